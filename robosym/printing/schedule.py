"""The order of the printed lines: depth first (the derivatives column by column), not level
order.

Pure module.  The printer walks a quantity's variables in level order
(:func:`robosym.core.graph.compute_levels`).  For the derivatives that order computes one
level of every column before the next level of any, so thousands of values are alive at
once and the compiled code spills them; :func:`line_order` instead places each output's not
yet placed ancestors just before it (depth first, :func:`robosym.core.graph.topological_order`),
the derivative outputs column by column (the forward-mode derivative of column j is one
chain of variables), which keeps few values alive (gcc -O3: half the stack operands on
random7, panda): the printed C of dP_dq, dP_dqd of panda, arm7, a random 7-DOF arm runs in
0.8–0.9× the time of level order (benchmarks/bench_derivatives.py).  The same for the
forward dynamics (H's rows from the last, the order its LTDL factorization reads them, then
the right-hand side) and the centroidal quantities (Ag, Jcom column by column): FD and Ag of
talos_reduced in 0.9× the time of level order, Ag of solo12 and ANYmal C in 0.85×, FD of
those 0.9–1.0× (benchmarks/bench_floating.py).  A function with none of these quantities
keeps level order (with one: its other quantities are depth first too).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from robosym.core import quantities as qty
from robosym.core.graph import Element, topological_order

#: the quantities whose printed lines are ordered column by column, depth first
COLUMNS = ("dP_dq", "dP_dqd", "dFD_dq", "dFD_dqd", "Ag", "Jcom")
#: the other quantities whose functions are printed depth first (FD: with H, row by row
#: from the last)
DEPTH_FIRST = ("FD", "com")


def line_order(order: Sequence[int], elements: Sequence[Element],
               addends: Mapping[int, Sequence[tuple[float, tuple[int, ...]]]]) -> list[int]:
    """``order`` (the level order of the printed codes) unchanged when ``elements`` hold no
    quantity of :data:`COLUMNS` or :data:`DEPTH_FIRST`; else depth first from the other
    elements' codes (with FD: H's by row max(i, j) from the last), then the elements of
    :data:`COLUMNS` column by column (quantity, column j, row i), then the codes no element
    reaches; ``addends[c]``: c's (coefficient, factors)."""
    if not any(e.quantity in COLUMNS or e.quantity in DEPTH_FIRST for e in elements):
        return list(order)
    fd = any(e.quantity == "FD" for e in elements)

    def key(e: Element) -> tuple[tuple[int, str], int, int, int]:
        if e.quantity in COLUMNS:
            return qty.order_key(e.quantity), e.j, e.i, e.k
        if fd and e.quantity == "H":
            return qty.order_key(e.quantity), -max(e.i, e.j), min(e.i, e.j), e.k
        return qty.order_key(e.quantity), e.i, e.j, e.k

    first = sorted((e for e in elements if e.quantity not in COLUMNS), key=key)
    cols = sorted((e for e in elements if e.quantity in COLUMNS), key=key)
    live = set(order)
    deps = {c: [f for _, fs in a for f in fs if f in live] for c, a in addends.items()}
    return topological_order(deps, [*(e.code for e in first), *(e.code for e in cols), *order])
