"""exp_form: fully developed analytic expressions of the marked variables of a graph.

Pure pass (no database): ``expand(g, roots, budget) -> AnalyticExpressions``.

Each marked root r becomes a main analytic variable (``graph_code = r``) whose expression is
r developed into a polynomial of *elementary variables* (Eq. 2 with degrees):

    x = Σᵢ kᵢ Πⱼ xᵢⱼ    ⇒    dev(x) = Σᵢ kᵢ Πⱼ dev(xᵢⱼ),

with dev(c) = c for a type-0 constant (folded into the coefficients) and dev(y) = y for a
type-1 or type-2 variable y (an elementary variable).  The development is memoised per graph
variable and computed bottom-up in topological order, so a shared sub-expression is
developed once however many roots use it.

Budget: a variable whose development would have more than ``budget`` addends (or whose
partial products already have) stays *opaque*: it becomes an elementary variable with
``graph_code`` = that variable, keeps its graph definition, and its users multiply by it as
by any other elementary variable.  A root beyond the budget gets its degree-one definition
with every computed factor opaque.

Coefficients: terms of one monomial are summed while the largest |coefficient| that went
into it is remembered; a sum with |Σ| <= 1e-12 · max |contribution| is exactly zero and the
term vanishes (docs/DESIGN.md §7; the pairwise rule |a+b| <= 1e-12·max(|a|,|b|) is the case of
two contributions).  Sums within 1e-12 of ±1 become ±1 exactly.

Internally a monomial is a sorted tuple of analytic codes, repeated once per degree; it is
turned into the ``(code, degree)`` pairs of :mod:`robosym.core.analytic` at the end.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence
from typing import Any, TypeVar

from robosym.core.analytic import (
    ELEMENTARY,
    MAIN,
    AnalyticExpressions,
    AnalyticVariable,
    Expression,
)
from robosym.core.graph import (
    COMPUTED,
    CONSTANT,
    CalculatingGraph,
    Variable,
    topological_order,
)
from robosym.core.quantities import element_name

CANCEL_TOLERANCE = 1e-12
DEFAULT_BUDGET = 2000

Flat = tuple[int, ...]          # monomial with repeated codes
FlatPoly = dict[Flat, float]
K = TypeVar("K", bound=Hashable)


class BudgetExceeded(Exception):
    """Internal signal: a development grew beyond the budget."""


class Accumulator:
    """Σ of terms with the cancellation rule against the largest contribution.

    ``add(mono, k)`` collects, ``result()`` returns {mono: Σk} without the terms that are
    round-off of zero and with ±1 snapped exactly.  ``limit`` raises BudgetExceeded as soon as
    more than ``limit`` distinct monomials are held.
    """

    __slots__ = ("limit", "scale", "sums")

    def __init__(self, limit: int | None = None) -> None:
        self.sums: dict[Any, float] = {}
        self.scale: dict[Any, float] = {}
        self.limit = limit

    def add(self, mono: Hashable, k: float) -> None:
        if k == 0.0:
            return
        sums = self.sums
        old = sums.get(mono)
        if old is None:
            sums[mono] = k
            self.scale[mono] = abs(k)
            if self.limit is not None and len(sums) > self.limit:
                raise BudgetExceeded
        else:
            sums[mono] = old + k
            a = abs(k)
            if a > self.scale[mono]:
                self.scale[mono] = a

    def result(self) -> dict[Any, float]:
        return _finish(self.sums, self.scale)


def _snap_bounds(tol: float) -> tuple[float, float]:
    """(lo, hi): the doubles a >= 0 with abs(a - 1.0) <= tol are exactly lo <= a <= hi (a - 1.0
    is exact near 1), so the hot loops compare instead of calling abs twice."""
    lo, hi = 1.0 - tol, 1.0 + tol
    while abs(lo - 1.0) > tol:
        lo = math.nextafter(lo, 2.0)
    while abs(math.nextafter(lo, 0.0) - 1.0) <= tol:
        lo = math.nextafter(lo, 0.0)
    while abs(hi - 1.0) > tol:
        hi = math.nextafter(hi, 0.0)
    while abs(math.nextafter(hi, 2.0) - 1.0) <= tol:
        hi = math.nextafter(hi, 2.0)
    return lo, hi


SNAP_LO, SNAP_HI = _snap_bounds(CANCEL_TOLERANCE)


def _finish(sums: dict[K, float], scale: dict[K, float]) -> dict[K, float]:
    """The sums without round-off zeros (against the largest contribution), ±1 snapped."""
    out: dict[K, float] = {}
    tol, lo, hi = CANCEL_TOLERANCE, SNAP_LO, SNAP_HI
    for m, k in sums.items():
        a = k if k >= 0.0 else -k
        if a <= tol * scale[m]:
            continue
        if lo <= a <= hi:
            k = 1.0 if k > 0 else -1.0
        out[m] = k
    return out


def _mul(a: FlatPoly, b: FlatPoly, limit: int | None) -> FlatPoly:
    """a·b with the cancellation rule; BudgetExceeded beyond ``limit`` terms.

    (The hot loop of the pass: Accumulator.add is inlined, |k| written out.  A one-term
    factor maps the monomials one to one: no sums, the rule of :func:`_scaled`.)"""
    if len(a) < len(b):
        a, b = b, a
    cap = limit if limit is not None else -1
    if len(b) == 1:
        if 0 <= cap < len(a):
            raise BudgetExceeded
        lo, hi = SNAP_LO, SNAP_HI
        ((mb, kb),) = b.items()
        out: FlatPoly = {}
        for ma, ka in a.items():
            v = ka * kb
            if v == 0.0:
                continue
            av = v if v >= 0.0 else -v
            if lo <= av <= hi:
                v = 1.0 if v > 0 else -1.0
            out[(tuple(sorted(ma + mb)) if ma else mb) if mb else ma] = v
        return out
    sums: FlatPoly = {}
    scale: FlatPoly = {}
    get = sums.get
    for mb, kb in b.items():
        for ma, ka in a.items():
            mono = (tuple(sorted(ma + mb)) if ma else mb) if mb else ma
            k = ka * kb
            ak = k if k >= 0.0 else -k
            old = get(mono)
            if old is None:
                sums[mono] = k
                scale[mono] = ak
                if len(sums) == cap + 1:
                    raise BudgetExceeded
            else:
                sums[mono] = old + k
                if ak > scale[mono]:
                    scale[mono] = ak
    return _finish(sums, scale)


def _scaled(p: FlatPoly, k: float) -> FlatPoly:
    """k·p with the rule of :func:`_finish`, each term being its own only contribution: a
    term is dropped only if it is exactly 0, one within the tolerance of ±1 snaps."""
    out: FlatPoly = {}
    lo, hi = SNAP_LO, SNAP_HI
    for m, c in p.items():
        v = c * k
        if v == 0.0:
            continue
        av = v if v >= 0.0 else -v
        if lo <= av <= hi:
            v = 1.0 if v > 0 else -1.0
        out[m] = v
    return out


def flat_cost(p: Mapping[Flat, float]) -> int:
    """The operation count (mul + add, :func:`robosym.core.opcount.expression_cost`) of the
    expression :func:`to_expression` makes of ``p``."""
    mul = 0
    for mono, k in p.items():
        if mono:
            mul += len(mono) - 1 + (1 if abs(k) != 1.0 else 0)
    return mul + max(len(p) - 1, 0)


def to_expression(p: Mapping[Flat, float]) -> Expression:
    """Repeated-code monomials -> sorted (code, degree) pairs."""
    out: Expression = {}
    for mono, k in p.items():
        pairs: list[tuple[int, int]] = []
        for c in mono:
            if pairs and pairs[-1][0] == c:
                pairs[-1] = (c, pairs[-1][1] + 1)
            else:
                pairs.append((c, 1))
        out[tuple(pairs)] = k
    return out


def element_names(g: CalculatingGraph) -> dict[int, str]:
    """Readable 1-based name of the first Element of each graph code: 'H[1,2]', 'C[1][2][3]'
    (:func:`robosym.core.quantities.element_name`)."""
    names: dict[int, str] = {}
    for e in g.elements:
        if e.code in names:
            continue
        names[e.code] = element_name(e.quantity, e.i, e.j, e.k)
    return names


class Expander:
    """exp_form over one graph, for several sets of roots (the checkpointed batches of
    :class:`robosym.app.expand_batches.ExpandInBatches`): the developments are memoised across
    calls, so a sub-expression shared by roots of different batches is developed once.

    The memo holds polynomials over *graph* codes (an elementary variable is named by its
    graph code); each call maps them to the analytic codes of its own result, created in
    the order the variables are met in the topological walk from its roots, which is the
    order a fresh expansion of those roots would create them in.  Whether a variable is
    over the budget depends on its definition and its factors' developments only, so the
    memo gives the same result as a fresh expansion."""

    def __init__(self, g: CalculatingGraph, budget: int = DEFAULT_BUDGET) -> None:
        self.g = g
        self.budget = budget
        self.by_code = g.by_code()
        self.defs: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
        for a in g.addends:
            v = self.by_code.get(a.code)
            if v is not None and v.type == COMPUTED:
                self.defs.setdefault(a.code, []).append((a.value, a.factors))
        self.deps = {c: [f for _, fs in adds for f in fs] for c, adds in self.defs.items()}
        self.names = element_names(g)
        self.memo: dict[int, FlatPoly] = {}       # graph code -> development (graph codes)
        self.over_budget: set[int] = set()

    def _leaf(self, code: int) -> FlatPoly:
        v = self.by_code.get(code)
        if v is not None and v.type == CONSTANT:
            c = float(v.value or 0.0)
            return {(): c} if c != 0.0 else {}
        return {(code,): 1.0}

    def _develop(self, code: int) -> FlatPoly:
        memo, limit = self.memo, self.budget
        defs = self.defs.get(code, ())
        sums: FlatPoly = {}
        scale: FlatPoly = {}
        get = sums.get
        for n, (k, factors) in enumerate(defs):
            if factors:
                # k times the first factor's development: _mul({(): k}, ·) without the
                # generic product loop (1·p is p itself: a development is collected)
                term = memo[factors[0]] if k == 1.0 else _scaled(memo[factors[0]], float(k))
                for f in factors[1:]:
                    if not term:
                        break
                    term = _mul(term, memo[f], limit)
                if n == 0:
                    # the first term starts the sums; it is collected already, so a lone
                    # one is its own result (what _finish would leave of it)
                    if len(term) > limit:
                        raise BudgetExceeded
                    if len(defs) == 1:
                        return dict(term)
                    sums.update(term)
                    scale.update((m, c if c >= 0.0 else -c) for m, c in term.items())
                    continue
            else:
                term = {(): float(k)}
            for m, c in term.items():
                old = get(m)
                ac = c if c >= 0.0 else -c
                if old is None:
                    sums[m] = c
                    scale[m] = ac
                else:
                    sums[m] = old + c
                    if ac > scale[m]:
                        scale[m] = ac
            if len(sums) > limit:
                raise BudgetExceeded
        return _finish(sums, scale)

    def _ensure(self, code: int, v: Variable | None) -> None:
        """The development of ``code`` in the memo (computed from its factors' ones, which
        must be there: topological order); a computed variable over the budget is opaque."""
        memo = self.memo
        if code in memo:
            return
        if v is None or v.type != COMPUTED:
            memo[code] = self._leaf(code)
            return
        try:
            memo[code] = self._develop(code)
        except BudgetExceeded:
            self.over_budget.add(code)
            memo[code] = {(code,): 1.0}

    def _root_poly(self, r: int) -> FlatPoly:
        """The main expression of root ``r`` over graph codes: its development, or, beyond the
        budget, its own definition over opaque computed factors."""
        if r not in self.over_budget:
            return self.memo[r]
        by_code = self.by_code
        acc = Accumulator()
        for k, factors in self.defs.get(r, ()):
            term: FlatPoly = {(): float(k)}
            for f in factors:
                fv = by_code.get(f)
                fp: FlatPoly = {(f,): 1.0} if fv is not None and fv.type == COMPUTED \
                    else self._leaf(f)
                term = _mul(term, fp, None)
            for m, c in term.items():
                acc.add(m, c)
        return acc.result()

    def development_cost(self, roots: Sequence[int], limit: float | None = None,
                         weights: Mapping[int, float] | None = None) -> float:
        """The summed operation count (:func:`flat_cost`) of the main expressions
        :meth:`expand` would write for ``roots``, computed in memory (the developments stay
        in the memo for the batches) and nothing written; ``weights``: {root: factor} its
        count is taken with (1 for a root not in it); with ``limit``, the sum stops as soon
        as it exceeds it (the roots taken in the order given)."""
        by_code = self.by_code
        wanted = set(roots)
        weights = weights or {}
        total: float = 0
        for code in topological_order(self.deps, roots):
            self._ensure(code, by_code.get(code))
            if code in wanted:
                total += flat_cost(self._root_poly(code)) * weights.get(code, 1)
                if limit is not None and total > limit:
                    break
        return total

    def expand(self, roots: set[int], first: int = 1,
               known: Mapping[int, int] | None = None) -> AnalyticExpressions:
        """Fully developed analytic expressions of the graph variables ``roots`` (see
        :func:`expand`), the main variables numbered from ``first``.  ``known``: {graph
        code: analytic code} of elementary variables that exist already (earlier batches):
        their codes are used and they are not returned; the new ones take the codes after
        the main variables, in the order they are met."""
        by_code = self.by_code
        known = known or {}
        result = AnalyticExpressions()
        sorted_roots = sorted(roots)
        for i, r in enumerate(sorted_roots, start=first):
            name = self.names.get(r) or (by_code[r].name if r in by_code else str(r))
            result.variables[i] = AnalyticVariable(i, MAIN, name, r)
        met: dict[int, None] = {}  # elementary graph codes in the order met

        for code in topological_order(self.deps, sorted_roots):
            v = by_code.get(code)
            self._ensure(code, v)
            if v is None or v.type != COMPUTED:
                if v is None or v.type != CONSTANT:
                    met[code] = None
            elif code in self.over_budget:
                met[code] = None

        polys: list[FlatPoly] = []
        for r in sorted_roots:
            if r in self.over_budget:
                for _, factors in self.defs.get(r, ()):
                    for f in factors:
                        fv = by_code.get(f)
                        if fv is not None and fv.type == COMPUTED:
                            met.setdefault(f, None)
            polys.append(self._root_poly(r))
        # Codes for the elementary variables the expressions use (not an over-budget root's
        # own one), in the order met.
        used = {c for p in polys for m in p for c in m}
        elementary: dict[int, int] = {}  # graph code -> analytic code
        nxt = first + len(sorted_roots)
        for code in met:
            if code not in used:
                continue
            if code in known:
                elementary[code] = known[code]
                continue
            v = by_code.get(code)
            result.variables[nxt] = AnalyticVariable(nxt, ELEMENTARY,
                                                     v.name if v else str(code), code)
            elementary[code] = nxt
            nxt += 1
        for i, p in enumerate(polys, start=first):
            result.expressions[i] = to_expression(
                {tuple(sorted([elementary[c] for c in m])): k for m, k in p.items()})
        return result


def expand(g: CalculatingGraph, roots: set[int], budget: int = DEFAULT_BUDGET
           ) -> AnalyticExpressions:
    """Fully developed analytic expressions of the graph variables ``roots``.

    Returns main analytic variables with codes 1..len(roots) (roots in increasing graph code,
    ``graph_code`` = root, named after their Element when they have one) and elementary
    variables after them (``graph_code`` = a type-1/2 variable or an opaque type-3 one).
    """
    return Expander(g, budget).expand(roots)
