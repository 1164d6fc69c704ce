"""Reading and writing the in-memory model containers to the tables, in bulk.

Many rows are written by :func:`robosym.db.bulk.bulk_insert` (tuples: multi-row INSERTs, COPY
on PostgreSQL), never one ORM object per row; deletes are set-based.  Functions take a
session and never commit: the caller owns the transaction
(:func:`robosym.db.database.transaction`).

A database holds any number of models, each a mechanism and its calculating graph, named
by ``calculating_graph.name`` (unique; by default the mechanism's name).  Which model a
command means is decided once, by :func:`model_info` (the one named, or the only one).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    CursorResult,
    Executable,
    Select,
    delete,
    func,
    insert,
    select,
    text,
    update,
)
from sqlalchemy.orm import Session

from robosym.core import quantities as qty
from robosym.core.analytic import AnalyticExpressions, AnalyticVariable
from robosym.core.graph import (
    PARAMETER,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
    VariableType,
)
from robosym.core.mechanism import Mechanism
from robosym.core.model_info import ModelInfo
from robosym.core.phases import NO_EXPRESSIONS, NO_GRAPH
from robosym.db import schema as t
from robosym.db.bulk import bulk_insert
from robosym.errors import DatabaseError, InputError, PhaseError


def now() -> datetime:
    return datetime.now(UTC).replace(tzinfo=None)


def insert_id(session: Session, stmt: Executable) -> int:
    """Execute the one-row INSERT ``stmt``; the primary key of the new row."""
    res = session.execute(stmt)
    if not isinstance(res, CursorResult) or res.inserted_primary_key is None:
        raise RuntimeError("an INSERT of one row returned no primary key")
    return int(res.inserted_primary_key[0])


def rows_changed(session: Session, stmt: Executable) -> int:
    """Execute the UPDATE or DELETE ``stmt``; the number of rows it matched."""
    res = session.execute(stmt)
    if not isinstance(res, CursorResult):
        raise RuntimeError("an UPDATE or DELETE returned no row count")
    return res.rowcount


def model_names(session: Session) -> list[str]:
    """The names of the models the database holds, in the order they were formed."""
    return list(session.execute(
        select(t.CalculatingGraph.name).order_by(t.CalculatingGraph.id)).scalars())


def _listed(names: Sequence[str], most: int = 8) -> str:
    shown = ", ".join(names[:most])
    return shown + (f", … ({len(names) - most} more)" if len(names) > most else "")


def sole_model_name(session: Session) -> str | None:
    """The name of the database's only model; None if it holds none or several."""
    names = session.execute(select(t.CalculatingGraph.name).limit(2)).scalars().all()
    return names[0] if len(names) == 1 else None


def model_info(session: Session, model: str | None = None) -> ModelInfo | None:
    """The model a command works on: the one named ``model``, or (no name) the database's
    only model.  None if there is no such model; InputError if no name is given and the
    database holds several (the one place the choice is made)."""
    cg = t.CalculatingGraph
    if model is not None:
        g = session.execute(select(cg).where(cg.name == model)).scalars().first()
    else:
        found = session.execute(select(cg).order_by(cg.id).limit(2)).scalars().all()
        if len(found) > 1:
            names = model_names(session)
            raise InputError(f"the database holds {len(names)} models ({_listed(names)}); "
                             "choose one with --model NAME (or ROBOSYM_MODEL)")
        g = found[0] if found else None
    if g is None:
        return None
    m = session.get(t.Mechanism, g.mechanism_id)
    if m is None:
        raise DatabaseError(f"the calculating graph {g.id} refers to mechanism "
                            f"{g.mechanism_id}, which the database does not hold")
    e = session.execute(
        select(t.AnalyticExpressions).where(t.AnalyticExpressions.graph_id == g.id)
    ).scalars().first()
    return ModelInfo(
        mechanism_id=m.id,
        graph_id=g.id,
        name=m.name,
        joint_names=json.loads(m.joint_names),
        joint_kinds=json.loads(m.joint_kinds),
        n=m.n_joints,
        n_constraints=m.n_constraints,
        graph_phase=g.phase,
        expressions_id=e.id if e else None,
        expr_phase=e.phase if e else NO_EXPRESSIONS,
        options=json.loads(m.options),
        model=g.name,
    )


def require_model(session: Session, model: str | None = None) -> ModelInfo:
    """:func:`model_info`, or PhaseError if there is no such model."""
    info = model_info(session, model)
    if info is None:
        if model is None:
            raise PhaseError("the database holds no model; run 'robosym form MECHANISM' first")
        names = model_names(session)
        held = f" (it holds {_listed(names)})" if names else " (it holds none)"
        raise PhaseError(f"the database holds no model named {model!r}{held}; run "
                         f"'robosym form MECHANISM --model {model}' first")
    return info


