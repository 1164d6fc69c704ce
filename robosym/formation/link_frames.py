"""Khalil's customised link frames: the same mechanism with every body frame turned and
slid so that its z axis is the joint axis and its x axis the common normal to its (first)
child's axis.

Pure module.  Joint torques, H, C, G and P do not depend on the frames the bodies are
described in, so formation may use frames that make the joint rotations cheap
(:mod:`robosym.formation.joint_rotation`): with z along every joint axis, ᵖRᵢ = A R_z(qᵢ + γ) with A
constant, and with x_p along the common normal of axis p and axis i, A = R_x(β) and the
origin of i (on its axis, at the normal's foot) is r = (a, 0, d) in p's axes — modified
Denavit–Hartenberg parameters chosen from any geometry.

Body i's new frame is U_i (columns: the new axes in the old body axes, U_i e_z = aᵢ) at
o_i = s_i aᵢ (on the joint axis).  Then, with p the parent,
    R_o′ = U_pᵀ R_o U_i,   t′ = U_pᵀ (t + R_o o_i − o_p),   axis′ = e_z,
    com′ = U_iᵀ (c − o_i),   I_c′ = U_iᵀ I_c U_i,
and the cut frames of closures on body i move likewise; the base frame (and a floating
base) is unchanged, so gravity, B and the base wrench are the same.  Applied only when
every length and inertial value is a number (:func:`customisable`): a frame chosen from
nominal values would be wrong for other values of a parameter.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from robosym.core.mechanism import (
    Body,
    Closure,
    Lin,
    Mechanism,
    lin_matvec,
    lin_rotate_tensor,
    snap_array,
)
from robosym.core.numeric import skew
from robosym.formation.joint_rotation import elementary, zxz

_EPS = 1e-9
_W_ORIGIN = 2  # an origin component costs more than a centre-of-mass one (X, r × f, CRBA)


def customisable(mech: Mechanism) -> bool:
    """True when every body's placement and inertial data and every cut frame are numbers."""
    for body in mech.bodies:
        values = [*body.origin_translation, body.mass, *body.com,
                  *(x for row in body.inertia for x in row)]
        if not all(v.is_numeric for v in values):
            return False
    return all(v.is_numeric for cl in mech.closures
               for v in (*cl.translation_a, *cl.translation_b))


def _to_z(a: np.ndarray) -> np.ndarray:
    """A rotation U with U e_z = a (the shortest one)."""
    a = a / np.linalg.norm(a)
    if a[2] > 1.0 - 1e-15:
        return np.eye(3)
    if a[2] < -1.0 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross([0.0, 0.0, 1.0], a)
    s = float(np.linalg.norm(k))
    K = skew(k / s)
    c = float(a[2])
    U: np.ndarray = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    return U


def _normal(u: np.ndarray, t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray | None, float]:
    """The common normal of the line through 0 along u and the line through t along v:
    (its unit direction from the first line to the second, or None when it is not defined,
    and μ, the foot t + μ v on the second line)."""
    w = np.cross(u, v)
    nw = float(np.linalg.norm(w))
    if nw > 1e-7:
        b = float(u @ v)
        d, e = float(-(u @ t)), float(-(v @ t))
        den = nw * nw  # 1 − (u·v)², without the cancellation
        lam, mu = (b * e - d) / den, (e - b * d) / den
        gap = t + mu * v - lam * u
        ng = float(np.linalg.norm(gap))
        return (gap / ng if ng > _EPS else w / nw), mu
    uv = float(v @ u)
    if abs(uv) < 0.5:  # a degenerate axis (zero vector): no normal, no shift
        return None, 0.0
    mu = -float(t @ u) / uv
    foot = t + mu * v
    nf = float(np.linalg.norm(foot))
    return (foot / nf if nf > _EPS else None), mu


