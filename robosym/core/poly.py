"""A small, fast polynomial algebra over graph-variable codes (the expressions of Eq. 2).

Pure module.  A polynomial is a ``dict`` ``{monomial: coefficient}`` where a monomial is a
sorted tuple of variable codes, a code repeated once per degree (x²y is ``(x, x, y)``), and
``()`` is the constant term:

    Y = Σᵢ kᵢ · Πⱼ xⱼ          ↔      {(x₁, x₂, …): k, …}

Coefficients are floats.  The cancellation rule (docs/DESIGN.md section 7): when two coefficients
are added, a sum with |a + b| <= 1e-12 · max(|a|, |b|) is exactly zero and the monomial is
removed, so float residues such as 1e-17 never survive as terms.  No polynomial ever holds a
zero coefficient.

Functions that build a new polynomial never modify their arguments; the ``*_into`` functions
accumulate into their first argument (the fast path of formation and of the passes).
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Mapping
from typing import TypeVar

from robosym.core.numeric import ZERO_TOL

K = TypeVar("K", bound=Hashable)

Monomial = tuple[int, ...]
Poly = dict[Monomial, float]

CANCEL_TOLERANCE = ZERO_TOL  # the package's one tolerance (robosym.core.numeric)


def cancels(a: float, b: float) -> bool:
    """True when a + b is zero under the cancellation rule |a+b| <= 1e-12·max(|a|,|b|)."""
    s = a + b
    return abs(s) <= CANCEL_TOLERANCE * max(abs(a), abs(b))


def const(c: float) -> Poly:
    """The constant polynomial c (empty for c = 0)."""
    return {(): float(c)} if c != 0.0 else {}


def var(code: int, c: float = 1.0) -> Poly:
    """The polynomial c·x for the variable ``code``."""
    return {(code,): float(c)} if c != 0.0 else {}


def snap_unit(k: float) -> float:
    """Coefficients within 1e-12 (relative) of ±1 become exactly ±1: a product of folded
    constants like 1.0000000000000002 must not cost a multiplication."""
    if abs(abs(k) - 1.0) <= CANCEL_TOLERANCE:
        return 1.0 if k > 0 else -1.0
    return k


def add_term_into(acc: dict[K, float], mono: K, c: float, *, unit_snap: bool = False) -> None:
    """acc += c·mono, applying the cancellation rule (and :func:`snap_unit` to the sum when
    ``unit_snap``).  Works for any hashable monomial: the graph's repeated-code tuples and
    the analytic (code, degree) tuples alike."""
    if c == 0.0:
        return
    old = acc.get(mono)
    if old is None:
        acc[mono] = c
        return
    s = old + c
    if abs(s) <= CANCEL_TOLERANCE * max(abs(old), abs(c)):
        del acc[mono]
    else:
        acc[mono] = snap_unit(s) if unit_snap else s


def add_into(acc: Poly, p: Mapping[Monomial, float], c: float = 1.0) -> Poly:
    """acc += c·p (in place; returns acc)."""
    if c == 0.0:
        return acc
    for mono, k in p.items():
        add_term_into(acc, mono, c * k)
    return acc


def mul_into(acc: Poly, a: Mapping[Monomial, float], b: Mapping[Monomial, float],
             c: float = 1.0) -> Poly:
    """acc += c·a·b (in place; returns acc)."""
    if c == 0.0:
        return acc
    for ma, ka in a.items():
        for mb, kb in b.items():
            mono = ma + mb
            if ma and mb:
                mono = tuple(sorted(mono))
            add_term_into(acc, mono, c * ka * kb)
    return acc


def add(a: Mapping[Monomial, float], b: Mapping[Monomial, float]) -> Poly:
    """a + b."""
    return add_into(dict(a), b)


def sub(a: Mapping[Monomial, float], b: Mapping[Monomial, float]) -> Poly:
    """a − b."""
    return add_into(dict(a), b, -1.0)


def scale(a: Mapping[Monomial, float], c: float) -> Poly:
    """c·a (empty for c = 0)."""
    if c == 0.0:
        return {}
    return {m: k * c for m, k in a.items()}


def mul(a: Mapping[Monomial, float], b: Mapping[Monomial, float]) -> Poly:
    """a·b."""
    return mul_into({}, a, b)


def total(terms: Iterable[Mapping[Monomial, float]]) -> Poly:
    """Σ of the polynomials in ``terms``."""
    acc: Poly = {}
    for p in terms:
        add_into(acc, p)
    return acc


def degree(p: Mapping[Monomial, float]) -> int:
    """Highest total degree (0 for constants and for the zero polynomial)."""
    return max((len(m) for m in p), default=0)


def variables(p: Mapping[Monomial, float]) -> set[int]:
    """The codes occurring in p."""
    return {x for m in p for x in m}


def evaluate(p: Mapping[Monomial, float], values: Mapping[int, float]) -> float:
    """Numeric value of p with ``values`` (code -> number) substituted."""
    s = 0.0
    for mono, k in p.items():
        t = k
        for x in mono:
            t *= values[x]
        s += t
    return s


def key(p: Mapping[Monomial, float]) -> tuple[tuple[Monomial, float], ...]:
    """Canonical hashable form (sorted terms): equal polynomials have equal keys."""
    return tuple(sorted(p.items()))