def phases(session: Session) -> tuple[int, int]:
    info = model_info(session)
    if info is None:
        return NO_GRAPH, NO_EXPRESSIONS
    return info.graph_phase, info.expr_phase


def delete_model(session: Session, info: ModelInfo) -> None:
    """graph_destruct: remove one model, its mechanism included, and its pass log (the
    history belongs to the model: a graph id may be used again by the next model).  Other
    models are not touched; tables keyed by calculating_graph.id with ON DELETE CASCADE go
    with the graph row."""
    gid = info.graph_id
    expressions = select(t.AnalyticExpressions.id).where(t.AnalyticExpressions.graph_id == gid)
    session.execute(delete(t.PassLog).where(t.PassLog.graph_id == gid))
    _delete_expression_rows(session, expressions)
    for gtable in (t.AnalyticExpressions, t.BaseRelation, t.BaseParameter, t.ModelElement,
                   t.GraphFactor, t.GraphAddend, t.GraphVariable, t.PassCheckpoint):
        session.execute(delete(gtable).where(gtable.graph_id == gid))
    session.execute(delete(t.CalculatingGraph).where(t.CalculatingGraph.id == gid))
    session.execute(delete(t.Mechanism).where(t.Mechanism.id == info.mechanism_id))


def stored_source(session: Session, info: ModelInfo) -> tuple[str, str, str]:
    """The model's mechanism as it was given: (source document, its format, its name)."""
    m = session.get(t.Mechanism, info.mechanism_id)
    if m is None:
        raise PhaseError(f"the database holds no mechanism for the model {info.model}")
    return m.source_document, m.source_format, m.name


def save_model(
    session: Session, mech: Mechanism, graph: CalculatingGraph, phase: int, options: dict[str, Any],
    name: str | None = None,
) -> int:
    """Insert the mechanism and its calculating graph, the model ``name`` (default: the
    mechanism's name); returns the graph id."""
    opts = dict(options)
    opts["parameters"] = {
        v.name: v.value for v in graph.variables if v.type == PARAMETER and v.value is not None
    }
    mech_id = insert_id(session, insert(t.Mechanism).values(
            name=mech.name,
            source_format=mech.source_format,
            source_document=mech.source_text,
            # the model's coordinates: the joints less the mimic joints (robosym.formation.mimic)
            joint_names=json.dumps(mech.coordinate_names),
            joint_kinds=json.dumps(mech.coordinate_kinds),
            n_joints=mech.n_coordinates,
            n_constraints=mech.n_constraints,
            options=json.dumps(opts),
            created_at=now(),
    ))
    graph_id = insert_id(session, insert(t.CalculatingGraph).values(
        name=name or mech.name, mechanism_id=mech_id, phase=phase, updated_at=now()))
    write_graph(session, graph_id, graph)
    return int(graph_id)


def write_graph(session: Session, graph_id: int, graph: CalculatingGraph) -> None:
    """Insert every variable, addend, factor and element of ``graph`` (bulk).  An element of
    a quantity that is not in the table of quantities is a DatabaseError (nothing written)."""
    for name in {e.quantity for e in graph.elements}:
        if not qty.is_quantity(name) or len(name) > t.QUANTITY_WIDTH:
            raise DatabaseError(f"an element of {name!r}, a name not in the table of "
                                "quantities (robosym.core.quantities), cannot be stored")
    insert_variables(session, graph_id, graph.variables, {}, marked=0)
    insert_addends(session, graph_id, graph.addends)
    bulk_insert(session, t.ModelElement.__table__,
                ("graph_id", "quantity", "i", "j", "k", "variable_code", "form"),
                [(graph_id, e.quantity, e.i, e.j, e.k, e.code, "recursive")
                 for e in graph.elements])


def insert_variables(session: Session, graph_id: int, variables: Iterable[Variable],
                     levels: dict[int, int], marked: int) -> None:
    """Insert graph variables, at ``levels[code]`` where given (else their own level)."""
    bulk_insert(session, t.GraphVariable.__table__,
                ("graph_id", "code", "name", "type", "level", "value", "input_kind",
                 "input_index", "marked"),
                [(graph_id, v.code, v.name, v.type, levels.get(v.code, v.level), v.value,
                  v.input_kind, v.input_index, marked) for v in variables])


def new_ids(session: Session, table: Any, n: int) -> list[int]:
    """``n`` new primary keys of ``table`` (graph_addend, analytic_addend), ascending.  On a
    server they come from the column's sequence, so that writers of different models, who
    run at the same time there, never take the same ids; on SQLite (one writer at a time)
    they follow the largest id."""
    if n == 0:
        return []
    if session.get_bind().dialect.name == "postgresql":
        return sorted(session.execute(text(
            "SELECT nextval(pg_get_serial_sequence(:t, 'id')) FROM generate_series(1, :n)"),
            {"t": table.__tablename__, "n": n}).scalars())
    start = (session.execute(select(func.max(table.id))).scalar() or 0) + 1
    return list(range(start, start + n))


