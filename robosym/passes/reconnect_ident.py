"""reconnect_ident: reconnect the calculating graph after neglect_ident.

Pure pass (no database).  neglect_ident erased every expression E identical to a kept one F
up to a constant factor, E = f·F.  In the graph the erased expression's node is disconnected
from its factors and connected to the kept one's node:

    node(E) := f · node(F)        (one addend with one factor)

so whatever used E now uses F through it, and the nodes E depended on become unreachable
(the next redundant_operations drops them).
"""

from __future__ import annotations

from collections.abc import Mapping

from robosym.core.analytic import AnalyticExpressions
from robosym.core.graph import Addend


def reconnect(a: AnalyticExpressions,
              erased: Mapping[int, tuple[int, float]]) -> dict[int, list[Addend]]:
    """The new definitions of the erased expressions' graph nodes.

    ``erased``: {erased main code: (kept main code, factor)} as neglect_ident returns it.
    Returns {graph code: [Addend]} for every erased expression that has a graph node."""
    rewired: dict[int, list[Addend]] = {}
    for gone, (kept, factor) in erased.items():
        ge, gk = a.variables[gone].graph_code, a.variables[kept].graph_code
        if ge is None or gk is None:
            continue
        rewired[ge] = [Addend(ge, factor, (gk,))]
    return rewired
