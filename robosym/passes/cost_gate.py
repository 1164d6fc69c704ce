"""cost_gate: per quantity, keep the cheaper of the recursive and the expanded form.

Pure module.  docs/DESIGN.md section 6: expansion pays for H and hG, while for the velocity terms
the recursive Newton–Euler graph is often cheaper.  For every quantity q (H, C, G, B, P: the
``quantity`` of the graph's elements) the operation count (:func:`robosym.core.opcount.graph_cost`
with the elements of q as roots, multiplications + additions + function calls) of

* the *recursive* form: the old calculating graph, and
* the *expanded* form: the new graph, after exp_form … extraction_of_monomes,

is compared; the strictly cheaper one is kept (ties keep the recursive form, which is the
unchanged one).

Contract between the two graphs: a code means the same quantity (the same value) in both;
the new graph only redefines the top variables and adds variables with new codes.  So any
mix of the two forms evaluates to the same model, and :func:`final_graph` may take each
top variable's addends from the graph its quantity chose and every other variable's from
the graph that defines it (the new one first).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence

import numpy as np

from robosym.core import quantities as qty
from robosym.core.analytic import MAIN, AnalyticExpressions
from robosym.core.graph import (
    COMPUTED,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
    reachable_order,
    topological_order,
)
from robosym.core.mechanism import Mechanism
from robosym.core.opcount import CostIndex, expression_cost
from robosym.passes.extraction_of_monomes import graph_levels

EXPANDED, RECURSIVE = "expanded", "recursive"

# A quantity whose expressions after trigonometric_ident cost more than its factor times its
# recursive form is not reduced further (over_factor of trig_costs: the divide and
# extraction steps never shrank a kept quantity's expressions by its factor, and the gate
# keeps the recursive form of any quantity that does not come out cheaper).  Evidence:
# BENCHMARKS.md, "The early stops of the reduction: their evidence"
# (benchmarks/bench_quantity_costs.py, 17 cases in its full run, early stop off).  On the final
# formation (customised frames, grouped inertia) the largest trig / recursive ratio of a
# quantity the gate then kept reduced is C 8.9 (z1: 4,118 -> 3,318), H 1.5 (Stanford), G 2.1
# (z1), P 0.75 (scara): margins 1.24 on C (11 / 8.9), 2.3 on H, G, P (5 / 2.15).  Random
# serial n = 6..8 have C at 12.3-13.7 and lose the one operation (of 5,206-12,652) that
# going on saves.  A quantity not measured keeps the old 30.
# The quantities of the second round with recursions of their own (Cm, FD, Ag, Jcom, com):
# run with --coriolis-matrix --centroidal --forward-dynamics --frame on puma560, arm7, ur5,
# z1, scara, stanford_arm, kinova, r:5, r:7 (and ANYmal C floating), they paid in the second
# round only on the scara, at 0.3-0.5 x their recursive form after trig; every one at 1.1 x
# or more (Jcom 1.1 and com 1.2 on ur5, Cm 3.0 and Ag 3.9 on stanford_arm, FD 6.0) ended
# recursive.  Factor 1: a margin of 2 over the scara.
# The derivatives (dP_dq, dP_dqd, dFD_dq, dFD_dqd) in the round of their own that `reduce
# --quantity` gives them (benchmarks/bench_quantity_costs.py --own-round, early stops off:
# scara, puma560, stanford_arm, r:4, ur5, z1, arm7, r:6, kinova; dFD's right-hand sides
# develop exactly as dP's): they paid only on the scara, at 0.4 x their recursive form after
# trig; at 3.0 x or more (stanford_arm's dP_dqd; 4.3-78.6 x elsewhere) every one ended at its
# recursive form (or within the 1-4 operations of its constant factors).  Factor 1, as for Cm.
EARLY_STOP_FACTOR = 30
STOP_FACTORS: dict[str, float] = {"C": 11.0, "H": 5.0, "G": 5.0, "P": 5.0,
                                  "Cm": 1.0, "FD": 1.0, "Ag": 1.0, "Jcom": 1.0, "com": 1.0,
                                  "dP_dq": 1.0, "dP_dqd": 1.0, "dFD_dq": 1.0, "dFD_dqd": 1.0}

# The second round of a whole-model reduce (P alone, Model.reduce) is skipped when, after
# trig in the first round, the expanded quantities together cost more than this many times
# their recursive form (whole_ratio).  Measured (same subsection): P's own ratio after trig
# in its round was at least 0.73 times that whole-round ratio on every case (xarm7; r:8
# 1.0, 1.15-7 elsewhere), so it would be at least 2.2, while the only P that the second
# round reduced and that paid had 0.5 (scara; every P ratio of 3.6 and above ended
# recursive): a margin of 4.4.  The cases this skips measured 3.2 (ur5) to 18.3 (xarm7),
# all ending P recursive.
SECOND_ROUND_SKIP_RATIO = 3.0
SECOND_ROUND_SKIPPED = "a second round cannot pay, reduce skips it"

# The derivatives of the dynamics (robosym.formation.derivatives: n² dense entries
# differentiated from P's recursive graph) are left out of that second round; `reduce
# --quantity dP_dq` still reduces them.  Measured (run --derivatives, this machine): on the
# PUMA 560 the second round over P, dP_dq, dP_dqd took 11 s of passes (exp_form 162,644
# operations, after trig 18,723, after divide 4,862) and the gate kept all three
# recursive (2,842 before and after); on arm7.urdf 37 s (after trig 56-61 x their
# recursive form), all kept recursive.  A closed chain's closure rows dFDgamma_dq,
# dFDgamma_dqd (k × n, few) stay in it: on fourbar.yaml the printed FD + dFD took 937
# operations with them in, 1,285 left out (fivebar 1,071 / 1,368; run's CPU time the same,
# benchmarks/bench_closed_derivatives.py).
SECOND_ROUND_LEFT_OUT: tuple[str, ...] = ("dP_dq", "dP_dqd", "dFD_dq", "dFD_dqd")


def second_round_quantities(present: Sequence[str]) -> list[str]:
    """The quantities of ``present`` that a whole-model reduce reduces in its second round:
    those exp_form does not develop in the first (``expand=False``: P, Cm, FD, com, Jcom,
    Ag, ...) less :data:`SECOND_ROUND_LEFT_OUT`."""
    return [q for q in present if not qty.spec(q).expand and q not in SECOND_ROUND_LEFT_OUT]

# StallWatch: the share of its cost the best next sum-angle step must offer a quantity over
# its stop factor for the search to go on with it (evidence in StallWatch's docstring).
STALL_GAIN = 0.14


# The budget before expansion (exp_form, Expander.over_budget_quantities): a quantity whose
# developed main expressions (before trig) cost more than its factor times its recursive form
# is not expanded at all and keeps its recursive form, since trig has never been seen to
# shrink a quantity's expressions enough to bring it under its stop factor.  The factor is
# stop_factor x the largest shrink exp_form -> trig measured x a margin of 1.2, per class
# of mechanism: with a pair of revolute joints whose axes are parallel (only prismatic
# joints between: a sum angle can form, sum_angle_pairs) the sum angles shrink C up to
# 10.7x (z1), H 4.15x (ur5), G 6.04x (z1), P 7.05x (ur5); without one, trig is (almost) only
# Pythagoras and shrank C at most 4.35x (arm7), H 1.56x (r:5), G 1.51x (xarm7), P 3.03x
# (r:4).  Evidence: BENCHMARKS.md, "per-quantity costs after exp_form and trig on the final
# formation" (17 cases) and "the budget before expansion"
# (benchmarks/bench_expansion_budget.py).  The quantities with a round of their own (FD,
# Cm, com, Jcom, Ag, the derivatives; stop factor 1 above), each reduced in that round on
# scara, puma560, stanford_arm, r:4, ur5, z1, arm7, r:6, kinova (benchmarks/
# bench_quantity_costs.py --own-round, early stops off): with a pair FD 7.42 (ur5), Cm 7.77
# (puma560), com 4.20, Jcom 4.84, Ag 6.00 (z1), dP_dq = dFD_dq 7.98, dP_dqd = dFD_dqd 7.77
# (puma560); without one FD 3.36 (r:4), Cm 3.55 (stanford_arm), com and Jcom 1.0 (never
# shrunk), Ag 3.59 (r:4), dP_dq 3.38, dP_dqd 3.55 (stanford_arm).  The budget then leaves
# out before exp_form every one that ended recursive there with a development over it, and
# none that paid (the scara's).  A quantity not listed is always expanded.
EXPAND_MARGIN = 1.2
MAX_SHRINK: dict[bool, dict[str, float]] = {
    True: {"C": 10.7, "H": 4.15, "G": 6.04, "P": 7.05,    # a sum angle can form
           "FD": 7.42, "Cm": 7.77, "com": 4.20, "Jcom": 4.84, "Ag": 6.00,
           "dP_dq": 7.98, "dP_dqd": 7.77, "dFD_dq": 7.98, "dFD_dqd": 7.77},
    False: {"C": 4.35, "H": 1.56, "G": 1.51, "P": 3.03,   # no parallel revolute pair
            "FD": 3.36, "Cm": 3.55, "com": 1.0, "Jcom": 1.0, "Ag": 3.59,
            "dP_dq": 3.38, "dP_dqd": 3.55, "dFD_dq": 3.38, "dFD_dqd": 3.55},
}
# The stop the budget assumes, where a class has its own evidence (else stop_factor).  C
# without a parallel revolute pair: run with every early stop off (benchmarks/
# bench_quantity_costs.py, which switches the budget off too), its C paid on stanford_arm
# (2.9 x its recursive form after exp_form, 0.8 after trig) and r:4 (11.2, 3.6: 1,521 from
# 1,801), and never else: r:5 (25.6 after exp_form, 10.0 after trig), kinova (60.5, 14.3),
# panda (73.1, 17.0), arm7 (73.5, 16.9) ended recursive, r:6 (25.6, 12.5) and r:7 (31.7,
# 12.3) one operation below it (5,205 of 5,206; 8,661 of 8,662).  Stop 3.6 x the margin of
# C's stop factor (11 / 8.9 = 1.24): 4.5, so a budget of 23 x (r:4's 11.2 below it by 2 x).
# Per entry (budget_weight, no_sum_angle_roots): in a mechanism with a pair, an entry that
# reaches no pair's two joints counts with MAX_SHRINK[True] / MAX_SHRINK[False] (talos_reduced:
# 96.5 % of C's development in such entries; z1, ur5, kinova, the bundled examples: no
# decision moved; BENCHMARKS.md, "The budget before expansion").
BUDGET_STOP: dict[bool, dict[str, float]] = {True: {}, False: {"C": 4.5}}
NOT_EXPANDED = "not expanded, cannot pay"


def expand_factor(quantity: str, sum_angles: bool) -> float | None:
    """The budget factor before expansion of ``quantity`` (None: no budget): the stop its
    class was seen to pay under (:data:`BUDGET_STOP`, else its :func:`stop_factor`) x the
    largest shrink of trig measured on its class x the margin."""
    shrink = MAX_SHRINK[sum_angles].get(quantity)
    if shrink is None:
        return None
    stop = BUDGET_STOP[sum_angles].get(quantity, stop_factor(quantity))
    return round(stop * shrink * EXPAND_MARGIN)


def sum_angle_pairs(mech: Mechanism, tol: float = 1e-9) -> list[tuple[int, int]]:
    """Pairs (i, j) of revolute joints (1-based, i an ancestor of j) with parallel axes and
    only prismatic joints between them: where trig's sum angles (S_ij = S_i C_j + C_i S_j)
    can form.  A prismatic joint does not turn the axes, so parallel at q = 0 is parallel
    everywhere."""
    out: list[tuple[int, int]] = []
    bodies = mech.bodies
    for j, b in enumerate(bodies):
        if b.joint_kind != "revolute":
            continue
        a = np.asarray(b.axis, dtype=float)
        p = b.parent
        r = np.asarray(b.origin_rotation, dtype=float)
        while p >= 0:
            pb = bodies[p]
            a_p = r @ a  # j's axis in p's frame
            if pb.joint_kind == "revolute":
                cos = float(np.dot(a_p, np.asarray(pb.axis, dtype=float)))
                cos /= float(np.linalg.norm(a_p) * np.linalg.norm(pb.axis)) or 1.0
                if abs(abs(cos) - 1.0) <= tol:
                    out.append((p + 1, j + 1))
                break
            a = a_p
            r = np.asarray(pb.origin_rotation, dtype=float)
            p = pb.parent
    return out


def sum_angle_inputs(mech: Mechanism) -> list[tuple[int, int]] | None:
    """:func:`sum_angle_pairs` as the input indices of the joints' sines and cosines (the
    graph's type-2 variables: q_offset + body, 0-based); None when they cannot be told (mimic
    joints take their source's coordinate)."""
    if mech.mimics:
        return None
    o = mech.q_offset
    return [(o + i - 1, o + j - 1) for i, j in sum_angle_pairs(mech)]


