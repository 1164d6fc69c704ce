"""The reduction steps of the paper (Fig. 3), each declared once, and their database halves.

:data:`STEPS` is the one registry: each :class:`Step` names its command, the paper's method,
the phase transition, its help text, its options and the function that runs it.  The phase
guard (:mod:`robosym.core.phases`), the runner (:meth:`robosym.app.model.Model.step`) and the click
commands (:mod:`robosym.interface.cli`) are derived from it.

A step's function takes a :class:`~robosym.app.step_context.StepContext` (session, model info,
options, the operation count before) and returns a :class:`~robosym.app.step_context.StepOutcome`:
the pass-log note, the operation count of the state it leaves, and the
:class:`~robosym.db.edits.GraphEdit` that the runner applies with
:func:`robosym.db.edits.apply_edit`.  The methods themselves are pure modules in
:mod:`robosym.passes`; this module only loads what a pass needs and hands back its result.
Only ``exp_form`` writes in checkpointed batches
(:class:`robosym.app.expand_batches.ExpandInBatches`).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from sqlalchemy import delete, text, update
from sqlalchemy.orm import Session

from robosym.app.expand_batches import ExpandInBatches
from robosym.app.step_context import (
    EXPAND_SKIP_KEY,
    SHADOW_KEY,
    TRIG_RATIO_KEY,
    StepContext,
    StepOutcome,
    load_checkpoint,
    save_checkpoint,
)
from robosym.core import phases as ph
from robosym.core.analytic import AnalyticExpressions
from robosym.core.graph import Addend, CalculatingGraph, Variable, with_levels
from robosym.core.model_info import ModelInfo
from robosym.core.opcount import OpCount, graph_cost, model_cost
from robosym.db import schema as t
from robosym.db import store
from robosym.db.edits import GraphEdit
from robosym.db.expression_cache import ExpressionCache
from robosym.errors import InputError, PhaseError

# The model option that holds the quantities of a whole-model reduce's second round while it
# is still to run (set by that round's extraction_of_monomes, cleared by the next graph_choice).
PENDING_ROUND = "pending_round"


@dataclass(frozen=True)
class Option:
    """A command-line option of a step: click's ``--flag`` (repeatable, comma-separated
    values) passed to the step as the list option ``key``."""

    flag: str
    key: str
    help: str


@dataclass(frozen=True)
class Step:
    """One arrow of the paper's state diagram, declared once."""

    command: str
    method: str
    transition: ph.Transition
    help: str
    run: Callable[[StepContext], StepOutcome] | None = None
    batched: ExpandInBatches | None = None
    options: tuple[Option, ...] = field(default_factory=tuple)


def load_cost(s: Session, info: ModelInfo, cache: ExpressionCache | None = None,
              graph: CalculatingGraph | None = None) -> OpCount:
    """Operation count of the model as stored now (see :func:`robosym.core.opcount.model_cost`);
    ``graph``: its calculating graph, when the caller has just loaded it."""
    g = graph if graph is not None else store.load_graph(s, info.graph_id)
    if info.expressions_id is None or info.expr_phase == ph.NO_EXPRESSIONS:
        return graph_cost(g)  # no expressions, or exp_form still writing its batches
    a = (cache or ExpressionCache()).load(s, info.expressions_id)
    return model_cost(g, a)


# -- redundant_operations, graph_choice ----------------------------------------------------


def redundant(c: StepContext) -> StepOutcome:
    """redundant_operations: ×0, ×1, +0, constants, aliases, unneeded variables."""
    from robosym.passes.redundant_operations import reduce_graph

    g = store.load_graph(c.session, c.info.graph_id)
    new = reduce_graph(g)
    return StepOutcome(f"{len(g.variables)} -> {len(new.variables)} variables",
                       graph_cost(new), GraphEdit(graph=new))


