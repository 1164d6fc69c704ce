"""Property tests of the polynomial algebra (robosym.core.poly) against direct evaluation."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core import poly as P

CODES = st.integers(min_value=1, max_value=5)
MONO = st.lists(CODES, max_size=3).map(lambda xs: tuple(sorted(xs)))
COEF = st.floats(min_value=-10, max_value=10, allow_nan=False).filter(lambda x: abs(x) > 1e-3)
POLY = st.dictionaries(MONO, COEF, max_size=6)
VALUES = {1: 0.3, 2: -1.2, 3: 2.0, 4: 0.7, 5: -0.4}


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


@given(POLY, POLY)
def test_add_and_sub_evaluate_like_numbers(a: P.Poly, b: P.Poly) -> None:
    assert close(P.evaluate(P.add(a, b), VALUES), P.evaluate(a, VALUES) + P.evaluate(b, VALUES))
    assert close(P.evaluate(P.sub(a, b), VALUES), P.evaluate(a, VALUES) - P.evaluate(b, VALUES))


@settings(max_examples=50)
@given(POLY, POLY, COEF)
def test_mul_and_scale_evaluate_like_numbers(a: P.Poly, b: P.Poly, c: float) -> None:
    prod = P.mul(a, b)
    assert close(P.evaluate(prod, VALUES), P.evaluate(a, VALUES) * P.evaluate(b, VALUES))
    assert close(P.evaluate(P.scale(a, c), VALUES), c * P.evaluate(a, VALUES))
    assert all(list(m) == sorted(m) for m in prod)


@given(POLY)
def test_no_zero_coefficients_and_exact_cancellation(a: P.Poly) -> None:
    assert P.sub(a, a) == {}
    assert P.add(a, P.scale(a, -1.0 + 1e-14)) == {}  # float residue cancels exactly
    assert all(k != 0.0 for k in P.add(a, a).values())


def test_cancellation_rule_is_relative() -> None:
    assert P.cancels(1.0, -1.0 + 5e-13)
    assert not P.cancels(1.0, -1.0 + 1e-9)
    assert P.add({(1,): 0.1 + 0.2}, {(1,): -0.3}) == {}
    assert P.add({(1,): 1e-20}, {(1,): 1e-20}) == {(1,): 2e-20}  # tiny but not cancelling


@given(POLY, POLY)
def test_key_is_canonical(a: P.Poly, b: P.Poly) -> None:
    s1, s2 = P.add(a, b), P.add(b, a)
    if P.key(s1) != P.key(s2):  # only float rounding of a+b vs b+a can differ
        assert all(close(s1[m], s2[m]) for m in s1)
    assert P.degree(P.mul(a, b)) <= P.degree(a) + P.degree(b)