def no_sum_angle_roots(g: CalculatingGraph, deps: Mapping[int, Sequence[int]],
                       roots: Sequence[int], pairs: Sequence[Sequence[int]]) -> set[int]:
    """The ``roots`` whose expressions can meet no sum angle: the sines and cosines they reach
    through ``deps`` (code -> codes it uses) include both joints of none of ``pairs``
    (:func:`sum_angle_inputs`).  Structural, nothing developed: a bit per joint, or-ed up."""
    by = g.by_code()
    masks: dict[int, int] = {}
    for code in topological_order(deps, roots):
        m = 0
        if code in deps:
            for f in deps[code]:
                m |= masks[f]
        else:
            v = by.get(code)
            if v is not None and v.input_kind in ("sin", "cos") and v.input_index is not None:
                m = 1 << v.input_index
        masks[code] = m
    want = [(1 << i) | (1 << j) for i, j in pairs]
    return {r for r in roots if not any(masks[r] & w == w for w in want)}


def budget_weight(quantity: str, sum_angles: bool) -> float:
    """The weight of the development of a root that can meet no sum angle (see
    :func:`no_sum_angle_roots`) in a mechanism whose class is ``sum_angles``: its class's
    largest shrink over the one where sum angles form (1 when there is none)."""
    if not sum_angles or quantity not in MAX_SHRINK[False]:
        return 1.0
    return MAX_SHRINK[True][quantity] / MAX_SHRINK[False][quantity]


