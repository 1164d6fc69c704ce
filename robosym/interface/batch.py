"""``robosym run-many``: form, reduce and print many models with N worker processes against
one database.

The inputs are mechanism files, globs of them, or *sweep files*: a YAML (or JSON) document
whose top level is a ``sweep`` mapping that names one mechanism (YAML or JSON) and lists
variants of its parameters::

    sweep:
      mechanism: planar_2r.yaml      # relative to the sweep file
      numeric: true                  # form each variant with its values substituted
                                     # (default true; false keeps the parameters symbolic
                                     # and the variants differ only in nominal values)
      variants:                      # each: parameters to override, optionally a name
        - {name: short, parameters: {l1: 0.5}}
        - parameters: {l1: 1.5, m2: 3.0}
      grid:                          # and/or every combination of these values
        l1: [0.5, 1.0]
        m2: [1.0, 2.0]

A variant's model is named ``name`` or ``<mechanism>-<k>`` (k = 1, 2, … over the variants,
then the grid, zero-padded).  A model is named after its mechanism otherwise, so two inputs
of one mechanism name collide (the second is reported as failed).

Every model is run by :meth:`robosym.app.model.Model.run` in a worker process with its own
engine: a model already reduced is not reduced again (only printed), one half-reduced
resumes where it stopped, a new one is formed.  So a killed batch, run again, finishes only
what was left.  A model that fails — an error, or its worker process dies — is reported and
the others go on.  On SQLite the workers' write transactions queue (BEGIN IMMEDIATE, up to
the busy timeout, which the workers raise to 600 s unless ROBOSYM_BUSY_TIMEOUT is set); on
PostgreSQL each locks only its model (:func:`robosym.db.database.lock_model`).
"""

from __future__ import annotations

import contextlib
import glob
import itertools
import json
import multiprocessing as mp
import os
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

import yaml

from robosym import printing
from robosym.core.options import FormOptions
from robosym.db.database import ensure_database
from robosym.errors import InputError, RobosymError

WORKER_BUSY_TIMEOUT = "600"


@dataclass
class Task:
    """One model of the batch: its name, where it comes from, and either a mechanism file
    (``path``) or a generated document (``text`` in ``fmt``); ``error``: refused already."""

    name: str
    source: str
    path: str | None = None
    text: str | None = None
    fmt: str = "yaml"
    numeric: bool = False
    error: str | None = None


@dataclass
class ModelRun:
    """One model's outcome in the batch: ``status`` is formed (formed and reduced now),
    resumed (reduced from where an earlier run stopped), complete (already reduced: only
    printed) or failed (``error`` says why)."""

    name: str
    source: str
    status: str
    error: str = ""
    joints: int = 0
    ops_formed: int | None = None
    ops_reduced: int | None = None
    steps: int = 0
    form_seconds: float = 0.0
    reduce_seconds: float = 0.0
    seconds: float = 0.0
    output: str | None = None
    worker: int | None = None


@dataclass
class BatchResult:
    """Every model's outcome, in input order, and the wall time of the batch."""

    models: list[ModelRun]
    workers: int
    seconds: float
    database: str = ""
    counts: dict[str, int] = field(default_factory=dict)

    @property
    def failed(self) -> list[ModelRun]:
        return [r for r in self.models if r.status == "failed"]

    def as_dict(self) -> dict[str, Any]:
        return {"database": self.database, "workers": self.workers,
                "seconds": round(self.seconds, 3), "counts": self.counts,
                "models_per_minute": round(self.per_minute(), 2),
                "models": [asdict(r) for r in self.models]}

    def per_minute(self) -> float:
        done = sum(1 for r in self.models if r.status != "failed")
        return 60.0 * done / self.seconds if self.seconds > 0 else 0.0


# -- the inputs ------------------------------------------------------------------------------


def _read_sweep(path: Path) -> dict[str, Any] | None:
    """The ``sweep`` mapping of ``path`` if it is a sweep file, else None."""
    if path.suffix.lower() not in (".yaml", ".yml", ".json"):
        return None
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None  # not readable as a sweep: let the mechanism loader say what is wrong
    if not isinstance(doc, dict) or "sweep" not in doc:
        return None
    sweep = doc["sweep"]
    if not isinstance(sweep, dict):
        raise InputError(f"{path}: 'sweep' must be a mapping (mechanism, variants, grid)")
    return sweep


