"""Chain closure: the matrix B of P = … + B(q)σ, and numeric helpers for loop-consistent states.

Pure module.  For a cut joint between ``frame_a`` (on body a) and ``frame_b`` (on body b), the
relative motion is

    v_rel = v(O_b) − v_a(O_b)      (origin of frame_b minus the coincident point of body a)
    ω_rel = ω_b − ω_a

expressed in frame_a's axes.  Joint j contributes with χⱼ = [j on b's path] − [j on a's path]
(joints common to both paths cancel, so only the paths below the closest common ancestor c
are formed), with zⱼ its axis and oⱼ its origin:

    revolute:   v_rel += χⱼ zⱼ × (O_b − oⱼ) q̇ⱼ,   ω_rel += χⱼ zⱼ q̇ⱼ
    prismatic:  v_rel += χⱼ zⱼ q̇ⱼ

so J = ∂(v_rel, ω_rel)/∂q̇ restricted to :func:`~robosym.mechanism.constrained_directions`
(in that order, closures in order) and **B = Jᵀ** (n × n_constraints); σ are the reactions in
those directions of frame_a.  In the graph, rotations ᶜRₖ = ᶜRₚ·Qₖ and positions
ᶜpₖ = ᶜpₚ + ᶜRₚ·rₖ are formed in the frame of c, then projected on frame_a's axes.

Numeric side (pure NumPy, parameters at their nominal values unless given):
``loop_residual`` is the relative pose error in the constrained directions: the position of
O_b − O_a in frame_a axes and the rotation-error vector e = vee(R − Rᵀ)/2 of R = R_aᵀR_b (zero
exactly when R is the identity, and its x, y components vanish for any rotation about z).
``complete_configuration`` closes the loops by Gauss–Newton on the dependent coordinates,
``consistent_velocity`` puts q̇ in the null space of Bᵀ, ``consistent_acceleration`` solves
Bᵀq̈ = −(dBᵀ/dt)q̇.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from . import poly as P
from .errors import InputError
from .mechanism import Closure, Lin, Mechanism, constrained_directions

if TYPE_CHECKING:
    from .newton_euler import GraphBuilder, Kinematics

_DIR_INDEX = {"vx": 0, "vy": 1, "vz": 2, "wx": 3, "wy": 4, "wz": 5}


# ---- symbolic: B into the calculating graph ----------------------------------------------
def _paths(mech: Mechanism, cl: Closure) -> tuple[int, list[int], list[int]]:
    """(closest common ancestor or -1, a's path below it, b's path below it), root first."""
    anc_a = mech.ancestors(cl.body_a) if cl.body_a >= 0 else []
    anc_b = mech.ancestors(cl.body_b) if cl.body_b >= 0 else []
    L = 0
    while min(len(anc_a), len(anc_b)) > L and anc_a[L] == anc_b[L]:
        L += 1
    return (anc_a[L - 1] if L else -1), anc_a[L:], anc_b[L:]


def form_closure_matrix(b: GraphBuilder, kin: Kinematics, mech: Mechanism
                        ) -> list[tuple[int, int, P.Poly]]:
    """The nonzero elements (i, l, polynomial) of B, formed into builder ``b``."""
    out: list[tuple[int, int, P.Poly]] = []
    col = 0
    for ci, cl in enumerate(mech.closures):
        dirs = constrained_directions(cl.kind)
        c, path_a, path_b = _paths(mech, cl)
        nm = f"L{ci + 1}"
        one, zero = P.const(1.0), {}
        ident = tuple(tuple(one if r == k else zero for k in range(3)) for r in range(3))
        R: dict[int, tuple] = {c: ident}
        p: dict[int, tuple] = {c: (zero, zero, zero)}
        for k in path_a + path_b:
            if k in R:
                continue
            par = mech.bodies[k].parent
            Rp, Q = R[par], kin.Q[k]
            R[k] = tuple(tuple(b.node(P.total(P.mul(Rp[r][s], Q[s][t]) for s in range(3)),
                                      f"{nm}R{k + 1}_{r + 1}{t + 1}") for t in range(3))
                         for r in range(3))
            p[k] = tuple(b.node(P.add(p[par][r], P.total(P.mul(Rp[r][s], kin.r[k][s])
                                                         for s in range(3))),
                                f"{nm}p{k + 1}{'xyz'[r]}") for r in range(3))

        tb = [b.lin(x, kin.params) for x in cl.translation_b]
        Rb, pb = R[cl.body_b], p[cl.body_b]
        Ob = [P.add(pb[r], P.total(P.mul(Rb[r][s], tb[s]) for s in range(3))) for r in range(3)]
        Ra_body, rot_a = R[cl.body_a], np.asarray(cl.rotation_a, dtype=float)
        for j, s in [(j, -1.0) for j in path_a] + [(j, 1.0) for j in path_b]:
            par = mech.bodies[j].parent
            za = np.asarray(mech.bodies[j].origin_rotation, dtype=float) @ kin.axis[j]
            z = [b.node(P.total(P.scale(R[par][r][t], float(za[t])) for t in range(3)),
                        f"{nm}z{j + 1}{'xyz'[r]}") for r in range(3)]
            if kin.kind[j] == "revolute":
                d = [b.node(P.sub(Ob[r], p[j][r]), f"{nm}d{j + 1}{'xyz'[r]}") for r in range(3)]
                v = [P.scale(P.sub(P.mul(z[(r + 1) % 3], d[(r + 2) % 3]),
                                   P.mul(z[(r + 2) % 3], d[(r + 1) % 3])), s) for r in range(3)]
                w = [P.scale(z[r], s) for r in range(3)]
            else:
                v = [P.scale(z[r], s) for r in range(3)]
                w = [{}, {}, {}]
            # Into frame_a's axes: rot_aᵀ · ᶜR_{body a}ᵀ · (v, ω).
            vb = [b.node(P.total(P.mul(Ra_body[t][r], v[t]) for t in range(3)),
                         f"{nm}v{j + 1}{'xyz'[r]}") for r in range(3)]
            wb = [b.node(P.total(P.mul(Ra_body[t][r], w[t]) for t in range(3)),
                         f"{nm}w{j + 1}{'xyz'[r]}") for r in range(3)]
            six = [P.total(P.scale(src[t], float(rot_a[t, r])) for t in range(3))
                   for src in (vb, wb) for r in range(3)]
            for l, dname in enumerate(dirs):
                e = six[_DIR_INDEX[dname]]
                if e:
                    out.append((j, col + l, e))
        col += len(dirs)
    return out


# ---- numeric kinematics -------------------------------------------------------------------
def _val(x: Lin, params: Mapping[str, float]) -> float:
    return x.value(params)


def _vec(v: Sequence[Lin], params: Mapping[str, float]) -> np.ndarray:
    return np.array([_val(x, params) for x in v])


def _axis_rotation(a: np.ndarray, angle: float) -> np.ndarray:
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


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
        out.extend(six[_DIR_INDEX[d]] for d in constrained_directions(cl.kind))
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
        _, path_a, path_b = _paths(mech, cl)
        J6 = np.zeros((6, mech.n))
        for j, s in [(j, -1.0) for j in path_a] + [(j, 1.0) for j in path_b]:
            z = Rs[j] @ np.asarray(mech.bodies[j].axis, dtype=float)
            if mech.bodies[j].joint_kind == "revolute":
                J6[:3, j] = s * (Ra.T @ np.cross(z, Ob - ps[j]))
                J6[3:, j] = s * (Ra.T @ z)
            else:
                J6[:3, j] = s * (Ra.T @ z)
        rows.extend(J6[_DIR_INDEX[d]] for d in constrained_directions(cl.kind))
    return np.array(rows).reshape(len(rows), mech.n)


def _split(n: int, independent: Sequence[int]) -> tuple[list[int], list[int]]:
    ind = [int(i) for i in independent]
    if len(set(ind)) != len(ind) or any(not 0 <= i < n for i in ind):
        raise InputError(f"independent coordinates {list(independent)} are not distinct "
                         f"joints 0..{n - 1}")
    return ind, [i for i in range(n) if i not in set(ind)]


def complete_configuration(mech: Mechanism, q_partial: np.ndarray, independent: list[int], *,
                           params: Mapping[str, float] | None = None, tol: float = 1e-12,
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
    if np.linalg.norm(J @ qd) > 1e-9 * max(1.0, np.linalg.norm(J) * np.linalg.norm(qd)):
        raise InputError("no loop-consistent velocity: the independent coordinates do not "
                         "parametrise the motion here (singular configuration?)")
    return qd


def bias_acceleration(mech: Mechanism, q: np.ndarray, qd: np.ndarray,
                      params: Mapping[str, float] | None = None) -> np.ndarray:
    """(dBᵀ/dt)·q̇ by central differences along q̇ with one Richardson step (≈1e-11 relative)."""
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)

    def D(h: float) -> np.ndarray:
        return (constraint_jacobian(mech, q + h * qd, params)
                - constraint_jacobian(mech, q - h * qd, params)) @ qd / (2 * h)

    h = 1e-3 / max(1.0, float(np.linalg.norm(qd)))
    return (4.0 * D(h / 2) - D(h)) / 3.0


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
