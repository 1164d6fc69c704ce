"""redundant_operations: remove the operations that do no work from a calculating graph.

Pure pass (no database): ``reduce_graph(g) -> g'`` with every Element's value unchanged.

Every type-3 variable x = Σᵢ kᵢ Πⱼ xᵢⱼ (Eq. 2) is rewritten bottom-up, factors before
products, into one of three *reduced forms*:

* a constant   x = k           (no addend, or one addend without factors),
* an alias     x = k · y       (one addend with one factor),
* an expression with at least two addends, or one addend with two or more factors.

While an addend is rewritten

* a type-0 factor c, or a factor whose reduced form is a constant c, is folded into the
  coefficient (k ← k·c), so multiplications by 0 and 1 vanish and an addend with k = 0 is
  dropped (adding 0);
* a factor that is an alias k'·y is replaced by y and k ← k·k' (aliases collapse) — for
  |k'| ≠ 1 only when the alias has a single use, since every user would pay the
  multiplication otherwise;
* the factors are sorted, and addends with equal factor multisets are merged by adding their
  coefficients under the cancellation rule |a+b| <= 1e-12·max(|a|,|b|) (docs/DESIGN.md §7).

Two reduced expressions that are identical (same addends) are hash-consed: the later one
becomes an alias of the first (the same value is never computed twice).

Elements: an Element whose variable reduces to 0 is identically zero and is dropped (the
graph convention: zero elements are absent).  One whose variable is an alias 1·y is repointed
to y (y may be an input variable); k·y with k ≠ 1 and constants k keep a one-addend definition.
Common constant factors are then taken out of the expressions into their users where that
saves multiplications (:mod:`robosym.passes.constant_factors`).
Finally every variable no Element needs is dropped and levels are recomputed
(0 for types 0–2, 1 + the highest factor level for type 3).
"""

from __future__ import annotations

from robosym.core.graph import (
    COMPUTED,
    CONSTANT,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
    reachable,
    topological_order,
)
from robosym.core.poly import CANCEL_TOLERANCE, snap_unit
from robosym.passes.constant_factors import factor_constants

Factors = tuple[int, ...]
Terms = dict[Factors, float]


def reduce_graph(g: CalculatingGraph) -> CalculatingGraph:
    """Return a new graph without redundant operations; ``g`` is not modified.

    Every Element keeps its value (up to 1e-12 relative from re-association of constant
    coefficients); Elements that are identically zero are dropped.
    """
    by_code = g.by_code()
    defs: dict[int, list[Addend]] = {
        v.code: [] for v in g.variables if v.type == COMPUTED
    }
    for a in g.addends:
        # An addend of a variable that is not type 3 would be ignored by the evaluator.
        if a.code in defs:
            defs[a.code].append(a)

    # Reduced forms: constants[x] = k, aliases[x] = (k, y), exprs[x] = {factors: k}.
    constants: dict[int, float] = {}
    for v in g.variables:
        if v.type == CONSTANT:
            constants[v.code] = float(v.value) if v.value is not None else 0.0
    aliases: dict[int, tuple[float, int]] = {}
    exprs: dict[int, Terms] = {}
    seen_exprs: dict[tuple[tuple[Factors, float], ...], int] = {}

    deps = {c: [f for a in adds for f in a.factors] for c, adds in defs.items()}
    uses: dict[int, int] = {}
    for adds in defs.values():
        for a in adds:
            for f in a.factors:
                uses[f] = uses.get(f, 0) + 1
    for e in g.elements:
        uses[e.code] = uses.get(e.code, 0) + 1
    for code in topological_order(deps, leaves=False):
        terms: Terms = {}
        scale: dict[Factors, float] = {}  # largest |coefficient| that went into each term
        for a in defs[code]:
            k = float(a.value)
            kept: list[int] = []
            for f in a.factors:
                if f in constants:
                    k *= constants[f]
                elif f in aliases:
                    c, y = aliases[f]
                    k *= c
                    kept.append(y)
                else:
                    kept.append(f)
                if k == 0.0:
                    break
            if k == 0.0:
                continue
            key = tuple(sorted(kept))
            old = terms.get(key)
            if old is None:
                terms[key] = k
                scale[key] = abs(k)
            else:
                terms[key] = old + k
                scale[key] = max(scale[key], abs(k))
        terms = {
            m: snap_unit(k)
            for m, k in terms.items()
            if abs(k) > CANCEL_TOLERANCE * scale[m]
        }
        if not terms:
            constants[code] = 0.0
        elif len(terms) == 1 and len(next(iter(terms))) <= 1 and (
            not next(iter(terms)) or abs(next(iter(terms.values()))) == 1.0
            or uses.get(code, 0) <= 1
        ):
            # x = k or x = ±y is folded into its users for free; x = k·y (|k| ≠ 1) only
            # when it has a single use — with more, every user would pay the multiplication.
            ((factors, k),) = terms.items()
            if not factors:
                constants[code] = k
            else:
                aliases[code] = (k, factors[0])
        else:
            sig = tuple(sorted(terms.items()))
            twin = seen_exprs.get(sig)
            if twin is not None:
                aliases[code] = (1.0, twin)
            else:
                seen_exprs[sig] = code
                exprs[code] = terms

    # Elements and the one-addend definitions that they still need.
    elements: list[Element] = []
    extra: dict[int, Terms] = {}
    for e in g.elements:
        c = e.code
        if c in constants and by_code.get(c) is not None and by_code[c].type == COMPUTED:
            k = constants[c]
            if k == 0.0:
                continue
            extra[c] = {(): k}
        elif by_code.get(c) is not None and by_code[c].type == CONSTANT:
            if constants[c] == 0.0:
                continue
        elif c in aliases:
            k, y = aliases[c]
            if k == 1.0:
                c = y
            else:
                extra[c] = {(y,): k}
        elements.append(Element(e.quantity, e.i, e.j, e.k, c))

    definitions: dict[int, Terms] = dict(exprs)
    definitions.update(extra)
    factor_constants(definitions, [e.code for e in elements])

    # Keep what the Elements need.
    live = reachable({c: [f for m in t for f in m] for c, t in definitions.items()},
                     [e.code for e in elements])

    levels: dict[int, int] = {}
    live_deps = {c: [f for m in t for f in m] for c, t in definitions.items() if c in live}
    for c in topological_order(live_deps, leaves=False):
        levels[c] = 1 + max(
            (levels.get(f, 0) for factors in definitions[c] for f in factors), default=0
        )

    variables: list[Variable] = []
    addends: list[Addend] = []
    for v in g.variables:
        if v.code not in live:
            continue
        if v.type == COMPUTED:
            variables.append(Variable(v.code, v.name, v.type, levels[v.code], v.value,
                                      v.input_kind, v.input_index))
            for factors, k in definitions[v.code].items():
                addends.append(Addend(v.code, k, factors))
        else:
            variables.append(Variable(v.code, v.name, v.type, 0, v.value,
                                      v.input_kind, v.input_index))
    return CalculatingGraph(variables, addends, elements)
