"""``robosym status``: what a person (or a script, as JSON) wants to know of the stored
model — phase and next command, rows per table, variables by type and level, elements per
quantity, operation count and the model's pass log; ``robosym list``: one line per model of
the database.  Read-only queries."""

from __future__ import annotations

import json
from typing import Any

from sqlalchemy import ColumnElement, Select, func, select
from sqlalchemy.orm import Session

from robosym.app import steps
from robosym.app.results import ModelSummary, Status
from robosym.core import phases as ph
from robosym.core import quantities as qty
from robosym.core.graph import CalculatingGraph
from robosym.core.model_info import ModelInfo
from robosym.db import records, store
from robosym.db import schema as t

TABLES = (t.Mechanism, t.CalculatingGraph, t.GraphVariable, t.GraphAddend, t.GraphFactor,
          t.ModelElement, t.AnalyticExpressions, t.AnalyticVariable, t.AnalyticAddend,
          t.Factor, t.PassLog, t.BaseParameter, t.BaseRelation)


def variables_by_type_level(graph_id: int | ColumnElement[int]) -> Select[Any]:
    """(type, level, variables) of one graph, ordered: the status report's and the browser
    view's query (:mod:`robosym.interface.serve`; ``graph_id`` a number or a SQL expression)."""
    gv = t.GraphVariable
    # select of a list: Select[Any] on SQLAlchemy 2.0 and 2.1 alike (2.1 types select(a, b, c)
    # as Select[int, int, int], which 2.0's Select, of one argument, refuses; 2.1 reads
    # Select[Any] as one column, so the rows are read by name)
    columns: list[Any] = [gv.type, gv.level, func.count().label("variables")]
    return (select(*columns)
            .where(gv.graph_id == graph_id).group_by(gv.type, gv.level)
            .order_by(gv.type, gv.level))


def _rows(s: Session, tbl: Any, info: ModelInfo | None) -> int:
    """Rows of ``tbl`` that belong to the model (the whole table when there is none)."""
    q = select(func.count()).select_from(tbl)
    if info is not None:
        if tbl is t.Mechanism:
            q = q.where(tbl.id == info.mechanism_id)
        elif tbl is t.CalculatingGraph:
            q = q.where(tbl.id == info.graph_id)
        elif hasattr(tbl, "expressions_id"):
            q = q.where(tbl.expressions_id == info.expressions_id)
        else:
            q = q.where(tbl.graph_id == info.graph_id)
    return s.execute(q).scalar() or 0


def read_status(s: Session, db: str, model: str | None = None) -> Status:
    """The :class:`~robosym.app.results.Status` of the model ``model`` in ``db`` (default: its
    only one; None fields when the database holds no such model)."""
    info = store.model_info(s, model)
    counts = {tbl.__tablename__: _rows(s, tbl, info) for tbl in TABLES}
    if info is None:
        return Status(db, counts,
                      {"graph": ph.GRAPH_PHASE_NAMES[ph.NO_GRAPH],
                       "expressions": ph.EXPRESSION_PHASE_NAMES[0]},
                      steps.next_command(0, 0))
    log = records.pass_log(s, info.graph_id)
    graph = store.load_graph(s, info.graph_id)
    reduced = any(r["pass"].startswith("extraction_of_monomes") for r in log)
    by_type_level: dict[str, dict[str, int]] = {}
    for r in s.execute(variables_by_type_level(info.graph_id)):
        by_type_level.setdefault(str(r.type), {})[str(r.level)] = r.variables
    me = t.ModelElement
    stored = {q: c for q, c in s.execute(
        select(me.quantity, func.count()).where(me.graph_id == info.graph_id)
        .group_by(me.quantity))}
    n, k = info.n, info.n_constraints
    base = records.load_base_parameters(s, info.graph_id)
    expected = {q: qty.expected_count(q, n, k, len(base) if q == "Yb" else 0)
                for q in sorted(set(qty.BASE) | set(stored), key=qty.order_key)}
    return Status(
        database=db, tables=counts,
        phase={"graph": ph.GRAPH_PHASE_NAMES[info.graph_phase],
               "expressions": ph.EXPRESSION_PHASE_NAMES[info.expr_phase],
               "graph_code": info.graph_phase, "expressions_code": info.expr_phase},
        next=steps.next_command(info.graph_phase, info.expr_phase, reduced,
                                info.options.get(steps.PENDING_ROUND) or ()),
        pass_log=log, model=info.model, mechanism=info.name, joints=info.joint_names,
        joint_kinds=info.joint_kinds, n_constraints=k, reduced=reduced,
        variables_by_type_level=by_type_level,
        max_level=max((int(lv) for d in by_type_level.values() for lv in d), default=0),
        elements={q: _element_counts(q, expected[q], stored.get(q, 0))
                  for q in expected if expected[q]},
        forms=store.element_forms(s, info.graph_id),
        operations=steps.load_cost(s, info, graph=graph).as_dict(),
        operations_by_quantity=_by_quantity(info, graph),
        options={k2: v for k2, v in info.options.items() if k2 != "parameters"},
        parameters=info.options.get("parameters", {}),
        identification=_identification(info.n, base, bool(info.options.get("floating")))
        if info.options.get("identification")
        else None,
    )