def insert_addends(session: Session, graph_id: int, addends: Sequence[Addend]) -> None:
    """Insert graph addends and their factor rows, assigning addend ids in one go."""
    ids = new_ids(session, t.GraphAddend, len(addends))
    bulk_insert(session, t.GraphAddend.__table__, ("id", "graph_id", "code", "value"),
                [(aid, graph_id, a.code, a.value) for aid, a in zip(ids, addends, strict=True)])
    bulk_insert(session, t.GraphFactor.__table__,
                ("addend_id", "position", "graph_id", "variable_code"),
                [(aid, pos, graph_id, f) for aid, a in zip(ids, addends, strict=True)
                 for pos, f in enumerate(a.factors)])


# Stored integer -> VariableType (a tuple index: the graph has up to ~10⁵ variables).
_VARIABLE_TYPES: tuple[VariableType, ...] = tuple(VariableType)


def load_graph(session: Session, graph_id: int) -> CalculatingGraph:
    """Read the whole calculating graph back into memory (addends in level order)."""
    gv = t.GraphVariable
    variables = [
        Variable(r.code, r.name, _VARIABLE_TYPES[r.type], r.level, r.value, r.input_kind,
                 r.input_index)
        for r in session.execute(
            select(gv.code, gv.name, gv.type, gv.level, gv.value, gv.input_kind, gv.input_index)
            .where(gv.graph_id == graph_id)
            .order_by(gv.level, gv.code)
        )
    ]
    factors: dict[int, list[int]] = {}
    for aid, code in session.execute(
        select(t.GraphFactor.addend_id, t.GraphFactor.variable_code)
        .where(t.GraphFactor.graph_id == graph_id)
        .order_by(t.GraphFactor.addend_id, t.GraphFactor.position)
    ):
        factors.setdefault(aid, []).append(code)
    addends = [
        Addend(code, value, tuple(factors.get(aid, ())))
        for aid, code, value in session.execute(
            select(t.GraphAddend.id, t.GraphAddend.code, t.GraphAddend.value)
            .where(t.GraphAddend.graph_id == graph_id)
            .order_by(t.GraphAddend.id)
        )
    ]
    return CalculatingGraph(variables, addends, load_elements(session, graph_id))


def load_elements(session: Session, graph_id: int) -> list[Element]:
    """The model's elements (which variable is H[i,j], C[i][j][k], ...), in a fixed order."""
    me = t.ModelElement
    return [
        Element(r.quantity, r.i, r.j, r.k, r.variable_code)
        for r in session.execute(
            select(me.quantity, me.i, me.j, me.k, me.variable_code)
            .where(me.graph_id == graph_id)
            .order_by(me.quantity, me.i, me.j, me.k)
        )
    ]


def element_forms(session: Session, graph_id: int) -> dict[str, str]:
    """Which form (recursive / expanded) each quantity's elements are kept in."""
    me = t.ModelElement
    out: dict[str, set[str]] = {}
    for q, form in session.execute(
        select(me.quantity, me.form).where(me.graph_id == graph_id).distinct()
    ):
        out.setdefault(q, set()).add(form)
    return {q: "+".join(sorted(f)) for q, f in out.items()}


def replace_graph(session: Session, graph_id: int, graph: CalculatingGraph,
                  forms: dict[str, str] | None = None) -> None:
    """Replace the stored graph's variables, addends and elements by ``graph`` (set-based
    deletes, then bulk inserts), keeping each element's recorded form unless ``forms`` gives
    a new one per quantity."""
    old_forms = element_forms(session, graph_id)
    session.execute(delete(t.ModelElement).where(t.ModelElement.graph_id == graph_id))
    session.execute(delete(t.GraphFactor).where(t.GraphFactor.graph_id == graph_id))
    session.execute(delete(t.GraphAddend).where(t.GraphAddend.graph_id == graph_id))
    session.execute(delete(t.GraphVariable).where(t.GraphVariable.graph_id == graph_id))
    write_graph(session, graph_id, graph)
    merged = {**old_forms, **(forms or {})}
    for q, form in merged.items():
        session.execute(
            update(t.ModelElement)
            .where(t.ModelElement.graph_id == graph_id, t.ModelElement.quantity == q)
            .values(form=form)
        )


def set_graph_phase(session: Session, graph_id: int, phase_from: int, phase_to: int) -> None:
    """Compare-and-set of the graph's phase: exactly one row must move."""
    moved = rows_changed(session,
        update(t.CalculatingGraph)
        .where(t.CalculatingGraph.id == graph_id, t.CalculatingGraph.phase == phase_from)
        .values(phase=phase_to, updated_at=now())
    )
    if moved != 1:
        raise PhaseError("the model's phase changed while this command ran; run it again")