def customised_frames(mech: Mechanism) -> Mechanism:
    """The mechanism in customised frames (the same mechanism if not :func:`customisable`)."""
    if not customisable(mech) or not mech.bodies:
        return mech
    n = mech.n
    axes = [np.asarray(b.axis, dtype=float) / np.linalg.norm(b.axis) for b in mech.bodies]
    t = [np.array([x.const for x in b.origin_translation]) for b in mech.bodies]
    Ro = [np.asarray(b.origin_rotation, dtype=float) for b in mech.bodies]
    shift = [0.0] * n
    xdir: list[np.ndarray | None] = [None] * n  # x axis of body p (old axes) from its first child
    for i, body in enumerate(mech.bodies):
        p = body.parent
        if p < 0:
            continue
        x, mu = _normal(axes[p], t[i], Ro[i] @ axes[i])
        shift[i] = mu
        if xdir[p] is None and x is not None and mech.children(p)[0] == i:
            xdir[p] = x
    U: list[np.ndarray] = []
    for i, body in enumerate(mech.bodies):
        U0 = _to_z(axes[i])
        x = xdir[i]
        if x is not None:
            phi = math.atan2(float(x @ U0[:, 1]), float(x @ U0[:, 0]))
        else:  # no child normal: make the joint's own angle offset zero
            Up = U[body.parent] if body.parent >= 0 else np.eye(3)
            phi = -zxz(Up.T @ Ro[i] @ U0)[2]
        U.append(snap_array(U0 @ elementary(2, phi)))
    o = _choose_origins(mech, U, axes, t, Ro, shift)

    def frame(k: int) -> tuple[np.ndarray, np.ndarray]:
        return (U[k], o[k]) if k >= 0 else (np.eye(3), np.zeros(3))

    bodies: list[Body] = []
    for i, body in enumerate(mech.bodies):
        Up, op = frame(body.parent)
        Ui, oi = U[i], o[i]
        tr = snap_array(Up.T @ (t[i] + Ro[i] @ oi - op))
        com = np.array([x.const for x in body.com])
        bodies.append(replace(
            body, origin_rotation=snap_array(Up.T @ Ro[i] @ Ui),
            origin_translation=tuple(Lin.of(float(x)) for x in tr),  # type: ignore[arg-type]
            axis=np.array([0.0, 0.0, 1.0]),
            com=tuple(Lin.of(float(x)) for x in snap_array(Ui.T @ (com - oi))),  # type: ignore[arg-type]
            inertia=lin_rotate_tensor(Ui.T, body.inertia),  # type: ignore[arg-type]
        ))
    closures: list[Closure] = []
    for cl in mech.closures:
        Ua, oa = frame(cl.body_a)
        Ub, ob = frame(cl.body_b)
        ta = np.array([x.const for x in cl.translation_a]) - oa
        tb = np.array([x.const for x in cl.translation_b]) - ob
        closures.append(replace(
            cl, rotation_a=snap_array(Ua.T @ cl.rotation_a),
            translation_a=lin_matvec(Ua.T, [Lin.of(float(x)) for x in ta]),
            rotation_b=snap_array(Ub.T @ cl.rotation_b),
            translation_b=lin_matvec(Ub.T, [Lin.of(float(x)) for x in tb])))
    return replace(mech, bodies=bodies, closures=closures)


def _choose_origins(mech: Mechanism, U: list[np.ndarray], axes: list[np.ndarray],
                    t: list[np.ndarray], Ro: list[np.ndarray], foot: list[float]
                    ) -> list[np.ndarray]:
    """o_i on each joint axis: at the foot of the common normal with the parent's axis
    (r = (a, 0, d)) or where the body's frame was, whichever leaves fewer nonzero
    components in the origins (weight 2) and centres of mass (coordinate descent, two
    sweeps; a tie keeps the foot)."""
    n = mech.n
    com = [np.array([x.const for x in b.com]) for b in mech.bodies]
    shift = [0.0] * n

    def nnz(v: np.ndarray) -> int:
        return int(np.count_nonzero(snap_array(v)))

    def cost(i: int) -> int:
        """Nonzeros that o_i touches: t′ of i and of its children, com′ of i."""
        oi = shift[i] * axes[i]
        p = mech.bodies[i].parent
        op = shift[p] * axes[p] if p >= 0 else np.zeros(3)
        Up = U[p] if p >= 0 else np.eye(3)
        total = _W_ORIGIN * nnz(Up.T @ (t[i] + Ro[i] @ oi - op)) + nnz(U[i].T @ (com[i] - oi))
        for c in mech.children(i):
            total += _W_ORIGIN * nnz(U[i].T @ (t[c] + Ro[c] @ (shift[c] * axes[c]) - oi))
        return total

    for _ in range(2):
        for i in range(n):
            if mech.bodies[i].parent < 0 or foot[i] == 0.0:
                continue
            best = None
            for cand in (foot[i], 0.0):
                shift[i] = cand
                k = cost(i)
                if best is None or k < best[0]:
                    best = (k, cand)
            assert best is not None
            shift[i] = best[1]
    return [shift[i] * axes[i] for i in range(n)]
