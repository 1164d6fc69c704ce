"""trigonometric_ident.apply_trig: values kept (S_i = sin q_i, C_i = cos q_i), counts fall."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from graph_eval_helper import analytic_values, graph_values, random_point
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.analytic import (
    ELEMENTARY,
    MAIN,
    AnalyticExpressions,
    AnalyticVariable,
    Expression,
)
from robosym.core.graph import COMPUTED, CalculatingGraph, Variable
from robosym.core.opcount import expression_cost
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from robosym.passes.exp_form import expand
from robosym.passes.graph_choice import select_roots
from robosym.passes.redundant_operations import reduce_graph
from robosym.passes.trigonometric_ident import apply_trig
from robosym.samples import random_mechanism

N_JOINTS = 3


def base_graph() -> CalculatingGraph:
    """S1..S3, C1..C3, qd1, parameters a, b (graph codes 1..10)."""
    vs = []
    for j in range(N_JOINTS):
        vs.append(Variable(len(vs) + 1, f"S{j + 1}", 2, input_kind="sin", input_index=j))
        vs.append(Variable(len(vs) + 1, f"C{j + 1}", 2, input_kind="cos", input_index=j))
    vs.append(Variable(len(vs) + 1, "qd1", 2, input_kind="qd", input_index=0))
    vs.append(Variable(len(vs) + 1, "a", 1, value=1.0))
    vs.append(Variable(len(vs) + 1, "b", 1, value=1.0))
    return CalculatingGraph(vs)


def analytic_over(g: CalculatingGraph, exprs: list[Expression]) -> AnalyticExpressions:
    """Main codes 1..len(exprs); elementary analytic code = 100 + graph code."""
    a = AnalyticExpressions()
    for i, e in enumerate(exprs, start=1):
        a.variables[i] = AnalyticVariable(i, MAIN, f"E{i}", 1000 + i)
        a.expressions[i] = e
    for v in g.variables:
        a.variables[100 + v.code] = AnalyticVariable(100 + v.code, ELEMENTARY, v.name, v.code)
    return a


def code(g: CalculatingGraph, name: str) -> int:
    return 100 + next(v.code for v in g.variables if v.name == name)


def mono(*pairs: tuple[int, int]) -> tuple[tuple[int, int], ...]:
    d: dict[int, int] = {}
    for c, e in pairs:
        d[c] = d.get(c, 0) + e
    return tuple(sorted((c, e) for c, e in d.items() if e))


def total_cost(a: AnalyticExpressions, n_new: int = 0) -> int:
    return sum(expression_cost(e).total for e in a.expressions.values()) + 3 * n_new


def check_values(g: CalculatingGraph, before: AnalyticExpressions, after: AnalyticExpressions,
                 new_vars: list, new_addends: list, rng: random.Random) -> None:
    g2 = CalculatingGraph(g.variables + new_vars, g.addends + new_addends, g.elements)
    for _ in range(3):
        point = random_point(g, rng)
        gv = graph_values(g2, point)
        x, y = analytic_values(before, gv), analytic_values(after, gv)
        for c in x:
            scale = sum(abs(k) * 8 for k in before.expressions[c].values())
            assert abs(x[c] - y[c]) <= 1e-9 * max(1.0, scale), (c, x[c], y[c])


def test_pythagoras_collapses_c2_plus_s2() -> None:
    g = base_graph()
    s2, c2, a_ = code(g, "S2"), code(g, "C2"), code(g, "a")
    e = {mono((c2, 2), (a_, 1)): 1.0, mono((s2, 2), (a_, 1)): 1.0}
    out, nv, na = apply_trig(analytic_over(g, [e]), g)
    assert out.expressions[1] == {mono((a_, 1)): 1.0}
    assert nv == [] and na == []


def test_pythagoras_picks_the_shorter_side() -> None:
    g = base_graph()
    s1, c1, a_, b_ = code(g, "S1"), code(g, "C1"), code(g, "a"), code(g, "b")
    # a·C1² + b − b·S1² = a·C1² + b·C1²... -> (a + b)·C1² : C² kept, S² turned into C²
    e = {mono((c1, 2), (a_, 1)): 1.0, mono((b_, 1)): 1.0, mono((s1, 2), (b_, 1)): -1.0}
    out, _, _ = apply_trig(analytic_over(g, [e]), g)
    assert out.expressions[1] == {mono((c1, 2), (a_, 1)): 1.0, mono((c1, 2), (b_, 1)): 1.0}
    # 0.3·C1⁴ + 0.3·C1²S1² (= 0.3·C1²): the pair rule, not a full rewrite
    e = {mono((c1, 4)): 0.3, mono((c1, 2), (s1, 2)): 0.3, mono((a_, 1)): 1.0}
    out, _, _ = apply_trig(analytic_over(g, [e]), g)
    assert out.expressions[1] == {mono((c1, 2)): 0.3, mono((a_, 1)): 1.0}


def test_sum_angle_variables() -> None:
    g = base_graph()
    s2, c2, s3, c3 = (code(g, n) for n in ("S2", "C2", "S3", "C3"))
    a_, b_, qd = code(g, "a"), code(g, "b"), code(g, "qd1")
    exprs = []
    for r in ((a_, 1), (b_, 1), (qd, 2)):
        exprs.append({mono((s2, 1), (c3, 1), r): 2.0, mono((c2, 1), (s3, 1), r): 2.0,
                      mono((c2, 1), (c3, 1), r): 0.5, mono((s2, 1), (s3, 1), r): -0.5})
    a = analytic_over(g, exprs)
    out, nv, na = apply_trig(a, g)
    assert sorted(v.name for v in nv) == ["C23", "S23"]
    assert all(v.type == COMPUTED and v.level == 1 for v in nv)
    assert min(v.code for v in nv) == max(v.code for v in g.variables) + 1
    by_name = {v.name: v.code for v in nv}
    defs = {(ad.code, ad.factors, ad.value) for ad in na}
    gs2, gc2, gs3, gc3 = (c - 100 for c in (s2, c2, s3, c3))
    assert defs == {(by_name["S23"], (gs2, gc3), 1.0), (by_name["S23"], (gc2, gs3), 1.0),
                    (by_name["C23"], (gc2, gc3), 1.0), (by_name["C23"], (gs2, gs3), -1.0)}
    assert all(len(e) == 2 for e in out.expressions.values())
    new_elem = {v.graph_code for v in out.variables.values() if v.kind == ELEMENTARY}
    assert set(by_name.values()) <= new_elem
    assert total_cost(out, len(nv)) < total_cost(a)
    check_values(g, a, out, nv, na, random.Random(0))


def test_sum_angle_not_introduced_when_it_does_not_pay() -> None:
    g = base_graph()
    s2, c2, s3, c3 = (code(g, n) for n in ("S2", "C2", "S3", "C3"))
    e = {mono((s2, 1), (c3, 1)): 1.0, mono((c2, 1), (s3, 1)): 1.0}  # saves 2, costs 3
    out, nv, _ = apply_trig(analytic_over(g, [e]), g)
    assert nv == [] and out.expressions[1] == e


def random_expression(rng: random.Random, g: CalculatingGraph) -> Expression:
    names = [v.name for v in g.variables]
    acc: dict = {}

    def rand_mono() -> tuple:
        return mono(*[(code(g, rng.choice(names)), rng.randint(1, 2))
                      for _ in range(rng.randint(0, 3))])

    for _ in range(rng.randint(1, 8)):
        m = rand_mono()
        k = rng.choice([1.0, -1.0, 2.0, 0.1, 0.7, rng.uniform(-3, 3)])
        r = rng.random()
        j = rng.randint(1, N_JOINTS)
        s, c = code(g, f"S{j}"), code(g, f"C{j}")
        if r < 0.3:  # plant k·m·(S² + C²)
            parts = [(mono(*m, (s, 2)), k), (mono(*m, (c, 2)), k)]
        elif r < 0.45:  # plant a sum angle k·m·(S_j C_l + C_j S_l)
            l = rng.choice([x for x in range(1, N_JOINTS + 1) if x != j])
            sl, cl = code(g, f"S{l}"), code(g, f"C{l}")
            parts = [(mono(*m, (s, 1), (cl, 1)), k), (mono(*m, (c, 1), (sl, 1)), k)]
        else:
            parts = [(m, k)]
        for mm, kk in parts:
            acc[mm] = acc.get(mm, 0.0) + kk
    return {m: k for m, k in acc.items() if k != 0.0}


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_expressions_keep_values_and_never_cost_more(seed: int) -> None:
    rng = random.Random(seed)
    g = base_graph()
    exprs = [random_expression(rng, g) for _ in range(rng.randint(1, 6))]
    a = analytic_over(g, exprs)
    out, nv, na = apply_trig(a, g)
    assert total_cost(out, len(nv)) <= total_cost(a)
    for e in out.expressions.values():
        assert all(k != 0.0 for k in e.values())
    check_values(g, a, out, nv, na, rng)
    # idempotent up to cost: a second application finds nothing that pays
    out2, nv2, _ = apply_trig(out, CalculatingGraph(g.variables + nv, g.addends + na))
    assert total_cost(out2, len(nv2)) <= total_cost(out)


@pytest.mark.parametrize("seed, n, tree", [(8, 4, False), (9, 5, True)])
def test_form_graph_models(seed: int, n: int, tree: bool) -> None:
    g = reduce_graph(form_graph(random_mechanism(seed, n, tree=tree)))
    roots = select_roots(g, {"H", "G"}, None, n)
    a = expand(g, roots)
    out, nv, na = apply_trig(a, g)
    assert total_cost(out, len(nv)) <= total_cost(a)
    check_values(g, a, out, nv, na, random.Random(seed))


def puma_gravity() -> tuple[CalculatingGraph, AnalyticExpressions]:
    # G read off the Newton–Euler torques: expanded it has products of sines and cosines that
    # only the sum-angle and C² = 1 − S² rules collapse (G from the composites is already
    # compact before trig)
    g = reduce_graph(form_graph(load_mechanism("examples/puma560.yaml"),
                                h_form="newton_euler"))
    return g, expand(g, select_roots(g, {"G"}, None, 6))


def test_puma_gravity_comes_out_at_its_true_size() -> None:
    """hG of the PUMA 560 in sums of angles: G2 and G3 depend on q2, q3, q4, q5 only through
    S2, C2, S23, C23, S4, C4, S5, C5, and no round-off residue survives as a term."""
    g, a = puma_gravity()
    before = sum(len(e) for e in a.expressions.values())
    out, nv, na = apply_trig(a, g)
    after = sum(len(e) for e in out.expressions.values())
    assert after <= 24 < before  # 24: SymPy expanded + C² = 1 − S² (docs/DESIGN.md §7)
    for e in out.expressions.values():
        biggest = max((abs(k) for k in e.values()), default=0.0)
        assert all(abs(k) > 1e-9 * biggest for k in e.values())
    check_values(g, a, out, nv, na, random.Random(5))
    # Pinocchio's test vectors (docs/DESIGN.md §8): hG(qn) = (0, 31.6399, 6.03514, 0, 0.0282528, 0)
    qn = (0.0, math.pi / 4, math.pi, 0.0, math.pi / 4, 0.0)
    g2 = CalculatingGraph(g.variables + nv, g.addends + na)
    point = {v.code: (math.sin if v.input_kind == "sin" else math.cos)(qn[v.input_index])
             for v in g.variables if v.input_kind in ("sin", "cos")}
    gv = graph_values(g2, point)
    got = {out.variables[c].name: x for c, x in analytic_values(out, gv).items()}
    want = {"G[2]": 31.6399, "G[3]": 6.03514, "G[5]": 0.0282528}
    for name, x in want.items():
        assert got[name] == pytest.approx(x, rel=1e-5)
    assert np.allclose([got.get(f"G[{i}]", 0.0) for i in (1, 4, 6)], 0.0, atol=1e-9)


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_sum_saving_is_the_cost_drop_of_the_substitution(seed: int) -> None:
    """The incremental saving of the sum-angle search equals the cost difference of the
    substituted expression, for every candidate, with a new target and with an existing one
    (whose monomials merge with the substituted terms)."""
    from robosym.passes.trig_identities import Angle, _cost, _substitute_sum, _sum_saving
    from robosym.passes.trigonometric_ident import _Indexed

    rng = random.Random(seed)
    g = base_graph()
    e = random_expression(rng, g)
    for m in list(e):  # coefficients the Accumulator changes: 0 and almost ±1
        r = rng.random()
        if r < 0.1:
            e[m] = 0.0
        elif r < 0.25:
            e[m] = rng.choice([1.0, -1.0]) * (1.0 + rng.choice([1e-13, -4e-13]))
    ix = _Indexed({1: e})
    angles = [Angle(frozenset([j - 1]), code(g, f"S{j}"), code(g, f"C{j}"))
              for j in range(1, N_JOINTS + 1)]
    for x in angles:
        for y in angles:
            if x is y:
                continue
            for kind in ("sin", "cos"):
                for target in (-1, code(g, "qd1"), code(g, "a")):
                    new = _substitute_sum(e, x, y, kind, target)
                    sv = _sum_saving(e, ix.index(1), ix.mul[1], x, y, kind, target, ix.loose[1])
                    if new is None:
                        assert sv is None
                    else:
                        assert sv == _cost(e) - _cost(new)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_sum_angle_pairs_do_not_depend_on_the_monomial_weights(seed: int) -> None:
    """The weights of MonoIndex only filter: with every weight equal (all monomials share
    one, nothing can be ruled out) the pairs, their order and the substituted expression are
    those of the real weights."""
    import robosym.passes.trig_identities as ti

    rng = random.Random(seed)
    g = base_graph()
    e = random_expression(rng, g)
    angles = [ti.Angle(frozenset([j - 1]), code(g, f"S{j}"), code(g, f"C{j}"))
              for j in range(1, N_JOINTS + 1)]
    cases = [(x, y, kind) for x in angles for y in angles if x is not y
             for kind in ("sin", "cos")]

    def run() -> list:  # type: ignore[type-arg]
        index = ti._index(e)
        return [(ti._matches(e, index, x, y, kind),
                 ti._substitute_sum(e, x, y, kind, code(g, "qd1"), index)) for x, y, kind in cases]

    real = run()
    hashed = ti._code_hash
    ti._code_hash = lambda c: 0  # type: ignore[assignment]
    try:
        assert run() == real
        assert all(len(ms) == len(e) for ms in ti._index(e).shared.values())
    finally:
        ti._code_hash = hashed


def test_same_result_whatever_the_hash_seed() -> None:
    """apply_trig is deterministic: two interpreters with different PYTHONHASHSEED agree."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    prog = (
        "import random, sys; sys.path[:0] = ['tests', '.'];"
        "from test_trigonometric_ident import base_graph, random_expression, analytic_over;"
        "from robosym.passes.trigonometric_ident import apply_trig;"
        "rng = random.Random(5); g = base_graph();"
        "a = analytic_over(g, [random_expression(rng, g) for _ in range(40)]);"
        "out, nv, na = apply_trig(a, g);"
        "print(repr([list(out.expressions[c].items()) for c in sorted(out.expressions)]),"
        " [v.name for v in nv])"
    )
    runs = {
        subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, check=True,
                       cwd=root, env={**os.environ, "PYTHONHASHSEED": seed}).stdout
        for seed in ("1", "2", "3")
    }
    assert len(runs) == 1


