"""graph_choice: mark the subgraph on which the complexity is to be reduced.

Pure part of the pass (no database).  The marked roots are the graph variables of the chosen
model Elements; the marked subgraph is everything they depend on,

    dependencies(R) = R ∪ { x : x is a factor of an addend of some y ∈ dependencies(R) },

computed here by a depth-first walk (the database version is a recursive CTE with UNION).

Element names are written 1-based as people write them:

    H[i,j]  (H[j,i] is the same element)      C[i][j][k] or C[i,j,k]  (C[i][k][j] is the same)
    G[i] (also hG[i])     B[i,l]     P[i]

An element that is identically zero has no graph variable and marks nothing.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from robosym.errors import InputError
from robosym.graph import QUANTITIES, CalculatingGraph, reachable

ARITY = {"H": 2, "C": 3, "G": 1, "B": 2, "P": 1}

_NAME = re.compile(r"^\s*(hG|[HCGBP])\s*((?:\[[^\[\]]*\]\s*)+)$")
_INDEX = re.compile(r"^\s*(\d+)\s*$")


def dependencies(g: CalculatingGraph, roots: Iterable[int]) -> set[int]:
    """Codes of the roots and of every variable they depend on."""
    return reachable(g, roots)


def parse_element(name: str, n: int) -> tuple[str, int, int, int]:
    """'H[2,1]' -> ('H', 0, 1, 0): quantity and canonical 0-based (i, j, k) of an Element.

    Raises InputError for an unknown quantity, a wrong number of indices or an index out of
    range (1..n; the closure index of B only has to be >= 1).
    """
    m = _NAME.match(name)
    if m is None:
        raise InputError(f"bad element name {name!r}: expected e.g. H[1,2], C[1][2][3], G[2], "
                         f"B[1,2] or P[3]")
    quantity = "G" if m.group(1) == "hG" else m.group(1)
    parts = [p for bracket in re.findall(r"\[([^\[\]]*)\]", m.group(2))
             for p in bracket.split(",")]
    indices: list[int] = []
    for p in parts:
        im = _INDEX.match(p)
        if im is None:
            raise InputError(f"bad element name {name!r}: index {p.strip()!r} is not a "
                             f"positive integer")
        indices.append(int(im.group(1)))
    if len(indices) != ARITY[quantity]:
        raise InputError(f"bad element name {name!r}: {quantity} takes {ARITY[quantity]} "
                         f"ind{'ex' if ARITY[quantity] == 1 else 'ices'}")
    for pos, x in enumerate(indices):
        upper = None if (quantity == "B" and pos == 1) else n
        if x < 1 or (upper is not None and x > upper):
            raise InputError(f"bad element name {name!r}: index {x} is out of range "
                             f"1..{upper if upper is not None else ''}")
    zero = [x - 1 for x in indices] + [0] * (3 - len(indices))
    i, j, k = zero
    if quantity == "H" and i > j:
        i, j = j, i
    if quantity == "C" and j > k:
        j, k = k, j
    return quantity, i, j, k


def select_roots(g: CalculatingGraph, quantities: set[str] | None, elements: list[str] | None,
                 n: int) -> set[int]:
    """Graph codes of the chosen Elements: all Elements of ``quantities`` plus the named
    ``elements``; with neither given, every Element of the model."""
    if quantities is None and elements is None:
        return {e.code for e in g.elements}
    roots: set[int] = set()
    if quantities:
        bad = sorted(q for q in quantities if q not in QUANTITIES)
        if bad:
            raise InputError(f"unknown quantity {', '.join(bad)}: expected one of "
                             f"{', '.join(QUANTITIES)}")
        roots.update(e.code for e in g.elements if e.quantity in quantities)
    if elements:
        index = {(e.quantity, e.i, e.j, e.k): e.code for e in g.elements}
        for name in elements:
            key = parse_element(name, n)
            if key in index:
                roots.add(index[key])
    return roots
