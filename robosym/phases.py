"""The state machine of the paper (Fig. 3), in one place.

Calculating graph:  (none) —graph_form→ Starting graph —redundant_operations→ Reduced graph
—graph_choice→ Marked graph —reconnect_ident→ Reconnected graph —connect_prod→ Connected graph
—extraction_of_monomes→ Reduced graph (again) —graph_destruct→ (none).

Analytic expressions: (none) —exp_form→ Starting expressions —trigonometric_ident→ Reduced
expressions —neglect_ident→ Without identities —divide_prod→ Divided products —exp_destruct→
(none), the last triggered by extraction_of_monomes.

A command names the phases it needs (of both objects) and the phases it leaves; the guard
compares before any write and the move is a compare-and-set in the same transaction.
"""

from __future__ import annotations

from dataclasses import dataclass

from robosym.errors import PhaseError

# Phases of the calculating graph (the paper's integer attribute *phase*).
NO_GRAPH = 0
STARTING_GRAPH = 1
REDUCED_GRAPH = 2
MARKED_GRAPH = 3
RECONNECTED_GRAPH = 4
CONNECTED_GRAPH = 5

GRAPH_PHASE_NAMES = {
    NO_GRAPH: "no graph",
    STARTING_GRAPH: "Starting graph",
    REDUCED_GRAPH: "Reduced graph",
    MARKED_GRAPH: "Marked graph",
    RECONNECTED_GRAPH: "Reconnected graph",
    CONNECTED_GRAPH: "Connected graph",
}

# Phases of the analytic expressions.
NO_EXPRESSIONS = 0
STARTING_EXPRESSIONS = 1
REDUCED_EXPRESSIONS = 2
WITHOUT_IDENTITIES = 3
DIVIDED_PRODUCTS = 4

EXPRESSION_PHASE_NAMES = {
    NO_EXPRESSIONS: "no expressions",
    STARTING_EXPRESSIONS: "Starting expressions",
    REDUCED_EXPRESSIONS: "Reduced expressions",
    WITHOUT_IDENTITIES: "Without identities",
    DIVIDED_PRODUCTS: "Divided products",
}


@dataclass(frozen=True)
class Transition:
    """One command's step: from (graph phase, expressions phase) to the phases it leaves."""

    command: str
    method: str
    graph_from: int
    expr_from: int
    graph_to: int
    expr_to: int


# The reduction sequence, in order; `robosym reduce` runs whatever remains of it.
REDUCTION: tuple[Transition, ...] = (
    Transition("redundant", "redundant_operations", STARTING_GRAPH, NO_EXPRESSIONS,
               REDUCED_GRAPH, NO_EXPRESSIONS),
    Transition("choose", "graph_choice", REDUCED_GRAPH, NO_EXPRESSIONS,
               MARKED_GRAPH, NO_EXPRESSIONS),
    Transition("expand", "exp_form", MARKED_GRAPH, NO_EXPRESSIONS,
               MARKED_GRAPH, STARTING_EXPRESSIONS),
    Transition("trig", "trigonometric_ident", MARKED_GRAPH, STARTING_EXPRESSIONS,
               MARKED_GRAPH, REDUCED_EXPRESSIONS),
    Transition("dedupe", "neglect_ident + reconnect_ident", MARKED_GRAPH, REDUCED_EXPRESSIONS,
               RECONNECTED_GRAPH, WITHOUT_IDENTITIES),
    Transition("divide", "divide_prod + connect_prod", RECONNECTED_GRAPH, WITHOUT_IDENTITIES,
               CONNECTED_GRAPH, DIVIDED_PRODUCTS),
    Transition("extract", "extraction_of_monomes + exp_destruct", CONNECTED_GRAPH,
               DIVIDED_PRODUCTS, REDUCED_GRAPH, NO_EXPRESSIONS),
)

FORM = Transition("form", "graph_form", NO_GRAPH, NO_EXPRESSIONS, STARTING_GRAPH, NO_EXPRESSIONS)

TRANSITIONS: dict[str, Transition] = {t.command: t for t in (FORM, *REDUCTION)}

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


def next_command(graph_phase: int, expr_phase: int) -> str:
    """The command a person should run next from this state."""
    if graph_phase == NO_GRAPH:
        return "robosym form MECHANISM"
    for t in REDUCTION:
        if (t.graph_from, t.expr_from) == (graph_phase, expr_phase):
            return f"robosym {t.command}"
    return "robosym eval / robosym print"


def check(command: str, graph_phase: int, expr_phase: int) -> Transition:
    """Return the transition of ``command`` or raise PhaseError naming the current phase and
    the command to run next."""
    t = TRANSITIONS[command]
    if (t.graph_from, t.expr_from) != (graph_phase, expr_phase):
        # A reduced graph may be marked and reduced again; any other mismatch is refused.
        raise PhaseError(
            f"'{command}' needs phase '{describe(t.graph_from, t.expr_from)}', but the model is "
            f"in phase '{describe(graph_phase, expr_phase)}'; "
            f"run '{next_command(graph_phase, expr_phase)}' next"
        )
    return t


def check_read(command: str, graph_phase: int, allowed: frozenset[int] = READ_PHASES) -> None:
    if graph_phase not in allowed:
        names = ", ".join(GRAPH_PHASE_NAMES[p] for p in sorted(allowed))
        raise PhaseError(
            f"'{command}' needs one of the phases {names}, but the model is in phase "
            f"'{describe(graph_phase, 0)}'; run '{next_command(graph_phase, 0)}' next"
        )


def remaining(graph_phase: int, expr_phase: int) -> list[Transition]:
    """The reduction steps `robosym reduce` still has to run from this state.

    From Starting graph: everything.  From Reduced graph: choose and everything after it
    (marking another subgraph and reducing again)."""
    state = (graph_phase, expr_phase)
    for idx, t in enumerate(REDUCTION):
        if (t.graph_from, t.expr_from) == state:
            return list(REDUCTION[idx:])
    return []