def _element_counts(q: str, distinct: int, stored: int) -> dict[str, int]:
    """Stored and zero elements of quantity ``q``.  The forward-dynamics family stores the
    right-hand sides of its solve (core/quantities.py): their zeros are zeros of the
    right-hand side, not of the value (H⁻¹ of an identity is dense), so they are counted as
    ``zero_right_hand_sides``."""
    zero = "zero_right_hand_sides" if q in qty.FD_FAMILY else "structurally_zero"
    return {"distinct": distinct, "stored": stored, zero: distinct - stored}


def _by_quantity(info: ModelInfo, g: CalculatingGraph) -> dict[str, dict[str, int]]:
    """Each quantity's operation count alone, while the model is its calculating graph only
    (no analytic expressions: formed, or reduced); {} during a reduction."""
    from robosym.core.opcount import quantity_costs

    if info.expressions_id is not None and info.expr_phase != ph.NO_EXPRESSIONS:
        return {}
    return {q: c.as_dict() for q, c in quantity_costs(g, qty.order_key).items()}


def _identification(n: int, base: list[tuple[str, str, list[tuple[str, float]]]],
                    floating: bool = False) -> dict[str, object]:
    """The standard parameters in Y's column order and, after ``robosym base``, b and the
    relations β = π_b + K π_d."""
    from robosym.formation.regressor import parameter_names

    return {"standard_parameters": (parameter_names(n - 6, True) if floating
                                    else parameter_names(n)),
            "b": len(base) if base else None,
            "base_parameters": [
                {"name": name, "terms": [{"parameter": p, "coefficient": c} for p, c in terms]}
                for name, _, terms in base]}


def list_models(s: Session) -> list[ModelSummary]:
    """Every model of the database, in the order they were formed: name, mechanism, joints,
    phase, and the operation count after its last finished step (pass_log, set-based: no
    graph is loaded)."""
    cg, m, e, pl = t.CalculatingGraph, t.Mechanism, t.AnalyticExpressions, t.PassLog
    last = (select(pl.graph_id, func.max(pl.id).label("id"))
            .where(pl.graph_id.is_not(None)).group_by(pl.graph_id).subquery())
    rows = s.execute(
        select(cg.name, m.name.label("mechanism"), m.n_joints, cg.phase,
               e.phase.label("expr_phase"), pl.pass_name, pl.finished_at,
               (pl.mul_after + pl.add_after + pl.fn_after).label("ops"), m.options)
        .join(m, m.id == cg.mechanism_id)
        .outerjoin(e, e.graph_id == cg.id)
        .outerjoin(last, last.c.graph_id == cg.id)
        .outerjoin(pl, pl.id == last.c.id)
        .order_by(cg.id)
    )
    return [ModelSummary(
        r.name, r.mechanism, r.n_joints,
        ph.describe(r.phase, r.expr_phase if r.expr_phase is not None else ph.NO_EXPRESSIONS),
        r.ops, r.pass_name,
        r.finished_at.isoformat(timespec="seconds") if r.finished_at else None,
        list(json.loads(r.options or "{}").get(steps.PENDING_ROUND) or []))
        for r in rows]
