"""extraction_of_monomes: common sub-monomials out, then the new calculating graph.

Pure module.  The paper's ref. [3] (the numeric-symbolic method) is not available; this is a
reconstruction.  After divide_prod every expression is a sum of monomials

    Y = Σᵢ kᵢ Πⱼ xⱼ^eᵢⱼ        (x: elementary variables or main variables of products)

and a monomial of total degree d costs d − 1 multiplications.  A product x·y that occurs in
m monomials (counted with multiplicity: min(eₓ, e_y) times in one monomial, ⌊eₓ/2⌋ times
for the square x·x) saves m − 1 multiplications when it is computed once as a new graph
node T = x·y and substituted.  Greedy: repeatedly take the pair with the largest m
(ties: the smallest codes, for a deterministic result), make it a node, substitute it in
every monomial, update the pair counts of the changed monomials only, until no pair occurs
twice.  Powers end as repeated factors (x³ → x·x·x) or as products of nodes (x⁴ → T·T with
T = x·x).

Then the new calculating graph is built: one new type-3 graph variable per main analytic
variable without ``graph_code`` (the products of division, keeping their names "A1", ...)
and per extracted pair ("T1", "T2", ...); the addends of every main variable in degree-one
factors (elementary variables by their ``graph_code``, main variables by their graph node);
and the levels (1 + the highest level among the factors; the levels of the graph variables
that are not redefined are taken from the old graph).
"""

from __future__ import annotations

import math
from collections import defaultdict

from robosym.core.analytic import MAIN, AnalyticExpressions
from robosym.core.graph import COMPUTED, Addend, CalculatingGraph, Variable, levels_of

Pair = tuple[int, int]


def _pairs(f: dict[int, int]) -> dict[Pair, int]:
    """How many times each pair (x ≤ y) can be taken out of the monomial f = {x: eₓ}."""
    out: dict[Pair, int] = {}
    xs = sorted(f)
    for i, x in enumerate(xs):
        ex = f[x]
        if ex >= 2:
            out[(x, x)] = ex // 2
        for y in xs[i + 1 :]:
            out[(x, y)] = min(ex, f[y])
    return out


def extract_pairs(
    monomials: list[dict[int, int]], first_code: int
) -> tuple[list[dict[int, int]], dict[int, Pair]]:
    """Greedy common sub-monomial extraction.

    ``monomials``: {factor code: degree} each (not modified).  New pair nodes get codes
    first_code, first_code + 1, ...  Returns the rewritten monomials and {node: (x, y)}
    in creation order (a node's factors are created before it).
    """
    mons = [dict(m) for m in monomials]
    count: dict[Pair, int] = defaultdict(int)
    where: dict[Pair, set[int]] = defaultdict(set)
    contrib: list[dict[Pair, int]] = []
    for i, f in enumerate(mons):
        p = _pairs(f)
        contrib.append(p)
        for pr, n in p.items():
            count[pr] += n
            where[pr].add(i)
    nodes: dict[int, Pair] = {}
    code = first_code
    while count:
        pair = max(count, key=lambda pr: (count[pr], -pr[0], -pr[1]))
        if count[pair] < 2:
            break
        x, y = pair
        nodes[code] = pair
        for i in list(where[pair]):
            f = mons[i]
            for pr, n in contrib[i].items():
                c = count[pr] - n
                if c:
                    count[pr] = c
                else:
                    del count[pr]
                where[pr].discard(i)
            if x == y:
                n = f[x] // 2
                f[x] -= 2 * n
            else:
                n = min(f[x], f[y])
                f[x] -= n
                f[y] -= n
                if not f[y]:
                    del f[y]
            if not f[x]:
                del f[x]
            f[code] = n
            p = _pairs(f)
            contrib[i] = p
            for pr, m in p.items():
                count[pr] += m
                where[pr].add(i)
        del where[pair]
        code += 1
    return mons, nodes


def graph_levels(addends: list[Addend], known: dict[int, int]) -> dict[int, int]:
    """Levels of the left-hand sides of ``addends`` (:func:`robosym.core.graph.levels_of`)."""
    deps: dict[int, set[int]] = defaultdict(set)
    for ad in addends:
        deps[ad.code].update(ad.factors)
    return levels_of(deps, known)


def _unit(k: float) -> bool:
    return abs(abs(k) - 1.0) <= 1e-12


