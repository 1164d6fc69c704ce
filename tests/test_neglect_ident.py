"""neglect_ident.find_identical: identical (up to a factor) expressions are kept once."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.analytic import (
    ELEMENTARY,
    MAIN,
    AnalyticExpressions,
    AnalyticVariable,
    Expression,
)
from robosym.core.opcount import expression_cost
from robosym.formation.newton_euler import form_graph
from robosym.passes.exp_form import expand
from robosym.passes.graph_choice import select_roots
from robosym.passes.neglect_ident import find_identical
from robosym.passes.redundant_operations import reduce_graph
from robosym.passes.trigonometric_ident import apply_trig
from robosym.samples import random_mechanism


def analytic(exprs: list[Expression], n_elementary: int = 4) -> AnalyticExpressions:
    a = AnalyticExpressions()
    for i, e in enumerate(exprs, start=1):
        a.variables[i] = AnalyticVariable(i, MAIN, f"E{i}", 1000 + i)
        a.expressions[i] = dict(e)
    for j in range(n_elementary):
        a.variables[100 + j] = AnalyticVariable(100 + j, ELEMENTARY, f"x{j}", j + 1)
    return a


def value(e: Expression, point: dict[int, float]) -> float:
    total = 0.0
    for mono, k in e.items():
        t = k
        for c, d in mono:
            t *= point[c] ** d
        total += t
    return total


def cost(a: AnalyticExpressions, erased: dict[int, tuple[int, float]]) -> int:
    reconnect = sum(1 for _, f in erased.values() if abs(f) != 1.0)
    return sum(expression_cost(e).total for e in a.expressions.values()) + reconnect


def test_identical_and_scaled() -> None:
    e = {((100, 1), (101, 2)): 0.1, ((102, 1),): 3.0}
    f = {((100, 1), (101, 2)): 0.1 * 3, ((102, 1),): 3.0 * 3}       # 3·e, with round-off
    h = {((100, 1), (101, 2)): -0.1, ((102, 1),): -3.0}             # −e
    other = {((100, 1), (101, 2)): 0.1, ((102, 1),): 3.1}
    a = analytic([e, f, dict(e), h, other])
    out, erased = find_identical(a)
    assert set(erased) == {2, 3, 4}
    assert erased[3] == (1, 1.0) and erased[4] == (1, -1.0)
    kept, factor = erased[2]
    assert kept == 1 and abs(factor - 3.0) < 1e-12
    assert set(out.expressions) == {1, 5} and 2 not in out.variables
    assert 1 in a.expressions and 2 in a.expressions  # input untouched


def test_cheap_scaled_copy_is_not_merged() -> None:
    e = {((100, 1),): 2.0}       # costs 1 multiplication
    f = {((100, 1),): 5.0}       # = 2.5·e, which would cost 1 too
    _, erased = find_identical(analytic([e, f, {((100, 1),): 2.0}]))
    assert erased == {3: (1, 1.0)}


def random_expr(rng: random.Random) -> Expression:
    e: Expression = {}
    for _ in range(rng.randint(0, 4)):
        mono = tuple(sorted({c: rng.randint(1, 3) for c in
                             rng.sample(range(100, 104), rng.randint(0, 3))}.items()))
        e[mono] = rng.choice([1.0, -1.0, 0.5, 2.0, rng.uniform(-5, 5)])
    return e


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_duplicates(seed: int) -> None:
    rng = random.Random(seed)
    base = [random_expr(rng) for _ in range(rng.randint(1, 4))]
    exprs = []
    for _ in range(rng.randint(1, 8)):
        e = rng.choice(base)
        f = rng.choice([1.0, -1.0, 3.0, 0.1, rng.uniform(-2, 2)])
        exprs.append({m: k * f for m, k in e.items()} if rng.random() < 0.6 else random_expr(rng))
    a = analytic(exprs)
    out, erased = find_identical(a)
    assert set(out.expressions) | set(erased) == set(a.expressions)
    assert not set(out.expressions) & set(erased)
    assert cost(out, erased) <= cost(a, {})
    for _ in range(3):
        point = {100 + j: rng.uniform(-2, 2) for j in range(4)}
        for c, (kept, factor) in erased.items():
            assert kept in out.expressions
            x, y = value(a.expressions[c], point), factor * value(out.expressions[kept], point)
            scale = sum(abs(k) * 16 for k in a.expressions[c].values())
            assert abs(x - y) <= 1e-9 * max(1.0, scale)
    # nothing identical is left
    _, again = find_identical(out)
    assert all(abs(f) != 1.0 for _, f in again.values()) or not again


def test_form_graph_coriolis() -> None:
    n = 4
    g = reduce_graph(form_graph(random_mechanism(12, n, tree=False)))  # seed 11 has no C
    roots = select_roots(g, {"C"}, None, n)
    assert roots
    a = expand(g, roots)
    b, _, _ = apply_trig(a, g)
    out, erased = find_identical(b)
    assert cost(out, erased) <= cost(b, {})
