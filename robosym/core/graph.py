"""The calculating graph in memory: variables, addends with degree-one factors, model elements.

Pure module.  :mod:`robosym.formation.newton_euler` produces a :class:`CalculatingGraph`;
:mod:`robosym.db.store` writes it into the tables in bulk and reads it back; the evaluator and the
passes work on the same shape.  Every expression has the form of Eq. 2 of the paper,

    Y = Σᵢ kᵢ · Πⱼ xⱼ        (degree one: a repeated factor is a repeated entry),

stored as :class:`Addend` rows whose ``code`` is the left-hand-side variable.

Variable types (the paper's attribute *type*): 0 constant, 1 mechanism parameter,
2 generalized-coordinate quantity (sin qᵢ, cos qᵢ, qᵢ of a prismatic joint, q̇ᵢ, q̈ᵢ, σₗ, τᵢ),
3 computed by an expression.  Level: 0 for types 0–2, else 1 + the highest level of its
factors.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Literal


class VariableType(IntEnum):
    """The paper's attribute *type* of a graph variable (stored as its integer)."""

    CONSTANT = 0     # a number
    PARAMETER = 1    # a mechanism parameter (nominal value in ``value``)
    COORDINATE = 2   # a generalized-coordinate quantity fed from the state (``input_kind``)
    COMPUTED = 3     # computed by an expression


# The module-level names of the variable types (equal to the stored integers 0..3).
CONSTANT = VariableType.CONSTANT
PARAMETER = VariableType.PARAMETER
COORDINATE = VariableType.COORDINATE
COMPUTED = VariableType.COMPUTED

# What feeds a type-2 variable from the state: (input_kind, 0-based index).  "msin"/"mcos"
# (mimic joints, robosym.formation.mimic) are sin(k·q[index]), cos(k·q[index]) with k = ``value``;
# "sgn" is sign(q̇[index]) of the Coulomb friction (robosym.formation.friction), sign(0) = 0.
# "tau" (the joint torques) feeds the forward dynamics (robosym.formation.forward_dynamics).
InputKind = Literal["sin", "cos", "q", "qd", "qdd", "sigma", "msin", "mcos", "sgn", "tau"]

# A quantity's name as the one table robosym.core.quantities declares them: H, C, G, B, P, Cm,
# T:<link>, J:<link> (the frame names are the mechanism's, so the type is open).
Quantity = str


@dataclass
class Variable:
    """One graph variable.  ``value``: the constant (type 0), the nominal value (type 1), or
    the multiplier k of a mimic input (type 2, kinds msin/mcos)."""

    code: int
    name: str
    type: VariableType
    level: int = 0
    value: float | None = None
    input_kind: InputKind | None = None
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

    quantity: Quantity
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


def reachable_order(deps: Mapping[int, Iterable[int]] | CalculatingGraph, roots: Iterable[int]
                    ) -> list[int]:
    """Every code reachable from ``roots`` (the roots included) through ``deps`` (code ->
    codes it uses; codes that are not keys are leaves), or through the factors of a
    :class:`CalculatingGraph`'s addends, each once, in the order a depth-first walk with an
    explicit stack first meets them (iterative: the graphs are hundreds of levels deep)."""
    if isinstance(deps, CalculatingGraph):
        uses: dict[int, list[int]] = {}
        for a in deps.addends:
            if a.factors:
                uses.setdefault(a.code, []).extend(a.factors)
        deps = uses
    order: list[int] = []
    seen: set[int] = set()
    stack = list(roots)
    while stack:
        c = stack.pop()
        if c in seen:
            continue
        seen.add(c)
        order.append(c)
        stack.extend(f for f in deps.get(c, ()) if f not in seen)
    return order


def reachable(deps: Mapping[int, Iterable[int]] | CalculatingGraph, roots: Iterable[int]
              ) -> set[int]:
    """The set of :func:`reachable_order`: ``roots`` and everything they use, transitively."""
    return set(reachable_order(deps, roots))


def topological_order(deps: Mapping[int, Iterable[int]], roots: Iterable[int] | None = None,
                      *, leaves: bool = True) -> list[int]:
    """Codes reachable from ``roots`` (default: every key of ``deps``) through ``deps``
    (code -> codes it uses), each after every code it uses.  ``leaves=False`` leaves out the
    codes that are not keys of ``deps`` (the inputs).  Iterative depth-first search: the
    graphs are hundreds of levels deep."""
    order: list[int] = []
    done: set[int] = set()
    for start in (deps if roots is None else roots):
        if start in done:
            continue
        done.add(start)
        stack = [(start, iter(deps.get(start, ())))]
        while stack:
            code, it = stack[-1]
            for f in it:
                if f not in done and (leaves or f in deps):
                    done.add(f)
                    stack.append((f, iter(deps.get(f, ()))))
                    break
            else:
                stack.pop()
                order.append(code)
    return order


def levels_of(deps: Mapping[int, Iterable[int]], known: Mapping[int, int]) -> dict[int, int]:
    """Level of every key of ``deps``: 1 + the highest level among the codes it uses; codes
    that are not keys take their level from ``known`` (0 if absent: inputs).  A cycle raises
    ValueError (a calculating graph never has one)."""
    level: dict[int, int] = {}
    open_: set[int] = set()
    for root in deps:
        if root in level:
            continue
        stack: list[tuple[int, bool]] = [(root, False)]
        while stack:
            c, ready = stack.pop()
            if c in level:
                continue
            if ready:
                open_.discard(c)
                level[c] = 1 + max(
                    (level[f] if f in deps else known.get(f, 0) for f in deps[c]), default=0
                )
                continue
            if c in open_:
                raise ValueError(f"the expressions are cyclic at graph code {c}")
            open_.add(c)
            stack.append((c, True))
            stack.extend((f, False) for f in deps[c] if f in deps and f not in level)
    return level


def compute_levels(graph: CalculatingGraph) -> dict[int, int]:
    """Level of every variable: 0 for types 0–2, 1 + max level of the factors for type 3
    (an expression without factors, a constant, is level 1)."""
    deps: dict[int, set[int]] = {v.code: set() for v in graph.variables if v.type == COMPUTED}
    for a in graph.addends:
        if a.code in deps:
            deps[a.code].update(a.factors)
    level = {v.code: 0 for v in graph.variables if v.type != COMPUTED}
    level.update(levels_of(deps, level))
    return level


def with_levels(graph: CalculatingGraph) -> CalculatingGraph:
    """The graph with every variable's level recomputed."""
    lv = compute_levels(graph)
    for v in graph.variables:
        v.level = lv[v.code]
    return graph