def choose(c: StepContext) -> StepOutcome:
    """graph_choice: mark the chosen elements and everything they depend on (a recursive
    CTE over the factor rows, in the database)."""
    from robosym.passes.graph_choice import select_roots

    s, info = c.session, c.info
    quantities = list(c.options.get("quantities") or []) or None
    elements = list(c.options.get("elements") or []) or None
    g = CalculatingGraph(elements=store.load_elements(s, info.graph_id))
    roots = select_roots(g, set(quantities) if quantities else None, elements, info.n)
    if not roots:
        raise InputError("the chosen quantities have no nonzero element to reduce")
    s.execute(update(t.GraphVariable).where(t.GraphVariable.graph_id == info.graph_id)
              .values(marked=0))
    s.execute(text("CREATE TEMP TABLE IF NOT EXISTS robosym_roots (code INTEGER PRIMARY KEY)"))
    s.execute(text("DELETE FROM robosym_roots"))
    s.execute(text("INSERT INTO robosym_roots (code) VALUES (:c)"), [{"c": r} for r in roots])
    s.execute(text(
        """
        WITH RECURSIVE dep(code) AS (
            SELECT code FROM robosym_roots
            UNION
            SELECT f.variable_code FROM dep
            JOIN graph_addend a ON a.graph_id = :g AND a.code = dep.code
            JOIN graph_factor f ON f.addend_id = a.id
        )
        UPDATE graph_variable SET marked = CASE WHEN code IN (SELECT code FROM robosym_roots)
                                                THEN 2 ELSE 1 END
        WHERE graph_id = :g AND code IN (SELECT code FROM dep)
        """
    ), {"g": info.graph_id})
    s.execute(text("DROP TABLE robosym_roots"))
    marked = s.execute(text("SELECT count(*) FROM graph_variable WHERE graph_id=:g AND marked>0"),
                       {"g": info.graph_id}).scalar()
    opts = dict(info.options)
    opts["chosen"] = {"quantities": quantities, "elements": elements}
    opts.pop(PENDING_ROUND, None)  # a choice replaces a second round still to run
    s.execute(update(t.Mechanism).where(t.Mechanism.id == info.mechanism_id)
              .values(options=json.dumps(opts)))
    return StepOutcome(f"{len(roots)} top variables marked, {marked} variables in the subgraph",
                       c.before)  # marking changes no expression


# -- exp_form ... extraction_of_monomes ---------------------------------------------------
# (exp_form: robosym.app.expand_batches; the shadows of the recursive forms:
# robosym.app.step_context)


def _graph_and_expressions(c: StepContext) -> tuple[CalculatingGraph, AnalyticExpressions]:
    if c.info.expressions_id is None:
        raise InputError("the model has no analytic expressions; run 'robosym expand' first")
    return (store.load_graph(c.session, c.info.graph_id),
            c.cache.load(c.session, c.info.expressions_id))


def trig(c: StepContext) -> StepOutcome:
    """trigonometric_ident: C² = 1 − S², sum angles as new graph variables."""
    from robosym.passes.cost_gate import (
        StallWatch,
        over_factor,
        stop_factor,
        trig_costs,
        whole_ratio,
        without,
    )
    from robosym.passes.trigonometric_ident import apply_trig

    g, a = _graph_and_expressions(c)
    before = sum(len(e) for e in a.expressions.values())
    # Stop early for a quantity that cannot pay: its expressions are dropped (in the
    # sum-angle rounds, or after them) and keep their recursive form (the gate would throw
    # them away after dedupe, divide, extract).
    shadows = {int(k): v for k, v in (load_checkpoint(c.session, c.info.graph_id, SHADOW_KEY)
                                      or {}).items()}
    watch = StallWatch(g, a, shadows)
    a2, new_vars, new_adds = apply_trig(a, g, stop=watch)
    by: dict[int, list[Addend]] = {}
    for ad in new_adds:
        by.setdefault(ad.code, []).append(ad)
    after = sum(len(e) for e in a2.expressions.values())
    note = f"{before} -> {after} addends, {len(new_vars)} sum-angle variables"
    costs = trig_costs(g, a2, shadows)
    costs.update({q: (x, r) for q, (x, r, _) in watch.stalled.items()})
    hopeless = over_factor(costs)
    # A quantity exp_form did not expand counts in the whole ratio with the least its
    # expressions could have cost after trig (its development over the largest shrink
    # measured: at least its stop factor times its recursive form).
    not_expanded = load_checkpoint(c.session, c.info.graph_id, EXPAND_SKIP_KEY) or {}
    for q, (x, r, f, *_) in not_expanded.items():
        costs.setdefault(q, (int(x * stop_factor(q) / f), int(r)))
    # For extract: whether the second round of a whole-model reduce can pay (Model.reduce).
    save_checkpoint(c.session, c.info.graph_id, TRIG_RATIO_KEY, whole_ratio(costs))
    skipped: list[tuple[str, str]] = []
    if hopeless:
        a2 = without(a2, g, set(hopeless))
        why = {q: f"{x} > {stop_factor(q):g} x {r}"
               + (f", the next sum angle saves at most {watch.stalled[q][2]}"
                  if q in watch.stalled else "") for q, (x, r) in sorted(hopeless.items())}
        note += "; kept recursive, cannot pay: " + ", ".join(
            f"{q} ({w})" for q, w in why.items())
        skipped = [(q, f"dropped in trig, kept recursive: {w}") for q, w in why.items()]
    edit = GraphEdit(new_variables=list(new_vars), rewritten=by, expressions=a2)
    return StepOutcome(note, edit=edit, graph=g, skipped=tuple(skipped))


