"""The trigonometric identities applied to one analytic expression, for
:mod:`robosym.passes.trigonometric_ident` (which searches where to apply them; its docstring
describes both steps).

Angles (:class:`Angle`); step 1, Pythagoras on the groups of one expression
(:func:`_pythagoras`); step 2, one sum-angle substitution in one expression
(:func:`_substitute_sum`) and its saving computed without building it (:func:`_sum_saving`).
Pure functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from robosym.analytic import AnalyticMonomial, Expression
from robosym.opcount import addend_cost, expression_cost
from robosym.passes.exp_form import CANCEL_TOLERANCE, Accumulator

# A small polynomial in (S, C) of one group: {(sin degree, cos degree): coefficient}.
SCPoly = dict[tuple[int, int], float]
# Which sum-angle identity: S_{A∪B} or C_{A∪B}.
SumKind = Literal["sin", "cos"]
SUM_KINDS: tuple[SumKind, ...] = ("sin", "cos")

SUM_ANGLE_DEFINITION_COST = 3  # 2 multiplications + 1 addition
MAX_ROUNDS = 50


@dataclass
class Angle:
    """Joint set and the analytic and graph codes of its sine and cosine (None if absent)."""

    joints: frozenset[int]
    sin: int | None = None
    cos: int | None = None
    sin_graph: int | None = None
    cos_graph: int | None = None

    def pair(self) -> tuple[int, int]:
        """(sine, cosine) analytic codes of an angle that has both."""
        if self.sin is None or self.cos is None:
            raise RuntimeError(f"angle {sorted(self.joints)} lacks its sine or cosine")
        return self.sin, self.cos

    def graph_pair(self) -> tuple[int, int]:
        """(sine, cosine) graph codes of an angle that has both."""
        if self.sin_graph is None or self.cos_graph is None:
            raise RuntimeError(f"angle {sorted(self.joints)} lacks its sine or cosine")
        return self.sin_graph, self.cos_graph


def _angle_name(prefix: str, joints: frozenset[int]) -> str:
    nums = [str(j + 1) for j in sorted(joints)]
    sep = "" if all(len(s) == 1 for s in nums) else "_"
    return prefix + sep.join(nums)


def _cost(expr: Expression) -> int:
    return expression_cost(expr).total


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= CANCEL_TOLERANCE * max(abs(a), abs(b))


# --- step 1: Pythagoras -------------------------------------------------------------------


def _binomial_row(m: int) -> list[int]:
    row = [1]
    for i in range(m):
        row.append(row[-1] * (m - i) // (i + 1))
    return row


def _reduce_full(p: SCPoly, swap: bool) -> SCPoly:
    """Every C^(2m+e) → C^e (1 − S²)^m (swap: the same with S and C exchanged)."""
    acc = Accumulator()
    for (s, c), k in p.items():
        if swap:
            s, c = c, s
        m, e = divmod(c, 2)
        for t, b in enumerate(_binomial_row(m)):
            key = (s + 2 * t, e)
            if swap:
                key = (key[1], key[0])
            acc.add(key, k * b * (-1 if t % 2 else 1))
    return acc.result()


def _reduce_pairs(p: SCPoly) -> SCPoly:
    """Only k·C²·Y + k·S²·Y → k·Y (equal coefficients), repeated while it applies."""
    q = dict(p)
    changed = True
    while changed:
        changed = False
        for s, c in sorted(q):
            partner = (s + 2, c - 2)
            if c < 2 or (s, c) not in q or partner not in q or not _close(q[partner], q[(s, c)]):
                continue
            k = q.pop((s, c))
            del q[partner]
            target = (s, c - 2)
            old = q.get(target)
            if old is None:
                q[target] = k
            elif abs(old + k) <= CANCEL_TOLERANCE * max(abs(old), abs(k)):
                del q[target]
            else:
                q[target] = old + k
            changed = True
    return q


def _group_cost(p: SCPoly, rest_degree: int) -> tuple[int, int]:
    """(addend costs + one addition per term, number of terms) of r·p(S, C)."""
    cost = sum(addend_cost(k, rest_degree + s + c) for (s, c), k in p.items()) + len(p)
    return cost, len(p)


def _pythagoras(expr: Expression, angle: Angle) -> Expression | None:
    """``expr`` with the cheapest Pythagorean rewriting of each group, or None if unchanged.

    A rewriting that cannot apply to a group (no C² for (b), no S² for (c), not both for
    (d)) would leave it as it is (collected) and is not tried; a group kept as it is keeps
    its monomials."""
    sa, ca = angle.pair()
    groups: dict[AnalyticMonomial, SCPoly] = {}
    originals: dict[AnalyticMonomial, list[AnalyticMonomial]] = {}
    reducible: set[AnalyticMonomial] = set()
    for mono, k in expr.items():
        s = c = 0
        for code, d in mono:
            if code == sa:
                s = d
            elif code == ca:
                c = d
        if s or c:
            r = tuple(x for x in mono if x[0] != sa and x[0] != ca)
            if s >= 2 or c >= 2:
                reducible.add(r)
        else:
            r = mono
        g = groups.get(r)
        if g is None:
            groups[r] = {(s, c): k}
            originals[r] = [mono]
        else:
            g[(s, c)] = k
            originals[r].append(mono)
    if not reducible:
        return None
    changed = False
    out: Expression = {}
    for r, p in groups.items():
        best = p
        if r in reducible:
            has_c = has_s = False
            for (s, c), k in p.items():
                if c >= 2:
                    has_c = True
                if s >= 2:
                    has_s = True
                if _loose(k):  # (b), (c) would collect it: try both
                    has_c = has_s = True
            rdeg = sum(d for _, d in r)
            best_key = _group_cost(p, rdeg)
            tries = []
            if has_c:
                tries.append(_reduce_full(p, False))
            if has_s:
                tries.append(_reduce_full(p, True))
            if has_c and has_s:
                tries.append(_reduce_pairs(p))
            for q in tries:
                key = _group_cost(q, rdeg)
                if key < best_key:
                    best, best_key = q, key
        if best is p:
            for mono in originals[r]:
                out[mono] = expr[mono]
            continue
        changed = True
        for (s, c), k in best.items():
            factors = list(r)
            if s:
                factors.append((sa, s))
            if c:
                factors.append((ca, c))
            out[tuple(sorted(factors))] = k
    return out if changed else None


# --- step 2: sum angles -------------------------------------------------------------------


def _divide(mono: AnalyticMonomial, x: int, y: int) -> AnalyticMonomial | None:
    """mono / (x·y), or None if x·y does not divide mono."""
    d = dict(mono)
    for v in (x, y):
        e = d.get(v, 0)
        if e < 1:
            return None
        if e == 1:
            del d[v]
        else:
            d[v] = e - 1
    return tuple(sorted(d.items()))


def _times(mono: AnalyticMonomial, *codes: int) -> AnalyticMonomial:
    d = dict(mono)
    for v in codes:
        d[v] = d.get(v, 0) + 1
    return tuple(sorted(d.items()))


def _substitute_sum(expr: Expression, a: Angle, b: Angle, kind: SumKind, target: int
                    ) -> Expression | None:
    """``expr`` with the sum-angle pairs of (a, b, kind) replaced by ``target``, or None."""
    sa, ca = a.pair()
    sb, cb = b.pair()
    if kind == "sin":
        # k·r·S_A·C_B + k·r·C_A·S_B → k·r·S_AB
        first, second, sign = (sa, cb), (ca, sb), 1.0
    else:
        # k·r·C_A·C_B − k·r·S_A·S_B → k·r·C_AB
        first, second, sign = (ca, cb), (sa, sb), -1.0
    used: set[AnalyticMonomial] = set()
    acc = Accumulator()
    for mono in sorted(expr):
        if mono in used:
            continue
        r = _divide(mono, *first)
        if r is None:
            continue
        partner = _times(r, *second)
        if partner == mono or partner in used or partner not in expr:
            continue
        k = expr[mono]
        if not _close(expr[partner], sign * k):
            continue
        used.add(mono)
        used.add(partner)
        acc.add(_times(r, target), k)
    if not used:
        return None
    for mono, k in expr.items():
        if mono not in used:
            acc.add(mono, k)
    return acc.result()


def _codes(expr: Expression) -> set[int]:
    return {c for m in expr for c, _ in m}


def _matches(expr: Expression, index: dict[int, set[AnalyticMonomial]], a: Angle, b: Angle,
             kind: SumKind) -> tuple[set[AnalyticMonomial], list[tuple[AnalyticMonomial, float]]]:
    """The pairs :func:`_substitute_sum` would replace: (used monomials, [(r, k)]).

    Exactly the loop of :func:`_substitute_sum`, restricted to the monomials that contain
    both factors of the first product (``index``: code -> monomials of ``expr`` with it),
    in the same sorted order."""
    sa, ca = a.pair()
    sb, cb = b.pair()
    if kind == "sin":
        p, q = sa, cb
        second, sign = (ca, sb), 1.0
    else:
        p, q = ca, cb
        second, sign = (sa, sb), -1.0
    sp, sq = index.get(p), index.get(q)
    used: set[AnalyticMonomial] = set()
    found: list[tuple[AnalyticMonomial, float]] = []
    if not sp or not sq:
        return used, found
    cands = sp & sq if len(sp) <= len(sq) else sq & sp
    for mono in sorted(cands):
        if mono in used:
            continue
        r = _divide(mono, p, q)
        if r is None:
            raise RuntimeError(f"monomial {mono} indexed under codes {p} and {q} lacks one")
        partner = _times(r, *second)
        if partner == mono or partner in used:
            continue
        kp = expr.get(partner)
        if kp is None:
            continue
        k = expr[mono]
        if not _close(kp, sign * k):
            continue
        used.add(mono)
        used.add(partner)
        found.append((r, k))
    return used, found


def _degree(mono: AnalyticMonomial) -> int:
    return sum(d for _, d in mono)


def _loose(k: float) -> bool:
    """A coefficient the Accumulator would change when collecting: 0, or within the
    tolerance of ±1 but not ±1."""
    return k == 0.0 or (abs(k) != 1.0 and abs(abs(k) - 1.0) <= CANCEL_TOLERANCE)


def _sum_saving(expr: Expression, index: dict[int, set[AnalyticMonomial]], mul: int,
                a: Angle, b: Angle, kind: SumKind, target: int,
                loose: set[AnalyticMonomial] | None = None) -> int | None:
    """``_cost(expr) − _cost(_substitute_sum(expr, a, b, kind, target))`` without building
    the new expression (None where _substitute_sum returns None).  ``mul``: the
    multiplications of ``expr``; ``loose``: its monomials with a coefficient the
    Accumulator changes (:func:`_loose`; none in a collected expression)."""
    used, found = _matches(expr, index, a, b, kind)
    if not used:
        return None
    n = len(expr)
    new_mul = mul
    new_n = n
    for m in used:
        new_mul -= addend_cost(expr[m], _degree(m))
    new_n -= len(used)
    merged: set[AnalyticMonomial] = set()
    for r, k in found:
        mt = _times(r, target)
        deg = _degree(mt)
        old = expr.get(mt) if mt not in used else None
        if old is None:
            total, scale = k, abs(k)
        else:
            merged.add(mt)
            new_mul -= addend_cost(old, deg)
            new_n -= 1
            total = k + old
            scale = max(abs(k), abs(old))
        if abs(total) <= CANCEL_TOLERANCE * scale:
            continue
        if abs(abs(total) - 1.0) <= CANCEL_TOLERANCE:
            total = 1.0 if total > 0 else -1.0
        new_mul += addend_cost(total, deg)
        new_n += 1
    for m in loose or ():
        if m in used or m in merged:
            continue
        k = expr[m]
        deg = _degree(m)
        new_mul -= addend_cost(k, deg)
        if k == 0.0:
            new_n -= 1
        else:
            new_mul += addend_cost(1.0, deg)
    return (mul + max(n - 1, 0)) - (new_mul + max(new_n - 1, 0))
