"""The order of the printed lines of the derivatives: depth first, column by column.

Pure module.  The printer walks a quantity's variables in level order
(:func:`robosym.core.graph.compute_levels`).  For the derivatives that order computes one
level of every column before the next level of any, so thousands of values are alive at
once and the compiled code spills them; :func:`derivative_order` instead places each
output's not yet placed ancestors just before it (depth first,
:func:`robosym.core.graph.topological_order`), the derivative outputs column by column (the
forward-mode derivative of column j is one chain of variables), which keeps few values
alive (gcc -O3: half the stack operands on random7, panda): the printed C of dP_dq,
dP_dqd of panda, arm7, a random 7-DOF arm runs in 0.8–0.9× the time of level order
(benchmarks/bench_derivatives.py).  Other quantities keep level order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from robosym.core import quantities as qty
from robosym.core.graph import Element, topological_order

#: the quantities whose printed lines are ordered column by column, depth first
COLUMNS = ("dP_dq", "dP_dqd", "dFD_dq", "dFD_dqd")


def derivative_order(order: Sequence[int], elements: Sequence[Element],
                     addends: Mapping[int, Sequence[tuple[float, tuple[int, ...]]]]
                     ) -> list[int]:
    """``order`` (the level order of the printed codes) unchanged when ``elements`` hold no
    quantity of :data:`COLUMNS`; else depth first from the other elements' codes, then
    the derivative elements' column by column (quantity, column j, row i), then the codes
    no element reaches; ``addends[c]``: c's (coefficient, factors)."""
    cols = sorted((e for e in elements if e.quantity in COLUMNS),
                  key=lambda e: (qty.order_key(e.quantity), e.j, e.i, e.k))
    if not cols:
        return list(order)
    live = set(order)
    deps = {c: [f for _, fs in a for f in fs if f in live] for c, a in addends.items()}
    roots = [e.code for e in elements if e.quantity not in COLUMNS]
    return topological_order(deps, [*roots, *(e.code for e in cols), *order])
