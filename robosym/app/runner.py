"""The step runner: one step of the registry (:data:`robosym.app.steps.STEPS`) in its
transactions, ``robosym base`` and graph_destruct, for :class:`robosym.app.model.Model`.

A step checks the model's phase, does its work, applies its edit, moves the phase by
compare-and-set and writes its pass-log row, all in one transaction (exp_form in
checkpointed batches, the phase moving in the last).  ``open_session(write=True)`` is the
Model's transaction (it takes the model's writer lock); ``model`` the model's name (None:
the database's only one).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from robosym.app import steps
from robosym.app.results import BaseResult, StepResult
from robosym.core import phases as ph
from robosym.core.model_info import ModelInfo
from robosym.core.opcount import OpCount
from robosym.db import records, store
from robosym.db.database import OpenSession
from robosym.db.expression_cache import ExpressionCache
from robosym.errors import InputError, PhaseError


@contextmanager
def gc_paused() -> Iterator[None]:
    """Python's cyclic garbage collector switched off for the block or the decorated
    function (and back on after it, if it was on): for a reduction step, graph_form and
    model_print.  They allocate millions of tuples and dictionaries that reference counting
    frees; the collector's passes over them (generation 2: every live object) cost z1's
    `run` about 0.7 CPU s of 5.8 and find next to nothing (its peak memory the same).
    Nothing depends on when a cycle is collected."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


@gc_paused()
def run_step(open_session: OpenSession, model: str | None, command: str,
             expect: tuple[int, int] | None, known_cost: OpCount | None,
             options: dict[str, Any], cache: ExpressionCache | None = None) -> StepResult:
    """Run the step ``command``.  ``expect``: the state the caller saw before (a different
    state now means another process moved the model); ``known_cost``: the operation count
    of the stored model if the caller has just measured it; ``cache``: the caller's
    expressions in memory (:mod:`robosym.db.expression_cache`), remembered after the commit."""
    st = steps.get(command)
    tr = st.transition
    t0 = time.perf_counter()
    cache = cache if cache is not None else ExpressionCache()
    ctx: dict[str, Any] = {"cache": cache}
    if st.batched is not None:
        b = st.batched
        with open_session(write=True) as s:
            info = check(s, model, st, expect)
            ctx = b.start(s, info, options, known_cost or steps.load_cost(s, info, cache),
                          store.count_rows(s, info.graph_id, info.expressions_id))
            ctx["cache"] = cache
        for k in b.remaining(ctx):
            with open_session(write=True) as s:
                info = check(s, model, st, expect)
                b.step(s, info, ctx, k)
    with open_session(write=True) as s:
        info = check(s, model, st, expect)
        started = store.now()
        if st.batched is not None:
            cp = ctx["cp"]
            before = OpCount(cp["before"]["mul"], cp["before"]["add"], cp["before"]["fn"])
            rows_before = cp["rows_before"]
            outcome = st.batched.finish(s, info, ctx)
        else:
            if st.run is None:
                raise RuntimeError(f"step {command!r} has no function")
            before = known_cost or steps.load_cost(s, info, cache)
            rows_before = store.count_rows(s, info.graph_id, info.expressions_id)
            outcome = st.run(steps.StepContext(s, info, options, before, cache))
        after = outcome.apply(s, info)
        written = outcome.edit.expressions if outcome.edit is not None else outcome.stored
        entry = None if written is None or info.expressions_id is None \
            else cache.pending(s, info.expressions_id, written)
        move_phase(s, info, tr)
        after_info = store.require_model(s, model)
        rows_after = store.count_rows(s, after_info.graph_id, after_info.expressions_id)
        seconds = time.perf_counter() - t0
        frm, to = ph.describe(*tr.source), ph.describe(*tr.target)
        records.log_pass(s, info.graph_id, st.method, started, seconds, frm, to,
                         rows_before, rows_after, before, after, outcome.note)
    if entry is not None:
        cache.put(entry)  # committed: the next step need not read them back
    return StepResult(command, st.method, frm, to, before, after, seconds, outcome.note,
                      outcome.cannot_pay, outcome.skipped)


def check(s: Session, model: str | None, st: steps.Step, expect: tuple[int, int] | None
          ) -> ModelInfo:
    """The model, if the step may run in its phase and nobody else moved it meanwhile."""
    info = store.require_model(s, model)
    state = (info.graph_phase, info.expr_phase)
    if expect is not None and state != expect:
        last = records.last_finished_step(s, info.graph_id)
        done = f"; {last}" if last else ""
        raise PhaseError(
            f"another robosym process is working on this model: its phase moved from "
            f"'{ph.describe(*expect)}' to '{ph.describe(*state)}' while this command "
            f"waited{done}; run 'robosym status' when it has finished")
    steps.check(st, *state)
    return info


