"""divide_prod: division of the analytic expressions into products (the paper's ref. [4]).

Pure module.  Racković & Surla split an expression into products of two expressions plus a
remainder,

    E = Σₖ Aₖ · Bₖ + R.

The text of [4] is not available; this is a reconstruction with kernel / co-kernel
rectangles (Brayton–McMullen; Hosangadi et al. for polynomials).  Write the terms of E as
u·v with co-kernel monomials u ∈ U and kernel monomials v ∈ V.  If every u·v is a term of E
and the coefficient matrix K_uv has rank one, K_uv = c·a_u·b_v, then

    E = c · (Σ a_u u) · (Σ b_v v) + R,        R = E − the |U|·|V| terms of the rectangle.

The cost of a rectangle is measured with :mod:`robosym.core.opcount` (a term with f factors and
coefficient k costs f − 1 multiplications, + 1 if |k| ≠ 1; N terms cost N − 1 additions):

    saved = Σ_uv cost(K_uv u v) + (|U||V| − 1)  −  cost(c · A · B)  −  cost(A)  −  cost(B)

where A (B) is inlined when |U| = 1 (|V| = 1) and costs nothing when an identical
sub-expression (equal up to a constant factor) already exists anywhere in the model.

Candidates, recomputed after every step (the expression shrinks by at least one term):

* *Horner rectangles*: for every variable x, the terms containing x, their greatest common
  cube g (co-kernel, |U| = 1) and the quotient E_x / g (kernel);
* *two-row rectangles*: for every pair of variables x, y, the quotients v with x·v and y·v
  both terms of E in the same ratio K_yv / K_xv (the rank-one condition), extended by every
  further variable z whose row has the same proportionality.

The greedy step takes the candidate with the largest saving (> 0), replaces its terms by
the single term c·u·A·B (A, B new main variables or inlined monomials), and repeats on the
remainder, so products nest (Horner form).  A and B are themselves divided recursively.
Each step strictly lowers the operation count, so the count never increases.  A shared
sub-expression is only reused if it does not depend on one being divided (no cycles).

Last, common two-term sums across the model (k·m₁ + k·r·m₂ in several expressions) become
one variable each, greedily by operations saved (the simplest kernel intersection); the
pair occurrences are indexed once and updated per step (a heap of savings), with the same
steps and ties as a full rescan per step.

New sub-expressions become new MAIN analytic variables (``graph_code`` None, names "A1",
"A2", ...) with codes from :meth:`AnalyticExpressions.next_code`; the divided expressions
refer to them as factors of degree one.  Identical sub-expressions anywhere in the model
(and sub-expressions equal to a whole top expression up to a constant) are one variable.
"""

from __future__ import annotations

import heapq
import math
from collections import defaultdict

from robosym.core.analytic import (
    MAIN,
    AnalyticExpressions,
    AnalyticMonomial,
    AnalyticVariable,
    Expression,
)
from robosym.core.graph import reachable
from robosym.core.opcount import OpCount, addend_cost, expression_cost
from robosym.core.poly import add_term_into, snap_unit

_KEYS: dict[float, str] = {}  # _key's memo (a run meets few distinct coefficients)


def _key(x: float) -> str:
    """A float rounded to 12 significant digits, as a dictionary key (memoised: the
    formatting was the pass's most frequent call; 0.0 == -0.0 are formatted each time)."""
    s = _KEYS.get(x)
    if s is None:
        s = f"{x:.11e}"
        if x != 0.0:
            if len(_KEYS) > 1_000_000:
                _KEYS.clear()
            _KEYS[x] = s
    return s


_snap = snap_unit  # values within 1e-12 of ±1 are exactly ±1 (no multiplication)


def _degree(m: AnalyticMonomial) -> int:
    return sum(d for _, d in m)


def _mul(a: AnalyticMonomial, b: AnalyticMonomial) -> AnalyticMonomial:
    """Product of two monomials."""
    if not a:
        return b
    if not b:
        return a
    out = dict(a)
    for c, d in b:
        out[c] = out.get(c, 0) + d
    return tuple(sorted(out.items()))


