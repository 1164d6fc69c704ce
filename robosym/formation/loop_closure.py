"""Closed chains, numerically: loop-consistent states (pure NumPy).

Pure module.  For a cut joint between ``frame_a`` (on body a) and ``frame_b`` (on body b),
parameters at their nominal values unless given:

``loop_residual`` is the relative pose error in the constrained directions
(:func:`~robosym.core.mechanism.constrained_directions`): the position of O_b − O_a in frame_a
axes and the rotation-error vector e = vee(R − Rᵀ)/2 of R = R_aᵀR_b (zero exactly when R is
the identity, and its x, y components vanish for any rotation about z).
``constraint_jacobian`` is J = Bᵀ (the symbolic B is :mod:`robosym.formation.closure`).
``complete_configuration`` closes the loops by Gauss–Newton on the dependent coordinates,
``consistent_velocity`` puts q̇ in the null space of Bᵀ, ``consistent_acceleration`` solves
Bᵀq̈ = −(dBᵀ/dt)q̇.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from robosym.core.mechanism import Lin, Mechanism, constrained_directions
from robosym.core.numeric import ZERO_TOL, skew
from robosym.errors import InputError

# Index of each constrained direction in the six (v_rel, ω_rel) of frame_a.
DIR_INDEX = {"vx": 0, "vy": 1, "vz": 2, "wx": 3, "wy": 4, "wz": 5}


# ---- numeric kinematics -------------------------------------------------------------------
def _val(x: Lin, params: Mapping[str, float]) -> float:
    return x.value(params)


def _vec(v: Sequence[Lin], params: Mapping[str, float]) -> np.ndarray:
    return np.array([_val(x, params) for x in v])


def _axis_rotation(a: np.ndarray, angle: float) -> np.ndarray:
    K = skew(a)
    R: np.ndarray = np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)
    return R


def forward_kinematics(mech: Mechanism, q: np.ndarray, params: Mapping[str, float] | None = None
                       ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Base-frame rotations (3×3) and origins (3,) of the body frames at configuration q."""
    prm = mech.parameters if params is None else params
    Rs: list[np.ndarray] = []
    ps: list[np.ndarray] = []
    for i, body in enumerate(mech.bodies):
        Ro = np.asarray(body.origin_rotation, dtype=float)
        a = np.asarray(body.axis, dtype=float)
        t = _vec(body.origin_translation, prm)
        if body.joint_kind == "revolute":
            Rl, pl = Ro @ _axis_rotation(a, q[i]), t
        else:
            Rl, pl = Ro, t + Ro @ a * q[i]
        if body.parent < 0:
            Rs.append(Rl)
            ps.append(pl)
        else:
            Rp, pp = Rs[body.parent], ps[body.parent]
            Rs.append(Rp @ Rl)
            ps.append(pp + Rp @ pl)
    return Rs, ps