def move_phase(s: Session, info: ModelInfo, tr: ph.Transition) -> None:
    """The transition's target phases, by compare-and-set from the phases found now."""
    now = store.require_model(s, info.model)
    if now.graph_phase != tr.graph_to:
        store.set_graph_phase(s, info.graph_id, now.graph_phase, tr.graph_to)
    if tr.expr_to != ph.NO_EXPRESSIONS and now.expressions_id is not None \
            and now.expr_phase != tr.expr_to:
        store.set_expr_phase(s, now.expressions_id, now.expr_phase, tr.expr_to)


def run_base(open_session: OpenSession, model: str | None, states: int | None,
             seed: int) -> BaseResult:
    """``robosym base`` (:meth:`robosym.app.model.Model.base`): Y at random states, stacked,
    the base parameters stored and logged."""
    from robosym.evaluation.evaluate import Plan
    from robosym.evaluation.states import make_state
    from robosym.formation.base_parameters import (
        DEFAULT_STATES,
        base_parameters,
        free_flyer_q,
        stacked,
    )
    from robosym.formation.regressor import parameter_names

    t0 = time.perf_counter()
    count = DEFAULT_STATES if states is None else int(states)
    if count < 1:
        raise InputError(f"--states must be at least 1, not {count}")
    with open_session(write=True) as s:
        info = store.require_model(s, model)
        steps.check_read("base", info.graph_phase)
        graph = store.load_graph(s, info.graph_id)
        if not any(e.quantity == "Y" for e in graph.elements):
            raise InputError("the model has no regressor Y: form it with --identification")
        started = store.now()
        plan = Plan(graph, info.options.get("parameters"))
        n = info.n
        floating = bool(info.options.get("floating"))

        def regressor(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
            if floating:  # the free-flyer's q: position, unit quaternion, joints
                q = free_flyer_q(q)
            return plan.evaluate(n, 0, make_state(n, 0, q, qd, qdd, nq=info.nq))["Y"]

        names = parameter_names(n - 6, True) if floating else parameter_names(n)
        bp = base_parameters(stacked(regressor, n, count, seed), names, count, seed)
        relations = bp.relations()
        records.save_base_parameters(s, info.graph_id, bp.base_names,
                                     [names[c] for c in bp.base], relations, bp.base)
        cost = steps.load_cost(s, info)
        phase = ph.describe(info.graph_phase, info.expr_phase)
        records.log_pass(s, info.graph_id, "base_parameters", started,
                         time.perf_counter() - t0, phase, phase, 0, 0, cost, cost,
                         f"b = {bp.b} of {len(names)} standard parameters, {count} states")
    return BaseResult(names, bp.base_names, relations, count, time.perf_counter() - t0)


def interruption(activity: tuple[str, tuple[int, int]] | None, state: tuple[int, int]) -> str:
    """A true one-line account of an interrupted command: ``activity`` the command running
    and the state it moves to (None: between steps), ``state`` the state read afterwards."""
    where = f"the model is in phase '{ph.describe(*state)}'"
    if activity is None:
        return f"robosym: interrupted between steps; every finished step was kept and " \
               f"{where} — run the same command again to go on"
    command, target = activity
    if state == target:
        return f"robosym: interrupted after '{command}' had completed; {where} — run " \
               "the same command again to go on"
    kept = " (its finished batches are kept)" if command == "expand" else ""
    return f"robosym: interrupted during '{command}'; nothing of it was written{kept} " \
           f"and {where} — run the same command again to resume"


def describe_interruption(close: Callable[[], None], open_session: OpenSession,
                          model: str | None, activity: tuple[str, tuple[int, int]] | None
                          ) -> str:
    """:func:`interruption` for the model as it is read now, its engines closed first (the
    interrupted connection may still be letting go: read up to three times)."""
    for attempt in range(3):
        close()
        try:
            with open_session() as s:
                info = store.model_info(s, model)
            state = (info.graph_phase, info.expr_phase) if info else (ph.NO_GRAPH, 0)
            return interruption(activity, state)
        except Exception:  # the database unreadable now: try again, then say what is known
            time.sleep(0.2 * (attempt + 1))
        finally:
            close()
    return "robosym: interrupted; run 'robosym status' to see where the model stands"


def destroy(open_session: OpenSession, model: str | None) -> str:
    """graph_destruct: remove the model (and its history) from the database, and nothing
    else, logging it; returns the model's name."""
    with open_session(write=True) as s:
        info = store.require_model(s, model)
        started = store.now()
        before = steps.load_cost(s, info)
        rows = store.count_rows(s, info.graph_id, info.expressions_id)
        store.delete_model(s, info)
        records.log_pass(s, None, "graph_destruct", started, 0.0,
                         ph.describe(info.graph_phase, info.expr_phase),
                         ph.describe(ph.NO_GRAPH, 0), rows, 0, before, OpCount(),
                         f"model {info.model} of {info.name}")
        return info.model