def stop_factor(quantity: str) -> float:
    """The early-stop factor of ``quantity`` (STOP_FACTORS, else EARLY_STOP_FACTOR)."""
    return STOP_FACTORS.get(quantity, EARLY_STOP_FACTOR)


def _roots(g: CalculatingGraph, quantity: str) -> list[int]:
    return [e.code for e in g.elements if e.quantity == quantity]


def choose_forms(
    old: CalculatingGraph, new: CalculatingGraph, quantities: Sequence[str]
) -> dict[str, str]:
    """{quantity: "expanded" | "recursive"} for every quantity with elements in either graph;
    the form whose reachable operation count (total) is strictly lower wins, ties keep the
    recursive form."""
    choice: dict[str, str] = {}
    i_old, i_new = CostIndex(old), CostIndex(new)
    for q in quantities:
        r_old, r_new = _roots(old, q), _roots(new, q)
        if not r_old and not r_new:
            continue
        if not r_new:
            choice[q] = RECURSIVE
        elif not r_old:
            choice[q] = EXPANDED
        else:
            c_old = i_old.cost(r_old).total
            c_new = i_new.cost(r_new).total
            choice[q] = EXPANDED if c_new < c_old else RECURSIVE
    return choice


def final_graph(
    old: CalculatingGraph, new: CalculatingGraph, choice: dict[str, str]
) -> CalculatingGraph:
    """The graph that keeps, per quantity, the chosen form of its top variables.

    Elements of quantity q come from the graph ``choice[q]`` names (the old graph for a
    quantity absent from ``choice``); a top variable shared by quantities with different
    choices keeps its recursive addends.  Every other computed variable takes its addends
    from the new graph if it defines it, else from the old one.  Computed variables not
    reachable from the elements are dropped; levels are recomputed.
    """
    quantities = {e.quantity for e in old.elements} | {e.quantity for e in new.elements}
    elements: list[Element] = []
    top_source: dict[int, str] = {}
    for q in sorted(quantities):
        src = new if choice.get(q, RECURSIVE) == EXPANDED else old
        form = EXPANDED if src is new else RECURSIVE
        for e in src.elements:
            if e.quantity == q:
                elements.append(Element(e.quantity, e.i, e.j, e.k, e.code))
                if top_source.get(e.code) != RECURSIVE:
                    top_source[e.code] = form

    old_add: dict[int, list[Addend]] = defaultdict(list)
    new_add: dict[int, list[Addend]] = defaultdict(list)
    for ad in old.addends:
        old_add[ad.code].append(ad)
    for ad in new.addends:
        new_add[ad.code].append(ad)

    by_code: dict[int, Variable] = old.by_code()
    by_code.update(new.by_code())

    def definition(code: int) -> list[Addend]:
        v = by_code.get(code)
        if v is not None and v.type != COMPUTED:
            return []  # inputs and constants have no expression
        form = top_source.get(code)
        if form == RECURSIVE and code in old_add:
            return old_add[code]
        if form == EXPANDED and code in new_add:
            return new_add[code]
        return new_add[code] if code in new_add else old_add.get(code, [])

    # Walk from the elements, taking each variable's chosen definition.
    codes = set(by_code) | set(old_add) | set(new_add)
    deps = {c: [f for ad in definition(c) for f in ad.factors] for c in codes}
    order = reachable_order(deps, [e.code for e in elements])
    addends = [Addend(ad.code, ad.value, tuple(ad.factors)) for c in order for ad in definition(c)]
    seen = set(order)

    defined = {ad.code for ad in addends}
    levels = graph_levels(addends, {})
    variables: list[Variable] = []
    for code in sorted(by_code):
        v = by_code[code]
        if v.type == COMPUTED and code not in seen:
            continue
        level = levels.get(code, 0) if code in defined else (0 if v.type != COMPUTED else 1)
        variables.append(
            Variable(v.code, v.name, v.type, level, v.value, v.input_kind, v.input_index)
        )
    return CalculatingGraph(variables=variables, addends=addends, elements=elements)