def count_rows(session: Session, graph_id: int, expressions_id: int | None = None) -> int:
    """Rows the model occupies now (graph variables, addends, factors; analytic rows too)."""
    n = 0
    for table in (t.GraphVariable, t.GraphAddend, t.GraphFactor):
        n += session.execute(
            select(func.count()).select_from(table).where(table.graph_id == graph_id)
        ).scalar() or 0
    if expressions_id is not None:
        for table2 in (t.AnalyticVariable, t.AnalyticAddend, t.Factor):
            n += session.execute(
                select(func.count()).select_from(table2)
                .where(table2.expressions_id == expressions_id)
            ).scalar() or 0
    return n


# -- analytic expressions ------------------------------------------------------------------

def save_expressions(session: Session, graph_id: int, a: AnalyticExpressions, phase: int) -> int:
    eid = insert_id(session, insert(t.AnalyticExpressions).values(graph_id=graph_id, phase=phase))
    write_expressions(session, eid, a)
    return eid


def write_expressions(session: Session, expressions_id: int, a: AnalyticExpressions) -> None:
    bulk_insert(session, t.AnalyticVariable.__table__,
                ("expressions_id", "code", "kind", "name", "value", "graph_code"),
                [(expressions_id, v.code, v.kind, v.name, None, v.graph_code)
                 for v in a.variables.values()])
    ids = new_ids(session, t.AnalyticAddend, sum(len(expr) for expr in a.expressions.values()))
    addends = [(code, mono, coef) for code, expr in a.expressions.items()
               for mono, coef in expr.items()]
    bulk_insert(session, t.AnalyticAddend.__table__, ("id", "expressions_id", "code", "value"),
                [(aid, expressions_id, code, coef)
                 for aid, (code, _, coef) in zip(ids, addends, strict=True)])
    bulk_insert(session, t.Factor.__table__,
                ("addend_id", "variable_code", "expressions_id", "degree"),
                [(aid, var, expressions_id, degree)
                 for aid, (_, mono, _) in zip(ids, addends, strict=True) for var, degree in mono])


def load_expressions(session: Session, expressions_id: int) -> AnalyticExpressions:
    av = t.AnalyticVariable.__table__
    variables = {
        r.code: AnalyticVariable(r.code, r.kind, r.name, r.graph_code)
        for r in session.execute(
            select(av.c.code, av.c.kind, av.c.name, av.c.graph_code)
            .where(av.c.expressions_id == expressions_id)
        )
    }
    monos: dict[int, list[tuple[int, int]]] = {}
    for aid, var, degree in session.execute(
        select(t.Factor.addend_id, t.Factor.variable_code, t.Factor.degree)
        .where(t.Factor.expressions_id == expressions_id)
    ):
        monos.setdefault(aid, []).append((var, degree))
    expressions: dict[int, dict[tuple[tuple[int, int], ...], float]] = {}
    for aid, code, value in session.execute(
        select(t.AnalyticAddend.id, t.AnalyticAddend.code, t.AnalyticAddend.value)
        .where(t.AnalyticAddend.expressions_id == expressions_id)
        .order_by(t.AnalyticAddend.id)
    ):
        mono = tuple(sorted(monos.get(aid, ())))
        expressions.setdefault(code, {})[mono] = value
    for v in variables.values():
        if v.kind == "main":
            expressions.setdefault(v.code, {})
    return AnalyticExpressions(variables, expressions)


def _delete_expression_rows(session: Session, ids: Select[Any] | list[int]) -> None:
    """The factors, addends and variables of the analytic expressions ``ids``."""
    for table in (t.Factor, t.AnalyticAddend, t.AnalyticVariable):
        session.execute(delete(table).where(table.expressions_id.in_(ids)))


def replace_expressions(session: Session, expressions_id: int, a: AnalyticExpressions) -> None:
    _delete_expression_rows(session, [expressions_id])
    write_expressions(session, expressions_id, a)


def set_expr_phase(session: Session, expressions_id: int, phase_from: int, phase_to: int) -> None:
    moved = rows_changed(session,
        update(t.AnalyticExpressions)
        .where(t.AnalyticExpressions.id == expressions_id,
               t.AnalyticExpressions.phase == phase_from)
        .values(phase=phase_to)
    )
    if moved != 1:
        raise PhaseError("the expressions' phase changed while this command ran; run it again")


def destroy_expressions(session: Session, expressions_id: int) -> None:
    """exp_destruct."""
    _delete_expression_rows(session, [expressions_id])
    session.execute(delete(t.AnalyticExpressions).where(t.AnalyticExpressions.id == expressions_id))
