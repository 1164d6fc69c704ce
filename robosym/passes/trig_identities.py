"""The trigonometric identities applied to one analytic expression, for
:mod:`robosym.passes.trigonometric_ident` (which searches where to apply them; its docstring
describes both steps).

Angles (:class:`Angle`); step 1, Pythagoras on the groups of one expression
(:func:`_pythagoras`); step 2, one sum-angle substitution in one expression
(:func:`_substitute_sum`) and its saving computed without building it (:func:`_sum_saving`).
Pure functions.
"""

from __future__ import annotations

import functools
from bisect import bisect_left
from dataclasses import dataclass
from typing import Literal

from robosym.core.analytic import AnalyticMonomial, Expression
from robosym.core.opcount import addend_cost, expression_cost
from robosym.passes.exp_form import CANCEL_TOLERANCE, Accumulator, _finish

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


@functools.cache
def _signed_binomial_row(m: int) -> tuple[tuple[int, int], ...]:
    """((t, (−1)^t·binom(m, t)) for t = 0..m): the expansion of (1 − X)^m."""
    row = [1]
    for i in range(m):
        row.append(row[-1] * (m - i) // (i + 1))
    return tuple((t, -b if t % 2 else b) for t, b in enumerate(row))


def _reduce_full(p: SCPoly, swap: bool) -> SCPoly:
    """Every C^(2m+e) → C^e (1 − S²)^m (swap: the same with S and C exchanged).

    The sums of an :class:`Accumulator`, inlined: the same terms in the same order, each
    ``k·b`` with b = ±binom(m, t) an int, so the same floats."""
    sums: SCPoly = {}
    scale: SCPoly = {}
    for (s, c), k in p.items():
        if swap:
            s, c = c, s
        for t, b in _signed_binomial_row(c >> 1):
            v = k * b
            if v == 0.0:
                continue
            key = (c & 1, s + 2 * t) if swap else (s + 2 * t, c & 1)
            old = sums.get(key)
            if old is None:
                sums[key] = v
                scale[key] = abs(v)
            else:
                sums[key] = old + v
                a = abs(v)
                if a > scale[key]:
                    scale[key] = a
    return _finish(sums, scale)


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
    cost = len(p)
    for (s, c), k in p.items():
        cost += addend_cost(k, rest_degree + s + c)
    return cost, len(p)


def _best_group(p: SCPoly, rdeg: int) -> SCPoly | None:
    """The cheapest rewriting of a group r·p with S² or C² (``rdeg``: the degree of r), or
    None if it is p as it is.

    A rewriting that cannot apply (no C² for (b), no S² for (c), not both for (d)) would
    leave p as it is (collected) and is not tried.  Nor is any for one term k·S^s·C^c whose
    k the collection keeps (not :func:`_loose`): (b) and (c) give it two terms or more, one
    of them ±k·S^s'·C^c' of the same degree (the same addend cost), and (d) leaves it."""
    if len(p) == 1:
        for k in p.values():
            if not _loose(k):
                return None
    has_c = has_s = False
    for (s, c), k in p.items():
        if c >= 2:
            has_c = True
        if s >= 2:
            has_s = True
        if k != 1.0 and k != -1.0 and _loose(k):  # (b), (c) would collect it: try both
            has_c = has_s = True
    tries = []
    if has_c:
        tries.append(_reduce_full(p, False))
    if has_s:
        tries.append(_reduce_full(p, True))
    if has_c and has_s:
        tries.append(_reduce_pairs(p))
    best: SCPoly | None = None
    best_key = _group_cost(p, rdeg)
    for q in tries:
        key = _group_cost(q, rdeg)
        if key < best_key:
            best, best_key = q, key
    return best


# (coefficients, rest degree) of a group -> its rewriting (:func:`_best_group`), for one run.
GroupMemo = dict[tuple[tuple[tuple[tuple[int, int], float], ...], int], SCPoly | None]


def _pythagoras(expr: Expression, angle: Angle, memo: GroupMemo | None = None
                ) -> tuple[Expression | None, bool]:
    """(``expr`` with the cheapest Pythagorean rewriting of each group, or None if unchanged;
    whether that new expression still has S_U² or C_U²).

    Only the groups with S² or C² can change (:func:`_best_group`); the others, and a
    group kept as it is, keep their monomials.  ``memo`` keeps the rewriting of each group
    met (the result is a function of its terms in order and the rest degree; a group with
    a zero coefficient is not kept, 0.0 and −0.0 being equal keys)."""
    sa, ca = angle.pair()
    groups: dict[AnalyticMonomial, SCPoly] = {}
    originals: dict[AnalyticMonomial, list[AnalyticMonomial]] = {}
    reducible: set[AnalyticMonomial] = set()
    for mono, k in expr.items():
        s = c = 0
        rest = []
        for f in mono:
            code = f[0]
            if code == sa:
                s = f[1]
            elif code == ca:
                c = f[1]
            else:
                rest.append(f)
        if s or c:
            r = tuple(rest)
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
    best_of: dict[AnalyticMonomial, SCPoly] = {}
    for r in reducible:
        rdeg = 0
        for f in r:
            rdeg += f[1]
        p = groups[r]
        if memo is None or 0.0 in p.values():
            best = _best_group(p, rdeg)
        else:
            key = (tuple(p.items()), rdeg)
            if key in memo:
                best = memo[key]
            else:
                best = memo[key] = _best_group(p, rdeg)
        if best is not None:
            best_of[r] = best
    if not best_of:
        return None, bool(reducible)
    # S_U² or C_U² is left in a reducible group kept as it is, or in a rewritten term.
    squared = len(best_of) < len(reducible) or any(
        s >= 2 or c >= 2 for best in best_of.values() for s, c in best)
    out: Expression = {}
    for r in groups:
        best = best_of.get(r)
        if best is None:
            for mono in originals[r]:
                out[mono] = expr[mono]
            continue
        for (s, c), k in best.items():
            factors = list(r)
            if s:
                factors.append((sa, s))
            if c:
                factors.append((ca, c))
            out[tuple(sorted(factors))] = k
    return out, squared


# --- step 2: sum angles -------------------------------------------------------------------


@dataclass(slots=True)
class MonoIndex:
    """What the sum-angle search needs of one expression, keyed by the weight of a monomial
    (Σ degree·_code_hash(code), linear: the weight of m·x·y/(p·q) follows from m's).

    ``by_code``: code -> the weights of the monomials that contain it; ``mono`` and
    ``coefficient``: weight -> the monomial and its coefficient, for a weight of one monomial;
    ``shared``: weight -> the monomials, for a weight of several (a hash collision, never
    ruled out).  A weight is only a filter: every pair it lets through is checked on the
    monomials."""

    by_code: dict[int, set[int]]
    mono: dict[int, AnalyticMonomial]
    coefficient: dict[int, float]
    shared: dict[int, list[AnalyticMonomial]]


@functools.cache
def _code_hash(code: int) -> int:
    """A well mixed 64-bit hash of a code (splitmix64): sums of them rarely coincide."""
    z = (code + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return z ^ (z >> 31)


def _index(expr: Expression) -> MonoIndex:
    by_code: dict[int, set[int]] = {}
    mono_of: dict[int, AnalyticMonomial] = {}
    coefficient: dict[int, float] = {}
    shared: dict[int, list[AnalyticMonomial]] = {}
    for mono, k in expr.items():
        w = 0
        for v, d in mono:
            w += d * _code_hash(v)
        for v, _ in mono:
            s = by_code.get(v)
            if s is None:
                by_code[v] = {w}
            else:
                s.add(w)
        if w in shared:
            shared[w].append(mono)
        elif w in mono_of:
            shared[w] = [mono_of.pop(w), mono]
            del coefficient[w]
        else:
            mono_of[w] = mono
            coefficient[w] = k
    return MonoIndex(by_code, mono_of, coefficient, shared)


def _has(mono: AnalyticMonomial, code: int) -> bool:
    return any(v == code for v, _ in mono)


def _divide(mono: AnalyticMonomial, x: int, y: int) -> AnalyticMonomial:
    """mono / (x·y) for a monomial that contains both x and y (x ≠ y)."""
    out = []
    for f in mono:
        v = f[0]
        if v in (x, y):
            if f[1] > 1:
                out.append((v, f[1] - 1))
        else:
            out.append(f)
    return tuple(out)


def _times(mono: AnalyticMonomial, *codes: int) -> AnalyticMonomial:
    """mono·Π codes (a monomial is sorted by code: each factor goes in its place)."""
    out = list(mono)
    for v in codes:
        i = bisect_left(out, (v,))
        if i < len(out) and out[i][0] == v:
            out[i] = (v, out[i][1] + 1)
        else:
            out.insert(i, (v, 1))
    return tuple(out)


def _substitute_sum(expr: Expression, a: Angle, b: Angle, kind: SumKind, target: int,
                    index: MonoIndex | None = None) -> Expression | None:
    """``expr`` with the sum-angle pairs of (a, b, kind) replaced by ``target``, or None.

    ``index``: :func:`_index` of ``expr`` (built if not given)."""
    used, found = _matches(expr, _index(expr) if index is None else index, a, b, kind)
    if not used:
        return None
    acc = Accumulator()
    for r, k in found:
        acc.add(_times(r, target), k)
    for mono, k in expr.items():
        if mono not in used:
            acc.add(mono, k)
    return acc.result()


def _matches(expr: Expression, index: MonoIndex, a: Angle, b: Angle, kind: SumKind
             ) -> tuple[set[AnalyticMonomial], list[tuple[AnalyticMonomial, float]]]:
    """The pairs of (a, b, kind) in ``expr``: (used monomials, [(r, k)]).

    In the sorted order of the monomials m = k·r·P·Q with both factors P, Q of the first
    product (S_A·C_B for sin, C_A·C_B for cos), each not yet used: m pairs with its partner
    m' = r·(second product) if m' is in ``expr``, not yet used, with the coefficient k (sin)
    or −k (cos); both are then used.  A monomial ruled out by the weights
    (:class:`MonoIndex`) never pairs and is skipped before sorting."""
    sa, ca = a.pair()
    sb, cb = b.pair()
    if kind == "sin":
        p, q = sa, cb
        x, y, sign = ca, sb, 1.0
    else:
        p, q = ca, cb
        x, y, sign = sa, sb, -1.0
    wp, wq = index.by_code.get(p), index.by_code.get(q)
    used: set[AnalyticMonomial] = set()
    found: list[tuple[AnalyticMonomial, float]] = []
    if not wp or not wq:
        return used, found
    mono_of, coefficient, shared = index.mono, index.coefficient, index.shared
    delta = _code_hash(x) + _code_hash(y) - _code_hash(p) - _code_hash(q)
    hits: list[AnalyticMonomial] = []
    if not shared:  # (the usual case) every weight names one monomial
        for w in wp & wq:
            kp = coefficient.get(w + delta)
            if kp is not None:  # _close(kp, sign·k), inlined
                k = sign * coefficient[w]
                if abs(kp - k) <= CANCEL_TOLERANCE * max(abs(kp), abs(k)):
                    hits.append(mono_of[w])
    else:
        for w in wp & wq:
            m = mono_of.get(w)
            if m is None:  # a shared weight: its monomials with both factors
                hits.extend(n for n in shared[w] if _has(n, p) and _has(n, q))
                continue
            kp = coefficient.get(w + delta)
            if kp is None:
                if w + delta not in shared:
                    continue
            else:  # not _close(kp, sign·k), inlined
                k = sign * coefficient[w]
                if not abs(kp - k) <= CANCEL_TOLERANCE * max(abs(kp), abs(k)):
                    continue
            hits.append(m)
    hits.sort()
    for mono in hits:
        if mono in used:
            continue
        r = _divide(mono, p, q)
        partner = _times(r, x, y)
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


def _sum_saving(expr: Expression, index: MonoIndex, mul: int,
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