def gate(
    old: CalculatingGraph, new: CalculatingGraph, quantities: Sequence[str]
) -> tuple[CalculatingGraph, dict[str, str]]:
    """:func:`choose_forms` then :func:`final_graph`."""
    choice = choose_forms(old, new, quantities)
    return final_graph(old, new, choice), choice


def _mains(g: CalculatingGraph, a: AnalyticExpressions) -> dict[str, list[int]]:
    """{quantity: the main codes of its top variables that have an expression in ``a``}."""
    main_of = {v.graph_code: c for c, v in a.variables.items()
               if v.kind == MAIN and v.graph_code is not None and c in a.expressions}
    out: dict[str, list[int]] = {}
    for q in sorted({e.quantity for e in g.elements}):
        roots = {e.code for e in g.elements if e.quantity == q}
        mains = [main_of[r] for r in sorted(roots) if r in main_of]
        if mains:
            out[q] = mains
    return out


def recursive_costs(g: CalculatingGraph, recursive_of: dict[int, int]) -> dict[str, int]:
    """{quantity: the operation count of its recursive form} (``recursive_of``: see
    :func:`trig_costs`)."""
    out: dict[str, int] = {}
    index = CostIndex(g)
    for q in sorted({e.quantity for e in g.elements}):
        roots = sorted({e.code for e in g.elements if e.quantity == q})
        out[q] = index.cost([recursive_of.get(r, r) for r in roots]).total
    return out


