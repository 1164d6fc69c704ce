"""The library behind the CLI: one function per command.

Each function opens the database, runs in one transaction (compare-and-set phase moves in the
same transaction as the writes) and returns plain data; the CLI only formats it.  Errors are
:class:`robosym.errors.RobosymError` subclasses.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sqlalchemy import func, insert, select
from sqlalchemy.orm import Session

from robosym import phases as ph
from robosym import schema as t
from robosym import store
from robosym.database import (
    ensure_database,
    init_database,
    open_engine,
    transaction,
    upgrade_database,
)
from robosym.errors import DatabaseError, PhaseError
from robosym.evaluate import State, batch_values, num_values
from robosym.opcount import OpCount, graph_cost

# -- opening -------------------------------------------------------------------------------


def init(db: str) -> str:
    return init_database(db)


def upgrade(db: str) -> tuple[str | None, str]:
    return upgrade_database(db)


# -- graph_form ----------------------------------------------------------------------------


@dataclass
class FormResult:
    name: str
    joints: list[str]
    variables: int
    addends: int
    factors: int
    seconds: float
    warnings: list[str] = field(default_factory=list)
    cost: OpCount = field(default_factory=OpCount)


def form(db: str, mechanism_path: str, *, replace: bool = False, numeric: bool = False,
         symbolic_inertia: bool = False) -> FormResult:
    """graph_form: load the mechanism, form its model by Newton–Euler into the calculating
    graph (phase Starting graph)."""
    from robosym.loaders import load_mechanism
    from robosym.newton_euler import form_graph

    t0 = time.perf_counter()
    mech = load_mechanism(mechanism_path)  # validate before touching the database
    if numeric:
        mech = mech.numeric()
    graph = form_graph(mech, symbolic_inertia=symbolic_inertia)
    ensure_database(db)
    engine = open_engine(db, write=True)
    try:
        with transaction(engine) as s:
            info = store.model_info(s)
            if info is not None:
                if not replace:
                    raise PhaseError(
                        f"the database already holds the model of '{info.name}' (phase "
                        f"'{ph.describe(info.graph_phase, info.expr_phase)}'); "
                        "use 'robosym form --replace' to overwrite it"
                    )
                store.delete_model(s)
            started = store.now()
            gid = store.save_model(
                s, mech, graph, ph.STARTING_GRAPH,
                {"numeric": numeric, "symbolic_inertia": symbolic_inertia,
                 "source_path": str(mechanism_path)},
            )
            cost = graph_cost(graph)
            rows = store.count_rows(s, gid)
            _log(s, gid, "graph_form", started, time.perf_counter() - t0,
                 ph.describe(ph.NO_GRAPH, 0), ph.describe(ph.STARTING_GRAPH, 0),
                 0, rows, OpCount(), cost, "; ".join(mech.warnings))
    finally:
        engine.dispose()
    return FormResult(
        mech.name, mech.joint_names, len(graph.variables), len(graph.addends),
        sum(len(a.factors) for a in graph.addends), time.perf_counter() - t0,
        list(mech.warnings), cost,
    )


def _log(s: Session, graph_id: int | None, name: str, started: Any, seconds: float,
         phase_from: str, phase_to: str, rows_before: int, rows_after: int,
         before: OpCount, after: OpCount, note: str = "") -> None:
    s.execute(insert(t.PassLog).values(
        graph_id=graph_id, pass_name=name, started_at=started, finished_at=store.now(),
        seconds=seconds, phase_from=phase_from, phase_to=phase_to,
        rows_before=rows_before, rows_after=rows_after,
        mul_before=before.mul, add_before=before.add, fn_before=before.fn,
        mul_after=after.mul, add_after=after.add, fn_after=after.fn, note=note,
    ))


# -- the reduction passes ------------------------------------------------------------------

@dataclass
class PassResult:
    command: str
    method: str
    phase_from: str
    phase_to: str
    before: OpCount
    after: OpCount
    seconds: float
    note: str


def run_pass(db: str, command: str, options: Mapping[str, Any] | None = None,
             known_cost: OpCount | None = None) -> PassResult:
    """Run one reduction step: check its phase, do its work, log it and move the phase, all
    in one transaction.  ``known_cost``: the model's operation count if the caller has just
    measured it (the previous step's result), which spares recounting it."""
    from robosym import pipeline

    options = dict(options or {})
    batched = pipeline.BATCHED.get(command)
    fn = None if batched is not None else pipeline.PASSES[command]
    engine = open_engine(db, write=True)
    try:
        t0 = time.perf_counter()
        if batched is not None:
            # Checkpointed batches, each its own transaction; the phase moves at the end.
            with transaction(engine) as s:
                info = store.require_model(s)
                tr = ph.check(command, info.graph_phase, info.expr_phase)
                ctx = batched.start(s, info, options, known_cost or current_cost(s, info),
                                    store.count_rows(s, info.graph_id, info.expressions_id))
            for b in batched.remaining(ctx):
                with transaction(engine) as s:
                    info = store.require_model(s)
                    ph.check(command, info.graph_phase, info.expr_phase)
                    batched.step(s, info, ctx, b)
        with transaction(engine) as s:
            info = store.require_model(s)
            tr = ph.check(command, info.graph_phase, info.expr_phase)
            started = store.now()
            if batched is not None:
                cp = ctx["cp"]
                before = OpCount(cp["before"]["mul"], cp["before"]["add"], cp["before"]["fn"])
                rows_before = cp["rows_before"]
                note = batched.finish(s, info, ctx)
            else:
                assert fn is not None
                before = known_cost or current_cost(s, info)
                rows_before = store.count_rows(s, info.graph_id, info.expressions_id)
                note = fn(s, info, options)
            info2 = store.require_model(s)
            if info2.graph_phase != tr.graph_to:
                store.set_graph_phase(s, info.graph_id, info.graph_phase, tr.graph_to)
            if tr.expr_to != ph.NO_EXPRESSIONS and info2.expressions_id is not None \
                    and info2.expr_phase != tr.expr_to:
                store.set_expr_phase(s, info2.expressions_id, info2.expr_phase, tr.expr_to)
            info3 = store.require_model(s)
            if isinstance(note, tuple):
                note, after = note
            elif command == "choose":
                after = before  # marking changes no expression
            else:
                after = current_cost(s, info3)
            rows_after = store.count_rows(s, info3.graph_id, info3.expressions_id)
            seconds = time.perf_counter() - t0
            _log(s, info.graph_id, tr.method, started, seconds,
                 ph.describe(tr.graph_from, tr.expr_from), ph.describe(tr.graph_to, tr.expr_to),
                 rows_before, rows_after, before, after, note)
            return PassResult(command, tr.method, ph.describe(tr.graph_from, tr.expr_from),
                              ph.describe(tr.graph_to, tr.expr_to), before, after, seconds, note)
    finally:
        engine.dispose()


def current_cost(s: Session, info: store.ModelInfo) -> OpCount:
    """Operation count of what is stored now: the analytic expressions while they exist
    (plus the graph part they do not cover), else the calculating graph."""
    from robosym import pipeline

    return pipeline.model_cost(s, info)


def reduce(db: str, options: Mapping[str, Any] | None = None,
           progress: Callable[[PassResult], None] | None = None) -> list[PassResult]:
    """Run every reduction step that remains from the current phase."""
    engine = open_engine(db, write=False)
    try:
        with transaction(engine) as s:
            info = store.require_model(s)
            todo = ph.remaining(info.graph_phase, info.expr_phase)
    finally:
        engine.dispose()
    if not todo:
        raise PhaseError(
            f"nothing to reduce in phase '{ph.describe(info.graph_phase, info.expr_phase)}'"
        )
    results: list[PassResult] = []
    for tr in todo:
        r = run_pass(db, tr.command, options, results[-1].after if results else None)
        results.append(r)
        if progress:
            progress(r)
    return results


# -- num_values ----------------------------------------------------------------------------


def evaluate(db: str, st: State, params: Mapping[str, float] | None = None,
             batch: bool | None = None) -> tuple[store.ModelInfo, dict[str, Any]]:
    """num_values for one state (level-ordered queries, values written to the database) or
    for many (the NumPy plan)."""
    use_batch = st.count > 1 if batch is None else batch
    engine = open_engine(db, write=not use_batch)
    try:
        with transaction(engine) as s:
            info = store.require_model(s)
            ph.check_read("eval", info.graph_phase)
            if use_batch:
                out = batch_values(s, info, st, params)
            else:
                out = num_values(s, info, st, params)
            return info, out
    finally:
        engine.dispose()


def model(db: str) -> store.ModelInfo:
    engine = open_engine(db, write=False)
    try:
        with transaction(engine) as s:
            return store.require_model(s)
    finally:
        engine.dispose()


# -- status and destroy --------------------------------------------------------------------


def status(db: str) -> dict[str, Any]:
    """Phase, counts per table, variables by type and level, operation count, pass log."""
    engine = open_engine(db, write=False)
    try:
        with transaction(engine) as s:
            info = store.model_info(s)
            counts = {
                tbl.__tablename__: s.execute(select(func.count()).select_from(tbl)).scalar() or 0
                for tbl in (t.Mechanism, t.CalculatingGraph, t.GraphVariable, t.GraphAddend,
                            t.GraphFactor, t.ModelElement, t.AnalyticExpressions,
                            t.AnalyticVariable, t.AnalyticAddend, t.Factor, t.PassLog)
            }
            log = [
                {
                    "pass": r.pass_name, "started": r.started_at.isoformat(timespec="seconds"),
                    "seconds": round(r.seconds, 3), "from": r.phase_from, "to": r.phase_to,
                    "rows_before": r.rows_before, "rows_after": r.rows_after,
                    "before": OpCount(r.mul_before, r.add_before, r.fn_before).as_dict(),
                    "after": OpCount(r.mul_after, r.add_after, r.fn_after).as_dict(),
                    "note": r.note,
                }
                for r in s.execute(select(t.PassLog).order_by(t.PassLog.id)).scalars()
            ]
            out: dict[str, Any] = {"database": db, "tables": counts, "pass_log": log}
            if info is None:
                out.update({"phase": {"graph": ph.GRAPH_PHASE_NAMES[ph.NO_GRAPH],
                                      "expressions": ph.EXPRESSION_PHASE_NAMES[0]},
                            "next": ph.next_command(0, 0)})
                return out
            gv = t.GraphVariable
            by_type_level: dict[str, dict[str, int]] = {}
            for typ, lvl, cnt in s.execute(
                select(gv.type, gv.level, func.count())
                .where(gv.graph_id == info.graph_id).group_by(gv.type, gv.level)
            ):
                by_type_level.setdefault(str(typ), {})[str(lvl)] = cnt
            me = t.ModelElement
            stored = {q: c for q, c in s.execute(
                select(me.quantity, func.count()).where(me.graph_id == info.graph_id)
                .group_by(me.quantity))}
            n, k = info.n, info.n_constraints
            expected = {"H": n * (n + 1) // 2, "C": n * n * (n + 1) // 2, "G": n,
                        "B": n * k, "P": n}
            elements = {
                q: {"distinct": expected[q], "stored": stored.get(q, 0),
                    "structurally_zero": expected[q] - stored.get(q, 0)}
                for q in expected if expected[q]
            }
            out.update({
                "model": info.name,
                "joints": info.joint_names,
                "joint_kinds": info.joint_kinds,
                "n_constraints": k,
                "phase": {"graph": ph.GRAPH_PHASE_NAMES[info.graph_phase],
                          "expressions": ph.EXPRESSION_PHASE_NAMES[info.expr_phase],
                          "graph_code": info.graph_phase, "expressions_code": info.expr_phase},
                "next": ph.next_command(info.graph_phase, info.expr_phase),
                "variables_by_type_level": by_type_level,
                "max_level": max((int(lv) for d in by_type_level.values() for lv in d), default=0),
                "elements": elements,
                "forms": store.element_forms(s, info.graph_id),
                "operations": current_cost(s, info).as_dict(),
                "options": {k2: v for k2, v in info.options.items() if k2 != "parameters"},
                "parameters": info.options.get("parameters", {}),
            })
            return out
    finally:
        engine.dispose()


def destroy(db: str) -> str:
    """graph_destruct: remove the model from the database."""
    engine = open_engine(db, write=True)
    try:
        with transaction(engine) as s:
            info = store.require_model(s)
            started = store.now()
            before = current_cost(s, info)
            rows = store.count_rows(s, info.graph_id, info.expressions_id)
            store.delete_model(s)
            _log(s, None, "graph_destruct", started, 0.0,
                 ph.describe(info.graph_phase, info.expr_phase), ph.describe(ph.NO_GRAPH, 0),
                 rows, 0, before, OpCount())
            return info.name
    finally:
        engine.dispose()


def write_file(path: str, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename, so that a killed or
    failed write never leaves half a program behind."""
    import os
    import tempfile

    from robosym.errors import InputError

    target = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent or ".")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from exc


def parse_params(items: Sequence[str]) -> dict[str, float]:
    """NAME=VALUE pairs from the command line."""
    from robosym.errors import InputError

    out = {}
    for item in items:
        name, sep, val = item.partition("=")
        if not sep or not name:
            raise InputError(f"--param wants NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = float(val)
        except ValueError as exc:
            raise InputError(f"--param {name}: {val!r} is not a number") from exc
    return out


def load_json_arg(text: str, name: str) -> Any:
    from robosym.errors import InputError

    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{name} is not valid JSON: {exc.msg}") from exc


def complete(db: str, request: Any, params: Mapping[str, float] | None = None) -> dict[str, Any]:
    """Closed chains: complete a configuration from the independent joints
    ({"q": [...], "independent": [1-based joint numbers]}) and report the loop residual."""
    from robosym.closure import complete_configuration, loop_residual
    from robosym.errors import InputError
    from robosym.loaders import load_mechanism_text

    info = model(db)
    if not info.n_constraints:
        raise InputError("the model has no closure; --complete is for closed chains")
    if not isinstance(request, dict) or "q" not in request or "independent" not in request:
        raise InputError('--complete wants {"q": [...], "independent": [1-based joints]}')
    engine = open_engine(db, write=False)
    try:
        with transaction(engine) as s:
            m = s.get(t.Mechanism, info.mechanism_id)
            assert m is not None
            mech = load_mechanism_text(m.source_document, m.source_format, m.name)
    finally:
        engine.dispose()
    if params:
        mech.parameters.update(params)
    independent = [int(i) - 1 for i in request["independent"]]
    if any(i < 0 or i >= info.n for i in independent):
        raise InputError(f"independent joints must be numbers 1..{info.n}")
    q = complete_configuration(mech, [float(x) for x in request["q"]], independent)
    return {"q": [float(x) for x in q],
            "residual": [float(x) for x in loop_residual(mech, q)]}


def print_model(db: str, lang: str, quantities: Sequence[str], name: str | None = None) -> str:
    """model_print: the model as text, Python or C (``name``: the function's name)."""
    from robosym.printing import print_model as _print

    engine = open_engine(db, write=False)
    try:
        with transaction(engine) as s:
            info = store.require_model(s)
            ph.check_read("print", info.graph_phase, ph.PRINT_PHASES)
            return _print(s, info, lang, list(quantities), name)
    finally:
        engine.dispose()


def run(db: str, mechanism_path: str, *, lang: str = "c", output: str | None = None,
        plot: str | None = None) -> list[str]:
    """The main job: form, reduce, print; returns the report."""
    from robosym.errors import InputError

    if plot:  # fail before the long work if matplotlib is missing
        import importlib.util

        from robosym.plot import MISSING

        if importlib.util.find_spec("matplotlib") is None:
            raise InputError(MISSING)
    r = form(db, mechanism_path, replace=True, numeric=False)
    lines = [f"{r.name}: {len(r.joints)} joints ({', '.join(r.joints)})",
             f"{'step':40} {'mul':>7} {'add':>7} {'fn':>4} {'total':>7}",
             f"{'graph_form':40} {r.cost.mul:7d} {r.cost.add:7d} {r.cost.fn:4d} {r.cost.total:7d}"]
    steps: list[Any] = [r]
    for res in reduce(db):
        steps.append(res)
        a = res.after
        lines.append(f"{res.method:40} {a.mul:7d} {a.add:7d} {a.fn:4d} {a.total:7d}")
    code = print_model(db, lang, [])
    if output:
        write_file(output, code)
        lines.append(f"wrote {lang} code to {output}")
    else:
        lines.append(code)
    if plot:
        from robosym.plot import plot_passes

        lines.append(f"wrote the operations per pass to {plot_passes(steps, plot, title=r.name)}")
    lines.append(f"model database: {db} (inspect with 'robosym status --db {db}' or sqlite3)")
    return lines


__all__ = ["DatabaseError"]