def test_stop_leaves_out_what_it_names_and_keeps_the_values_of_the_rest() -> None:
    """apply_trig(stop=...): stop sees every live expression's count and the largest saving
    one sum-angle candidate offers it; the expressions it names are absent from the result,
    the others keep their values and are reduced as far as without a stop (the PUMA's G,
    where every round offers something)."""
    g, a = puma_gravity()
    first = min(a.expressions)
    calls: list[tuple[dict[int, int], dict[int, int]]] = []

    def stop(costs, gains):  # type: ignore[no-untyped-def]
        calls.append((dict(costs), dict(gains)))
        return [first] if len(calls) == 1 else []

    out, nv, na = apply_trig(a, g, stop=stop)
    costs0, gains0 = calls[0]
    assert set(costs0) == set(a.expressions)
    assert gains0 and all(v > 0 for v in gains0.values()) and set(gains0) <= set(costs0)
    assert all(first not in c for c, _ in calls[1:])
    assert first not in out.expressions and first in out.variables
    assert set(out.expressions) == set(a.expressions) - {first}
    rest = AnalyticExpressions(dict(a.variables),
                               {c: e for c, e in a.expressions.items() if c != first})
    check_values(g, rest, out, nv, na, random.Random(5))
    alone, _, _ = apply_trig(rest, g)
    assert total_cost(out) <= total_cost(alone) + 3 * len(nv)