def trig_costs(g: CalculatingGraph, a: AnalyticExpressions, recursive_of: dict[int, int]
               ) -> dict[str, tuple[int, int]]:
    """{quantity: (its main expressions' count, its recursive count)} for every quantity with
    main expressions in ``a``.

    ``recursive_of``: {top variable: the variable that keeps its recursive form} (the
    shadows of exp_form; a top variable not in it is its own recursive form).  The
    expressions' count is that of the quantity's main expressions alone (the opaque graph
    part they use is left out, so a test on it errs on the side of reducing)."""
    mains = _mains(g, a)
    rec = recursive_costs(g, recursive_of)
    return {q: (sum(expression_cost(a.expressions[c]).total for c in codes), rec[q])
            for q, codes in mains.items()}


def over_factor(costs: dict[str, tuple[int, int]], factor: float | None = None
                ) -> dict[str, tuple[int, int]]:
    """The entries of :func:`trig_costs` whose expressions' count is above ``factor``
    (default: the quantity's :func:`stop_factor`) times the recursive count."""
    return {q: (x, r) for q, (x, r) in costs.items()
            if x > (stop_factor(q) if factor is None else factor) * r}


def whole_ratio(costs: dict[str, tuple[int, int]]) -> float:
    """Σ expressions' count / Σ recursive count over the quantities of :func:`trig_costs`
    (0 when there is none)."""
    rec = sum(r for _, r in costs.values())
    return sum(x for x, _ in costs.values()) / rec if rec else 0.0