def _div(t: AnalyticMonomial, c: AnalyticMonomial) -> AnalyticMonomial:
    """Quotient t / c of monomials (c divides t; both sorted by code, as every monomial)."""
    if not c:
        return t
    out = []
    j, n = 0, len(c)
    for v, d in t:
        if j < n and v == c[j][0]:
            r = d - c[j][1]
            j += 1
            if r:
                out.append((v, r))
        else:
            out.append((v, d))
    return tuple(out)


def _gcd(monos: list[AnalyticMonomial]) -> AnalyticMonomial:
    """Greatest common cube of the monomials."""
    common = dict(monos[0])
    for m in monos[1:]:
        md = dict(m)
        for v in list(common):
            d = md.get(v)
            if d is None:
                del common[v]
            elif d < common[v]:
                common[v] = d
        if not common:
            break
    return tuple(sorted(common.items()))


# Canonical key of an expression up to a constant: its sorted (monomial, rounded coefficient).
CanonKey = tuple[tuple[AnalyticMonomial, str], ...]
# A two-term sum m1 + r·m2 of the kernel intersection: (m1, m2, rounded r).
PairKey = tuple[AnalyticMonomial, AnalyticMonomial, str]
# A rectangle of :meth:`_Divider._best`: (covered terms, A, B) with the terms = A · B.
Rectangle = tuple[list[AnalyticMonomial], Expression, Expression]


def _add_term(e: Expression, m: AnalyticMonomial, k: float) -> None:
    """e += k·m, dropping exact cancellations, snapping ±1."""
    add_term_into(e, m, k, unit_snap=True)


def _canonical(e: Expression) -> tuple[CanonKey, float, Expression]:
    """(key, scale, canon) with e = scale · canon; equal keys for expressions equal up to a
    constant.  The scale is the most frequent |coefficient| (so most canonical coefficients
    are ±1 and cost nothing), signed so that the first monomial's coefficient is positive."""
    counts: dict[str, int] = defaultdict(int)
    first: dict[str, float] = {}
    for k in e.values():
        kk = _key(abs(k))
        counts[kk] += 1
        first.setdefault(kk, abs(k))
    best = max(counts, key=lambda kk: (counts[kk], -first[kk]))
    m0 = min(e)
    scale = math.copysign(first[best], e[m0])
    canon = {m: _snap(k / scale) for m, k in e.items()}
    key = tuple([(m, _key(canon[m])) for m in sorted(canon)])  # the monomials are distinct
    return key, scale, canon


def _terms_cost(e: Expression) -> int:
    return expression_cost(e).total


