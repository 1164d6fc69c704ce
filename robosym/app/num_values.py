"""num_values: the stored model evaluated from the database, as the paper navigates it.

* :func:`num_values` navigates the database bottom-up: the type-2 inputs of the state are
  written into ``graph_variable.value``, then for each level one query reads the addends of
  that level's variables with their factors' values, and one bulk UPDATE writes the level's
  values.  One state at a time, so it holds the model's write lock while it runs.  Type-1
  parameters (given by ``params`` or nominal) are used from memory: their stored value is the
  nominal and is never changed.
* many states go through the in-memory :class:`~robosym.evaluation.evaluate.Plan`, compiled
  once from the stored graph (read only).

:func:`evaluate_model` and :func:`evaluate_batches` are the bodies of
:meth:`robosym.Model.evaluate` and :meth:`robosym.Model.evaluate_batches`; the arrays they give
are described in :mod:`robosym.evaluation.evaluate`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any, cast

import numpy as np
from sqlalchemy import Table, bindparam, select, update
from sqlalchemy.orm import Session

from robosym.app import steps
from robosym.core.graph import CONSTANT, PARAMETER, Element
from robosym.core.model_info import ModelInfo
from robosym.db import schema as t
from robosym.db.database import OpenSession
from robosym.db.store import load_elements, load_graph, require_model
from robosym.errors import InputError
from robosym.evaluation.evaluate import (
    Plan,
    assemble,
    needed_quantities,
    select_outputs,
    with_derived,
)
from robosym.evaluation.states import (
    PIECE,
    State,
    chunks,
    input_values,
    model_state,
    parameter_values,
    resolve_parameters,
)


def batch_plan(session: Session, info: ModelInfo,
               quantities: Iterable[str] | None = None) -> Plan:
    """The batch path's plan, compiled from the stored graph (only what ``quantities``
    reach, when given)."""
    return Plan(load_graph(session, info.graph_id), info.options.get("parameters"), quantities)


def num_values(session: Session, info: ModelInfo, st: State,
               params: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """The paper's num_values for one state: bottom-up, one query per level, values written
    into ``graph_variable.value``.  Returns arrays with a leading axis of length 1."""
    if st.count != 1:
        raise InputError("num_values evaluates one state; use the batch path for many")
    gid = info.graph_id
    gv = cast(Table, t.GraphVariable.__table__)
    ga = t.GraphAddend.__table__
    gf = t.GraphFactor.__table__
    values: dict[int, float] = {}
    # Inputs: parameters (given or nominal) and the state's coordinate quantities.  The
    # parameters' values are kept in memory only: a --param acts on this evaluation, the
    # stored graph_variable.value of a type-1 variable stays its nominal value.
    param_rows = [(r.code, r.name, r.value) for r in session.execute(
        select(gv.c.code, gv.c.name, gv.c.value)
        .where(gv.c.graph_id == gid, gv.c.type == PARAMETER))]
    values.update(resolve_parameters(param_rows, params, info.options.get("parameters")))
    param_codes = {code for code, _, _ in param_rows}
    inputs: dict[int, float] = {}
    mimic_inputs: dict[int, float] = {}  # their stored value is the multiplier: kept
    for code, kind, idx, stored in session.execute(
        select(gv.c.code, gv.c.input_kind, gv.c.input_index, gv.c.value)
        .where(gv.c.graph_id == gid, gv.c.type == 2)
    ):
        target = mimic_inputs if kind in ("msin", "mcos") else inputs
        target[code] = float(input_values(kind, idx, st, stored)[0])
    values.update(inputs)
    values.update(mimic_inputs)
    for code, val in session.execute(
        select(gv.c.code, gv.c.value).where(gv.c.graph_id == gid, gv.c.type == CONSTANT)
    ):
        values[code] = float(val or 0.0)
    upd = (
        update(gv)
        .where(gv.c.graph_id == bindparam("g"), gv.c.code == bindparam("c"))
        .values(value=bindparam("v"))
    )
    if inputs:
        session.execute(upd, [{"g": gid, "c": c, "v": v} for c, v in inputs.items()])
    max_level = session.execute(
        select(gv.c.level).where(gv.c.graph_id == gid).order_by(gv.c.level.desc()).limit(1)
    ).scalar() or 0
    fv = gv.alias("fv")
    # each level's addends (code, id, coefficient, factor), kept for the second stage
    kept: list[list[tuple[int, int, float, int | None]]] = []
    for level in range(1, max_level + 1):
        # One query: this level's addends, each with its factors' values (NULL: no factor).
        rows = session.execute(
            select(ga.c.code, ga.c.id, ga.c.value, gf.c.variable_code, fv.c.value)
            .select_from(
                ga.join(gv, (gv.c.graph_id == ga.c.graph_id) & (gv.c.code == ga.c.code))
                .outerjoin(gf, gf.c.addend_id == ga.c.id)
                .outerjoin(fv, (fv.c.graph_id == gf.c.graph_id) & (fv.c.code == gf.c.variable_code))
            )
            .where(gv.c.graph_id == gid, gv.c.level == level)
            .order_by(ga.c.id)
        ).all()
        level_vals: dict[int, float] = {}
        prods: dict[int, list[float]] = {}
        kept.append([(code, aid, coef, fcode) for code, aid, coef, fcode, _ in rows])
        for code, aid, coef, fcode, fval in rows:
            p = prods.get(aid)
            if p is None:
                p = prods[aid] = [code, coef]
            if fcode in param_codes or fcode in mimic_inputs:
                # the given or nominal value, or the mimic input's: not the stored one
                p[1] *= values[fcode]
            elif fval is not None:
                p[1] *= fval
        for code, prod in prods.values():
            level_vals[int(code)] = level_vals.get(int(code), 0.0) + prod
        if level_vals:
            session.execute(upd, [{"g": gid, "c": c, "v": v} for c, v in level_vals.items()])
            values.update(level_vals)
    stage2 = session.execute(
        select(gv.c.code, gv.c.input_kind, gv.c.input_index)
        .where(gv.c.graph_id == gid, gv.c.type == 2, gv.c.input_kind.in_(("qdd", "sigma")))
    ).all()

    def second(qdd: np.ndarray, sigma: np.ndarray | None) -> Callable[[int], float]:
        """The forward dynamics' second stage, in memory over the rows read above: the
        values at q̈ := ``qdd`` and, for a closed chain, σ := ``sigma`` (nothing written)."""
        vals = dict(values)
        for c, kind, i in stage2:
            if kind == "qdd":
                vals[c] = float(qdd[0, i])
            elif sigma is not None:
                vals[c] = float(sigma[0, i])
        for rows2 in kept:
            prods2: dict[int, list[float]] = {}
            for code, aid, coef, fcode in rows2:
                p2 = prods2.get(aid)
                if p2 is None:
                    p2 = prods2[aid] = [code, coef]
                if fcode is not None:
                    p2[1] *= vals.get(fcode, 0.0)
            level2: dict[int, float] = {}
            for lhs, prod in prods2.values():
                level2[int(lhs)] = level2.get(int(lhs), 0.0) + prod
            vals.update(level2)
        return lambda c: vals.get(c, 0.0)

    return assemble(load_elements(session, gid), lambda c: values.get(c, 0.0), info.n,
                    info.n_constraints, 1, st, None, second)


# -- a stored model's evaluation (the bodies of Model.evaluate and Model.evaluate_batches) ------


def _checked(info: ModelInfo, elements: list[Element], q: Any, qd: Any, qdd: Any, sigma: Any,
             wanted: Sequence[str] | None, tau: Any) -> tuple[State, list[str] | None]:
    """The checked state of the stored model and the outputs asked for (None: all)."""
    st = model_state(info, q, qd, qdd, sigma, tau)
    return st, select_outputs(wanted or (), elements, info.n_constraints, st, info.floating)


def evaluate_batches(session: OpenSession, model: str | None, q: Any, qd: Any = None,
                     qdd: Any = None, sigma: Any = None,
                     params: Mapping[str, float] | None = None,
                     wanted: Sequence[str] | None = None, chunk: int | None = None,
                     tau: Any = None) -> Iterator[dict[str, np.ndarray]]:
    """The batch path in pieces: the inputs are checked and the plan compiled now (only what
    ``wanted`` needs), then each step of the returned iterator evaluates the next ``chunk``
    states and gives their arrays (leading axis: those states)."""
    with session() as s:
        info = require_model(s, model)
        elements = load_elements(s, info.graph_id)
        st, want = _checked(info, elements, q, qd, qdd, sigma, wanted, tau)
        steps.check_read("eval", info.graph_phase)
        plan = batch_plan(s, info, needed_quantities(want, {e.quantity for e in elements}))
    n, k = info.n, info.n_constraints
    parameter_values(plan.graph, params, plan.nominal)  # a bad --param: refused now

    def pieces() -> Iterator[dict[str, np.ndarray]]:
        for sub in chunks(st, chunk or PIECE):
            yield with_derived(plan.evaluate_chunk(n, k, sub, params), sub, want,
                               not info.floating)

    return pieces()


def evaluate_model(session: OpenSession, model: str | None, q: Any, qd: Any = None,
                   qdd: Any = None, sigma: Any = None,
                   params: Mapping[str, float] | None = None, batch: bool | None = None,
                   wanted: Sequence[str] | None = None,
                   tau: Any = None) -> dict[str, np.ndarray]:
    """One state (q of shape (n,)) by :func:`num_values` (unless ``batch``), many (N, n) by
    the plan; the arrays have no batch axis for one state."""
    single = np.ndim(q) == 1
    if (not single) if batch is None else batch:
        parts = list(evaluate_batches(session, model, q, qd, qdd, sigma, params, wanted,
                                      tau=tau))
        out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    else:
        with session() as s:  # bad input is refused before waiting for the writer's lock
            info = require_model(s, model)
            elements = load_elements(s, info.graph_id) if wanted else []
        st, want = _checked(info, elements, q, qd, qdd, sigma, wanted, tau)
        with session(write=True) as s:
            info = require_model(s, model)
            steps.check_read("eval", info.graph_phase)
            out = with_derived(num_values(s, info, st, params), st, want, not info.floating)
    return {k: v[0] for k, v in out.items()} if single else out