def dedupe(c: StepContext) -> StepOutcome:
    """neglect_ident + reconnect_ident: identical expressions kept once; the erased one's
    graph node is disconnected from its factors and connected to the kept one's node."""
    from robosym.passes.neglect_ident import find_identical
    from robosym.passes.reconnect_ident import reconnect

    g, a = _graph_and_expressions(c)
    a2, erased = find_identical(a)
    edit = GraphEdit(rewritten=reconnect(a, erased), expressions=a2)
    return StepOutcome(f"{len(erased)} identical expressions reconnected", edit=edit, graph=g)


def divide(c: StepContext) -> StepOutcome:
    """divide_prod + connect_prod: E = Σ A·B + R; every new product expression gets a graph
    node and the divided expressions are connected to them in the graph."""
    from robosym.passes.connect_prod import connect
    from robosym.passes.divide_prod import divide_products

    g, a = _graph_and_expressions(c)
    a2 = divide_products(a)
    new_vars, rewritten = connect(g, a2)
    edit = GraphEdit(new_variables=new_vars, rewritten=rewritten, expressions=a2)
    return StepOutcome(f"{len(new_vars)} product expressions", edit=edit, graph=g)


def extract(c: StepContext) -> StepOutcome:
    """extraction_of_monomes (new calculating graph, with levels), the cost gate per quantity,
    exp_destruct, and the clean-up of what no element needs any more.

    The reduction never raises the operation count: the gate keeps, per quantity, the
    cheaper of the recursive and the reduced form, and if the whole model came out costlier
    than its recursive form (sharing across quantities can do that) the recursive form is
    kept whole."""
    from robosym.passes.cost_gate import (
        SECOND_ROUND_SKIP_RATIO,
        SECOND_ROUND_SKIPPED,
        gate,
        second_round_quantities,
    )
    from robosym.passes.extraction_of_monomes import extract_monomials
    from robosym.passes.redundant_operations import reduce_graph

    s, info = c.session, c.info
    g, a = _graph_and_expressions(c)
    new_vars, new_adds, _ = extract_monomials(a, g)
    replaced = {ad.code for ad in new_adds}
    new = CalculatingGraph(
        [Variable(v.code, v.name, v.type, v.level, v.value, v.input_kind, v.input_index)
         for v in [*g.variables, *new_vars]],
        [ad for ad in g.addends if ad.code not in replaced] + list(new_adds),
        list(g.elements),
    )
    with_levels(new)
    shadows = {int(k): v for k, v in (load_checkpoint(s, info.graph_id, SHADOW_KEY) or {}).items()}
    shadow_of = {sh: r for r, sh in shadows.items()}
    old = CalculatingGraph(list(g.variables), [
        ad for ad in g.addends if ad.code not in shadows
    ] + [Addend(shadow_of[ad.code], ad.value, ad.factors) for ad in g.addends
         if ad.code in shadow_of], list(g.elements))
    with_levels(old)
    quantities = sorted({e.quantity for e in g.elements})
    final, choice = gate(old, new, quantities)
    final = reduce_graph(final)
    with_levels(final)
    recursive = reduce_graph(old)
    if graph_cost(final).total > graph_cost(recursive).total:
        with_levels(recursive)
        final, choice = recursive, {q: "recursive" for q in choice}
    ratio = load_checkpoint(s, info.graph_id, TRIG_RATIO_KEY)
    s.execute(delete(t.PassCheckpoint).where(t.PassCheckpoint.graph_id == info.graph_id))
    chosen = info.options.get("chosen") or {}
    skip = ""
    # The quantities a whole-model reduce would reduce in its second round (P, Cm, FD, com,
    # Jcom, Ag, ...): none of them can pay after a first round over the ratio.
    later = second_round_quantities(quantities)
    if ratio is not None and ratio > SECOND_ROUND_SKIP_RATIO and not chosen.get("quantities") \
            and not chosen.get("elements") and later:
        skip = (f"; {SECOND_ROUND_SKIPPED}: after trig the expanded quantities cost "
                f"{ratio:.1f} x their recursive form (> {SECOND_ROUND_SKIP_RATIO:g})")
    # A whole-model round leaves its second round (over ``later``) to run: recorded in this
    # transaction, so that an interrupted `reduce` resumes it and status says it is to run.
    whole = not chosen.get("quantities") and not chosen.get("elements")
    pending = later if whole and not skip and later and len(later) < len(quantities) else []
    if pending or PENDING_ROUND in info.options:
        opts = {k: v for k, v in info.options.items() if k != PENDING_ROUND}
        if pending:
            opts[PENDING_ROUND] = pending
        s.execute(update(t.Mechanism).where(t.Mechanism.id == info.mechanism_id)
                  .values(options=json.dumps(opts)))
    # "recursive" in the gate's choice is the form the quantity had before this reduction.
    forms = store.element_forms(s, info.graph_id)
    changed = {q: f for q, f in choice.items() if f != "recursive"}
    edit = GraphEdit(graph=final, forms=changed, destroy_expressions=True)
    return StepOutcome("kept " + ", ".join(
        f"{q}: {changed.get(q, forms.get(q, 'recursive'))}" for q in sorted(choice)) + skip,
        graph_cost(final), edit, cannot_pay=tuple(later) if skip else (),
        skipped=tuple((q, "second round skipped: " + skip[2:].split(": ", 1)[1])
                      for q in later) if skip else ())