class _Divider:
    """The state of one run: the output expressions and the sharing table."""

    def __init__(self, a: AnalyticExpressions) -> None:
        self.variables = dict(a.variables)
        self.expressions: dict[int, Expression] = {}
        self.shared: dict[CanonKey, tuple[int, float]] = {}  # key -> (main code, its scale)
        self.next_code = a.next_code()
        self.n_new = 0
        self.in_progress: set[int] = set()
        self.usable: dict[int, bool] = {}
        self.top_done: dict[int, Expression] = {}
        taken = {v.name for v in a.variables.values()}
        self.taken_names = taken

    def _new_name(self) -> str:
        while True:
            self.n_new += 1
            name = f"A{self.n_new}"
            if name not in self.taken_names:
                self.taken_names.add(name)
                return name

    def register_top(self, code: int, e: Expression) -> None:
        """Let later sub-expressions equal (up to a constant) to top expression ``code``
        refer to it."""
        if len(e) >= 2:
            key, scale, _ = _canonical(e)
            self.shared.setdefault(key, (code, scale))

    def _usable(self, code: int) -> bool:
        """May the expression being divided refer to ``code``?  Not if ``code`` is being
        divided itself or depends on an expression that is (that would close a cycle)."""
        hit = self.usable.get(code)
        if hit is not None:
            return hit
        ok = True
        seen: set[int] = set()
        todo = [code]
        while todo:
            c = todo.pop()
            if c in seen:
                continue
            seen.add(c)
            if c in self.in_progress:
                ok = False
                break
            e = self.expressions.get(c) or self.top_done.get(c)
            if e:
                todo.extend(v for m in e for v, _ in m if v in self.variables)
        self.usable[code] = ok
        return ok

    def begin(self, code: int) -> None:
        self.in_progress.add(code)
        self.usable.clear()

    def end(self, code: int) -> None:
        self.in_progress.discard(code)
        self.usable.clear()

    def lookup(self, e: Expression,
               canonical: tuple[CanonKey, float, Expression] | None = None
               ) -> tuple[CanonKey, float, Expression, int | None, float]:
        """(key, scale, canon, code, s) of e (``canonical``: :func:`_canonical` of ``e``,
        when the caller has it); code None when no usable shared variable equals it."""
        key, scale, canon = _canonical(e) if canonical is None else canonical
        hit = self.shared.get(key)
        if hit is None or not self._usable(hit[0]):
            return key, scale, canon, None, 1.0
        return key, scale, canon, hit[0], hit[1]

    def share(self, e: Expression) -> tuple[int, float]:
        """(code, s) with e = s · variable ``code``; a new main variable if none is equal."""
        key, scale, canon, code, vscale = self.lookup(e)
        if code is not None:
            return code, scale / vscale
        code = self.next_code
        self.next_code += 1
        self.variables[code] = AnalyticVariable(code, MAIN, self._new_name(), None)
        self.shared[key] = (code, 1.0)
        self.begin(code)
        self.expressions[code] = self.divide(canon)
        self.end(code)
        return code, scale

    # -- the greedy step ---------------------------------------------------------------

    def _sub_cost(self, e: Expression,
                  canonical: tuple[CanonKey, float, Expression] | None = None) -> int:
        """What a sub-expression adds to the model: nothing if it already exists
        (``canonical``: :func:`_canonical` of ``e``, when the caller has it)."""
        if len(e) < 2:
            return 0
        _, _, canon, code, _ = self.lookup(e, canonical)
        return 0 if code is not None else _terms_cost(canon)

    def _best(self, e: Expression) -> Rectangle | None:
        """The best rectangle of e: (saving, covered terms, A, B) or None."""
        by_var: dict[int, list[AnalyticMonomial]] = defaultdict(list)
        cost_of: dict[AnalyticMonomial, int] = {}  # addend_cost of each term
        # rows_of[v][x] = K_xv: the coefficient of the term x·v (v = the term / x)
        rows_of: dict[AnalyticMonomial, dict[int, float]] = defaultdict(dict)
        for m, k in e.items():
            n = 0
            for i, (var, d) in enumerate(m):
                n += d
                by_var[var].append(m)
                rows_of[m[:i] + m[i + 1:] if d == 1 else
                        (*m[:i], (var, d - 1), *m[i + 1:])][var] = k
            cost_of[m] = addend_cost(k, n)
        best: Rectangle | None = None
        best_rank: tuple[int, int] = (0, 0)

        # A candidate's saving is at most what it removes less the product's own
        # multiplications (a sub-expression costs >= 0): one that cannot beat the best so
        # far is not built (the same best, found with fewer canonical forms).
        # Horner rectangles: one co-kernel cube, the whole quotient as kernel.
        for x in sorted(by_var):
            terms = by_var[x]
            n = len(terms)
            if n < 2:
                continue
            removed = n - 1
            for t in terms:
                removed += cost_of[t]
            if removed <= 0 or (removed, n) <= best_rank:
                continue
            g = _gcd(terms)
            dg = _degree(g)
            if removed - dg <= 0 or (removed - dg, n) <= best_rank:
                continue  # the product costs addend_cost(s, dg + 1) >= dg
            kernel = {_div(t, g): e[t] for t in terms}
            canon = _canonical(kernel)
            saving = removed - addend_cost(canon[1], dg + 1) - self._sub_cost(kernel, canon)
            rank = (saving, n)
            if saving > 0 and rank > best_rank:
                best_rank = rank
                best = (terms, {g: 1.0}, kernel)

        # Two-row rectangles: rows x, y (and more), columns v with K_yv / K_xv constant.
        groups: dict[tuple[int, int, str], list[AnalyticMonomial]] = defaultdict(list)
        for v, rows in rows_of.items():
            if len(rows) < 2:
                continue
            xs = sorted(rows)
            for i, x in enumerate(xs):
                kx = rows[x]
                for y in xs[i + 1 :]:
                    groups[(x, y, _key(rows[y] / kx))].append(v)
        for (x, y, _), cols in groups.items():
            if len(cols) < 2:
                continue
            ratio = rows_of[cols[0]][y] / rows_of[cols[0]][x]
            a_row: dict[int, float] = {x: 1.0, y: ratio}
            # Further rows z proportional on every column.
            common = set(rows_of[cols[0]])
            for v in cols[1:]:
                common &= rows_of[v].keys()
            for z in sorted(common - {x, y}):
                rz = rows_of[cols[0]][z] / rows_of[cols[0]][x]
                kz = _key(rz)
                if all(_key(rows_of[v][z] / rows_of[v][x]) == kz for v in cols[1:]):
                    a_row[z] = rz
            covered = [_mul(((u, 1),), v) for u in a_row for v in cols]
            if len(set(covered)) != len(covered):
                continue  # x·v = y·v′: the rectangle would use a term twice
            removed = len(covered) - 1
            for t in covered:
                removed += cost_of[t]
            if removed - 1 <= 0 or (removed - 1, len(covered)) <= best_rank:
                continue  # the product costs addend_cost(sa·sb, 2) >= 1
            a_expr: Expression = {((u, 1),): ku for u, ku in a_row.items()}
            b_expr: Expression = {v: rows_of[v][x] for v in cols}
            ca, cb = _canonical(a_expr), _canonical(b_expr)
            saving = (removed - addend_cost(ca[1] * cb[1], 2) - self._sub_cost(a_expr, ca)
                      - self._sub_cost(b_expr, cb))
            rank = (saving, len(covered))
            if saving > 0 and rank > best_rank:
                best_rank = rank
                best = (covered, a_expr, b_expr)
        return best

    def divide(self, e: Expression) -> Expression:
        """E divided into products: the returned expression refers to new main variables."""
        e = dict(e)
        while len(e) >= 2:
            step = self._best(e)
            if step is None:
                break
            covered, a_expr, b_expr = step
            for t in covered:
                del e[t]
            mono: AnalyticMonomial = ()
            coef = 1.0
            for part in (a_expr, b_expr):
                if len(part) == 1:
                    ((m, k),) = part.items()
                    mono = _mul(mono, m)
                    coef *= k
                else:
                    code, s = self.share(part)
                    mono = _mul(mono, ((code, 1),))
                    coef *= s
            _add_term(e, mono, _snap(coef))
        return e


