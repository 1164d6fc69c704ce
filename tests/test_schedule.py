"""The order of the printed lines (robosym.printing.schedule.line_order): a topological
permutation of the level order, the derivative outputs (and Ag) column by column, FD's H row
by row from the last, each right after its own not yet placed ancestors; other quantities
keep the level order."""

from __future__ import annotations

import random

from robosym.core.graph import Element, levels_of, reachable
from robosym.printing.schedule import line_order


def _graph(seed: int, n: int = 400) -> tuple[dict[int, list[tuple[float, tuple[int, ...]]]],
                                             dict[int, list[int]], list[int]]:
    rng = random.Random(seed)
    deps = {c: rng.sample(range(c), min(c, rng.randint(1, 4))) for c in range(10, n)}
    addends = {c: [(1.0, tuple(fs[:2])), (2.0, tuple(fs[2:]))] for c, fs in deps.items()}
    levels = levels_of(deps, {})
    order = sorted(range(n), key=lambda c: (levels.get(c, 0), c))
    return addends, deps, order


def test_line_order_topological_column_by_column() -> None:
    for seed in range(10):
        addends, deps, order = _graph(seed)
        rng = random.Random(seed)
        codes = rng.sample(range(200, 400), 2 + 3 * 3)
        P = [Element("P", i, 0, 0, codes[i]) for i in range(2)]
        d = [Element("dP_dq", i, j, 0, codes[2 + 3 * i + j]) for i in range(3) for j in range(3)]
        assert line_order(order, P, addends) == order
        out = line_order(order, P + d, addends)
        assert sorted(out) == sorted(order)
        pos = {c: k for k, c in enumerate(out)}
        assert all(pos[f] < pos[c] for c, fs in deps.items() for f in fs)
        roots = [e.code for e in P] + [e.code for e in sorted(d, key=lambda e: (e.j, e.i))]
        _check_depth_first(out, deps, roots)


def _check_depth_first(out: list[int], deps: dict[int, list[int]], roots: list[int]) -> None:
    """Each root right after the codes it reaches that were not placed before it."""
    pos = {c: k for k, c in enumerate(out)}
    seen: set[int] = set()
    start = 0
    for r in roots:
        if r in seen:
            continue
        new = reachable(deps, [r]) - seen
        assert out[pos[r]] == r and set(out[start:pos[r] + 1]) == new
        seen |= new
        start = pos[r] + 1


def test_line_order_forward_dynamics_and_centroidal() -> None:
    """FD's function: H's elements by row max(i, j) from the last, then FD's; Ag column by
    column; H alone keeps the level order."""
    for seed in range(5):
        addends, deps, order = _graph(seed)
        rng = random.Random(seed)
        n = 4
        codes = rng.sample(range(200, 400), 10 + n + 6)
        H = [Element("H", i, j, 0, codes[k]) for k, (i, j) in
             enumerate((i, j) for j in range(n) for i in range(j + 1))]
        FD = [Element("FD", i, 0, i, codes[10 + i]) for i in range(n)]
        assert line_order(order, H, addends) == order
        out = line_order(order, FD + H, addends)
        assert sorted(out) == sorted(order)
        assert all(out.index(f) < out.index(c) for c, fs in deps.items() for f in fs)
        rows = sorted(H, key=lambda e: (-max(e.i, e.j), min(e.i, e.j)))
        _check_depth_first(out, deps, [e.code for e in rows + FD])
        Ag = [Element("Ag", r, c, 0, codes[10 + n + 3 * c + r]) for r in range(3)
              for c in range(2)]
        out = line_order(order, Ag, addends)
        _check_depth_first(out, deps, [e.code for e in sorted(Ag, key=lambda e: (e.j, e.i))])