# -- the registry --------------------------------------------------------------------------

_QUANTITY = Option("quantity", "quantities", "quantities to mark: H, C, G, B, P, Cm, "
                   "T:<link>, J:<link> "
                   "(comma-separated or repeated; default: all)")
_ELEMENT = Option("element", "elements", "one element to mark, e.g. 'H[1,2]' or "
                  "'C[1][2][3]' (repeatable)")

STEPS: tuple[Step, ...] = (
    Step("redundant", "redundant_operations",
         ph.Transition(ph.STARTING_GRAPH, ph.NO_EXPRESSIONS, ph.REDUCED_GRAPH, ph.NO_EXPRESSIONS),
         "remove ×0, ×1 and +0, fold constants, collapse aliases, drop unneeded variables.",
         run=redundant),
    Step("choose", "graph_choice",
         ph.Transition(ph.REDUCED_GRAPH, ph.NO_EXPRESSIONS, ph.MARKED_GRAPH, ph.NO_EXPRESSIONS),
         "mark the whole model or chosen quantities / elements for reduction.",
         run=choose, options=(_QUANTITY, _ELEMENT)),
    Step("expand", "exp_form",
         ph.Transition(ph.MARKED_GRAPH, ph.NO_EXPRESSIONS, ph.MARKED_GRAPH,
                       ph.STARTING_EXPRESSIONS),
         "fully developed analytic expressions of the marked quantities.",
         batched=ExpandInBatches()),
    Step("trig", "trigonometric_ident",
         ph.Transition(ph.MARKED_GRAPH, ph.STARTING_EXPRESSIONS, ph.MARKED_GRAPH,
                       ph.REDUCED_EXPRESSIONS),
         "C²=1−S² and sum-angle variables in the analytic expressions.", run=trig),
    Step("dedupe", "neglect_ident + reconnect_ident",
         ph.Transition(ph.MARKED_GRAPH, ph.REDUCED_EXPRESSIONS, ph.RECONNECTED_GRAPH,
                       ph.WITHOUT_IDENTITIES),
         "keep identical expressions once and reconnect the graph.", run=dedupe),
    Step("divide", "divide_prod + connect_prod",
         ph.Transition(ph.RECONNECTED_GRAPH, ph.WITHOUT_IDENTITIES, ph.CONNECTED_GRAPH,
                       ph.DIVIDED_PRODUCTS),
         "divide expressions into products and connect them in the graph.", run=divide),
    Step("extract", "extraction_of_monomes + exp_destruct",
         ph.Transition(ph.CONNECTED_GRAPH, ph.DIVIDED_PRODUCTS, ph.REDUCED_GRAPH,
                       ph.NO_EXPRESSIONS),
         "extract common monomials into a new calculating graph.", run=extract),
)

