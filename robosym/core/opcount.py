"""The operation count: the paper's "numerical complexity", one definition everywhere.

docs/DESIGN.md, "Operation count".  For a calculating graph (degree-one factors):

* an addend with f factors and coefficient k costs f − 1 multiplications, plus one if
  |k| ≠ 1 (an addend with no factor is a constant and costs nothing);
* an expression with N addends costs N − 1 additions (a coefficient −1 turns an addition into
  a subtraction, which is counted as an addition: it is free only in the sense that it costs
  no multiplication);
* each sin/cos of a joint angle used counts once as a function call.

For an analytic expression a factor of degree e costs e − 1 multiplications.
Only variables reachable from the given roots (the model's elements) are counted.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from robosym.core.analytic import MAIN, AnalyticExpressions, Expression
from robosym.core.graph import COMPUTED, CalculatingGraph, reachable

TRIG_KINDS = ("sin", "cos", "msin", "mcos")  # inputs that cost one function evaluation


@dataclass(frozen=True)
class OpCount:
    mul: int = 0
    add: int = 0
    fn: int = 0

    @property
    def total(self) -> int:
        return self.mul + self.add + self.fn

    def __add__(self, other: OpCount) -> OpCount:
        return OpCount(self.mul + other.mul, self.add + other.add, self.fn + other.fn)

    def as_dict(self) -> dict[str, int]:
        return {"mul": self.mul, "add": self.add, "fn": self.fn, "total": self.total}


def addend_cost(value: float, n_factors: int) -> int:
    """Multiplications of one addend k·x₁···x_f."""
    if n_factors == 0:
        return 0
    return n_factors - 1 + (1 if abs(value) != 1.0 else 0)


def graph_cost(graph: CalculatingGraph, roots: Iterable[int] | None = None) -> OpCount:
    """Operation count of the variables reachable from ``roots`` (default: every element)."""
    return CostIndex(graph).cost(roots)


class CostIndex:
    """:func:`graph_cost` of one graph for many sets of roots (one per quantity): the
    factors each code uses and each code's own count (its addends' multiplications, their
    number − 1 additions, one function call for a sin/cos input) are gathered once, so that
    each :meth:`cost` walks only what its roots reach.  The graph must not change while
    the index is used."""

    def __init__(self, graph: CalculatingGraph) -> None:
        self.elements = [e.code for e in graph.elements]
        uses: dict[int, list[int]] = {}
        own: dict[int, list[int]] = {}  # code -> [mul, number of addends, fn]
        for a in graph.addends:
            if a.factors:
                uses.setdefault(a.code, []).extend(a.factors)
            o = own.get(a.code)
            if o is None:
                own[a.code] = [addend_cost(a.value, len(a.factors)), 1, 0]
            else:
                o[0] += addend_cost(a.value, len(a.factors))
                o[1] += 1
        for v in graph.variables:
            if v.type != COMPUTED and v.input_kind in TRIG_KINDS:
                own.setdefault(v.code, [0, 0, 0])[2] = 1
        self.uses = uses
        self.own = own

    def cost(self, roots: Iterable[int] | None = None) -> OpCount:
        """:func:`graph_cost` of the graph with these ``roots`` (default: every element)."""
        own = self.own
        mul = add = fn = 0
        for c in reachable(self.uses, self.elements if roots is None else roots):
            o = own.get(c)
            if o is not None:
                mul += o[0]
                if o[1]:
                    add += o[1] - 1
                fn += o[2]
        return OpCount(mul, add, fn)


def quantity_costs(graph: CalculatingGraph, order: Callable[[str], Any]) -> dict[str, OpCount]:
    """The operation count of each quantity's elements alone (a variable two quantities
    share is counted in each), in the order ``order`` gives the quantity names."""
    roots: dict[str, list[int]] = {}
    for e in graph.elements:
        roots.setdefault(e.quantity, []).append(e.code)
    index = CostIndex(graph)
    return {q: index.cost(roots[q]) for q in sorted(roots, key=order)}


def expression_cost(expr: Expression) -> OpCount:
    """Operation count of one analytic expression (factors with degrees); no function calls."""
    mul = 0
    for mono, k in expr.items():
        n = sum(d for _, d in mono)
        mul += addend_cost(k, n)
    return OpCount(mul, max(len(expr) - 1, 0), 0)


def model_cost(g: CalculatingGraph, a: AnalyticExpressions | None = None) -> OpCount:
    """Operation count of a model: the calculating graph reachable from its elements, or,
    while analytic expressions exist (``a``), every main expression's analytic count plus
    the graph part the expressions do not cover (unmarked elements, opaque elementary
    variables), where a main variable's graph node counts as computed by its expression."""
    if a is None:
        return graph_cost(g)
    covered = {v.graph_code for v in a.variables.values() if v.kind == MAIN and v.graph_code}
    cost = OpCount()
    for expr in a.expressions.values():
        cost = cost + expression_cost(expr)
    roots = {e.code for e in g.elements if e.code not in covered}
    roots |= {v.graph_code for v in a.variables.values()
              if v.kind != MAIN and v.graph_code is not None and v.graph_code not in covered}
    deps: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
    for ad in g.addends:
        deps.setdefault(ad.code, []).append((ad.value, ad.factors))
    seen: set[int] = set()
    stack = list(roots)
    mul = add = 0
    while stack:
        c = stack.pop()
        if c in seen or c in covered:
            continue
        seen.add(c)
        rows = deps.get(c, [])
        add += max(len(rows) - 1, 0)
        for value, factors in rows:
            mul += addend_cost(value, len(factors))
            stack.extend(factors)
    by = g.by_code()
    fn_codes = {c for c in seen if c in by and by[c].input_kind in TRIG_KINDS}
    fn_codes |= {v.graph_code for v in a.variables.values()
                 if v.graph_code in by and by[v.graph_code].input_kind in TRIG_KINDS}
    return cost + OpCount(mul, add, len(fn_codes))
