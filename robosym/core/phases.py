"""The state machine of the paper (Fig. 3), in one place.

Calculating graph:  (none) —graph_form→ Starting graph —redundant_operations→ Reduced graph
—graph_choice→ Marked graph —reconnect_ident→ Reconnected graph —connect_prod→ Connected graph
—extraction_of_monomes→ Reduced graph (again) —graph_destruct→ (none).

Analytic expressions: (none) —exp_form→ Starting expressions —trigonometric_ident→ Reduced
expressions —neglect_ident→ Without identities —divide_prod→ Divided products —exp_destruct→
(none), the last triggered by extraction_of_monomes.

This module is pure: the phases, their names and the arrows.  Each reduction step names the
arrow it follows in the one registry, :data:`robosym.app.steps.STEPS`; the guard there compares
before any write and the move is a compare-and-set in the same transaction.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class GraphPhase(IntEnum):
    """Phases of the calculating graph (the paper's integer attribute *phase*)."""

    NO_GRAPH = 0
    STARTING_GRAPH = 1
    REDUCED_GRAPH = 2
    MARKED_GRAPH = 3
    RECONNECTED_GRAPH = 4
    CONNECTED_GRAPH = 5


class ExpressionPhase(IntEnum):
    """Phases of the analytic expressions."""

    NO_EXPRESSIONS = 0
    STARTING_EXPRESSIONS = 1
    REDUCED_EXPRESSIONS = 2
    WITHOUT_IDENTITIES = 3
    DIVIDED_PRODUCTS = 4


# The module-level names of the phases (equal to the stored integers).
NO_GRAPH = GraphPhase.NO_GRAPH
STARTING_GRAPH = GraphPhase.STARTING_GRAPH
REDUCED_GRAPH = GraphPhase.REDUCED_GRAPH
MARKED_GRAPH = GraphPhase.MARKED_GRAPH
RECONNECTED_GRAPH = GraphPhase.RECONNECTED_GRAPH
CONNECTED_GRAPH = GraphPhase.CONNECTED_GRAPH

NO_EXPRESSIONS = ExpressionPhase.NO_EXPRESSIONS
STARTING_EXPRESSIONS = ExpressionPhase.STARTING_EXPRESSIONS
REDUCED_EXPRESSIONS = ExpressionPhase.REDUCED_EXPRESSIONS
WITHOUT_IDENTITIES = ExpressionPhase.WITHOUT_IDENTITIES
DIVIDED_PRODUCTS = ExpressionPhase.DIVIDED_PRODUCTS

GRAPH_PHASE_NAMES: dict[int, str] = {
    NO_GRAPH: "no graph",
    STARTING_GRAPH: "Starting graph",
    REDUCED_GRAPH: "Reduced graph",
    MARKED_GRAPH: "Marked graph",
    RECONNECTED_GRAPH: "Reconnected graph",
    CONNECTED_GRAPH: "Connected graph",
}

EXPRESSION_PHASE_NAMES: dict[int, str] = {
    NO_EXPRESSIONS: "no expressions",
    STARTING_EXPRESSIONS: "Starting expressions",
    REDUCED_EXPRESSIONS: "Reduced expressions",
    WITHOUT_IDENTITIES: "Without identities",
    DIVIDED_PRODUCTS: "Divided products",
}


@dataclass(frozen=True)
class Transition:
    """One arrow of the state diagram: from (graph phase, expressions phase) to the phases
    it leaves.  The steps that follow these arrows are declared in :mod:`robosym.app.steps`."""

    graph_from: GraphPhase
    expr_from: ExpressionPhase
    graph_to: GraphPhase
    expr_to: ExpressionPhase

    @property
    def source(self) -> tuple[int, int]:
        return (self.graph_from, self.expr_from)

    @property
    def target(self) -> tuple[int, int]:
        return (self.graph_to, self.expr_to)


# graph_form and graph_destruct, the two arrows that are not reduction steps.
FORM = Transition(NO_GRAPH, NO_EXPRESSIONS, STARTING_GRAPH, NO_EXPRESSIONS)

# Commands that read the model: any phase with a graph (every pass preserves its values).
READ_PHASES = frozenset(GRAPH_PHASE_NAMES) - {NO_GRAPH}
# model_print prints a finished graph only.
PRINT_PHASES = frozenset({STARTING_GRAPH, REDUCED_GRAPH})


def describe(graph_phase: int, expr_phase: int) -> str:
    """Human-readable pair of phases, e.g. 'Marked graph / Starting expressions'."""
    g = GRAPH_PHASE_NAMES.get(graph_phase, f"unknown phase {graph_phase}")
    if expr_phase == NO_EXPRESSIONS:
        return g
    return f"{g} / {EXPRESSION_PHASE_NAMES.get(expr_phase, f'unknown phase {expr_phase}')}"
