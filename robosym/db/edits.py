"""What a reduction step changes (:class:`GraphEdit`) and the one function that writes it to
the stored model (:func:`apply_edit`: bulk inserts, set-based deletes and updates).

A pass (:mod:`robosym.passes`) computes in memory; its step in :mod:`robosym.app.steps` returns a
GraphEdit, and the runner applies it inside the step's transaction.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

from sqlalchemy import Table, bindparam, delete, select, update
from sqlalchemy.orm import Session

from robosym.core.analytic import AnalyticExpressions
from robosym.core.graph import Addend, CalculatingGraph, Variable, compute_levels
from robosym.core.model_info import ModelInfo
from robosym.db import schema as t
from robosym.db import store


@dataclass
class GraphEdit:
    """What a reduction step changes, applied by :func:`apply_edit`.

    Either ``graph`` replaces the whole calculating graph (``forms``: the form each quantity
    is now kept in), or ``new_variables`` are added and the variables in ``rewritten`` get new
    addends (levels are recomputed, changed rows only).  ``expressions`` replaces the
    analytic expressions; ``destroy_expressions`` is exp_destruct."""

    new_variables: list[Variable] = field(default_factory=list)
    rewritten: dict[int, list[Addend]] = field(default_factory=dict)
    graph: CalculatingGraph | None = None
    forms: dict[str, str] | None = None
    expressions: AnalyticExpressions | None = None
    destroy_expressions: bool = False


def apply_edit(session: Session, info: ModelInfo, g: CalculatingGraph | None,
               edit: GraphEdit) -> None:
    """Write ``edit`` to the stored model (bulk inserts, set-based deletes and updates).

    ``g``: the graph as stored, in memory (needed for a partial edit; changed in place)."""
    if edit.graph is not None:
        store.replace_graph(session, info.graph_id, edit.graph, forms=edit.forms)
    elif edit.new_variables or edit.rewritten:
        if g is None:
            raise ValueError("a partial edit needs the stored graph")
        _rewrite(session, info.graph_id, g, edit.rewritten, edit.new_variables)
    if info.expressions_id is not None:
        if edit.destroy_expressions:
            store.destroy_expressions(session, info.expressions_id)
        elif edit.expressions is not None:
            store.replace_expressions(session, info.expressions_id, edit.expressions)


def _rewrite(session: Session, graph_id: int, g: CalculatingGraph,
             new_addends: dict[int, list[Addend]], new_vars: list[Variable]) -> None:
    """Replace the addends of some variables and add new (marked) variables, then recompute
    every level and update the rows whose level changed."""
    old_levels = {v.code: v.level for v in g.variables}
    g.variables.extend(new_vars)
    g.addends = [a for a in g.addends if a.code not in new_addends]
    for adds in new_addends.values():
        g.addends.extend(adds)
    levels = compute_levels(g)
    store.insert_variables(session, graph_id, new_vars, levels, marked=1)
    codes = list(new_addends)
    for i in range(0, len(codes), 500):
        chunk = codes[i:i + 500]
        ids = select(t.GraphAddend.id).where(t.GraphAddend.graph_id == graph_id,
                                             t.GraphAddend.code.in_(chunk))
        session.execute(delete(t.GraphFactor).where(t.GraphFactor.addend_id.in_(ids)))
        session.execute(delete(t.GraphAddend).where(t.GraphAddend.graph_id == graph_id,
                                                    t.GraphAddend.code.in_(chunk)))
    store.insert_addends(session, graph_id, [a for adds in new_addends.values() for a in adds])
    changed = [{"g": graph_id, "c": c, "lv": lv} for c, lv in levels.items()
               if c in old_levels and old_levels[c] != lv]
    if changed:
        gv = cast(Table, t.GraphVariable.__table__)
        session.execute(update(gv).where(gv.c.graph_id == bindparam("g"),
                                         gv.c.code == bindparam("c"))
                        .values(level=bindparam("lv")), changed)