def _sweep_tasks(path: Path, sweep: dict[str, Any]) -> list[Task]:
    unknown = sorted(set(sweep) - {"mechanism", "numeric", "variants", "grid"})
    if unknown:
        raise InputError(f"{path}: unknown sweep key {unknown[0]!r} (mechanism, numeric, "
                         "variants, grid)")
    mech = sweep.get("mechanism")
    if not isinstance(mech, str):
        raise InputError(f"{path}: sweep.mechanism must name a YAML or JSON mechanism file")
    base = (path.parent / mech) if not Path(mech).is_absolute() else Path(mech)
    if base.suffix.lower() not in (".yaml", ".yml", ".json"):
        raise InputError(f"{path}: sweep.mechanism {mech!r}: only YAML and JSON mechanisms "
                         "have named parameters to vary")
    try:
        doc = yaml.safe_load(base.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise InputError(f"{path}: cannot read sweep.mechanism {mech!r}: {exc}") from exc
    if not isinstance(doc, dict):
        raise InputError(f"{path}: sweep.mechanism {mech!r} is not a mechanism document")
    numeric = sweep.get("numeric", True)
    if not isinstance(numeric, bool):
        raise InputError(f"{path}: sweep.numeric must be true or false")
    params = doc.get("parameters") or {}
    variants: list[tuple[str | None, dict[str, Any]]] = []
    for k, v in enumerate(sweep.get("variants") or []):
        if not isinstance(v, dict) or not set(v) <= {"name", "parameters"} \
                or not isinstance(v.get("parameters", {}), dict):
            raise InputError(f"{path}: sweep.variants[{k}] must be {{name, parameters: "
                             "{NAME: VALUE}}}")
        variants.append((v.get("name"), dict(v.get("parameters") or {})))
    grid = sweep.get("grid") or {}
    if not isinstance(grid, dict) or not all(isinstance(x, list) and x for x in grid.values()):
        raise InputError(f"{path}: sweep.grid must map parameter names to lists of values")
    for combo in itertools.product(*grid.values()):
        variants.append((None, dict(zip(grid, combo, strict=True))))
    if not variants:
        raise InputError(f"{path}: the sweep lists no variants (variants or grid)")
    mech_name = str(doc.get("name") or base.stem)
    width = len(str(len(variants)))
    tasks = []
    for k, (name, values) in enumerate(variants, start=1):
        for p, val in values.items():
            if p not in params:
                raise InputError(f"{path}: variant {k}: {mech!r} has no parameter {p!r} "
                                 f"(it has {', '.join(params) or 'none'})")
            if isinstance(val, bool) or not isinstance(val, int | float):
                raise InputError(f"{path}: variant {k}: {p} must be a number, not {val!r}")
        varied = dict(doc)
        varied["parameters"] = {**params, **values}
        tasks.append(Task(name=str(name) if name else f"{mech_name}-{k:0{width}d}",
                          source=f"{path.name}#{k}", text=yaml.safe_dump(varied, sort_keys=False),
                          fmt="json" if base.suffix.lower() == ".json" else "yaml",
                          numeric=numeric))
    return tasks


def _file_task(path: Path, accept_invalid_inertia: bool = False) -> Task:
    from robosym.loaders import load_mechanism

    try:
        mech = load_mechanism(path, accept_invalid_inertia)
    except RobosymError as exc:
        return Task(name=path.stem, source=str(path), path=str(path), error=str(exc))
    return Task(name=mech.name, source=str(path), path=str(path))


def expand_inputs(inputs: Sequence[str], accept_invalid_inertia: bool = False) -> list[Task]:
    """The batch's models from mechanism files, globs and sweep files, in the order given
    (a glob's matches sorted).  A model name given twice: the second is refused.
    ``accept_invalid_inertia``: as for :meth:`Model.form <robosym.app.model.Model.form>`
    (a file read to name its model)."""
    if not inputs:
        raise InputError("run-many needs at least one MECHANISM (a file, a glob or a sweep)")
    tasks: list[Task] = []
    for arg in inputs:
        if glob.has_magic(arg):
            paths = sorted(glob.glob(arg))
            if not paths:
                raise InputError(f"{arg}: no file matches")
        else:
            if not Path(arg).is_file():
                raise InputError(f"{arg}: no such file")
            paths = [arg]
        for p in map(Path, paths):
            sweep = _read_sweep(p)
            tasks.extend(_sweep_tasks(p, sweep) if sweep is not None
                         else [_file_task(p, accept_invalid_inertia)])
    seen: dict[str, str] = {}
    for task in tasks:
        if task.error is None and task.name in seen:
            task.error = (f"model name {task.name!r} is already taken in this batch by "
                          f"{seen[task.name]}")
        seen.setdefault(task.name, task.source)
    return tasks


# -- one model (in a worker) -----------------------------------------------------------------


def run_task(db: str, task: Task, lang: str, out_dir: str | None,
             options: FormOptions | None = None) -> ModelRun:
    """Form, reduce and print one model (resuming it if it is in the database already), with
    the formation ``options`` (a sweep's variant: numeric)."""
    from robosym.app.model import Model
    from robosym.interface.terminal import write_output
    from robosym.loaders import load_mechanism_text

    t0 = time.perf_counter()
    r = ModelRun(task.name, task.source, "failed", worker=os.getpid())
    try:
        with Model(db, model=task.name) as m:
            mech: Any = task.path
            opts = FormOptions.of(options, numeric=task.numeric)
            if task.text is not None:
                mech = load_mechanism_text(task.text, task.fmt, task.source,
                                           opts.accept_invalid_inertia)
            res = m.run(mech, lang=lang, options=opts)
            if res.form is not None:
                r.status, r.form_seconds = "formed", res.form.seconds
                r.joints = len(res.form.joints)
            else:
                r.status = "resumed" if res.steps else "complete"
                r.joints = m.info().n
            r.steps = len(res.steps)
            r.reduce_seconds = sum(s.seconds for s in res.steps)
            st = m.status()
            r.ops_formed = next((e["after"]["total"] for e in st.pass_log
                                 if e["pass"] == "graph_form"), None)
            r.ops_reduced = res.steps[-1].after.total if res.steps else \
                st.operations["total"]
            if out_dir is not None:
                safe = task.name.replace(os.sep, "_").replace("/", "_")
                path = Path(out_dir) / (safe + printing.suffix(lang))
                r.output = write_output(str(path), res.code)
    except RobosymError as exc:
        r.status, r.error = "failed", str(exc)
    except Exception as exc:  # a bug in one model must not stop the batch: report it
        r.status, r.error = "failed", f"{type(exc).__name__}: {exc}"
    r.seconds = time.perf_counter() - t0
    return r


def _serve(conn: Connection, db: str, lang: str, out_dir: str | None,
           options: FormOptions | None = None) -> None:
    """A worker process: run the tasks the parent sends until it sends None."""
    os.environ.setdefault("ROBOSYM_BUSY_TIMEOUT", WORKER_BUSY_TIMEOUT)
    while True:
        try:
            task = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        if task is None:
            return
        conn.send(run_task(db, task, lang, out_dir, options))


# -- the batch (in the parent) ---------------------------------------------------------------


@dataclass
class _Worker:
    process: Any
    conn: Connection
    index: int | None = None  # the task it runs


Event = Callable[[str, ModelRun | Task, int], None]


def run_batch(db: str, tasks: Sequence[Task], *, workers: int = 1, lang: str = "c",
              out_dir: str | None = None, on_event: Event | None = None,
              options: FormOptions | None = None) -> BatchResult:
    """Run ``tasks`` with ``workers`` processes against ``db``, each model formed with
    ``options`` (:class:`~robosym.core.options.FormOptions`).  ``on_event(kind, what,
    pid)`` is called in this process with ("start", task, worker pid) when a model is
    handed to a worker and ("done", ModelRun, pid) when it has finished or failed."""
    if workers < 1:
        raise InputError(f"--workers must be at least 1, not {workers}")
    if lang not in printing.PRINTERS:
        raise InputError(f"unknown language {lang!r}")
    if out_dir is not None:
        try:
            Path(out_dir).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create {out_dir}: {exc.strerror or exc}") from exc
    t0 = time.perf_counter()
    ensure_database(db)  # once, here: workers creating it at once would race
    results: list[ModelRun | None] = [None] * len(tasks)
    pending: deque[int] = deque()
    for k, task in enumerate(tasks):
        if task.error is not None:
            results[k] = ModelRun(task.name, task.source, "failed", error=task.error)
            if on_event:
                on_event("done", results[k] or task, 0)
        else:
            pending.append(k)
    ctx = mp.get_context("spawn")  # no engine or thread of this process is inherited
    pool: list[_Worker] = []

    def start() -> None:
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_serve, args=(child, db, lang, out_dir, options), daemon=True)
        p.start()
        child.close()
        pool.append(_Worker(p, parent))

    def assign(w: _Worker) -> None:
        if pending:
            w.index = pending.popleft()
            w.conn.send(tasks[w.index])
            if on_event:
                on_event("start", tasks[w.index], w.process.pid)
        else:
            w.index = None
            with contextlib.suppress(OSError):
                w.conn.send(None)

    def finish(w: _Worker, r: ModelRun) -> None:
        if w.index is None:
            return
        results[w.index] = r
        if on_event:
            on_event("done", r, w.process.pid)

    try:
        for _ in range(min(workers, len(pending))):
            start()
        for w in pool:
            assign(w)
        while any(w.index is not None for w in pool):
            busy = [w for w in pool if w.index is not None]
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy])
            for w in busy:
                if w.conn in ready or w.process.sentinel in ready:
                    try:
                        got = w.conn.recv() if w.conn.poll() else None
                    except (EOFError, OSError):
                        got = None
                    if isinstance(got, ModelRun):
                        finish(w, got)
                        assign(w)
                        continue
                    if w.process.sentinel in ready or not w.process.is_alive():
                        w.process.join()
                        lost = tasks[w.index] if w.index is not None else None
                        if lost is not None:
                            code = w.process.exitcode
                            how = f"killed by signal {-code}" if code and code < 0 \
                                else f"exited with status {code}"
                            finish(w, ModelRun(lost.name, lost.source, "failed",
                                               error=f"its worker process {w.process.pid} "
                                               f"was {how}; run the batch again to resume it",
                                               worker=w.process.pid))
                        w.index = None
                        pool.remove(w)
                        w.conn.close()
                        if pending:
                            start()
                            assign(pool[-1])
    finally:
        for w in pool:
            if w.process.is_alive():
                with contextlib.suppress(OSError):
                    w.conn.send(None)
        for w in pool:
            w.process.join(timeout=5)
            if w.process.is_alive():
                w.process.terminate()
                w.process.join()
            w.conn.close()
    out = [r if r is not None else ModelRun(t.name, t.source, "failed", error="not run")
           for r, t in zip(results, tasks, strict=True)]
    counts: dict[str, int] = {}
    for r in out:
        counts[r.status] = counts.get(r.status, 0) + 1
    return BatchResult(out, workers, time.perf_counter() - t0, db, counts)


