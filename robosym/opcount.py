"""The operation count: the paper's "numerical complexity", one definition everywhere.

DESIGN.md section 5.  For a calculating graph (degree-one factors):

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

from collections.abc import Iterable
from dataclasses import dataclass

from robosym.analytic import Expression
from robosym.graph import COMPUTED, CalculatingGraph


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


def reachable(graph: CalculatingGraph, roots: Iterable[int]) -> set[int]:
    """Codes of every variable the roots depend on, the roots included."""
    deps: dict[int, set[int]] = {}
    for a in graph.addends:
        deps.setdefault(a.code, set()).update(a.factors)
    seen: set[int] = set()
    stack = list(roots)
    while stack:
        c = stack.pop()
        if c in seen:
            continue
        seen.add(c)
        stack.extend(deps.get(c, ()))
    return seen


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
        if c in by_code and by_code[c].type != COMPUTED and by_code[c].input_kind in ("sin", "cos")
    )
    return OpCount(mul, add, fn)


def expression_cost(expr: Expression) -> OpCount:
    """Operation count of one analytic expression (factors with degrees); no function calls."""
    mul = 0
    for mono, k in expr.items():
        n = sum(d for _, d in mono)
        mul += addend_cost(k, n)
    return OpCount(mul, max(len(expr) - 1, 0), 0)
