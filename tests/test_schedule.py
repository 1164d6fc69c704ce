"""The order of the printed derivatives (robosym.printing.schedule.derivative_order): a
topological permutation of the level order, the derivative outputs column by column, each
right after its own not yet placed ancestors; other quantities keep the level order."""

from __future__ import annotations

import random

from robosym.core.graph import Element, levels_of, reachable
from robosym.printing.schedule import derivative_order


def _graph(seed: int, n: int = 400) -> tuple[dict[int, list[tuple[float, tuple[int, ...]]]],
                                             dict[int, list[int]], list[int]]:
    rng = random.Random(seed)
    deps = {c: rng.sample(range(c), min(c, rng.randint(1, 4))) for c in range(10, n)}
    addends = {c: [(1.0, tuple(fs[:2])), (2.0, tuple(fs[2:]))] for c, fs in deps.items()}
    levels = levels_of(deps, {})
    order = sorted(range(n), key=lambda c: (levels.get(c, 0), c))
    return addends, deps, order


def test_derivative_order_topological_column_by_column() -> None:
    for seed in range(10):
        addends, deps, order = _graph(seed)
        rng = random.Random(seed)
        codes = rng.sample(range(200, 400), 2 + 3 * 3)
        P = [Element("P", i, 0, 0, codes[i]) for i in range(2)]
        d = [Element("dP_dq", i, j, 0, codes[2 + 3 * i + j]) for i in range(3) for j in range(3)]
        assert derivative_order(order, P, addends) == order
        out = derivative_order(order, P + d, addends)
        assert sorted(out) == sorted(order)
        pos = {c: k for k, c in enumerate(out)}
        assert all(pos[f] < pos[c] for c, fs in deps.items() for f in fs)
        roots = [e.code for e in P] + [e.code for e in sorted(d, key=lambda e: (e.j, e.i))]
        seen: set[int] = set()
        start = 0
        for r in roots:  # each root right after the codes it reaches that were not placed
            if r in seen:
                continue
            new = reachable(deps, [r]) - seen
            assert out[pos[r]] == r and set(out[start:pos[r] + 1]) == new
            seen |= new
            start = pos[r] + 1
