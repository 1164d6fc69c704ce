"""The inputs of an evaluation: the state (q, q̇, q̈, σ, τ) checked and shaped, the values of
the type-2 inputs it gives the graph, and the values of the type-1 parameters.

A :class:`State` holds arrays of shape (N, n) (σ: (N, k)), None for what was not given; both
evaluation paths of :mod:`robosym.evaluation.evaluate` read their inputs through
:func:`input_values` and their parameters through :func:`resolve_parameters` (one rule for both).
Units: SI (rad, m, N·m, N).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from robosym.core.graph import PARAMETER, CalculatingGraph
from robosym.core.model_info import ModelInfo
from robosym.errors import InputError, RobosymWarning


@dataclass
class State:
    """One or many states: arrays of shape (N, n) (σ: (N, k)); None when not given."""

    q: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    sigma: np.ndarray | None = None
    tau: np.ndarray | None = None

    @property
    def count(self) -> int:
        return int(self.q.shape[0])


def make_state(n: int, k: int, q: object, qd: object = None, qdd: object = None,
               sigma: object = None, tau: object = None, nq: int | None = None) -> State:
    """Validate and shape the inputs: each is (n,) or (N, n); σ is (k,) or (N, k); q has
    ``nq`` entries when given (a floating base: nq = n + 1, :mod:`robosym.formation.floating`)."""

    def arr(x: object, width: int, name: str) -> np.ndarray | None:
        if x is None:
            return None
        try:
            a = np.array(x, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{name} must be a list of numbers") from exc
        if a.ndim == 1:
            a = a[None, :]
        if a.ndim != 2 or a.shape[1] != width:
            raise InputError(f"{name} must have {width} entries per state, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name} contains NaN or infinity")
        return a

    try:
        qa = arr(q, n if nq is None else nq, "q")
    except InputError as exc:
        if nq is None or nq == n:
            raise
        raise InputError(f"{exc} (floating base: position 3, quaternion x y z w, then the "
                         f"{n - 6} joints)") from None
    if qa is None:
        raise InputError("q is required")
    if nq is not None and nq != n:
        qa = unit_quaternions(qa)
    st = State(qa, arr(qd, n, "qd"), arr(qdd, n, "qdd"), arr(sigma, k, "sigma") if k else None,
               arr(tau, n, "tau"))
    for other, name in ((st.qd, "qd"), (st.qdd, "qdd"), (st.sigma, "sigma"), (st.tau, "tau")):
        if other is not None and other.shape[0] != st.count:
            raise InputError(f"{name} has {other.shape[0]} states but q has {st.count}")
    return st


QUATERNION_TOL = 1e-9  # |‖quaternion‖ − 1| above this: normalised with a warning


def unit_quaternions(q: np.ndarray) -> np.ndarray:
    """q (N, nq) of a floating base with its quaternions q[:, 3:7] made unit: a zero one is
    refused (InputError), one whose norm is off 1 by more than ``QUATERNION_TOL`` is
    normalised with one :class:`~robosym.errors.RobosymWarning` for all the states."""
    norm = np.linalg.norm(q[:, 3:7], axis=1)
    if np.any(norm < 1e-12):
        k = int(np.argmax(norm < 1e-12))
        raise InputError(f"the base quaternion q[3..6] of state {k + 1} is zero: it is no "
                         "orientation (a unit quaternion x y z w, e.g. 0 0 0 1)")
    off = np.abs(norm - 1.0) > QUATERNION_TOL
    if not np.any(off):
        return q
    k = int(np.argmax(off))
    what = (f"of {int(off.sum())} states" if q.shape[0] > 1 else "")
    warnings.warn(RobosymWarning(
        f"the base quaternion q[3..6] {what + ' ' if what else ''}is not unit (norm "
        f"{norm[k]:.6g}{' in state ' + str(k + 1) if what else ''}): normalised"),
        stacklevel=3)
    out = q.copy()
    out[:, 3:7] /= norm[:, None]
    return out


def model_state(info: ModelInfo, q: object, qd: object = None, qdd: object = None,
                sigma: object = None, tau: object = None) -> State:
    """:func:`make_state` for a stored model: σ only for a closed chain (zeros when q̈ is
    given without it), q̈ only with q̇, τ only when the forward dynamics was formed."""
    if sigma is not None and not info.n_constraints:
        raise InputError("sigma (closure reactions) is for closed chains; this model "
                         "has no closure")
    if qdd is not None and qd is None:
        raise InputError("qdd needs qd too (P = H q̈ + q̇ᵀCq̇ + hG): give both")
    if tau is not None and not info.options.get("forward_dynamics"):
        raise InputError("tau is for the forward dynamics; this model was formed without "
                         "it (form with --forward-dynamics)")
    st = make_state(info.n, info.n_constraints, q, qd, qdd, sigma, tau=tau, nq=info.nq)
    if st.sigma is None and info.n_constraints and st.qdd is not None:
        st.sigma = np.zeros((st.count, info.n_constraints))
    return st


def input_values(kind: str | None, index: int | None, st: State,
                 value: float | None = None) -> np.ndarray:
    """Values (N,) of one type-2 input for every state: sin qᵢ, cos qᵢ, qᵢ, q̇ᵢ, q̈ᵢ, σₗ, τᵢ, or
    for a mimic joint (:mod:`robosym.formation.mimic`) sin(k·qᵢ) ("msin"), cos(k·qᵢ) ("mcos") with
    the multiplier k = ``value`` (the variable's stored value)."""
    if index is None:
        raise InputError(f"graph input of kind {kind!r} has no index")
    if kind in ("msin", "mcos"):
        if value is None:
            raise InputError(f"graph input {kind}[{index}] has no multiplier")
        arg = float(value) * st.q[:, index]
        out: np.ndarray = np.sin(arg) if kind == "msin" else np.cos(arg)
        return out
    if kind in ("sin", "cos"):
        trig: np.ndarray = (np.sin if kind == "sin" else np.cos)(st.q[:, index])
        return trig
    if kind == "q":
        return st.q[:, index]
    if kind == "sgn":  # sign(q̇ᵢ) of the Coulomb friction; sign(0) = 0 (robosym.formation.friction)
        if st.qd is None:
            return np.zeros(st.count)
        sign: np.ndarray = np.sign(st.qd[:, index])
        return sign
    src = {"qd": st.qd, "qdd": st.qdd, "sigma": st.sigma, "tau": st.tau}[kind or ""]
    if src is None:  # a velocity term asked without velocities: zero (P needs qd, qdd)
        return np.zeros(st.count)
    return src[:, index]


def resolve_parameters(rows: Iterable[tuple[int, str, float | None]],
                       params: Mapping[str, float] | None,
                       nominal: Mapping[str, float | None] | None = None) -> dict[int, float]:
    """Value of every type-1 variable ``(code, name, stored value)`` of ``rows``: the given
    value, else the nominal one (``nominal``, else the stored value).  The one rule of both
    evaluation paths: a given name that is no parameter of the model, or a parameter with no
    value, is refused with one line naming it and the known parameters."""
    rows = list(rows)
    given = dict(params or {})
    nominal = dict(nominal or {})
    known = sorted({name for _, name, _ in rows} | set(nominal))
    listing = ", ".join(known) or "none"
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise InputError(f"unknown parameter {unknown[0]!r}; the model's parameters are: "
                         + listing)
    out = {}
    for code, name, stored in rows:
        val = given.get(name, nominal.get(name, stored))
        if val is None:
            raise InputError(f"parameter {name!r} has no value; give --param {name}=VALUE "
                             "(the model's parameters are: " + listing + ")")
        out[code] = float(val)
    return out


def parameter_values(graph: CalculatingGraph, params: Mapping[str, float] | None,
                     nominal: Mapping[str, float | None] | None = None) -> dict[int, float]:
    """Value of every type-1 variable: the given value, else the nominal one."""
    return resolve_parameters(((v.code, v.name, v.value) for v in graph.variables
                               if v.type == PARAMETER), params, nominal)


# States evaluated at a time by the batch path: its arrays (variables × states) stay in the
# cache and its memory is bounded by a piece; 2,048 measured as fast as 4,096 and 1,024 on
# the PUMA 560 (benchmarks/bench_eval_states.py), with 24 MB less at the peak than 4,096.
PIECE = 2048


def chunks(st: State, size: int = PIECE) -> Iterator[State]:
    """The states of ``st`` in consecutive pieces of at most ``size`` states (views)."""
    for s in range(0, st.count, size):
        yield State(st.q[s : s + size],
                    None if st.qd is None else st.qd[s : s + size],
                    None if st.qdd is None else st.qdd[s : s + size],
                    None if st.sigma is None else st.sigma[s : s + size],
                    None if st.tau is None else st.tau[s : s + size])
