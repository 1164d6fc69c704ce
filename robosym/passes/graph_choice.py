"""graph_choice: mark the subgraph on which the complexity is to be reduced.

Pure part of the pass (no database).  The marked roots are the graph variables of the chosen
model Elements; the marked subgraph is everything they depend on,

    dependencies(R) = R ∪ { x : x is a factor of an addend of some y ∈ dependencies(R) },

computed here by a depth-first walk (the database version is a recursive CTE with UNION).

Element names are written 1-based as people write them:

    H[i,j]  (H[j,i] is the same element)      C[i][j][k] or C[i,j,k]  (C[i][k][j] is the same)
    G[i] (also hG[i])     B[i,l]     P[i]     Cm[i,j]     T:<link>[r,c]     J:<link>[r,j]

(the table of quantities is :mod:`robosym.core.quantities`; ``<link>`` may be the body's 1-based
number).
An element that is identically zero has no graph variable and marks nothing.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

from robosym.core import quantities as Q
from robosym.core.graph import CalculatingGraph, reachable
from robosym.errors import InputError

ARITY = {kind: s.ndim for kind, s in Q.SPECS.items()}

# An element's name, from the table of quantities: a kind (longest first, so FDsigma is not
# read as FD), hG for G, or KIND:<link> of a frame kind; then its [indices].
_KINDS = sorted((k for k, s in Q.SPECS.items() if not s.per_frame), key=len, reverse=True)
_FRAME_KINDS = [k for k, s in Q.SPECS.items() if s.per_frame]
_NAME = re.compile(r"^\s*(hG|" + "|".join(map(re.escape, _KINDS)) + r"|(?:"
                   + "|".join(map(re.escape, _FRAME_KINDS)) + r"):[^\[\]]+?)\s*"
                   r"((?:\[[^\[\]]*\]\s*)+)$")
_INDEX = re.compile(r"^\s*(\d+)\s*$")


def dependencies(g: CalculatingGraph, roots: Iterable[int]) -> set[int]:
    """Codes of the roots and of every variable they depend on."""
    return reachable(g, roots)


def parse_element(name: str, n: int, frames: Mapping[str, int] | None = None
                  ) -> tuple[str, int, int, int]:
    """'H[2,1]' -> ('H', 0, 1, 0): quantity and canonical 0-based (i, j, k) of an Element.

    ``frames`` (link name -> 0-based body index, :func:`robosym.core.quantities.frames_of`) is
    needed for T:<link>[r,c] and J:<link>[r,j]; their k is the body index.  Raises
    InputError for an unknown quantity, a wrong number of indices or an index out of
    range (1..n; the closure index of B only has to be >= 1; T: 1..3, 1..4; J: 1..6, 1..n).
    """
    m = _NAME.match(name)
    if m is None:
        raise InputError(f"bad element name {name!r}: expected e.g. H[1,2], C[1][2][3], G[2], "
                         f"B[1,2] or P[3]")
    quantity = "G" if m.group(1) == "hG" else m.group(1)
    body = 0
    if ":" in quantity:
        frames = frames or {}
        quantity = Q.resolve(quantity, frames)
        body = frames[Q.link_of(quantity)]  # type: ignore[index]
    kind = Q.kind_of(quantity)
    bounds = {"T": (3, 4), "J": (6, n), "Y": (n, 14 * n)}.get(kind)
    parts = [p for bracket in re.findall(r"\[([^\[\]]*)\]", m.group(2))
             for p in bracket.split(",")]
    indices: list[int] = []
    for p in parts:
        im = _INDEX.match(p)
        if im is None:
            raise InputError(f"bad element name {name!r}: index {p.strip()!r} is not a "
                             f"positive integer")
        indices.append(int(im.group(1)))
    if len(indices) != ARITY[kind]:
        raise InputError(f"bad element name {name!r}: {quantity} takes {ARITY[kind]} "
                         f"ind{'ex' if ARITY[kind] == 1 else 'ices'}")
    for pos, x in enumerate(indices):
        upper = None if (quantity == "B" and pos == 1) else n
        if bounds is not None:
            upper = bounds[pos]
        if x < 1 or (upper is not None and x > upper):
            raise InputError(f"bad element name {name!r}: index {x} is out of range "
                             f"1..{upper if upper is not None else ''}")
    zero = [x - 1 for x in indices] + [body] * (3 - len(indices))
    return (quantity, *Q.canonical(quantity, *zero))


def select_roots(g: CalculatingGraph, quantities: set[str] | None, elements: list[str] | None,
                 n: int) -> set[int]:
    """Graph codes of the chosen Elements: all Elements of ``quantities`` plus the named
    ``elements``; with neither given, every Element of the model."""
    if quantities is None and elements is None:
        return {e.code for e in g.elements}
    roots: set[int] = set()
    frames = Q.frames_of((e.quantity, e.k) for e in g.elements)
    if quantities:  # a frame may be named by the link's number: J:3
        quantities = {Q.resolve(q, frames) if ":" in q else q for q in quantities}
        bad = sorted(q for q in quantities if not Q.is_quantity(q))
        if bad:
            kinds = [k if not Q.SPECS[k].per_frame else f"{k}:<link>" for k in Q.ORDER]
            raise InputError(f"unknown quantity {', '.join(bad)}: expected one of "
                             f"{', '.join(kinds)}")
        stored = {e.quantity for e in g.elements}
        missing = sorted((q for q in quantities if q not in stored), key=Q.order_key)
        if missing:
            raise InputError(f"the model has no {', '.join(missing)} to reduce "
                             f"({Q.how_to_form(missing[0])})")
        roots.update(e.code for e in g.elements if e.quantity in quantities)
    if elements:
        index = {(e.quantity, e.i, e.j, e.k): e.code for e in g.elements}
        for name in elements:
            key = parse_element(name, n, frames)
            if key in index:
                roots.add(index[key])
    return roots