def _common_sums(d: _Divider, out: dict[int, Expression]) -> None:
    """Common two-term sums across the whole model (Hosangadi's kernel intersection in its
    simplest form), in place.

    If the terms k·m₁ + k·r·m₂ occur (same ratio r) in several expressions, D = m₁ + r·m₂
    becomes one main variable and every occurrence the single term k·D.  Greedy by
    operations saved; a sum D may grow on later rounds (D + r′·m₃).

    The pair occurrences of the expressions with 2..60 terms are indexed once and kept up to
    date: a step changes only the expressions it rewrites (and adds one), so only the pairs
    of those (and the pairs whose shared home may have changed) are evaluated again.  Ties
    go to the pair met first in the order of ``out`` (then of its sorted monomials).
    """
    pos = {c: i for i, c in enumerate(out)}
    pairs_of: dict[int, list[PairKey]] = {}
    occ: dict[PairKey, set[int]] = {}
    canon2: dict[int, CanonKey] = {}               # code -> canonical key, 2-term exprs
    whole: dict[CanonKey, set[int]] = {}           # canonical key -> 2-term exprs with it
    by_key: dict[CanonKey, set[PairKey]] = defaultdict(set)  # canonical key -> pairs using it
    # pair -> (users, home, scale, canonical sum)
    cache: dict[PairKey, tuple[list[int], int | None, float, Expression]] = {}
    stamp: dict[PairKey, int] = {}
    dirty: set[PairKey] = set()
    heap: list[tuple[int, int, AnalyticMonomial, AnalyticMonomial, int, PairKey]] = []

    def touch_key(key: CanonKey) -> None:
        dirty.update(by_key.get(key, ()))

    def index(code: int) -> None:
        e = out[code]
        if len(e) == 2:
            key = _canonical(e)[0]
            canon2[code] = key
            whole.setdefault(key, set()).add(code)
            touch_key(key)
        if 2 <= len(e) <= 60:
            ms = sorted(e)
            lst: list[PairKey] = []
            for i, m1 in enumerate(ms):
                k1 = e[m1]
                for m2 in ms[i + 1 :]:
                    pk = (m1, m2, _key(e[m2] / k1))
                    occ.setdefault(pk, set()).add(code)
                    lst.append(pk)
            pairs_of[code] = lst
            dirty.update(lst)

    def unindex(code: int) -> None:
        key = canon2.pop(code, None)
        if key is not None:
            whole[key].discard(code)
            touch_key(key)
        for pk in pairs_of.pop(code, ()):
            cs = occ[pk]
            cs.discard(code)
            if not cs:
                del occ[pk]
            dirty.add(pk)

    def evaluate(pk: PairKey) -> None:
        stamp[pk] = stamp.get(pk, 0) + 1
        cache.pop(pk, None)
        cs = occ.get(pk)
        if cs is None or len(cs) < 2:
            return
        codes = sorted(cs, key=pos.__getitem__)
        m1, m2, _ = pk
        e0 = out[codes[0]]
        pair = {m1: 1.0, m2: e0[m2] / e0[m1]}
        key, scale, canon = _canonical(pair)
        by_key[key].add(pk)
        homes = whole.get(key)
        home = min(homes, key=pos.__getitem__) if homes else None
        users = [c for c in codes if c != home]
        saving = -(0 if home is not None else _terms_cost(canon))
        for c in users:
            e = out[c]
            before = addend_cost(e[m1], _degree(m1)) + addend_cost(e[m2], _degree(m2)) + 1
            saving += before - addend_cost(e[m1] * scale, 1)
        if saving > 0:
            cache[pk] = (users, home, scale, canon)
            heapq.heappush(heap, (-saving, pos[codes[0]], m1, m2, stamp[pk], pk))

    for code in list(out):
        index(code)
    while True:
        for pk in dirty:  # independent evaluations: any order
            evaluate(pk)
        dirty.clear()
        while heap:
            top = heap[0]
            pk = top[-1]
            if pk in cache and stamp[pk] == top[-2]:
                break
            heapq.heappop(heap)
        if not heap:
            return
        pk = heapq.heappop(heap)[-1]
        users, home, scale, canon = cache.pop(pk)
        m1, m2, _ = pk
        if home is not None:
            code, vscale = home, _canonical(out[home])[1]
        else:
            code, vscale = d.next_code, 1.0
            d.next_code += 1
            d.variables[code] = AnalyticVariable(code, MAIN, d._new_name(), None)
            out[code] = canon
            pos[code] = len(pos)
            index(code)
        for c in users:
            unindex(c)
            e = out[c]
            k1 = e.pop(m1)
            del e[m2]
            _add_term(e, ((code, 1),), _snap(k1 * scale / vscale))
            index(c)


