"""neglect_ident: keep identical analytic expressions once.

Pure pass (no database): ``find_identical(a) -> (a', {erased: (kept, factor)})``.

Two expressions E and F are identical up to a constant factor when E = f·F.  Each expression
is normalised by its *leading coefficient* (that of its smallest monomial in the canonical
sort order, which identical expressions share):

    N(E) = E / lead(E),        E = f·F  ⇔  N(E) = N(F),   f = lead(E) / lead(F).

Candidates are found by hashing N(E) with its coefficients rounded to 10 significant digits
(cheap hash-consing of the canonical term lists) and are verified exactly, term by term with
relative tolerance 1e-12, before they are merged.  In each class of identical expressions the
one with the smallest main code is kept.  An erased expression is reconnected by
reconnect_ident as factor · kept node, which costs one multiplication unless |factor| = 1, so
a merge with |factor| ≠ 1 is made only when the erased expression costs more than that.
The zero expression is identical to every other zero expression (factor 1).
"""

from __future__ import annotations

from robosym.core.analytic import (
    AnalyticExpressions,
    AnalyticMonomial,
    AnalyticVariable,
    Expression,
)
from robosym.core.opcount import expression_cost

TOLERANCE = 1e-12
HASH_DIGITS = 10


def _normalised(expr: Expression) -> tuple[float, list[tuple[AnalyticMonomial, float]]]:
    """(leading coefficient, sorted terms divided by it)."""
    terms = sorted(expr.items())
    if not terms:
        return 1.0, []
    lead = terms[0][1]
    return lead, [(m, k / lead) for m, k in terms]


HashKey = tuple[tuple[AnalyticMonomial, float], ...]


def _hash_key(terms: list[tuple[AnalyticMonomial, float]]) -> HashKey:
    return tuple((m, float(f"{k:.{HASH_DIGITS}g}")) for m, k in terms)


def _same(a: list[tuple[AnalyticMonomial, float]], b: list[tuple[AnalyticMonomial, float]]) -> bool:
    if len(a) != len(b):
        return False
    for (ma, ka), (mb, kb) in zip(a, b, strict=True):
        if ma != mb or abs(ka - kb) > TOLERANCE * max(abs(ka), abs(kb)):
            return False
    return True


def find_identical(a: AnalyticExpressions
                   ) -> tuple[AnalyticExpressions, dict[int, tuple[int, float]]]:
    """Expressions of ``a`` without the duplicates, and {erased main code: (kept, factor)}
    with erased = factor · kept.  ``a`` is not modified; the erased main variables are left
    out of the returned variables (their graph codes are in ``a``)."""
    classes: dict[HashKey, list[tuple[int, float, list[tuple[AnalyticMonomial, float]]]]] = {}
    erased: dict[int, tuple[int, float]] = {}
    for code in sorted(a.expressions):
        expr = a.expressions[code]
        lead, terms = _normalised(expr)
        bucket = classes.setdefault(_hash_key(terms), [])
        for kept, kept_lead, kept_terms in bucket:
            if not _same(terms, kept_terms):
                continue
            factor = lead / kept_lead
            if abs(abs(factor) - 1.0) <= TOLERANCE:
                factor = 1.0 if factor > 0 else -1.0
            reconnect_cost = 0 if abs(factor) == 1.0 else 1
            if expression_cost(expr).total > reconnect_cost or reconnect_cost == 0:
                erased[code] = (kept, factor)
            break
        else:
            bucket.append((code, lead, terms))
    out = AnalyticExpressions(
        variables={c: AnalyticVariable(v.code, v.kind, v.name, v.graph_code)
                   for c, v in a.variables.items() if c not in erased},
        expressions={c: dict(e) for c, e in a.expressions.items() if c not in erased},
    )
    return out, erased
