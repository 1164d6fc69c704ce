"""Numerical values of a calculating graph in memory (no database).

:class:`Plan` is compiled once from the graph's level-ordered addends into NumPy index arrays
and evaluates N states at once: for each level and each number of factors f,
``value[lhs] += k · x[f₁] ··· x[f_f]`` as array operations over (addends, states).  The
database's own evaluation, one state level by level as the paper navigates it, is
:func:`robosym.app.num_values.num_values`; both give the same arrays.

Both return a dict of arrays with leading batch shape (N,):
"H" (N, n, n) full symmetric, "C" (N, n, n, n) with C[i][j][k] = C[i][k][j], "G" (N, n),
"B" (N, n, k) for closed chains, "P" (N, n) when q̇ and q̈ are given (σ defaults to 0),
"Cm" (N, n, n) when q̇ is given, "T:<link>" (N, 3, 4) and "J:<link>" (N, 6, n) when formed
(:mod:`robosym.core.quantities`), "F" (N, n) when formed and q̇ is given, "Y" (N, n, 14n) and
"Yb" (N, n, b) when formed and q̇, q̈ are given, "FD" (N, n) = q̈ when τ is given and the
forward dynamics was formed (with "FDsigma" (N, k) for a closed chain).  The input sign(q̇ᵢ)
of the Coulomb friction (kind "sgn") is NumPy's sign: sign(0) = 0.
Units: SI (rad, m, N·m, N).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from robosym.core import quantities
from robosym.core import quantities as quantities_
from robosym.core.graph import COMPUTED, CONSTANT, PARAMETER, CalculatingGraph, Element, reachable
from robosym.errors import InputError
from robosym.evaluation.states import (
    PIECE,
    State,
    chunks,
    input_values,
    make_state,
    parameter_values,
)
from robosym.formation.forward_dynamics import forward_dynamics

# What eval gives beside the stored quantities: V = q̇ᵀCq̇ (the velocity torques, given q̇),
# and Cm (given q̇) from C when the model has no Cm elements.
DERIVED = ("V",)
DERIVATIVES = ("dP_dq", "dP_dqd", "dFD_dq", "dFD_dqd", "dFD_dtau")


def needed_quantities(want: Iterable[str] | None, stored: Iterable[str]) -> set[str] | None:
    """The stored quantities to evaluate for the outputs ``want`` (None: all): V and a Cm
    that is not stored come from C (V from a stored Cm when C is not wanted)."""
    if want is None:
        return None
    want, stored = set(want), set(stored)
    need = want - set(DERIVED)
    if "Cm" in want and "Cm" not in stored:
        need = (need - {"Cm"}) | {"C"}
    if "V" in want and not need & {"C", "Cm"}:
        need.add("Cm" if "Cm" in stored else "C")
    return need


def select_outputs(texts: Iterable[str], elements: Iterable[Element], n_constraints: int,
                   st: State, floating: bool = False) -> list[str] | None:
    """The outputs a person asked eval for (``--quantity``: H, C, G, B, P, V, Cm, T:<link>,
    J:<link>, names as :func:`robosym.core.quantities.resolve` reads them), in output order;
    None when none was named (all).  InputError for a single element, an unknown quantity,
    B without a closure, P without q̇ and q̈, V or Cm without q̇, Cm of a floating base
    formed without it (``floating``: Σₖ Cᵢⱼₖ q̇ₖ is not Christoffel-consistent there)."""
    texts = list(texts)
    if not texts:
        return None
    elements = list(elements)
    stored = {e.quantity for e in elements}
    frames = quantities.frames_of((e.quantity, e.k) for e in elements)
    out: list[str] = []
    for text in texts:
        if "[" in text:
            raise InputError(f"eval --quantity takes whole quantities (H, C, G, B, P, V, Cm, "
                             f"T:LINK, J:LINK), not the element {text!r}")
        name = "V" if text.strip().upper() == "V" else quantities.resolve(text, frames)
        if name == "B" and not n_constraints:
            raise InputError("--quantity B: the model has no closure (B is for closed chains)")
        if name == "P" and (st.qd is None or st.qdd is None):
            raise InputError("--quantity P needs qd and qdd (P = H q̈ + q̇ᵀCq̇ + hG + Bσ)")
        if name in ("V", "Cm") and st.qd is None:
            raise InputError(f"--quantity {name} needs qd (the velocity terms)")
        if name == "Cm" and floating and "Cm" not in stored:
            raise InputError("--quantity Cm: this floating-base model was formed without the "
                             "Coriolis matrix (its C's base rows are not Christoffel symbols); "
                             "form it with --coriolis-matrix")
        if name in DERIVATIVES and not stored & set(DERIVATIVES if name.startswith("dP")
                                                    else ("dFD_dtau",)):
            fd = " --forward-dynamics" if name.startswith("dFD") else ""
            raise InputError(f"--quantity {name}: the model was formed without the "
                             f"derivatives; form it with --derivatives{fd}")
        if name in quantities.FD_CLOSURE_ROWS:
            raise InputError(f"--quantity {name}: a closure row of the right-hand side the "
                             "constrained solve reads, not an output; ask for dFD_dq, dFD_dqd")
        if name in quantities.FD_FAMILY and st.tau is None:
            raise InputError(f"--quantity {name} needs tau (--tau: the forward dynamics gives q̈ "
                             "from τ)")
        if name in ("dP_dq", "dP_dqd") and (st.qd is None or st.qdd is None):
            raise InputError(f"--quantity {name} needs qd and qdd (the derivative of P = "
                             "H q̈ + q̇ᵀCq̇ + hG + F at that state)")
        if name not in out:
            out.append(name)
    order = ("H", "C", "G", "B", "V", "P", "Cm")
    return sorted(out, key=lambda q: (order.index(q), "") if q in order
                  else (len(order), *quantities.order_key(q)[1:]))


def with_derived(out: dict[str, np.ndarray], st: State, want: Sequence[str] | None,
                 cm_from_c: bool = True) -> dict[str, np.ndarray]:
    """Add the derived outputs to evaluated quantities: given q̇, V = q̇ᵀCq̇ (from C, or from
    a stored Cm when C was not evaluated) and, when ``cm_from_c`` (a fixed base: C is the
    Christoffel symbols), Cm = Σₖ Cᵢⱼₖ q̇ₖ for a model without Cm elements; then keep
    ``want`` (None: all) in that order."""
    if st.qd is not None:
        if (want is None or "V" in want) and ("C" in out or "Cm" in out):
            out["V"] = (np.einsum("nijk,nj,nk->ni", out["C"], st.qd, st.qd) if "C" in out
                        else np.einsum("nij,nj->ni", out["Cm"], st.qd))
        if cm_from_c and "Cm" not in out and "C" in out and (want is None or "Cm" in want):
            out["Cm"] = np.einsum("nijk,nk->nij", out["C"], st.qd)
    return out if want is None else {q: out[q] for q in want}


class Plan:
    """The calculating graph compiled into NumPy index arrays, for batch evaluation.
    ``quantities``: compile only what the elements of those quantities reach (None: all)."""

    def __init__(self, graph: CalculatingGraph,
                 nominal: Mapping[str, float | None] | None = None,
                 quantities: Iterable[str] | None = None) -> None:
        self.only = None if quantities is None else set(quantities)
        if self.only is not None:
            # q̈ = H⁻¹·(the FD elements): the solve needs H (and B, γ for a closed chain)
            need = self.only | ({"H", "B", "gamma", "FD", *quantities_.FD_CLOSURE_ROWS}
                                if self.only & set(quantities_.FD_FAMILY) else set())
            elements = [e for e in graph.elements if e.quantity in need]
            keep = reachable(graph, [e.code for e in elements])
            graph = CalculatingGraph(graph.variables,
                                     [a for a in graph.addends if a.code in keep], elements)
        self.graph = graph
        self.nominal = dict(nominal or {})
        self.codes = [v.code for v in graph.variables]
        self.index = {c: i for i, c in enumerate(self.codes)}
        by_code = graph.by_code()
        self.inputs = [
            (self.index[v.code], v.input_kind, v.input_index, v.value)
            for v in graph.variables if v.type not in (PARAMETER, CONSTANT, COMPUTED)
        ]
        self.constants = [(self.index[v.code], v.value or 0.0)
                          for v in graph.variables if v.type == CONSTANT]
        # steps[level] = list of (lhs index array, coef array, factor index matrix (m, f))
        levels: dict[int, dict[int, list[tuple[int, float, tuple[int, ...]]]]] = {}
        for a in graph.addends:
            lvl = by_code[a.code].level
            levels.setdefault(lvl, {}).setdefault(len(a.factors), []).append(
                (self.index[a.code], a.value, tuple(self.index[f] for f in a.factors))
            )
        # Per level: the addends of every factor count f are computed as one array
        # product each, then summed into their left-hand sides with one reduceat (addends
        # sorted by left-hand side) — no per-row Python and no slow np.add.at.
        self.steps = []
        for lvl in sorted(levels):
            rows = sorted(
                (r for nf in sorted(levels[lvl]) for r in levels[lvl][nf]), key=lambda r: r[0]
            )
            lhs_all = np.array([r[0] for r in rows], dtype=np.int64)
            starts = np.flatnonzero(np.r_[True, lhs_all[1:] != lhs_all[:-1]])
            groups = []
            for nf in sorted(levels[lvl]):
                pos = np.array([i for i, r in enumerate(rows) if len(r[2]) == nf], dtype=np.int64)
                coef = np.array([rows[i][1] for i in pos], dtype=float)
                fac = np.array([rows[i][2] for i in pos], dtype=np.int64).reshape(len(pos), nf)
                groups.append((pos, coef, fac))
            # Slot j holds the j-th addend of every left-hand side that has more than j:
            # the sum is a first assignment plus one vectorised += per slot (faster than
            # reduceat over many short segments).
            counts = np.diff(np.r_[starts, len(rows)])
            slots = []
            for j in range(int(counts.max())):
                has = np.flatnonzero(counts > j)
                slots.append((lhs_all[starts[has]], starts[has] + j))
            self.steps.append((len(rows), slots, groups))
        self.elements = graph.elements

    def values(self, st: State, params: Mapping[str, float] | None = None) -> np.ndarray:
        """All variable values, shape (n_variables, N)."""
        N = st.count
        V = np.zeros((len(self.codes), N))
        for idx, kind, i, k in self.inputs:
            V[idx] = input_values(kind, i, st, k)
        for idx, val in self.constants:
            V[idx] = val
        for code, val in parameter_values(self.graph, params, self.nominal).items():
            V[self.index[code]] = val
        for n_rows, slots, groups in self.steps:
            terms = np.empty((n_rows, N))
            for pos, coef, fac in groups:
                if fac.shape[1] == 0:
                    prod = np.repeat(coef[:, None], N, axis=1)
                else:
                    prod = V[fac[:, 0]] * coef[:, None]
                    for j in range(1, fac.shape[1]):
                        prod *= V[fac[:, j]]
                terms[pos] = prod
            targets, first = slots[0]
            V[targets] = terms[first]
            for targets, rows_j in slots[1:]:
                V[targets] += terms[rows_j]
        return V

    def evaluate(self, n: int, k: int, st: State, params: Mapping[str, float] | None = None,
                 chunk: int = PIECE) -> dict[str, np.ndarray]:
        """The model's quantities for every state (see the module docstring for shapes)."""
        outs = []
        for sub in chunks(st, chunk):
            outs.append(self.evaluate_chunk(n, k, sub, params))
        return {key: np.concatenate([o[key] for o in outs]) for key in outs[0]}

    def evaluate_chunk(self, n: int, k: int, st: State,
                       params: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
        """The model's quantities (those compiled) for the states of ``st``, in one go."""
        V = self.values(st, params)

        def second(qdd: np.ndarray, sigma: np.ndarray | None) -> Callable[[int], np.ndarray]:
            """The values at q̈ := ``qdd``, σ := ``sigma`` (the forward dynamics' second
            stage; σ: FDsigma of a closed chain)."""
            V2 = self.values(State(st.q, st.qd, qdd, st.sigma if sigma is None else sigma,
                                   st.tau), params)
            return lambda c: V2[self.index[c]]

        return assemble(self.elements, lambda c: V[self.index[c]], n, k, st.count, st,
                        self.only, second)


def _fill(elements: Iterable[Element], q: str, value_of: Callable[[int], np.ndarray], n: int,
          k: int, N: int) -> np.ndarray:
    """The full array (N, shape) of quantity ``q`` from its stored elements."""
    a = np.zeros((N, *quantities.shape(q, n, k)))
    for e in elements:
        if e.quantity == q:
            v = value_of(e.code)
            for pos in quantities.mirrors(q, e.i, e.j, e.k):
                idx: tuple[Any, ...] = (slice(None), *quantities.index(q, *pos))
                a[idx] = v
    return a


def assemble(elements: list[Element], value_of, n: int, k: int, N: int,  # type: ignore[no-untyped-def]
             st: State, only: set[str] | None = None,
             second: Callable[[np.ndarray, np.ndarray | None], Callable[[int], Any]]
             | None = None
             ) -> dict[str, np.ndarray]:
    """Fill full arrays from the stored elements, every stored element into each position
    it stands for (:func:`robosym.core.quantities.mirrors`: H symmetric, C symmetric in j, k).
    H, C, G always; B for closed chains; P given q̇ and q̈; Cm given q̇; T:/J:<link> when
    formed; FD = q̈ given τ (the sparse LTDL solve of its right-hand side elements,
    :mod:`robosym.formation.forward_dynamics`) and, when formed, its derivatives dFD_dq,
    dFD_dqd, dFD_dtau (``second(qdd, sigma)``: the values of the graph at q̈ := qdd, σ :=
    sigma, for dFD_dq's right-hand side at q̈ = FD, σ = FDsigma); dP_dq, dP_dqd given q̇ and
    q̈.  ``only``: exactly those
    quantities instead."""
    if only is not None and only & set(quantities.FD_FAMILY):
        full = assemble(elements, value_of, n, k, N, st, None, second)
        return {q: full[q] for q in sorted(only & set(full), key=quantities.order_key)}
    if only is not None:
        chosen = {q: np.zeros((N, *quantities.shape(q, n, k))) for q in only}
        for e in elements:
            if e.quantity in chosen:
                v = value_of(e.code)
                for pos in quantities.mirrors(e.quantity, e.i, e.j, e.k):
                    at: tuple[Any, ...] = (slice(None), *quantities.index(e.quantity, *pos))
                    chosen[e.quantity][at] = v
        return {q: chosen[q] for q in sorted(chosen, key=quantities.order_key)}
    arrays = {q: np.zeros((N, *quantities.shape(q, n, k))) for q in quantities.BASE}
    for e in elements:
        a = arrays.get(e.quantity)
        if a is None:
            a = arrays[e.quantity] = np.zeros((N, *quantities.shape(e.quantity, n, k, e.k)))
        v = value_of(e.code)
        for pos in quantities.mirrors(e.quantity, e.i, e.j, e.k):
            where: tuple[Any, ...] = (slice(None), *quantities.index(e.quantity, *pos))
            a[where] = v
    if arrays.keys() & set(DERIVATIVES):  # a derivative that is structurally zero
        for q in ("dP_dq", "dP_dqd", *(("dFD_dq", "dFD_dqd") if "dFD_dtau" in arrays else ())):
            arrays.setdefault(q, np.zeros((N, *quantities.shape(q, n, k))))
    out = {q: arrays[q] for q in ("H", "C", "G")}
    if k:
        out["B"] = arrays["B"]
    if st.qd is not None and st.qdd is not None:
        out["P"] = arrays["P"]
    for q in sorted(set(arrays) - set(quantities.BASE), key=quantities.order_key):
        if q in ("Y", "Yb", "dP_dq", "dP_dqd"):
            if st.qd is not None and st.qdd is not None:
                out[q] = arrays[q]
        elif q == "FD":
            if st.tau is not None:
                out.update(forward_dynamics(
                    arrays, elements, n, None if second is None else
                    lambda fd, sigma: {r: _fill(elements, r, second(fd, sigma), n, k, N)
                                       for r in ("dFD_dq", "dFDgamma_dq")}))
        elif q in (*quantities.FD_FAMILY, *quantities.FD_CLOSURE_ROWS):
            continue  # values of the solve (FD's branch), or read by it
        elif q == "gamma":
            if st.qd is not None:
                out[q] = arrays[q]
        elif q not in ("Cm", "F") or st.qd is not None:
            out[q] = arrays[q]
    return out


def evaluate_graph(graph: CalculatingGraph, n: int, n_constraints: int, q: object,
                   qd: object = None, qdd: object = None, sigma: object = None,
                   params: Mapping[str, float] | None = None, tau: object = None,
                   nq: int | None = None) -> dict[str, np.ndarray]:
    """Batch evaluation of an in-memory graph (compiles a :class:`Plan`): q (N, nq) or (nq,)
    (nq = n unless given: n + 1 for a floating base); q̇, q̈ default to zeros and σ to
    zeros, so "P" is always in the result ("FD" given τ).  Parameters the graph does not use
    (a link length that drops out of the dynamics) are ignored."""
    qa = np.atleast_2d(np.asarray(q, dtype=float))
    if params is not None:
        used = {v.name for v in graph.variables if v.type == PARAMETER}
        params = {k: v for k, v in params.items() if k in used}
    zeros = np.zeros((qa.shape[0], n))
    st = make_state(n, n_constraints, qa, zeros if qd is None else qd,
                    zeros if qdd is None else qdd,
                    (np.zeros((qa.shape[0], n_constraints)) if sigma is None else sigma)
                    if n_constraints else None, tau=tau, nq=nq)
    return Plan(graph).evaluate(n, n_constraints, st, params)
