"""What a model records beside its graph: the pass log (each step run, with its times and
operation counts) and the base parameters of ``robosym base``.

Like :mod:`robosym.db.store`, these functions take a session and never commit; the caller owns
the transaction.  Both kinds of rows are keyed by the model's graph id and go with the model
(:func:`robosym.db.store.delete_model`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sqlalchemy import (
    delete,
    insert,
    select,
)
from sqlalchemy.orm import Session

from robosym.core.opcount import OpCount
from robosym.db import schema as t
from robosym.db.bulk import bulk_insert
from robosym.db.store import now


def log_pass(s: Session, graph_id: int | None, name: str, started: Any, seconds: float,
             phase_from: str, phase_to: str, rows_before: int, rows_after: int,
             before: OpCount, after: OpCount, note: str = "") -> None:
    """One pass_log row: what ran, when, how long, rows and operation counts around it."""
    s.execute(insert(t.PassLog).values(
        graph_id=graph_id, pass_name=name, started_at=started, finished_at=now(),
        seconds=seconds, phase_from=phase_from, phase_to=phase_to,
        rows_before=rows_before, rows_after=rows_after,
        mul_before=before.mul, add_before=before.add, fn_before=before.fn,
        mul_after=after.mul, add_after=after.add, fn_after=after.fn, note=note,
    ))


def pass_log(s: Session, graph_id: int) -> list[dict[str, Any]]:
    """The model's pass log, oldest first, as plain dictionaries (status, JSON)."""
    return [
        {
            "pass": r.pass_name, "started": r.started_at.isoformat(timespec="seconds"),
            "seconds": round(r.seconds, 3), "from": r.phase_from, "to": r.phase_to,
            "rows_before": r.rows_before, "rows_after": r.rows_after,
            "before": OpCount(r.mul_before, r.add_before, r.fn_before).as_dict(),
            "after": OpCount(r.mul_after, r.add_after, r.fn_after).as_dict(),
            "note": r.note,
        }
        for r in s.execute(select(t.PassLog).where(t.PassLog.graph_id == graph_id)
                           .order_by(t.PassLog.id)).scalars()
    ]


def last_finished_step(s: Session, graph_id: int) -> str:
    """"its last finished step is METHOD at TIME UTC" from the model's pass log ("" if none)."""
    last = s.execute(select(t.PassLog.pass_name, t.PassLog.finished_at)
                     .where(t.PassLog.graph_id == graph_id)
                     .order_by(t.PassLog.id.desc()).limit(1)).first()
    if last is None:
        return ""
    return f"its last finished step is {last[0]} at {last[1].isoformat(timespec='seconds')} UTC"


def save_base_parameters(session: Session, graph_id: int, names: Sequence[str],
                         standards: Sequence[str],
                         relations: Sequence[Sequence[tuple[str, float]]],
                         base_columns: Sequence[int]) -> int:
    """Replace the model's base parameters (rows of base_parameter and base_relation) and
    its base regressor Yb: Yb[i, a] is the variable of Y[i, base_columns[a]], with its form;
    the elements carry b in k.  Returns the number of Yb elements."""
    me = t.ModelElement
    session.execute(delete(t.BaseRelation).where(t.BaseRelation.graph_id == graph_id))
    session.execute(delete(t.BaseParameter).where(t.BaseParameter.graph_id == graph_id))
    session.execute(delete(me).where(me.graph_id == graph_id, me.quantity == "Yb"))
    bulk_insert(session, t.BaseParameter.__table__, ("graph_id", "position", "name", "standard"),
                [(graph_id, a, name, std)
                 for a, (name, std) in enumerate(zip(names, standards, strict=True))])
    bulk_insert(session, t.BaseRelation.__table__,
                ("graph_id", "position", "standard", "coefficient"),
                [(graph_id, a, std, k) for a, terms in enumerate(relations) for std, k in terms])
    b = len(base_columns)
    where = {c: a for a, c in enumerate(base_columns)}
    rows = [
        (graph_id, "Yb", r.i, where[r.j], b, r.variable_code, r.form)
        for r in session.execute(
            select(me.i, me.j, me.variable_code, me.form)
            .where(me.graph_id == graph_id, me.quantity == "Y"))
        if r.j in where
    ]
    bulk_insert(session, me.__table__,
                ("graph_id", "quantity", "i", "j", "k", "variable_code", "form"), rows)
    return len(rows)


def load_base_parameters(session: Session, graph_id: int
                         ) -> list[tuple[str, str, list[tuple[str, float]]]]:
    """(name, standard, [(standard, coefficient)]) of each base parameter, in β's order
    (empty when ``robosym base`` has not run)."""
    rel: dict[int, list[tuple[str, float]]] = {}
    br = t.BaseRelation
    for pos, std, k in session.execute(
        select(br.position, br.standard, br.coefficient).where(br.graph_id == graph_id)
    ):
        rel.setdefault(pos, []).append((std, float(k)))
    bp = t.BaseParameter
    out = []
    for pos, name, std in session.execute(
        select(bp.position, bp.name, bp.standard).where(bp.graph_id == graph_id)
        .order_by(bp.position)
    ):
        terms = rel.get(pos, [])
        terms.sort(key=lambda x: (x[0] != std,))  # its own standard parameter first
        out.append((name, std, terms))
    return out
