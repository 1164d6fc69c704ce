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
    if roots is None:
        roots = [e.code for e in graph.elements]
    live = reachable(graph, roots)
    mul = add = 0
    n_addends: dict[int, int] = {}
    for a in graph.addends:
        if a.code in live:
            mul += addend_cost(a.value, len(a.factors))
            n_addends[a.code] = n_addends.get(a.code, 0) + 1
    add = sum(k - 1 for k in n_addends.values())
    by_code = graph.by_code()
    fn = sum(
        1
        for c in live
        if c in by_code and by_code[c].type != COMPUTED and by_code[c].input_kind in TRIG_KINDS
    )
    return OpCount(mul, add, fn)


def quantity_costs(graph: CalculatingGraph, order: Callable[[str], Any]) -> dict[str, OpCount]:
    """The operation count of each quantity's elements alone (a variable two quantities
    share is counted in each), in the order ``order`` gives the quantity names."""
    roots: dict[str, list[int]] = {}
    for e in graph.elements:
        roots.setdefault(e.quantity, []).append(e.code)
    return {q: graph_cost(graph, roots[q]) for q in sorted(roots, key=order)}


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
