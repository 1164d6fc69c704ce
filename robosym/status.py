"""``robosym status``: what a person (or a script, as JSON) wants to know of the stored
model — phase and next command, rows per table, variables by type and level, elements per
quantity, operation count and the model's pass log.  Read-only queries."""

from __future__ import annotations

from sqlalchemy import ColumnElement, Select, func, select
from sqlalchemy.orm import Session

from robosym import phases as ph
from robosym import quantities as qty
from robosym import schema as t
from robosym import steps, store
from robosym.results import Status

TABLES = (t.Mechanism, t.CalculatingGraph, t.GraphVariable, t.GraphAddend, t.GraphFactor,
          t.ModelElement, t.AnalyticExpressions, t.AnalyticVariable, t.AnalyticAddend,
          t.Factor, t.PassLog, t.BaseParameter, t.BaseRelation)


def variables_by_type_level(graph_id: int | ColumnElement[int]) -> Select[int, int, int]:
    """(type, level, variables) of one graph, ordered: the status report's and the browser
    view's query (:mod:`robosym.serve`; ``graph_id`` a number or a SQL expression)."""
    gv = t.GraphVariable
    return (select(gv.type, gv.level, func.count().label("variables"))
            .where(gv.graph_id == graph_id).group_by(gv.type, gv.level)
            .order_by(gv.type, gv.level))


def read_status(s: Session, db: str) -> Status:
    """The :class:`~robosym.results.Status` of the model in ``db`` (None fields when the
    database holds no model)."""
    info = store.model_info(s)
    counts = {
        tbl.__tablename__: s.execute(select(func.count()).select_from(tbl)).scalar() or 0
        for tbl in TABLES
    }
    if info is None:
        return Status(db, counts,
                      {"graph": ph.GRAPH_PHASE_NAMES[ph.NO_GRAPH],
                       "expressions": ph.EXPRESSION_PHASE_NAMES[0]},
                      steps.next_command(0, 0))
    log = store.pass_log(s, info.graph_id)
    reduced = any(r["pass"].startswith("extraction_of_monomes") for r in log)
    by_type_level: dict[str, dict[str, int]] = {}
    for typ, lvl, cnt in s.execute(variables_by_type_level(info.graph_id)):
        by_type_level.setdefault(str(typ), {})[str(lvl)] = cnt
    me = t.ModelElement
    stored = {q: c for q, c in s.execute(
        select(me.quantity, func.count()).where(me.graph_id == info.graph_id)
        .group_by(me.quantity))}
    n, k = info.n, info.n_constraints
    base = store.load_base_parameters(s, info.graph_id)
    expected = {q: qty.expected_count(q, n, k, len(base) if q == "Yb" else 0)
                for q in sorted(set(qty.BASE) | set(stored), key=qty.order_key)}
    return Status(
        database=db, tables=counts,
        phase={"graph": ph.GRAPH_PHASE_NAMES[info.graph_phase],
               "expressions": ph.EXPRESSION_PHASE_NAMES[info.expr_phase],
               "graph_code": info.graph_phase, "expressions_code": info.expr_phase},
        next=steps.next_command(info.graph_phase, info.expr_phase, reduced),
        pass_log=log, model=info.name, joints=info.joint_names,
        joint_kinds=info.joint_kinds, n_constraints=k, reduced=reduced,
        variables_by_type_level=by_type_level,
        max_level=max((int(lv) for d in by_type_level.values() for lv in d), default=0),
        elements={q: {"distinct": expected[q], "stored": stored.get(q, 0),
                      "structurally_zero": expected[q] - stored.get(q, 0)}
                  for q in expected if expected[q]},
        forms=store.element_forms(s, info.graph_id),
        operations=steps.load_cost(s, info).as_dict(),
        options={k2: v for k2, v in info.options.items() if k2 != "parameters"},
        parameters=info.options.get("parameters", {}),
        identification=_identification(info.n, base) if info.options.get("identification")
        else None,
    )


def _identification(n: int, base: list[tuple[str, str, list[tuple[str, float]]]]
                    ) -> dict[str, object]:
    """The standard parameters in Y's column order and, after ``robosym base``, b and the
    relations β = π_b + K π_d."""
    from robosym.regressor import parameter_names

    return {"standard_parameters": parameter_names(n),
            "b": len(base) if base else None,
            "base_parameters": [
                {"name": name, "terms": [{"parameter": p, "coefficient": c} for p, c in terms]}
                for name, _, terms in base]}