def _sole(g: CalculatingGraph, a: AnalyticExpressions, quantities: set[str]) -> set[int]:
    """The main codes of the top variables that belong to ``quantities`` only."""
    keep = {e.code for e in g.elements if e.quantity not in quantities}
    gone = {e.code for e in g.elements if e.quantity in quantities} - keep
    return {c for c, v in a.variables.items() if v.kind == MAIN and v.graph_code in gone}


def without(a: AnalyticExpressions, g: CalculatingGraph, quantities: set[str]
            ) -> AnalyticExpressions:
    """``a`` without the main expressions (and main variables) of the top variables that
    belong to ``quantities`` only: those keep their graph definition, the recursive form.
    ``a`` is not modified."""
    drop = _sole(g, a, quantities)
    return AnalyticExpressions(
        variables={c: v for c, v in a.variables.items() if c not in drop},
        expressions={c: e for c, e in a.expressions.items() if c not in drop},
    )


class StallWatch:
    """The ``stop`` of :func:`robosym.passes.trigonometric_ident.apply_trig`: in a sum-angle
    round, a quantity whose main expressions cost more than its :func:`stop_factor` times
    its recursive form, and to which the best one-step offers (the sum over its expressions
    of the largest saving one candidate offers each, an upper bound of what the next
    substitution can save it) less than ``STALL_GAIN`` of that cost, is left out of the
    search: its expressions are dropped there, as the test after trig (:func:`over_factor`
    of :func:`trig_costs`) would drop them (``stalled`` records {quantity: (count,
    recursive count, best-step saving)}).

    A heuristic, like the stop factors.  Evidence (BENCHMARKS.md, "The early stops of the reduction:
    their evidence", ``benchmarks/bench_stall.py``, 17 cases in its full run): the quantities over
    their factor that went on to pay (z1's C, ur5's C, z1's G) were offered 19.1-41.7 % in
    each round while over it; those that did not (kinova, panda, talos_left_arm, xarm7: C,
    G, H) at most 10.0 %."""

    def __init__(self, g: CalculatingGraph, a: AnalyticExpressions,
                 recursive_of: dict[int, int]) -> None:
        self.mains = _mains(g, a)
        self.recursive = recursive_costs(g, recursive_of)
        self.sole = {q: _sole(g, a, {q}) for q in self.mains}
        self.stalled: dict[str, tuple[int, int, int]] = {}

    def __call__(self, costs: Mapping[int, int], gains: Mapping[int, int]) -> list[int]:
        gone: list[int] = []
        for q, codes in self.mains.items():
            if q in self.stalled:
                continue
            live = [c for c in codes if c in costs]
            cost = sum(costs[c] for c in live)
            gain = sum(gains.get(c, 0) for c in live)
            rec = self.recursive[q]
            if live and cost > stop_factor(q) * rec and gain < STALL_GAIN * cost:
                self.stalled[q] = (cost, rec, gain)
                gone.extend(sorted(self.sole[q]))
        return gone
