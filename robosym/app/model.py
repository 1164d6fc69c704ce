"""The library API: :class:`Model`, one object per model database.

    with robosym.Model("puma.db") as m:
        m.form("examples/puma560.yaml")
        m.reduce()
        H = m.evaluate(q=[0, 0.5, 0, 0, 0, 0])["H"]      # (6, 6) NumPy array
        code = m.print("c")

A database holds any number of models, each with a name (by default its mechanism's name).
``Model(db, model=NAME)`` works on the model NAME; ``Model(db)`` on the one it has formed or
run last, else on the database's only model (InputError if it holds several).

A Model owns its engines for its lifetime (close it, or use it as a context manager).  Each
method runs in its own transaction — a reduction step's writes, its compare-and-set phase
move and its pass-log row commit together — and returns plain data (dataclasses, NumPy
arrays, text).  The CLI (:mod:`robosym.interface.cli`) is a thin layer that formats what these
methods return.  Errors are :class:`robosym.errors.RobosymError` subclasses.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from sqlalchemy.engine import Engine
from sqlalchemy.orm import Session

from robosym.app import runner, steps
from robosym.app.options import prepare_mechanism
from robosym.app.results import BaseResult, FormResult, ModelSummary, RunResult, Status, StepResult
from robosym.core import phases as ph
from robosym.core.graph import CalculatingGraph
from robosym.core.mechanism import Mechanism
from robosym.core.model_info import ModelInfo
from robosym.core.opcount import OpCount, graph_cost
from robosym.core.options import FormOptions
from robosym.db import records, store
from robosym.db.database import (
    ensure_database,
    init_database,
    lock_model,
    open_engine,
    transaction,
    upgrade_database,
)
from robosym.db.expression_cache import ExpressionCache
from robosym.errors import DatabaseError, InputError, PhaseError, RobosymError

# -- the model -----------------------------------------------------------------------------


class Model:
    """A model database (SQLite path or SQLAlchemy URL) and one model in it: ``model``
    names it (None: the one this object formed or ran last, else the database's only one)."""

    def __init__(self, db: str = "model.db", model: str | None = None) -> None:
        self.db = db
        self.model = model
        self._formed: str | None = None  # the model form/run made (when ``model`` is None)
        self._engines: dict[bool, Engine] = {}
        # The analytic expressions of the last step, in memory (robosym.db.expression_cache).
        self._expressions = ExpressionCache()
        # The step in progress (command, the state it leaves), for a true message when the
        # user interrupts: see describe_interruption().
        self.activity: tuple[str, tuple[int, int]] | None = None

    # context management ------------------------------------------------------------------

    def __enter__(self) -> Model:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        for e in self._engines.values():
            e.dispose()
        self._engines.clear()

    def _engine(self, write: bool) -> Engine:
        # One engine at a time.  Measured on SQLite (WAL): with the read engine's pooled
        # connection still open, another process's BEGIN IMMEDIATE succeeded while this
        # process's write transaction was open, so writers did not exclude each other.
        # Switching between reading and writing therefore disposes the other engine.
        other = self._engines.pop(not write, None)
        if other is not None:
            other.dispose()
        if write not in self._engines:
            self._engines[write] = open_engine(self.db, write=write)
        return self._engines[write]

    @property
    def selected(self) -> str | None:
        """The name of the model this object works on (None: the database's only one)."""
        return self.model or self._formed

    @contextlib.contextmanager
    def session(self, write: bool = False, lock: str | None = None) -> Iterator[Session]:
        """One transaction; commits on success, rolls back on any error.  ``write``: BEGIN
        IMMEDIATE (SQLite) and the lock of one model (PostgreSQL: ``lock``, default the
        selected model; see :func:`robosym.db.database.lock_model`).  A writer that waited in
        vain for the lock is told what the other process last finished."""
        try:
            with transaction(self._engine(write)) as s:
                if write:
                    name = lock or self.selected or store.sole_model_name(s)
                    if name is not None:
                        lock_model(s, name)
                yield s
        except DatabaseError as exc:
            if not write or "busy" not in str(exc):
                raise
            raise DatabaseError(f"{exc}; {self._last_step()}") from exc

    def _last_step(self) -> str:
        try:
            with transaction(self._engine(False)) as s:
                info = store.model_info(s, self.selected)
                if info is None:
                    return "the database holds no such model yet"
                last = records.last_finished_step(s, info.graph_id)
        except RobosymError:
            return "the model could not be read either"
        where = f"the model of '{info.name}' is in phase " \
                f"'{ph.describe(info.graph_phase, info.expr_phase)}'"
        if not last:
            return where
        return f"another robosym process is working on this model: {where}, {last}"

    # database ------------------------------------------------------------------------------

    def init(self) -> str:
        """Create an empty model database at the current schema revision; returns it."""
        self.close()
        return init_database(self.db)

    def upgrade(self) -> tuple[str | None, str]:
        """Migrate an older database; returns (revision before, revision after)."""
        self.close()
        return upgrade_database(self.db)

    def info(self) -> ModelInfo:
        """The stored model (PhaseError if the database holds none)."""
        with self.session() as s:
            return store.require_model(s, self.selected)

    def graph(self) -> CalculatingGraph:
        """The stored calculating graph, in memory (it can be evaluated with
        :func:`robosym.evaluation.evaluate.evaluate_graph` and printed with
        :func:`robosym.printing.print_graph` without a database)."""
        with self.session() as s:
            return store.load_graph(s, store.require_model(s, self.selected).graph_id)

    def quantities(self) -> list[str]:
        """The quantities the stored model has elements of (H, C, G, B, P, Cm, T:…, J:…)."""
        with self.session() as s:
            info = store.require_model(s, self.selected)
            return sorted({e.quantity for e in store.load_elements(s, info.graph_id)})

    def _find(self, name: str) -> ModelInfo | None:
        """The model ``name`` if the database exists and holds it."""
        from robosym.db.database import is_uninitialised

        if is_uninitialised(self.db):
            return None
        with self.session() as s:
            return store.model_info(s, name)

    # graph_form ----------------------------------------------------------------------------

    def form(self, mechanism: str | Mechanism, *, replace: bool = False,
             options: FormOptions | None = None, **choices: Any) -> FormResult:
        """graph_form: load the mechanism (a YAML, JSON or URDF path, or a
        :class:`~robosym.core.mechanism.Mechanism`), form its model by Newton–Euler into the
        calculating graph (phase Starting graph), as the model named ``model`` (default: the
        mechanism's name).  Refuses to replace a stored model of that name unless
        ``replace``; other models are left as they are.  The formation choices are
        ``options`` (:class:`~robosym.core.options.FormOptions`) or its fields as keywords
        (``Model.form(path, coriolis_matrix=True)``).  ``mimic``: "coupled" (mimic joints
        follow their source, the model is in the independent coordinates) or "independent"
        (each mimic joint is a coordinate);
        see :mod:`robosym.formation.mimic`.  ``frames``: links (body names or 1-based numbers) whose
        pose T:<link> and Jacobian J:<link> are formed too; ``coriolis_matrix``: the
        Coriolis matrix Cm is formed too; ``forward_dynamics``: the forward dynamics FD
        (q̈ from τ, :mod:`robosym.formation.forward_dynamics`) is formed too; ``derivatives``:
        dP_dq, dP_dqd (and with the forward dynamics dFD_dq, dFD_dqd, dFD_dtau,
        :mod:`robosym.formation.derivatives`) are formed too; ``centroidal``: the centre of
        mass com, its Jacobian Jcom and the centroidal momentum map Ag
        (:mod:`robosym.formation.centroidal`).  ``identification``:
        the ten standard inertial parameters of every link and Ia, Fv, Fc, Fo of every joint are
        symbolic (their order: :func:`robosym.formation.regressor.parameter_names`) and the
        regressor Y is formed (``symbolic_inertia`` is its inertial half alone); then :meth:`base`.
        ``floating``: the root link floats, moved by Pinocchio's free-flyer joint
        (:mod:`robosym.formation.floating`: q has 7 + n entries, v and H 6 + n); a document or URDF
        may declare a floating base itself.  ``friction=False`` leaves the joint friction
        of the file out (URDF ``<dynamics damping friction>``, YAML ``friction``: P is the
        textbook rigid-body model); the armature stays (it is rotor inertia, part of H).
        Either way :attr:`FormResult.friction_joints` says how many joints carry friction in
        the file.  ``accept_invalid_inertia``: a file's inertia tensors that are not positive
        semi-definite are loaded as given (as Pinocchio loads them, with one warning)
        instead of refused."""
        from robosym.loaders import load_mechanism

        t0 = time.perf_counter()
        opts = FormOptions.of(options, **choices)
        loaded = mechanism if isinstance(mechanism, Mechanism) else \
            load_mechanism(mechanism, opts.accept_invalid_inertia)
        return self._form(loaded, mechanism if isinstance(mechanism, str) else None, opts,
                          replace, t0)

    @runner.gc_paused()
    def _form(self, loaded: Mechanism, source_path: str | None, opts: FormOptions,
              replace: bool, t0: float) -> FormResult:
        """:meth:`form` of a loaded mechanism (``source_path``: the file it was read from)."""
        from robosym.formation.newton_euler import form_graph

        mech = prepare_mechanism(loaded, opts)  # before the database
        friction_joints = mech.friction_joints()
        if not opts.friction:
            if opts.identification:
                raise InputError("--no-friction and --identification: the identification "
                                 "model's regressor has the friction parameters Fv, Fc, Fo "
                                 "of every joint; leave one of them out")
            mech = mech.without_friction()
        name = self.model or mech.name
        if not replace:
            found = self._find(name)
            if found is not None:
                self._refuse_replace(found)
        graph = form_graph(mech, opts)
        ensure_database(self.db)
        self.activity = ("form", ph.FORM.target)
        with self.session(write=True, lock=name) as s:
            info = store.model_info(s, name)
            if info is not None:
                if not replace:
                    self._refuse_replace(info)
                store.delete_model(s, info)
            started = store.now()
            stored = _settled(opts, loaded).stored()
            stored["source_path"] = source_path
            # for exp_form's budget (a mechanism built in memory stores no document to read)
            from robosym.passes.cost_gate import sum_angle_inputs, sum_angle_pairs

            stored["sum_angle_pairs"] = [list(p) for p in sum_angle_pairs(mech)]
            inputs = sum_angle_inputs(mech)
            stored["sum_angle_inputs"] = None if inputs is None else [list(p) for p in inputs]
            gid = store.save_model(s, mech, graph, ph.STARTING_GRAPH, stored, name=name)
            cost = graph_cost(graph)
            rows = store.count_rows(s, gid)
            records.log_pass(s, gid, "graph_form", started, time.perf_counter() - t0,
                           ph.describe(ph.NO_GRAPH, 0), ph.describe(ph.STARTING_GRAPH, 0),
                           0, rows, OpCount(), cost, "; ".join(mech.warnings))
        self.activity = None
        if self.model is None:
            self._formed = name
        return FormResult(
            mech.name, mech.coordinate_names, len(graph.variables), len(graph.addends),
            sum(len(a.factors) for a in graph.addends), time.perf_counter() - t0,
            list(mech.warnings), cost, mech.floating, friction_joints, mech.n, opts.friction,
        )

    def _refuse_replace(self, info: ModelInfo) -> None:
        named = f" named '{info.model}'" if info.model != info.name else ""
        raise PhaseError(
            f"the database {self.db} already holds the model of '{info.name}'{named} (phase "
            f"'{ph.describe(info.graph_phase, info.expr_phase)}'); use --replace to "
            "overwrite it, --model NAME to form another model, or another --db")

    # the reduction steps -------------------------------------------------------------------

    def step(self, command: str, *, expect: tuple[int, int] | None = None,
             known_cost: OpCount | None = None, **options: Any) -> StepResult:
        """Run one reduction step: check its phase, do its work, log it and move the phase,
        all in one transaction (exp_form: in checkpointed batches, the phase moving in the
        last; :func:`robosym.app.runner.run_step`).  ``expect``: the state the caller saw before
        (a different state now means another process moved the model); ``known_cost``: the
        operation count of the stored model if the caller has just measured it."""
        self.activity = (command, steps.get(command).transition.target)
        try:
            return runner.run_step(self.session, self.selected, command, expect, known_cost,
                                   options, self._expressions)
        finally:
            self.activity = None

    def redundant(self) -> StepResult:
        """redundant_operations (see :mod:`robosym.passes.redundant_operations`)."""
        return self.step("redundant")

    def choose(self, quantities: Sequence[str] = (), elements: Sequence[str] = ()
               ) -> StepResult:
        """graph_choice: mark the whole model (default) or quantities / single elements."""
        return self.step("choose", quantities=list(quantities), elements=list(elements))

    def expand(self, budget: int | None = None) -> StepResult:
        """exp_form, in checkpointed batches (an interrupted run resumes)."""
        return self.step("expand", budget=budget)

    def trig(self) -> StepResult:
        """trigonometric_ident."""
        return self.step("trig")

    def dedupe(self) -> StepResult:
        """neglect_ident + reconnect_ident."""
        return self.step("dedupe")

    def divide(self) -> StepResult:
        """divide_prod + connect_prod."""
        return self.step("divide")

    def extract(self) -> StepResult:
        """extraction_of_monomes + exp_destruct."""
        return self.step("extract")

    def reduce(self, quantities: Sequence[str] = (), elements: Sequence[str] = (),
               progress: Callable[[StepResult], None] | None = None,
               before_step: Callable[[str], None] | None = None) -> list[StepResult]:
        """Run every reduction step that remains from the current phase.  ``before_step``
        is called with each step's method name before it starts, ``progress`` with each
        result after it."""
        info = self.info()
        state = (info.graph_phase, info.expr_phase)
        pending = list(info.options.get(steps.PENDING_ROUND) or [])
        if pending and not quantities and not elements:
            # The second round of an interrupted whole-model reduce is still to run.
            return self.reduce(quantities=pending, progress=progress, before_step=before_step)
        todo = steps.remaining(*state)
        if not todo:
            raise PhaseError(f"nothing to reduce in phase '{ph.describe(*state)}'")
        results: list[StepResult] = []
        for st in todo:
            if before_step:
                before_step(st.method)
            r = self.step(st.command, expect=state,
                          known_cost=results[-1].after if results else None,
                          quantities=list(quantities), elements=list(elements))
            state = st.transition.target
            results.append(r)
            if progress:
                progress(r)
        # The whole model was reduced in one round, where P (and Cm) stay combinations of the
        # other quantities or keep their recursive form: its extraction_of_monomes recorded a
        # second round over them alone (steps.PENDING_ROUND; none when it found they cannot
        # pay), which reduces them as `reduce --quantity P` would; its cost gate never raises
        # the count.
        if self.info().options.get(steps.PENDING_ROUND) and not quantities and not elements:
            results += self.reduce(progress=progress, before_step=before_step)
        return results

    # base parameters -----------------------------------------------------------------------

    def base(self, states: int | None = None, seed: int = 0) -> BaseResult:
        """The base parameters (:mod:`robosym.formation.base_parameters`): Y evaluated at ``states``
        random states (nominal parameters), stacked, its rank by QR with column pivoting,
        β = π_b + K π_d stored in base_parameter / base_relation and the base regressor Yb
        (the columns of Y of π_b) as elements of the model.  Needs a model formed with
        ``identification``; run again, it replaces what it stored."""
        return runner.run_base(self.session, self.selected, states, seed)

    # num_values ----------------------------------------------------------------------------

    def evaluate(self, q: Any, qd: Any = None, qdd: Any = None, sigma: Any = None,
                 params: Mapping[str, float] | None = None,
                 batch: bool | None = None,
                 quantities: Sequence[str] | None = None,
                 tau: Any = None) -> dict[str, np.ndarray]:
        """num_values: H (n×n), C (n×n×n), G (n), B (n×k, closed chains), given q̇ the
        velocity torques V = q̇ᵀCq̇ (n) and the Coriolis matrix Cm (n×n), given q̇ and q̈
        P (n), and the formed frames' T:<link> (3×4) and J:<link> (6×n), as NumPy arrays.  One
        state (q of shape (n,)) is evaluated bottom-up by level-ordered queries (the paper's
        num_values); many (q of shape (N, n)) by the NumPy plan, with a leading axis of
        length N.  ``params`` overrides named parameters for
        this evaluation only.  ``quantities``: only those outputs (H, C, G, B, P, V, Cm,
        'T:LINK', 'J:LINK', F, Y, Yb, FD; the batch path then computes only what they need).
        Given ``tau`` (the joint torques; q̇ defaults to 0) a model formed with
        ``forward_dynamics`` gives FD = q̈ = H⁻¹(τ − q̇ᵀCq̇ − hG − F) (n)."""
        from robosym.app.num_values import evaluate_model

        return evaluate_model(self.session, self.selected, q, qd, qdd, sigma, params, batch,
                              quantities, tau)

    def evaluate_batches(self, q: Any, qd: Any = None, qdd: Any = None, sigma: Any = None,
                         params: Mapping[str, float] | None = None,
                         quantities: Sequence[str] | None = None,
                         chunk: int | None = None, tau: Any = None
                         ) -> Iterator[dict[str, np.ndarray]]:
        """The batch path of :meth:`evaluate` in pieces: the inputs are checked and the plan
        compiled now (only what ``quantities`` need), then each step of the returned iterator
        evaluates the next ``chunk`` states (None: :data:`robosym.evaluation.states.PIECE`)
        and gives their arrays (leading axis: those
        states), so that a caller can write them out without holding all."""
        from robosym.app.num_values import evaluate_batches

        return evaluate_batches(self.session, self.selected, q, qd, qdd, sigma, params,
                                quantities, chunk, tau)

    def complete(self, q: Sequence[float], independent: Sequence[int],
                 params: Mapping[str, float] | None = None) -> dict[str, list[float]]:
        """Closed chains: complete a configuration from the independent joints (1-based
        numbers); returns {"q": [...], "residual": [...]} (the loop residual)."""
        from robosym.formation.loop_closure import complete_checked
        from robosym.loaders import load_mechanism_text

        with self.session() as s:
            info = store.require_model(s, self.selected)
            source = store.stored_source(s, info)
        accept = bool(info.options.get("accept_invalid_inertia"))
        return complete_checked(load_mechanism_text(*source, accept), info.n_constraints, q,
                                independent, params)

    # model_print ---------------------------------------------------------------------------

    @runner.gc_paused()
    def print(self, lang: str = "text", quantities: Sequence[str] = (),
              name: str | None = None, batch: bool = False) -> str:
        """model_print: the chosen quantities (default: all) as text, Python, C, a SymPy
        module, MATLAB/Octave or C++/Eigen (``lang``: text, python, c, sympy, matlab, cpp);
        ``batch``: C also prints NAME_batch over a leading axis of N states (other
        languages refuse it, InputError)."""
        from robosym.printing import PrintHeader, print_graph

        with self.session() as s:
            info = store.require_model(s, self.selected)
            steps.check_read("print", info.graph_phase, ph.PRINT_PHASES)
            graph = store.load_graph(s, info.graph_id)
        return print_graph(graph, PrintHeader.from_info(info), lang, list(quantities), name=name,
                           batch=batch)

    def to_sympy(self, quantities: Sequence[str] = ()) -> dict[str, Any]:
        """The chosen quantities (default: all) as SymPy matrices of the symbols q1..qn,
        qd1.., qdd1.., sigma1.. and the parameters (see :mod:`robosym.printing.sympy_export`);
        needs the optional sympy (InputError if it is missing)."""
        from robosym.printing import PrintHeader
        from robosym.printing.sympy_export import graph_to_sympy, require_sympy

        require_sympy()
        with self.session() as s:
            info = store.require_model(s, self.selected)
            steps.check_read("print", info.graph_phase, ph.PRINT_PHASES)
            graph = store.load_graph(s, info.graph_id)
        return graph_to_sympy(graph, PrintHeader.from_info(info), list(quantities))

    # status, destroy -----------------------------------------------------------------------

    def status(self) -> Status:
        """Phase, counts per table, variables by type and level, operation count, pass log
        (see :func:`robosym.app.status.read_status`)."""
        from robosym.app.status import read_status

        with self.session() as s:
            return read_status(s, self.db, self.selected)

    def models(self) -> list[ModelSummary]:
        """Every model of the database (``robosym list``; see
        :func:`robosym.app.status.list_models`); none if the database does not exist yet."""
        from robosym.app.status import list_models
        from robosym.db.database import is_uninitialised

        if is_uninitialised(self.db):
            return []
        with self.session() as s:
            return list_models(s)

    def destroy(self) -> str:
        """graph_destruct: remove the model (and its history) from the database, and nothing
        else; returns the model's name."""
        removed = runner.destroy(self.session, self.selected)
        if self._formed == removed:
            self._formed = None
        return removed

    # the main job --------------------------------------------------------------------------

    def run(self, mechanism: str | Mechanism, *, lang: str = "c", replace: bool = False,
            name: str | None = None, batch: bool = False,
            before_step: Callable[[str], None] | None = None,
            progress: Callable[[StepResult], None] | None = None,
            options: FormOptions | None = None, **choices: Any) -> RunResult:
        """form + reduce + print the model named ``model`` (default: the mechanism's name).
        A model of that name and of the same mechanism already in the database is resumed
        where it stopped (a reduced one is only printed); a different one is refused unless
        ``replace``.  ``options`` / ``choices``: as for :meth:`form` (a model formed with
        other choices is another model); ``batch``: as for :meth:`print`."""
        from robosym.loaders import load_mechanism
        from robosym.printing import PRINTERS

        if batch and lang in PRINTERS:  # refused before the long work
            PRINTERS[lang].check_batch()

        asked = FormOptions.of(options, **choices)
        mech = mechanism if isinstance(mechanism, Mechanism) else \
            load_mechanism(mechanism, asked.accept_invalid_inertia)
        formed: FormResult | None = None
        resumed: str | None = None
        target = self.model or mech.name
        info = None if replace else self._find(target)
        if info is not None:
            wanted = _settled(asked, mech)
            with self.session() as s:
                document = store.stored_source(s, info)[0]
            if (document != mech.source_text
                    or FormOptions.from_stored(info.options).choices() != wanted.choices()):
                self._refuse_replace(info)
            resumed = ph.describe(info.graph_phase, info.expr_phase)
            if self.model is None:
                self._formed = target
        if resumed is None:
            if before_step:
                before_step("graph_form")
            formed = self._form(mech, mechanism if isinstance(mechanism, str) else None,
                                asked, replace, time.perf_counter())
        start = self.status()
        done: list[StepResult] = []
        if not (resumed and start.reduced and start.phase["graph_code"] == ph.REDUCED_GRAPH
                and not start.options.get(steps.PENDING_ROUND)):
            done = self.reduce(progress=progress, before_step=before_step)
        if before_step:
            before_step("model_print")
        code = self.print(lang, name=name, batch=batch)
        quantities = self.quantities()
        return RunResult(formed, resumed, done, code, quantities,
                         formed.cost if formed else OpCount(**{
                             k: start.operations[k] for k in ("mul", "add", "fn")}))

    # interruption --------------------------------------------------------------------------

    def describe_interruption(self) -> str:
        """A true one-line account of where an interrupted command left the model."""
        return runner.describe_interruption(self.close, self.session, self.selected,
                                            self.activity)

def _settled(opts: FormOptions, mech: Mechanism) -> FormOptions:
    """The options as the model has them: a file that declares a floating base floats, and
    leaving out the friction of a file that has none is no other choice."""
    return FormOptions.of(opts, floating=opts.floating or mech.floating,
                          friction=opts.friction or mech.friction_joints() == 0)


__all__ = ["Model"]
