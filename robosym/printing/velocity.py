"""The velocity torques V = q̇ᵀCq̇ as a printed quantity, derived from the calculating graph.

Pure module.  V is never stored (:mod:`robosym.core.quantities`: no elements); evaluation
computes it from the evaluated C (:func:`robosym.evaluation.evaluate.with_derived`), and the
printers print it from variables this module adds to the graph in memory.  V is Pinocchio's
``nonLinearEffects(q, q̇) − computeGeneralizedGravity(q)``: the Coriolis and centrifugal
torques, without gravity and without the joint friction F.  Three ways to form it from what
the graph holds; :func:`with_velocity_torques` takes the one that adds the fewest operations
to what is printed beside it (the operation count of :mod:`robosym.core.opcount`):

* ``P``: Vᵢ = Pᵢ|₍q̈ = 0, σ = 0₎ − Gᵢ − Fᵢ.  Every variable of P that depends on q̈ or σ is
  copied with those inputs set to 0 (addends with a zero factor dropped, variables that
  become 0 dropped with them, a copy that is one other variable replaced by it); the rest
  of P's graph is shared.  With P's recursive form this is the recursive Newton–Euler
  algorithm at q̈ = 0, O(n).  Where Pᵢ's own addends hold Fᵢ (Pᵢ = A + Fᵢ, as formed),
  Vᵢ = A|₍q̈ = 0, σ = 0₎ − Gᵢ: F is then neither computed nor subtracted.
* ``C``: Vᵢ = Σⱼ≤ₖ cⱼₖ Cᵢⱼₖ wⱼₖ with wⱼⱼ = q̇ⱼ², wⱼₖ = 2 q̇ⱼq̇ₖ (j < k) shared by every i.
* ``Cm`` (a model formed with the Coriolis matrix): Vᵢ = Σⱼ Cmᵢⱼ q̇ⱼ (Cm q̇ = q̇ᵀCq̇).

The added variables get codes above the graph's; their names end in ``~V`` and they are not
in the database.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from robosym.core.graph import (
    COMPUTED,
    COORDINATE,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
    compute_levels,
    reachable,
)
from robosym.core.opcount import OpCount, graph_cost

WAYS = {"P": "P at qdd = 0 and sigma = 0 minus G (and F)",
        "C": "sum over j <= k of C[i][j][k] qd_j qd_k (x2 for j < k)",
        "Cm": "Cm qd"}


@dataclass
class Derived:
    """The graph with V's elements and the variables they need; ``way`` is the construction
    taken (a key of :data:`WAYS`); ``codes`` the variables added (not in the database)."""

    graph: CalculatingGraph
    way: str
    codes: set[int]
    cost: OpCount


def derivable(elements: Iterable[Element]) -> bool:
    """V can be printed from these elements (P, or C, or Cm)."""
    return bool({e.quantity for e in elements} & {"P", "C", "Cm"})


class _Builder:
    """New variables and addends on top of a graph."""

    def __init__(self, graph: CalculatingGraph) -> None:
        self.graph = graph
        self.next = max((v.code for v in graph.variables), default=0) + 1
        self.variables: list[Variable] = []
        self.addends: list[Addend] = []
        self.inputs: dict[tuple[str | None, int | None], int] = {
            (v.input_kind, v.input_index): v.code for v in graph.variables
            if v.type == COORDINATE}

    def computed(self, name: str, terms: Sequence[tuple[float, tuple[int, ...]]]) -> int:
        code = self.next
        self.next += 1
        self.variables.append(Variable(code, f"{name}~V", COMPUTED))
        self.addends += [Addend(code, k, fs) for k, fs in terms]
        return code

    def qd(self, j: int) -> int:
        """The input q̇ⱼ (created if the reduced graph dropped it)."""
        key = ("qd", j)
        if key not in self.inputs:
            code = self.next
            self.next += 1
            self.variables.append(Variable(code, f"qd{j + 1}", COORDINATE, input_kind="qd",
                                           input_index=j))
            self.inputs[key] = code
        return self.inputs[key]

    def result(self, n: int, V: dict[int, int], way: str,
               others: Sequence[int]) -> Derived:
        elements = [Element("V", i, 0, 0, V[i]) for i in range(n) if i in V]
        g = CalculatingGraph(self.graph.variables + self.variables,
                             self.graph.addends + self.addends,
                             self.graph.elements + elements)
        cost = graph_cost(g, [*others, *(e.code for e in elements)])
        return Derived(g, way, {v.code for v in self.variables}, cost)


def from_P(graph: CalculatingGraph, n: int, others: Sequence[int]) -> Derived | None:
    """Vᵢ = Pᵢ(q̈ = 0, σ = 0) − Gᵢ − Fᵢ (None without P)."""
    P = {e.i: e.code for e in graph.elements if e.quantity == "P"}
    if not P:
        return None
    b = _Builder(graph)
    by_code = graph.by_code()
    terms: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
    for a in graph.addends:
        terms.setdefault(a.code, []).append((a.value, a.factors))
    # None: the variable is 0 at q̈ = 0, σ = 0; otherwise the code that stands for it there
    at_rest: dict[int, int | None] = {c: None for c, v in by_code.items()
                                      if v.type == COORDINATE and v.input_kind in
                                      ("qdd", "sigma")}
    levels = compute_levels(graph)
    for c in sorted(reachable(graph, P.values()), key=lambda c: (levels.get(c, 0), c)):
        if c in at_rest or by_code[c].type != COMPUTED:
            continue
        kept: list[tuple[float, tuple[int, ...]]] = []
        changed = False
        for k, fs in terms.get(c, ()):
            mapped = [at_rest.get(f, f) for f in fs]
            if any(f is None for f in mapped):
                changed = True
                continue
            if mapped != list(fs):
                changed = True
            kept.append((k, tuple(f for f in mapped if f is not None)))
        if not changed:
            continue
        if not kept:
            at_rest[c] = None
        elif len(kept) == 1 and kept[0][0] == 1.0 and len(kept[0][1]) == 1:
            at_rest[c] = kept[0][1][0]
        else:
            at_rest[c] = b.computed(by_code[c].name, kept)
    G = {e.i: e.code for e in graph.elements if e.quantity == "G"}
    F = {e.i: e.code for e in graph.elements if e.quantity == "F"}
    V: dict[int, int] = {}
    for i in range(n):
        parts: list[tuple[float, tuple[int, ...]]]
        own = terms.get(P[i], []) if i in P else []
        if i in F and (1.0, (F[i],)) in own:
            # Pᵢ = A + Fᵢ, addend by addend (as formed: friction.p_terms): Vᵢ = A(q̈ = 0,
            # σ = 0) − Gᵢ from A's addends, so Fᵢ is neither computed nor subtracted
            rest = list(own)
            rest.remove((1.0, (F[i],)))
            parts = []
            for k, fs in rest:
                mapped = [at_rest.get(f, f) for f in fs]
                if all(f is not None for f in mapped):
                    parts.append((k, tuple(f for f in mapped if f is not None)))
            parts += [(-1.0, (G[i],))] if i in G else []
        else:
            p = at_rest.get(P[i], P[i]) if i in P else None
            parts = [(1.0, (p,))] if p is not None else []
            parts += [(-1.0, (G[i],))] if i in G else []
            parts += [(-1.0, (F[i],))] if i in F else []
        if parts:
            V[i] = b.computed(f"V{i + 1}", parts)
    return b.result(n, V, "P", others)


def from_C(graph: CalculatingGraph, n: int, others: Sequence[int]) -> Derived | None:
    """Vᵢ = Σⱼ≤ₖ Cᵢⱼₖ wⱼₖ, wⱼₖ = (2 −δⱼₖ) q̇ⱼq̇ₖ (None without C)."""
    C = [e for e in graph.elements if e.quantity == "C"]
    if not C:
        return None
    b = _Builder(graph)
    w: dict[tuple[int, int], int] = {}
    rows: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
    for e in sorted(C, key=lambda e: (e.i, e.j, e.k)):
        j, k = min(e.j, e.k), max(e.j, e.k)
        if (j, k) not in w:
            w[(j, k)] = b.computed(f"qd{j + 1}qd{k + 1}",
                                   [(1.0 if j == k else 2.0, (b.qd(j), b.qd(k)))])
        rows.setdefault(e.i, []).append((1.0, (e.code, w[(j, k)])))
    V = {i: b.computed(f"V{i + 1}", t) for i, t in rows.items()}
    return b.result(n, V, "C", others)


def from_Cm(graph: CalculatingGraph, n: int, others: Sequence[int]) -> Derived | None:
    """Vᵢ = Σⱼ Cmᵢⱼ q̇ⱼ (None without Cm)."""
    Cm = [e for e in graph.elements if e.quantity == "Cm"]
    if not Cm:
        return None
    b = _Builder(graph)
    rows: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
    for e in sorted(Cm, key=lambda e: (e.i, e.j)):
        rows.setdefault(e.i, []).append((1.0, (e.code, b.qd(e.j))))
    V = {i: b.computed(f"V{i + 1}", t) for i, t in rows.items()}
    return b.result(n, V, "Cm", others)


def with_velocity_torques(graph: CalculatingGraph, n: int,
                          others: Sequence[int] = ()) -> Derived:
    """The graph with the elements of V (n entries; structurally zero ones absent), by the
    construction that costs the fewest operations together with ``others`` (the codes of the
    other elements printed beside V: what they compute already is free).  Ties go to P,
    then C."""
    found = [d for d in (from_P(graph, n, others), from_C(graph, n, others),
                         from_Cm(graph, n, others)) if d is not None]
    if not found:
        raise ValueError("V is derived from P, C or Cm; the graph has none of them")
    return min(found, key=lambda d: d.cost.total)
