"""The analytic expressions in memory: fully developed polynomials of the marked quantities.

Pure module, the in-memory twin of the tables ``analytic_expressions``, ``analytic_variable``
(kind 'main' or 'elementary'), ``analytic_addend`` and ``factor`` (with its *degree*).

A *main analytic variable* is the left-hand side of an expression; it stands for graph
variable ``graph_code`` (a marked top variable, or after divide_prod a new product
sub-expression with ``graph_code`` None until connect_prod gives it a node).  An *elementary
variable* is a basic robotic quantity (S2, C3, qd1, a parameter) or, when the expansion
budget was exceeded, an opaque graph variable that keeps its graph definition; it always
has a ``graph_code``.

An expression is ``{monomial: coefficient}`` where a monomial is a sorted tuple of
``(variable code, degree)`` pairs with degree >= 1; the factors are elementary variables or,
after divide_prod, other main variables.  The empty monomial ``()`` is the constant term.
"""

from __future__ import annotations

from dataclasses import dataclass, field

AnalyticMonomial = tuple[tuple[int, int], ...]
Expression = dict[AnalyticMonomial, float]

MAIN, ELEMENTARY = "main", "elementary"


@dataclass
class AnalyticVariable:
    code: int
    kind: str  # MAIN or ELEMENTARY
    name: str
    graph_code: int | None = None


@dataclass
class AnalyticExpressions:
    variables: dict[int, AnalyticVariable] = field(default_factory=dict)
    expressions: dict[int, Expression] = field(default_factory=dict)  # main code -> poly

    def next_code(self) -> int:
        return max(self.variables, default=0) + 1
