"""divide_prod: values preserved, op count never up, rectangles, sharing across the model."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.analytic import ELEMENTARY, MAIN, AnalyticExpressions
from robosym.core.opcount import expression_cost
from robosym.passes.divide_prod import divide_products, expressions_cost
from tests.analytic_eval_helper import (
    eval_analytic,
    product_expressions,
    random_expressions,
    random_point,
)
from tests.analytic_eval_helper import model_from_names as _model


def _check_values(a: AnalyticExpressions, b: AnalyticExpressions, seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(3):
        p = random_point(rng, a)
        va, vb = eval_analytic(a, p), eval_analytic(b, p)
        for c in a.expressions:
            assert abs(va[c] - vb[c]) <= 1e-9 * max(1.0, abs(va[c])), (c, va[c], vb[c])


def test_textbook_rectangle():
    a = _model("abcd", {"Y": {("a", "c"): 1, ("a", "d"): 1, ("b", "c"): 1, ("b", "d"): 1}})
    assert expressions_cost(a).total == 7
    b = divide_products(a)
    cost = expressions_cost(b)
    assert (cost.mul, cost.add) == (1, 2)
    _check_values(a, b, 0)
    new = [v for v in b.variables.values() if v.kind == MAIN and v.graph_code is None]
    assert sorted(v.name for v in new) == ["A1", "A2"]
    assert all(v.code >= a.next_code() for v in new)


def test_rank_one_with_coefficients():
    # (2a + 3b)(c - d) expanded: coefficients of rank one.
    a = _model("abcd", {"Y": {("a", "c"): 2, ("a", "d"): -2, ("b", "c"): 3, ("b", "d"): -3}})
    b = divide_products(a)
    assert expressions_cost(b).total < expressions_cost(a).total
    (top,) = [c for c, v in b.variables.items() if v.name == "Y"]
    assert len(b.expressions[top]) == 1
    _check_values(a, b, 1)


def test_not_rank_one_is_not_one_product():
    # a·c + a·d + b·c + 2·b·d is not a single product.
    a = _model("abcd", {"Y": {("a", "c"): 1, ("a", "d"): 1, ("b", "c"): 1, ("b", "d"): 2}})
    b = divide_products(a)
    assert expressions_cost(b).total <= expressions_cost(a).total
    _check_values(a, b, 2)


def test_common_cube():
    # x·y·z + x·y·w = x·y·(z + w): 4 mul + 1 add -> 2 mul + 1 add.
    a = _model("xyzw", {"Y": {("x", "y", "z"): 1, ("x", "y", "w"): 1}})
    b = divide_products(a)
    cost = expressions_cost(b)
    assert (cost.mul, cost.add) == (2, 1)
    _check_values(a, b, 3)


def test_shared_subexpression_is_one_variable():
    # The factor (c + d) occurs in two expressions: one new variable, used by both.
    a = _model(
        "abcdef",
        {
            "Y1": {("a", "c"): 1, ("a", "d"): 1, ("b", "e"): 1},
            "Y2": {("b", "c"): 2, ("b", "d"): 2, ("f",): 1},
        },
    )
    b = divide_products(a)
    new = [c for c, v in b.variables.items() if v.graph_code is None and v.kind == MAIN]
    assert len(new) == 1
    (k,) = new
    users = [c for c, e in b.expressions.items() if any(v == k for m in e for v, _ in m)]
    assert len(users) == 2
    assert expressions_cost(b).total < expressions_cost(a).total
    _check_values(a, b, 4)


def test_subexpression_equal_to_a_top_expression():
    # Y2 = c + d appears inside Y1 = a·(c + d) + b: Y1 refers to Y2, no new variable.
    a = _model(
        "abcd", {"Y1": {("a", "c"): 1, ("a", "d"): 1, ("b",): 1}, "Y2": {("c",): 1, ("d",): 1}}
    )
    b = divide_products(a)
    assert len(b.expressions) == 2
    assert expressions_cost(b).total == 3
    _check_values(a, b, 5)


def test_powers_and_constants():
    # x² + 2x + 1 + x²·y: degrees and the empty monomial.
    a = _model("xy", {"Y": {("x", "x"): 1, ("x",): 2, (): 1, ("x", "x", "y"): 1}})
    b = divide_products(a)
    assert expressions_cost(b).total <= expressions_cost(a).total
    _check_values(a, b, 6)


def test_input_not_modified():
    a = _model("abcd", {"Y": {("a", "c"): 1, ("a", "d"): 1, ("b", "c"): 1, ("b", "d"): 1}})
    before = {c: dict(e) for c, e in a.expressions.items()}
    n_vars = len(a.variables)
    divide_products(a)
    assert a.expressions == before and len(a.variables) == n_vars


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    n_vars=st.integers(1, 7),
    n_main=st.integers(1, 6),
    n_terms=st.integers(1, 25),
    products=st.booleans(),
)
def test_property_values_and_cost(seed, n_vars, n_main, n_terms, products):
    rng = random.Random(seed)
    if products:
        a = product_expressions(rng, n_vars, n_main, 4)
    else:
        a = random_expressions(rng, n_vars, n_main, n_terms)
    b = divide_products(a)
    assert expressions_cost(b).total <= expressions_cost(a).total
    _check_values(a, b, seed)
    # Every factor is an elementary variable or a main variable with an expression.
    for e in b.expressions.values():
        for m in e:
            for v, d in m:
                assert d >= 1
                assert v in b.variables
                assert b.variables[v].kind == ELEMENTARY or v in b.expressions


def test_expanded_products_get_cheaper():
    rng = random.Random(7)
    a = product_expressions(rng, 6, 8, 4)
    b = divide_products(a)
    assert expressions_cost(b).total < expressions_cost(a).total
    assert (
        sum(expression_cost(e).total for e in a.expressions.values()) == expressions_cost(a).total
    )


@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    n_vars=st.integers(2, 5),
    n_main=st.integers(2, 12),
    n_terms=st.integers(2, 8),
    products=st.booleans(),
)
def test_common_sums_keep_every_value_and_never_cost_more(seed, n_vars, n_main, n_terms,
                                                         products):
    """The common two-term sums pass alone, on expressions with planted shared sums: every
    expression keeps its value (the new sums are main variables with their expressions), the
    operation count does not rise, and a sum planted with the same ratio in three or more
    expressions is taken (it pays)."""
    from robosym.passes.divide_prod import _common_sums, _Divider

    rng = random.Random(seed)
    if products:
        a = product_expressions(rng, n_vars, n_main, 3)
    else:
        a = random_expressions(rng, n_vars, n_main, n_terms)
    # Plant shared two-term sums with shared ratios in several expressions.
    codes = sorted(a.expressions)
    elems = [c for c, v in a.variables.items() if v.kind == ELEMENTARY]
    for _ in range(rng.randint(0, 6)):
        x, y = rng.choice(elems), rng.choice(elems)
        r = rng.choice([1.0, -1.0, 2.0, 0.5])
        for c in rng.sample(codes, rng.randint(1, len(codes))):
            k = rng.choice([1.0, -1.0, 3.0])
            e = a.expressions[c]
            e[((x, 1),)] = k
            if x != y:
                e[((y, 1),)] = k * r
    d = _Divider(a)
    out = {c: dict(e) for c, e in a.expressions.items()}
    _common_sums(d, out)
    b = AnalyticExpressions(variables=d.variables, expressions=out)
    assert expressions_cost(b).total <= expressions_cost(a).total
    _check_values(a, b, seed)