def divide_products(a: AnalyticExpressions) -> AnalyticExpressions:
    """The expressions of ``a`` divided into products (see the module docstring).

    Returns new :class:`AnalyticExpressions`: every main variable of ``a`` keeps its code and
    its (divided) expression; the new product sub-expressions are new main variables with
    ``graph_code`` None.  ``a`` is not modified.  Values are preserved (float, relative
    ~1e-12) and :func:`expressions_cost` never increases.
    """
    d = _Divider(a)
    for code in sorted(a.expressions):
        d.register_top(code, a.expressions[code])
    out: dict[int, Expression] = {}
    for code in sorted(a.expressions):
        e = a.expressions[code]
        d.begin(code)
        out[code] = d.divide(e) if len(e) >= 2 else dict(e)
        d.end(code)
        d.top_done[code] = out[code]
    out.update(d.expressions)
    _common_sums(d, out)
    return AnalyticExpressions(variables=d.variables, expressions=out)


def expressions_cost(a: AnalyticExpressions, roots: list[int] | None = None) -> OpCount:
    """Operation count of the main variables reachable from ``roots`` (default: the main
    variables that stand for a graph variable, or every main variable if none does)."""
    if roots is None:
        roots = [c for c in a.expressions if a.variables[c].graph_code is not None]
        if not roots:
            roots = list(a.expressions)
    deps = {c: [v for m in e for v, _ in m if v in a.expressions]
            for c, e in a.expressions.items()}
    total = OpCount()
    for c in reachable(deps, roots):
        if c in a.expressions:
            total = total + expression_cost(a.expressions[c])
    return total
