"""robosym.core.graph.reachable: the one reachability walk, against a brute-force closure."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.graph import Addend, CalculatingGraph, reachable, reachable_order

# code -> the codes it uses (self-loops and cycles allowed: the walk must not care).
deps_strategy = st.dictionaries(st.integers(0, 30), st.lists(st.integers(0, 40), max_size=5),
                                max_size=30)


def brute_force(deps: dict[int, list[int]], roots: list[int]) -> set[int]:
    closure = set(roots)
    while True:
        bigger = closure | {f for c in closure for f in deps.get(c, ())}
        if bigger == closure:
            return closure
        closure = bigger


@settings(max_examples=200, deadline=None)
@given(deps_strategy, st.lists(st.integers(0, 40), max_size=6))
def test_reachable_is_the_transitive_closure(deps: dict[int, list[int]], roots: list[int]) -> None:
    got = reachable(deps, roots)
    assert got == brute_force(deps, roots)
    order = reachable_order(deps, roots)
    assert len(order) == len(set(order)) and set(order) == got


@settings(max_examples=100, deadline=None)
@given(deps_strategy, st.lists(st.integers(0, 40), max_size=6))
def test_reachable_through_a_graphs_addends(deps: dict[int, list[int]], roots: list[int]) -> None:
    graph = CalculatingGraph(addends=[Addend(c, 1.0, tuple(fs)) for c, fs in deps.items()])
    assert reachable(graph, roots) == brute_force(deps, roots)


def test_reachable_deep_chain_is_iterative() -> None:
    deps = {i: [i + 1] for i in range(100_000)}
    assert len(reachable(deps, [0])) == 100_001