def _frame(Rs: list[np.ndarray], ps: list[np.ndarray], body: int, rot: np.ndarray,
           trans: Sequence[Lin], prm: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    Rb, pb = (np.eye(3), np.zeros(3)) if body < 0 else (Rs[body], ps[body])
    return Rb @ np.asarray(rot, dtype=float), pb + Rb @ _vec(trans, prm)


def loop_residual(mech: Mechanism, q: np.ndarray, params: Mapping[str, float] | None = None
                  ) -> np.ndarray:
    """Relative pose error of every cut, in its constrained directions, shape (n_constraints,)."""
    prm = mech.parameters if params is None else params
    Rs, ps = forward_kinematics(mech, np.asarray(q, dtype=float), prm)
    out: list[float] = []
    for cl in mech.closures:
        Ra, Oa = _frame(Rs, ps, cl.body_a, cl.rotation_a, cl.translation_a, prm)
        Rb, Ob = _frame(Rs, ps, cl.body_b, cl.rotation_b, cl.translation_b, prm)
        R = Ra.T @ Rb
        e = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        six = np.concatenate([Ra.T @ (Ob - Oa), e])
        out.extend(six[DIR_INDEX[d]] for d in constrained_directions(cl.kind))
    return np.array(out)


def constraint_jacobian(mech: Mechanism, q: np.ndarray, params: Mapping[str, float] | None = None
                        ) -> np.ndarray:
    """J = Bᵀ (n_constraints × n): q̇ ↦ relative motion in the constrained directions."""
    prm = mech.parameters if params is None else params
    q = np.asarray(q, dtype=float)
    Rs, ps = forward_kinematics(mech, q, prm)
    rows: list[np.ndarray] = []
    for cl in mech.closures:
        Ra, _ = _frame(Rs, ps, cl.body_a, cl.rotation_a, cl.translation_a, prm)
        _, Ob = _frame(Rs, ps, cl.body_b, cl.rotation_b, cl.translation_b, prm)
        _, path_a, path_b = mech.closure_paths(cl)
        J6 = np.zeros((6, mech.n))
        for j, s in [(j, -1.0) for j in path_a] + [(j, 1.0) for j in path_b]:
            z = Rs[j] @ np.asarray(mech.bodies[j].axis, dtype=float)
            if mech.bodies[j].joint_kind == "revolute":
                J6[:3, j] = s * (Ra.T @ np.cross(z, Ob - ps[j]))
                J6[3:, j] = s * (Ra.T @ z)
            else:
                J6[:3, j] = s * (Ra.T @ z)
        rows.extend(J6[DIR_INDEX[d]] for d in constrained_directions(cl.kind))
    return np.array(rows).reshape(len(rows), mech.n)


def _split(n: int, independent: Sequence[int]) -> tuple[list[int], list[int]]:
    ind = [int(i) for i in independent]
    if len(set(ind)) != len(ind) or any(not 0 <= i < n for i in ind):
        raise InputError(f"independent coordinates {list(independent)} are not distinct "
                         f"joints 0..{n - 1}")
    return ind, [i for i in range(n) if i not in set(ind)]


def complete_configuration(mech: Mechanism, q_partial: np.ndarray, independent: list[int], *,
                           params: Mapping[str, float] | None = None, tol: float = ZERO_TOL,
                           max_iter: int = 100) -> np.ndarray:
    """q with the independent coordinates of ``q_partial`` kept and the others (starting
    from ``q_partial``'s values) solved so that :func:`loop_residual` vanishes.

    Damped Gauss–Newton with a finite-difference Jacobian (the residual itself is exact).
    Raises InputError when it does not converge (no closed configuration nearby)."""
    q = np.array(q_partial, dtype=float)
    _, dep = _split(mech.n, independent)
    r = loop_residual(mech, q, params)
    if not dep:
        if np.linalg.norm(r) > tol * 1e3:
            raise InputError("no dependent coordinates, and the loops are not closed")
        return q
    h = 1e-7
    for _ in range(max_iter):
        norm = np.linalg.norm(r)
        if norm <= tol:
            return q
        J = np.empty((r.size, len(dep)))
        for c, j in enumerate(dep):
            dq = np.zeros(mech.n)
            dq[j] = h
            J[:, c] = (loop_residual(mech, q + dq, params)
                       - loop_residual(mech, q - dq, params)) / (2 * h)
        step = np.linalg.lstsq(J, -r, rcond=1e-10)[0]
        t = 1.0
        while t > 1e-4:
            qn = q.copy()
            qn[dep] += t * step
            rn = loop_residual(mech, qn, params)
            if np.linalg.norm(rn) < norm:
                break
            t *= 0.5
        else:
            break
        q, r = qn, rn
    if np.linalg.norm(r) <= tol * 1e3:
        return q
    raise InputError(f"loop closure did not converge (residual {np.linalg.norm(r):.3g}); "
                     "choose other independent coordinates or a better starting guess")


def consistent_velocity(mech: Mechanism, q: np.ndarray, qd_independent: np.ndarray,
                        independent: list[int], *, params: Mapping[str, float] | None = None
                        ) -> np.ndarray:
    """q̇ with the given independent velocities and Bᵀq̇ = 0 (least squares on the others)."""
    ind, dep = _split(mech.n, independent)
    J = constraint_jacobian(mech, q, params)
    qd = np.zeros(mech.n)
    qd[ind] = qd_independent
    if dep:
        qd[dep] = np.linalg.lstsq(J[:, dep], -J[:, ind] @ qd[ind], rcond=1e-10)[0]
    if np.linalg.norm(J @ qd) > 1e-9 * max(1.0, float(np.linalg.norm(J) * np.linalg.norm(qd))):
        raise InputError("no loop-consistent velocity: the independent coordinates do not "
                         "parametrise the motion here (singular configuration?)")
    return qd


def bias_acceleration(mech: Mechanism, q: np.ndarray, qd: np.ndarray,
                      params: Mapping[str, float] | None = None) -> np.ndarray:
    """(dBᵀ/dt)·q̇ by central differences along q̇ with one Richardson step (≈1e-11 relative)."""
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)

    def D(h: float) -> np.ndarray:
        d: np.ndarray = (constraint_jacobian(mech, q + h * qd, params)
                         - constraint_jacobian(mech, q - h * qd, params)) @ qd / (2 * h)
        return d

    h = 1e-3 / max(1.0, float(np.linalg.norm(qd)))
    bias: np.ndarray = (4.0 * D(h / 2) - D(h)) / 3.0
    return bias


def consistent_acceleration(mech: Mechanism, q: np.ndarray, qd: np.ndarray,
                            qdd_independent: np.ndarray, independent: list[int], *,
                            params: Mapping[str, float] | None = None) -> np.ndarray:
    """q̈ with the given independent accelerations and Bᵀq̈ + (dBᵀ/dt)q̇ = 0."""
    ind, dep = _split(mech.n, independent)
    J = constraint_jacobian(mech, q, params)
    qdd = np.zeros(mech.n)
    qdd[ind] = qdd_independent
    rhs = -bias_acceleration(mech, q, qd, params) - J[:, ind] @ qdd[ind]
    if dep:
        qdd[dep] = np.linalg.lstsq(J[:, dep], rhs, rcond=1e-10)[0]
    return qdd


def complete_checked(mech: Mechanism, n_constraints: int, q: object, independent: object,
                     params: Mapping[str, float] | None = None) -> dict[str, list[float]]:
    """``eval --complete``: the user's q (a list of n numbers) and independent joints
    (1-based) checked, the configuration completed; {"q": [...], "residual": [...]}."""
    n = mech.n
    if not n_constraints:
        raise InputError("the model has no closure; --complete is for closed chains")
    if not isinstance(q, list | tuple) or len(q) != n or not all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in q):
        raise InputError(f"--complete: q must be a list of {n} numbers")
    if not isinstance(independent, list | tuple) or not independent or not all(
            isinstance(i, int) and not isinstance(i, bool) for i in independent):
        raise InputError("--complete: independent must be a list of 1-based joint numbers")
    if any(i < 1 or i > n for i in independent):
        raise InputError(f"--complete: independent joints must be numbers 1..{n}")
    if params:
        unknown = sorted(set(params) - set(mech.parameters))
        if unknown:
            raise InputError(f"unknown parameter {unknown[0]!r}")
        mech.parameters.update(params)
    qc = complete_configuration(mech, np.array(q, dtype=float), [i - 1 for i in independent])
    return {"q": [float(x) for x in qc],
            "residual": [float(x) for x in loop_residual(mech, qc)]}