BY_COMMAND: dict[str, Step] = {s.command: s for s in STEPS}


def get(command: str) -> Step:
    try:
        return BY_COMMAND[command]
    except KeyError:
        raise InputError(f"unknown step {command!r}; the steps are "
                         + ", ".join(BY_COMMAND)) from None


def remaining(graph_phase: int, expr_phase: int) -> list[Step]:
    """The steps `robosym reduce` still has to run from this state.

    From Starting graph: everything.  From Reduced graph: choose and everything after it
    (marking another subgraph and reducing again)."""
    state = (graph_phase, expr_phase)
    for idx, st in enumerate(STEPS):
        if st.transition.source == state:
            return list(STEPS[idx:])
    return []


def next_command(graph_phase: int, expr_phase: int, reduced: bool = False,
                 pending: Sequence[str] = ()) -> str:
    """What a person should run next from this state (``reduced``: the model has been
    through extraction_of_monomes at least once; ``pending``: the quantities of a
    whole-model reduce's second round, still to run)."""
    if graph_phase == ph.NO_GRAPH:
        return "robosym form MECHANISM"
    if pending and (graph_phase, expr_phase) == (ph.REDUCED_GRAPH, ph.NO_EXPRESSIONS):
        return (f"robosym reduce: its second round, over {', '.join(pending)}, is still to "
                "run (the model can already be printed and evaluated)")
    if reduced and (graph_phase, expr_phase) == (ph.REDUCED_GRAPH, ph.NO_EXPRESSIONS):
        return ("the model is reduced: robosym print / robosym eval, or robosym choose "
                "--quantity ... to mark another subgraph and reduce it again")
    for st in STEPS:
        if st.transition.source == (graph_phase, expr_phase):
            return f"robosym {st.command}"
    return "robosym eval / robosym print"


def check(step: Step, graph_phase: int, expr_phase: int) -> None:
    """Raise PhaseError naming the current phase and the command to run next unless
    ``step`` may run in this state."""
    if step.transition.source != (graph_phase, expr_phase):
        tr = step.transition
        raise PhaseError(
            f"'{step.command}' needs phase '{ph.describe(tr.graph_from, tr.expr_from)}', but "
            f"the model is in phase '{ph.describe(graph_phase, expr_phase)}'; "
            f"run '{next_command(graph_phase, expr_phase)}' next"
        )


def check_read(command: str, graph_phase: int,
               allowed: frozenset[int] = ph.READ_PHASES) -> None:
    """Raise PhaseError unless a reading command (eval, print) may run in this phase."""
    if graph_phase not in allowed:
        names = ", ".join(ph.GRAPH_PHASE_NAMES[p] for p in sorted(allowed))
        raise PhaseError(
            f"'{command}' needs one of the phases {names}, but the model is in phase "
            f"'{ph.describe(graph_phase, 0)}'; run '{next_command(graph_phase, 0)}' next"
        )


__all__ = ["PENDING_ROUND", "STEPS", "Step", "StepContext", "StepOutcome", "check", "check_read",
           "get", "load_cost", "next_command", "remaining"]
