"""The CasADi baseline's articulated-body algorithm: a textbook SX ABA (Featherstone, RBDA
§7.3, in Pinocchio's conventions) beside benchmarks/casadi_baseline.py's RNEA and CRBA.

Written as the RNEA there is: scalar ``casadi.SX`` operations over casadi_baseline's
:class:`~casadi_baseline.Joint` (spatial vectors (linear, angular) in each joint's frame;
parent → child = the constant placement, then the joint motion), products by constant
0 / ±1 dropped (casadi_baseline.mul / add).  A 6 × 6 spatial inertia is three 3 × 3 blocks
(A, B, C): f = A v + B ω, n = Bᵀ v + C ω (a rigid body: A = m 1, B = −m [c]×,
C = I_c − m [c]×²), A and C symmetric (upper triangles computed).

    pass 1 (root → tip): vᵢ = Xᵢ v_λ + Sᵢ q̇ᵢ,  cᵢ = vᵢ × Sᵢ q̇ᵢ,  Iᴬᵢ = Iᵢ,  pᴬᵢ = vᵢ ×* Iᵢ vᵢ
    pass 2 (tip → root): Uᵢ = Iᴬᵢ Sᵢ,  Dᵢ = Sᵢᵀ Uᵢ,  uᵢ = τᵢ − Sᵢᵀ pᴬᵢ;  with Wᵢ = Uᵢ / Dᵢ
                         Iᵃ = Iᴬᵢ − Wᵢ Uᵢᵀ,  pᵃ = pᴬᵢ + Iᵃ cᵢ + Wᵢ uᵢ,
                         Iᴬ_λ += Xᵢᵀ Iᵃ Xᵢ,  pᴬ_λ += Xᵢᵀ pᵃ
    pass 3 (root → tip): a₀ = −g,  a′ = Xᵢ a_λ + cᵢ,  q̈ᵢ = (uᵢ − Uᵢᵀ a′) / Dᵢ,
                         aᵢ = a′ + Sᵢ q̈ᵢ

Xᵀ I X (the inertia carried to the parent) goes through the joint motion, then the
placement, each a rotation (Rᵀ-conjugation of the blocks) and a translation by p:
A′ = A, B′ = B − A [p]×, C′ = C − Bᵀ [p]× + [p]× B′.  One division per joint (1/Dᵢ).
Checked against ``pin.aba`` (:func:`verify_aba`).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import casadi_baseline as cb
import numpy as np
import pinocchio as pin

Mat = list[list[Any]]
Vec = list[Any]
Spatial = tuple[Mat, Mat, Mat]  # (A, B, C) blocks of a 6 × 6 spatial inertia


def transpose(M: Mat) -> Mat:
    return [[M[r][c] for r in range(3)] for c in range(3)]


def sym(M: Mat) -> Mat:
    """M with its lower triangle the mirror of its upper one."""
    return [[M[min(r, c)][max(r, c)] for c in range(3)] for r in range(3)]


def msub(X: Mat, Y: Mat) -> Mat:
    return [[cb.add(X[r][c], cb.neg(Y[r][c])) for c in range(3)] for r in range(3)]


def madd(X: Mat, Y: Mat) -> Mat:
    return [[cb.add(X[r][c], Y[r][c]) for c in range(3)] for r in range(3)]


def rotate(R: Mat, Y: Spatial) -> Spatial:
    """The inertia in the axes R (child axes in parent ones): R A Rᵀ, R B Rᵀ, R C Rᵀ."""
    A, B, C = Y
    return cb.rot_sym(R, A), cb.matmul(cb.matmul(R, B), transpose(R)), cb.rot_sym(R, C)


def translate(p: Vec, Y: Spatial) -> Spatial:
    """The inertia about a point at −p (the child origin at p in the parent)."""
    if all(cb.is_num(x) and x == 0.0 for x in p):
        return Y
    A, B, C = Y
    px = cb.skew(p)
    B2 = msub(B, cb.matmul(A, px))
    right = cb.matmul(px, B2)
    left = cb.matmul(transpose(B), px)
    C2: Mat = [[0.0] * 3 for _ in range(3)]
    for r in range(3):
        for c in range(r, 3):
            C2[r][c] = cb.add(C[r][c], cb.add(right[r][c], cb.neg(left[r][c])))
    return A, B2, sym(C2)


def identity() -> Mat:
    return [[1.0 if r == c else 0.0 for c in range(3)] for r in range(3)]


def to_parent(J: cb.Joint, q: Any, Y: Spatial) -> Spatial:
    """Xᵀ Y X: through the joint motion (Rj, t), then the placement (R, p)."""
    Y = rotate(J.rot(q), Y) if J.kind == "R" else translate(J.trans(q), Y)
    return translate(J.p, rotate(J.R, Y))


def times(Y: Spatial, v: Vec, w: Vec) -> tuple[Vec, Vec]:
    """The force (f, n) = Y (v, ω)."""
    A, B, C = Y
    return (cb.vadd(cb.matvec(A, v), cb.matvec(B, w)),
            cb.vadd(cb.tmatvec(B, v), cb.matvec(C, w)))


def outer_sub(Y: Spatial, W: tuple[Vec, Vec], U: tuple[Vec, Vec]) -> Spatial:
    """Y − W Uᵀ (W = U / D, so the result is symmetric: upper triangles of A, C)."""
    A, B, C = Y
    (wl, wa), (ul, ua) = W, U
    A2: Mat = [[0.0] * 3 for _ in range(3)]
    C2: Mat = [[0.0] * 3 for _ in range(3)]
    for r in range(3):
        for c in range(r, 3):
            A2[r][c] = cb.add(A[r][c], cb.neg(cb.mul(wl[r], ul[c])))
            C2[r][c] = cb.add(C[r][c], cb.neg(cb.mul(wa[r], ua[c])))
    B2 = [[cb.add(B[r][c], cb.neg(cb.mul(wl[r], ua[c]))) for c in range(3)] for r in range(3)]
    return sym(A2), B2, sym(C2)


def rigid(J: cb.Joint) -> Spatial:
    cx = cb.skew(J.c)
    cxcx = cb.matmul(cx, cx)
    A = [[J.m if r == c else 0.0 for c in range(3)] for r in range(3)]
    B = [[cb.mul(-J.m, cx[r][c]) for c in range(3)] for r in range(3)]
    C = [[J.Ic[r][c] - J.m * cxcx[r][c] for c in range(3)] for r in range(3)]
    return A, B, C


def aba(joints: list[cb.Joint], g: list[float], q: Any, qd: Any, tau: Any) -> list[Any]:
    """q̈ = ABA(q, q̇, τ) as a list of SX scalars (module docstring)."""
    n = len(joints)
    V: dict[int, tuple[Vec, Vec]] = {0: ([0.0] * 3, [0.0] * 3)}
    c: dict[int, tuple[Vec, Vec]] = {}
    IA: dict[int, Spatial] = {}
    pA: dict[int, tuple[Vec, Vec]] = {}
    for i, J in enumerate(joints, start=1):
        qi, qdi = q[J.iq], qd[J.iq]
        sv, sw = J.S()
        v, w = J.motion_in(qi, *V[J.parent])
        svq, swq = cb.scale(qdi, sv), cb.scale(qdi, sw)
        v, w = cb.vadd(v, svq), cb.vadd(w, swq)
        V[i] = (v, w)
        c[i] = (cb.vadd(cb.cross(w, svq), cb.cross(v, swq)), cb.cross(w, swq))
        IA[i] = rigid(J)
        hf, hn = times(IA[i], v, w)
        pA[i] = (cb.cross(w, hf), cb.vadd(cb.cross(w, hn), cb.cross(v, hf)))
    U: dict[int, tuple[Vec, Vec]] = {}
    Dinv: dict[int, Any] = {}
    u: dict[int, Any] = {}
    for i in range(n, 0, -1):
        J = joints[i - 1]
        sv, sw = J.S()
        A, B, C = IA[i]
        if J.kind == "R":  # U = Y (0, a)
            U[i] = (cb.matvec(B, J.axis), cb.matvec(C, J.axis))
        else:              # U = Y (a, 0)
            U[i] = (cb.matvec(A, J.axis), cb.tmatvec(B, J.axis))
        D = cb.add(cb.dot(sv, U[i][0]), cb.dot(sw, U[i][1]))
        Dinv[i] = 1.0 / D
        u[i] = cb.add(tau[J.iq], cb.neg(cb.add(cb.dot(sv, pA[i][0]), cb.dot(sw, pA[i][1]))))
        if J.parent > 0:
            W = (cb.scale(Dinv[i], U[i][0]), cb.scale(Dinv[i], U[i][1]))
            Ia = outer_sub(IA[i], W, U[i])
            f, nn = times(Ia, *c[i])
            f = cb.vadd(cb.vadd(pA[i][0], f), cb.scale(u[i], W[0]))
            nn = cb.vadd(cb.vadd(pA[i][1], nn), cb.scale(u[i], W[1]))
            f, nn = J.force_out(q[J.iq], f, nn)
            p = J.parent
            pA[p] = (cb.vadd(pA[p][0], f), cb.vadd(pA[p][1], nn))
            Ap, Bp, Cp = IA[p]
            A2, B2, C2 = to_parent(J, q[J.iq], Ia)
            IA[p] = (madd(Ap, A2), madd(Bp, B2), madd(Cp, C2))
    qdd: list[Any] = [0.0] * n
    acc: dict[int, tuple[Vec, Vec]] = {0: ([-x for x in g], [0.0] * 3)}
    for i, J in enumerate(joints, start=1):
        sv, sw = J.S()
        a, al = J.motion_in(q[J.iq], *acc[J.parent])
        a, al = cb.vadd(a, c[i][0]), cb.vadd(al, c[i][1])
        x = cb.mul(cb.add(u[i], cb.neg(cb.add(cb.dot(U[i][0], a), cb.dot(U[i][1], al)))),
                   Dinv[i])
        qdd[J.iq] = x
        acc[i] = (cb.vadd(a, cb.scale(x, sv)), cb.vadd(al, cb.scale(x, sw)))
    return qdd


def sx_aba(model: pin.Model) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """(q, q̇, τ, q̈ = ABA) as SX of Pinocchio's (rounded) model."""
    n = model.nv
    joints = [cb.Joint(model, i) for i in range(1, model.njoints)]
    g = [float(x) for x in cb.rnd(model.gravity.linear)]
    q, qd, tau = (ca.SX.sym(s, n) for s in ("q", "qd", "tau"))
    out = aba(joints, g, *([x[i] for i in range(n)] for x in (q, qd, tau)))
    return q, qd, tau, ca.vertcat(*[cb.sx(x) for x in out])


def verify_aba(model: pin.Model, states: int = 5, seed: int = 2, tol: float = 1e-10) -> float:
    """The SX ABA against ``pin.aba`` at random states: the largest error relative to
    max(1, the largest |q̈|); SystemExit above ``tol``."""
    q, qd, tau, qdd = sx_aba(model)
    f = ca.Function("aba", [q, qd, tau], [qdd])
    rng = np.random.default_rng(seed)
    data = model.createData()
    n = model.nv
    worst = 0.0
    for _ in range(states):
        x = [rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(scale=5.0, size=n)]
        ref = pin.aba(model, data, *x)
        got = np.array(f(*x)).ravel()
        worst = max(worst, float(np.abs(got - ref).max() / max(1.0, np.abs(ref).max())))
    if worst > tol:
        raise SystemExit(f"the CasADi SX ABA disagrees with pin.aba: {worst:.2e}")
    return worst
