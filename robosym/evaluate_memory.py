"""Evaluation of an in-memory calculating graph for a batch of states (tests of formation).

Pure module.  Variables are evaluated bottom-up in level order, each one vectorised over the
N states of the batch:  Y = Σᵢ kᵢ Πⱼ xⱼ  (Eq. 2).  Inputs: S{i} = sin qᵢ, C{i} = cos qᵢ,
q{i}, qd{i}, qdd{i}, sigma{l}; parameters take ``params[name]`` or their nominal value.
The database evaluator (num_values) is separate; this one only reads a CalculatingGraph.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping

import numpy as np

from .errors import InputError
from .graph import COMPUTED, CONSTANT, COORDINATE, PARAMETER, CalculatingGraph


def evaluate_graph(graph: CalculatingGraph, n: int, n_constraints: int, q: np.ndarray,
                   qd: np.ndarray | None = None, qdd: np.ndarray | None = None,
                   sigma: np.ndarray | None = None,
                   params: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """Model quantities for the states ``q`` (N, n) [, ``qd``, ``qdd`` (N, n), ``sigma`` (N, k)].

    Returns "H" (N, n, n) symmetric, "C" (N, n, n, n) symmetric in its last two indices,
    "G" (N, n), "B" (N, n, k) when k > 0, and "P" (N, n) when qd and qdd are given
    (sigma defaults to zeros).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    N = q.shape[0]
    if q.shape[1] != n:
        raise InputError(f"q has {q.shape[1]} columns, the model has {n} joints")
    want_p = qd is not None and qdd is not None
    zeros = np.zeros((N, n))
    qd_ = zeros if qd is None else np.atleast_2d(np.asarray(qd, dtype=float))
    qdd_ = zeros if qdd is None else np.atleast_2d(np.asarray(qdd, dtype=float))
    sig = (np.zeros((N, n_constraints)) if sigma is None
           else np.atleast_2d(np.asarray(sigma, dtype=float)))
    sources = {"sin": np.sin(q), "cos": np.cos(q), "q": q, "qd": qd_, "qdd": qdd_, "sigma": sig}
    params = params or {}

    terms: dict[int, list[tuple[float, tuple[int, ...]]]] = defaultdict(list)
    for a in graph.addends:
        terms[a.code].append((a.value, a.factors))
    vals: dict[int, np.ndarray] = {}
    computed = []
    for v in graph.variables:
        if v.type == CONSTANT:
            vals[v.code] = np.full(N, float(v.value or 0.0))
        elif v.type == PARAMETER:
            vals[v.code] = np.full(N, float(params.get(v.name, v.value or 0.0)))
        elif v.type == COORDINATE:
            vals[v.code] = sources[v.input_kind][:, v.input_index]  # type: ignore[index]
        elif v.type == COMPUTED:
            computed.append(v)
    for v in sorted(computed, key=lambda x: x.level):
        acc = np.zeros(N)
        for k, factors in terms[v.code]:
            t = np.full(N, k)
            for f in factors:
                t = t * vals[f]
            acc += t
        vals[v.code] = acc

    out: dict[str, np.ndarray] = {
        "H": np.zeros((N, n, n)), "C": np.zeros((N, n, n, n)), "G": np.zeros((N, n)),
    }
    if n_constraints:
        out["B"] = np.zeros((N, n, n_constraints))
    if want_p:
        out["P"] = np.zeros((N, n))
    for e in graph.elements:
        x = vals[e.code]
        if e.quantity == "H":
            out["H"][:, e.i, e.j] = x
            out["H"][:, e.j, e.i] = x
        elif e.quantity == "C":
            out["C"][:, e.i, e.j, e.k] = x
            out["C"][:, e.i, e.k, e.j] = x
        elif e.quantity == "G":
            out["G"][:, e.i] = x
        elif e.quantity == "B" and n_constraints:
            out["B"][:, e.i, e.j] = x
        elif e.quantity == "P" and want_p:
            out["P"][:, e.i] = x
    return out