def format_table(b: BatchResult) -> str:
    """The summary table of a batch: one line per model, then the totals."""
    w = max([len("model"), *(len(r.name) for r in b.models)])
    lines = [f"{'model':{w}}  {'status':9}  {'joints':>6}  {'ops formed':>10}  "
             f"{'reduced':>8}  {'form s':>7}  {'reduce s':>8}  {'total s':>7}"]
    for r in b.models:
        ops_f = "" if r.ops_formed is None else str(r.ops_formed)
        ops_r = "" if r.ops_reduced is None else str(r.ops_reduced)
        line = (f"{r.name:{w}}  {r.status:9}  {r.joints:6d}  {ops_f:>10}  {ops_r:>8}  "
                f"{r.form_seconds:7.2f}  {r.reduce_seconds:8.2f}  {r.seconds:7.2f}")
        if r.error:
            line += f"  {r.error}"
        lines.append(line.rstrip())
    counts = ", ".join(f"{n} {k}" for k, n in sorted(b.counts.items()))
    lines.append(f"{len(b.models)} models ({counts}) with {b.workers} worker"
                 f"{'s' if b.workers != 1 else ''} in {b.seconds:.1f} s: "
                 f"{b.per_minute():.1f} models per minute")
    return "\n".join(lines)


def to_json(b: BatchResult) -> str:
    return json.dumps(b.as_dict(), indent=2)
