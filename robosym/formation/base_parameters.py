"""The base parameters: the minimal set β = π_b + K π_d with P = Yb β (Gautier's numerical
method), and the base regressor Yb.

Pure module (NumPy and SciPy); the database half is the step ``robosym base``
(:meth:`robosym.app.model.Model.base`).

Method.  Y (n × p, :mod:`robosym.formation.regressor`) is evaluated at ``states`` random states
(q uniform in [−π, π], q̇ and q̈ standard normal, the mechanism's other parameters at their
nominal values) and stacked into W (states·n × p).  Its numerical rank b comes from the QR
decomposition with column pivoting (``scipy.linalg.qr(pivoting=True)``): the number of
|Rₖₖ| > ``RANK_TOL``·|R₀₀|.  The b independent columns (π_b) are then chosen in Khalil's order
of preference, each kept if it adds to the rank of those kept before it (the same test on
the residual of its column): first XX XY XZ YZ ZZ MX MY of the links 1…n, then Ia Fv Fc Fo,
last YY MZ M (the parameters Khalil and Bennis regroup away: XXR = XX − YY, the mass and
first moment MZ of a revolute link into its predecessor).  K solves W_b K = W_d (least
squares, entries below ``ZERO_K`` relative set to 0), so that Y π = Yb β with Yb = W's
columns π_b, i.e. the base regressor is the columns of Y of the base parameters.

Names.  A base parameter is named after its standard parameter, with the suffix R when it
regroups others (K's row is nonzero): ZZ1R = ZZ1 + Ia1 + ..., as in Khalil's notation.  The
coefficients are numeric: they are the Khalil–Bennis closed forms (2·rⱼ, rⱼ², dⱼ·sin αⱼ …)
evaluated at the nominal geometry; the closed forms themselves are not derived here.

If the greedy choice does not reach the rank (a borderline column), the pivoted QR's own
column set is used instead.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from robosym.formation.regressor import INERTIAL_PARAMETERS, JOINT_PARAMETERS

RANK_TOL = 1e-9
ZERO_K = 1e-10
DEFAULT_STATES = 40
PREFERRED_LAST = ("YY", "MZ", "M")


@dataclass
class BaseParameters:
    """``names``: the standard parameters π (p); ``base``: positions in π of π_b (b of them,
    in the order of β); ``dependent``: positions of π_d; ``K`` (b × d): β = π_b + K π_d;
    ``base_names``: ZZ1R, XY2, …"""

    names: list[str]
    base: list[int]
    dependent: list[int]
    K: np.ndarray
    base_names: list[str]
    states: int
    seed: int

    @property
    def b(self) -> int:
        return len(self.base)

    def beta(self, pi: Sequence[float] | np.ndarray) -> np.ndarray:
        """β of a standard parameter vector π (ordered as ``names``)."""
        x = np.asarray(pi, dtype=float)
        return np.asarray(x[self.base] + self.K @ x[self.dependent])

    def relations(self) -> list[list[tuple[str, float]]]:
        """Per base parameter, its standard terms [(name, coefficient)], its own first."""
        out = []
        for a, col in enumerate(self.base):
            terms = [(self.names[col], 1.0)]
            terms += [(self.names[d], float(self.K[a, c])) for c, d in enumerate(self.dependent)
                      if self.K[a, c] != 0.0]
            out.append(terms)
        return out

    def text(self) -> list[str]:
        """One line per base parameter: 'ZZ1R = ZZ1 + Ia1 + 0.1296*M3'."""
        return [f"{name} = {relation_text(terms)}"
                for name, terms in zip(self.base_names, self.relations(), strict=True)]


def relation_text(terms: Sequence[tuple[str, float]]) -> str:
    out = ""
    for pos, (name, k) in enumerate(terms):
        sign = "-" if k < 0 else "+"
        mag = abs(k)
        body = name if mag == 1.0 else f"{mag:.12g}*{name}"
        out += (("-" if sign == "-" else "") + body) if pos == 0 else f" {sign} {body}"
    return out


def preference(names: Sequence[str]) -> list[int]:
    """Positions of π in Khalil's order of preference for π_b (module docstring)."""
    def key(pos: int) -> tuple[int, int, int]:
        name = names[pos]
        kind = name.rstrip("0123456789")
        link = int(name[len(kind):])
        if kind in PREFERRED_LAST:
            return (2, link, PREFERRED_LAST.index(kind))
        if kind in JOINT_PARAMETERS:
            return (1, link, JOINT_PARAMETERS.index(kind))
        return (0, link, INERTIAL_PARAMETERS.index(kind))
    return sorted(range(len(names)), key=key)


def free_flyer_q(q: np.ndarray) -> np.ndarray:
    """Free-flyer configurations (N, nv + 1) from points of (N, nv): the position q[:, 0:3],
    the unit quaternion (x, y, z, w) of the rotation vector q[:, 3:6], the joints q[:, 6:]."""
    theta = np.linalg.norm(q[:, 3:6], axis=1)
    axis = q[:, 3:6] / np.where(theta > 0.0, theta, 1.0)[:, None]
    quat = np.hstack([axis * np.sin(theta / 2)[:, None], np.cos(theta / 2)[:, None]])
    return np.hstack([q[:, :3], quat, q[:, 6:]])


def random_states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
            rng.normal(size=(count, n)))


def stacked(regressor: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray], n: int,
            states: int, seed: int) -> np.ndarray:
    """W = Y stacked over ``states`` random states (``regressor``(q, q̇, q̈) -> (N, n, p))."""
    q, qd, qdd = random_states(n, states, seed)
    Y = regressor(q, qd, qdd)
    return np.asarray(Y.reshape(-1, Y.shape[-1]))


def base_parameters(W: np.ndarray, names: Sequence[str], states: int = 0, seed: int = 0
                    ) -> BaseParameters:
    """The base parameters of the stacked regressor W (columns ordered as ``names``)."""
    names = list(names)
    _, R, piv = scipy.linalg.qr(W, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    scale = float(d[0]) if d.size else 0.0
    rank = int(np.sum(d > RANK_TOL * scale)) if scale else 0
    chosen: list[int] = []
    basis = np.zeros((W.shape[0], 0))
    for pos in preference(names):
        if len(chosen) == rank:
            break
        col = W[:, pos]
        res = col - basis @ (basis.T @ col)
        res = res - basis @ (basis.T @ res)  # re-orthogonalised
        norm = float(np.linalg.norm(res))
        if norm > RANK_TOL * scale:
            chosen.append(pos)
            basis = np.column_stack([basis, res / norm])
    if len(chosen) != rank:  # borderline: the pivoted QR's own choice
        chosen = [int(x) for x in piv[:rank]]
    base = sorted(chosen)
    dependent = [x for x in range(len(names)) if x not in set(base)]
    if dependent and base:
        K, *_ = np.linalg.lstsq(W[:, base], W[:, dependent], rcond=None)
        big = max(1.0, float(np.max(np.abs(K))))
        K[np.abs(K) < ZERO_K * big] = 0.0
        K = np.where(np.abs(K - np.round(K)) < ZERO_K * big, np.round(K), K)
    else:
        K = np.zeros((len(base), len(dependent)))
    base_names = [names[col] + ("R" if np.any(K[a]) else "") for a, col in enumerate(base)]
    return BaseParameters(names, base, dependent, K, base_names, states, seed)
