"""The calculating graph in memory: variables, addends with degree-one factors, model elements.

Pure module.  :mod:`robosym.newton_euler` produces a :class:`CalculatingGraph`;
:mod:`robosym.store` writes it into the tables in bulk and reads it back; the evaluator and the
passes work on the same shape.  Every expression has the form of Eq. 2 of the paper,

    Y = Σᵢ kᵢ · Πⱼ xⱼ        (degree one: a repeated factor is a repeated entry),

stored as :class:`Addend` rows whose ``code`` is the left-hand-side variable.

Variable types (the paper's attribute *type*): 0 constant, 1 mechanism parameter,
2 generalized-coordinate quantity (sin qᵢ, cos qᵢ, qᵢ of a prismatic joint, q̇ᵢ, q̈ᵢ, σₗ),
3 computed by an expression.  Level: 0 for types 0–2, else 1 + the highest level of its
factors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

CONSTANT, PARAMETER, COORDINATE, COMPUTED = 0, 1, 2, 3

# What feeds a type-2 variable from the state: (input_kind, 0-based index).
InputKind = Literal["sin", "cos", "q", "qd", "qdd", "sigma"]

# The model's quantities: H (n×n, symmetric), C (n×n×n, C[i][j][k] = C[i][k][j]),
# G = hG (n), B (n×k), P (n).
Quantity = Literal["H", "C", "G", "B", "P"]
QUANTITIES: tuple[str, ...] = ("H", "C", "G", "B", "P")


@dataclass
class Variable:
    """One graph variable.  ``value``: the constant (type 0) or nominal value (type 1)."""

    code: int
    name: str
    type: int
    level: int = 0
    value: float | None = None
    input_kind: str | None = None
    input_index: int | None = None


@dataclass
class Addend:
    """k · x₁ · x₂ ··· of the expression of variable ``code`` (factors may repeat)."""

    code: int
    value: float
    factors: tuple[int, ...] = ()


@dataclass
class Element:
    """Element (i, j, k) (0-based; unused indices are 0) of quantity ``quantity`` is graph
    variable ``code``.  H is stored for i <= j only; C for j <= k only.  Elements that are
    identically zero are absent."""

    quantity: str
    i: int
    j: int
    k: int
    code: int


@dataclass
class CalculatingGraph:
    variables: list[Variable] = field(default_factory=list)
    addends: list[Addend] = field(default_factory=list)
    elements: list[Element] = field(default_factory=list)

    def by_code(self) -> dict[int, Variable]:
        return {v.code: v for v in self.variables}


def compute_levels(graph: CalculatingGraph) -> dict[int, int]:
    """Level of every variable: 0 for types 0–2, 1 + max level of the factors for type 3
    (an expression without factors, a constant, is level 1).  Iterative, no recursion."""
    deps: dict[int, set[int]] = {}
    for a in graph.addends:
        deps.setdefault(a.code, set()).update(a.factors)
    level: dict[int, int] = {}
    for v in graph.variables:
        if v.type != COMPUTED:
            level[v.code] = 0
    for v in graph.variables:
        if v.code in level:
            continue
        stack: list[tuple[int, bool]] = [(v.code, False)]
        while stack:
            c, ready = stack.pop()
            if c in level:
                continue
            fs = deps.get(c, set())
            if ready:
                level[c] = 1 + max((level[f] for f in fs), default=0)
                continue
            stack.append((c, True))
            stack.extend((f, False) for f in fs if f not in level)
    return level


def with_levels(graph: CalculatingGraph) -> CalculatingGraph:
    """The graph with every variable's level recomputed."""
    lv = compute_levels(graph)
    for v in graph.variables:
        v.level = lv[v.code]
    return graph