def propagate_scales(addends: list[Addend], movable: set[int], order: list[int]) -> list[Addend]:
    """Push constant factors of the nodes ``movable`` into their users.

    A node N = Σ kᵢ Πᵢ may be stored as N′ = N / s if every use c·N·… becomes (c·s)·N′·…;
    a coefficient of magnitude 1 costs no multiplication, so the best s is the one that
    makes the most coefficients of N and of its users ±1.  The nodes are visited in
    ``order`` (factors before their users, so a constant can travel up a chain); a scale is
    taken only if it does not raise the operation count.  Values are unchanged.
    """
    ads = [Addend(ad.code, ad.value, ad.factors) for ad in addends]
    defs: dict[int, list[int]] = defaultdict(list)
    uses: dict[int, list[int]] = defaultdict(list)
    for i, ad in enumerate(ads):
        defs[ad.code].append(i)
        for f in set(ad.factors):
            if f in movable:
                uses[f].append(i)
    for n in order:
        if n not in movable or not defs[n]:
            continue
        own = [ads[i] for i in defs[n] if ads[i].factors]
        users = [(ads[i], ads[i].factors.count(n)) for i in uses[n]]
        cands = {abs(ad.value) for ad in own if not _unit(ad.value) and ad.value != 0.0}
        base = sum(not _unit(ad.value) for ad in own) + sum(not _unit(u.value) for u, _ in users)
        best_s, best = 1.0, base
        for sc in sorted(cands):
            cost = sum(not _unit(ad.value / sc) for ad in own) + sum(
                not _unit(u.value * sc**m) for u, m in users
            )
            if cost < best or (cost == best and best_s == 1.0):
                best_s, best = sc, cost
        if best_s == 1.0 or best > base:
            continue
        for i in defs[n]:
            v = ads[i].value / best_s
            ads[i].value = math.copysign(1.0, v) if _unit(v) else v
        for u, m in users:
            v = u.value * best_s**m
            u.value = math.copysign(1.0, v) if _unit(v) else v
    return ads


def extract_monomials(
    a: AnalyticExpressions, g: CalculatingGraph
) -> tuple[list[Variable], list[Addend], dict[int, int]]:
    """Extraction of monomials from the divided expressions ``a`` and the new graph parts.

    Returns ``(variables, addends, main_to_graph)``:

    * ``variables``: the new graph variables (type 3, with levels): one per main analytic
      variable without ``graph_code`` and one per extracted pair, codes from
      max(codes of g) + 1;
    * ``addends``: the addends of the new variables and the replacement addends of every
      main variable that has a ``graph_code`` (the caller deletes that node's old addends
      and inserts these); an identically zero expression is one addend 0 with no factor;
      a main variable whose graph node is not computed (an element equal to a constant or
      an input) gets none;
    * ``main_to_graph``: main analytic code -> graph code.

    The levels of the replaced nodes change too: ``graph_levels`` recomputes them (the
    caller updates the rows of the nodes it keeps).
    """
    next_graph = max((v.code for v in g.variables), default=0)
    next_graph = max([next_graph, *(v.graph_code or 0 for v in a.variables.values())]) + 1
    names = {v.name for v in g.variables}

    # Graph codes of the analytic variables.
    to_graph: dict[int, int] = {}
    new_vars: list[Variable] = []
    for code in sorted(a.variables):
        av = a.variables[code]
        if av.graph_code is not None:
            to_graph[code] = av.graph_code
        elif av.kind == MAIN:
            to_graph[code] = next_graph
            name = av.name if av.name not in names else f"{av.name}_{next_graph}"
            names.add(name)
            new_vars.append(Variable(next_graph, name, COMPUTED))
            next_graph += 1
    main_to_graph = {c: to_graph[c] for c, v in a.variables.items() if v.kind == MAIN}

    # The monomials of every expression, with factors as graph codes.
    owners: list[tuple[int, float]] = []
    monos: list[dict[int, int]] = []
    empty: list[int] = []
    g_type = {v.code: v.type for v in g.variables}
    for code in sorted(a.expressions):
        if g_type.get(main_to_graph[code], COMPUTED) != COMPUTED:
            continue  # an element that is an input or a constant: it keeps no addends
        e = a.expressions[code]
        if not e:
            empty.append(code)
        for mono, k in e.items():
            owners.append((main_to_graph[code], k))
            monos.append({to_graph[v]: d for v, d in mono})

    mons, nodes = extract_pairs(monos, next_graph)

    addends: list[Addend] = []
    n_t = 0
    for code, (x, y) in nodes.items():
        n_t += 1
        name = f"T{n_t}"
        while name in names:
            n_t += 1
            name = f"T{n_t}"
        names.add(name)
        new_vars.append(Variable(code, name, COMPUTED))
        addends.append(Addend(code, 1.0, (x, y)))
    for (lhs, k), f in zip(owners, mons, strict=True):
        factors = tuple(c for c in sorted(f) for _ in range(f[c]))
        addends.append(Addend(lhs, k, factors))
    for code in empty:
        addends.append(Addend(main_to_graph[code], 0.0, ()))

    known = {v.code: v.level for v in g.variables}
    level = graph_levels(addends, known)
    # Only the new nodes may be scaled: every use of them is among these addends.
    movable = {v.code for v in new_vars}
    addends = propagate_scales(addends, movable, sorted(movable, key=lambda c: (level[c], c)))
    for v in new_vars:
        v.level = level.get(v.code, 1)
    return new_vars, addends, main_to_graph
