"""Common constant factors: x = Σ kᵢ mᵢ with several |kᵢ| = k becomes x′ = Σ (kᵢ/k) mᵢ and
every user of x takes k into its own coefficient (part of redundant_operations).

Pure.  ``factor_constants(defs, roots)`` rewrites, in place, the definitions of a reduced
graph (code -> {sorted factor codes: coefficient}).  A coefficient costs one multiplication
in an addend with factors unless it is ±1 (robosym.core.opcount), so dividing x's addends by
k saves one for every kᵢ = ±k and costs one for every kᵢ = ±1, and a user's addend that
holds x (e times) changes its coefficient c to c·kᵉ: free when c was already no ±1, one more
multiplication when it was ±1, one less when c·kᵉ = ±1.  Variables are taken in topological
order, each with the k (among its own |kᵢ|) that saves most, when it saves in x and costs
nothing overall: a user sees the factors pushed into it before its own turn, so a constant
travels down a chain (k·R v rotated by R′: R′(R v), one k at the end).  Elements'
variables (``roots``) keep their values and are not rewritten, nor is an alias k·y, and no
user k·x is left an alias ±x.  Values change only by the rounding of kᵢ/k and c·kᵉ.
"""

from __future__ import annotations

from collections.abc import Iterable

from robosym.core.graph import topological_order
from robosym.core.poly import snap_unit

Factors = tuple[int, ...]
Terms = dict[Factors, float]


def _cost(k: float, factors: Factors) -> int:
    return 1 if factors and abs(k) != 1.0 else 0


def factor_constants(defs: dict[int, Terms], roots: Iterable[int]) -> int:
    """Rewrite ``defs`` in place; return the multiplications saved."""
    keep = set(roots)
    users: dict[int, list[tuple[int, Factors, int]]] = {}
    for code, terms in defs.items():
        for factors in terms:
            for f in set(factors):
                if f in defs:
                    users.setdefault(f, []).append((code, factors, factors.count(f)))
    deps = {c: [f for m in t for f in m] for c, t in defs.items()}
    saved = 0
    for code in topological_order(deps, leaves=False):
        if code in keep:
            continue
        terms = defs[code]
        if len(terms) == 1 and len(next(iter(terms))) <= 1:
            continue  # k·y stays an alias of its own (redundant_operations' rule)
        cands = {abs(k) for m, k in terms.items() if m and abs(k) != 1.0}
        best, best_k = (1, 0), 0.0
        for k in sorted(cands):
            own = sum(_cost(snap_unit(c / k), m) - _cost(c, m) for m, c in terms.items())
            d = own
            for u, m, e in users.get(code, ()):
                c = defs[u][m]
                new = snap_unit(c * k ** e)
                if abs(new) == 1.0 and len(m) == 1 and len(defs[u]) == 1:
                    d = 1  # a user k·x would become an alias ±x
                    break
                d += _cost(new, m) - _cost(c, m)
            if own < 0 and (d, own) < best:
                best, best_k = (d, own), k
        if best[0] > 0:
            continue
        saved -= best[0]
        for m in terms:
            terms[m] = snap_unit(terms[m] / best_k)
        for u, m, e in users.get(code, ()):
            defs[u][m] = snap_unit(defs[u][m] * best_k ** e)
    return saved
