"""Pᵢ by the plain recursive Newton–Euler algorithm, with q̇ᵢ and q̈ᵢ as graph variables.

Pure module.  :func:`recursive_tau` is the second recursion of formation: where
:mod:`robosym.formation.newton_euler` carries every quantity as coefficients over the basis {q̈ⱼ},
{q̇ⱼq̇ₖ}, "g" (to read off H, C, G), this one carries plain vectors whose components are
polynomials in q̇, q̈ — far fewer operations for P = H q̈ + q̇ᵀC q̇ + hG (form_graph's
``p_form="recursive"``).  Same frames, inertia and equations as the closed form.
"""

from __future__ import annotations

import numpy as np

from robosym.core import poly as P
from robosym.core.mechanism import Mechanism
from robosym.formation.floating import RootInputs, gravity_in_base
from robosym.formation.graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    cvec,
    matvec_into,
    nonzero,
    scaled,
    vadd_into,
    vnode,
)
from robosym.formation.joint_rotation import Rotation, Turn
from robosym.formation.kinematics import Kinematics, body_inertia

_XYZ = "xyz"


def recursive_tau(b: GraphBuilder, mech: Mechanism, kin: Kinematics, qd: list[int],
                   qdd: list[int] | None, grav: np.ndarray, symbolic_inertia: bool,
                   root: RootInputs | None = None) -> list[Poly]:
    """τᵢ of the plain recursive Newton–Euler algorithm in body frames, over q̇ᵢ, q̈ᵢ
    (``qdd`` None: q̈ = 0, the bias q̇ᵀCq̇ + hG of :mod:`robosym.formation.forward_dynamics`).

    Forward (body axes, v̇₀ = −gravity):
        ωᵢ = Qᵀωₚ [+ a q̇ᵢ],  ω̇ᵢ = Qᵀω̇ₚ [+ a q̈ᵢ + (Qᵀωₚ) × a q̇ᵢ],
        v̇ᵢ = Qᵀ(v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r)) [+ a q̈ᵢ + 2 ωᵢ × a q̇ᵢ  (prismatic)].
    Wrenches about the body origin: Fᵢ = m v̇ᵢ + ω̇ᵢ × h + ωᵢ × (ωᵢ × h),
    Nᵢ = I_O ω̇ᵢ + ωᵢ × (I_O ωᵢ) + h × v̇ᵢ; backward fᵢ = Fᵢ + Σ Q_c f_c,
    nᵢ = Nᵢ + Σ (Q_c n_c + r_c × Q_c f_c); τᵢ = a·nᵢ or a·fᵢ.  Exact zeros vanish (axis = z
    leaves one component), every sum of products of atoms becomes one variable, and the
    builder shares identical terms.  A revolute leaf whose grouped inertia is ZZ alone is
    taken in its parent's axes (:func:`_spin_wrench`): no turn by its angle.

    Floating base (``root``, :mod:`robosym.formation.floating`): the base has ω₀ = (v₃, v₄, v₅),
    ω̇₀ = (v̇₃, v̇₄, v̇₅), v̇₀ = (v̇₀, v̇₁, v̇₂) + ω₀ × (v₀, v₁, v₂) + Rᵀ(−g); τ₀…τ₅ are the base
    wrench (f₀, n₀) and joint i's τ is at 6 + i.
    """
    n = mech.n
    off = mech.v_offset
    base = _root_motion(b, root, grav, qdd is not None) if root is not None else None
    W: list[Vec3] = []
    WD: list[Vec3] = []
    VD: list[Vec3] = []
    Z: Vec3 = ({}, {}, {})
    spin: dict[int, tuple[Vec3, Poly]] = {}
    for i, body in enumerate(mech.bodies):
        r, ax = kin.r[i], kin.axis[i]
        parent = body.parent
        nm = str(i + 1)
        if parent < 0 and base is not None:
            w_p, wd_p, vd_p = base
            pnm = "0"
        elif parent < 0:
            w_p, wd_p, vd_p = Z, Z, cvec(grav)
            pnm = "0"
        else:
            w_p, wd_p, vd_p = W[parent], WD[parent], VD[parent]
            pnm = str(parent + 1)
        leaf = _spin_leaf(b, mech, kin, i, symbolic_inertia)
        if leaf is not None:
            spin[i] = _spin_wrench(b, leaf[0], leaf[1], w_p, wd_p, qd[i],
                                   qdd[i] if qdd is not None else None, nm)
            W.append(Z)
            WD.append(Z)
            VD.append(Z)
            continue
        # X = v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r) = v̇ₚ + Uₚ r in the parent's axes.
        X: list[Poly] = [dict(vd_p[c]) for c in range(3)]
        if nonzero(r):
            matvec_into(X, u_matrix(b, w_p, wd_p, pnm), r, False)
        Xn = vnode(b, X, f"X{nm}")
        rot = kin.rot[i]
        wq = rot.apply(b, w_p, f"wp{nm}", True)
        wd = rot.apply(b, wd_p, f"wdp{nm}", True)
        vd = rot.apply(b, Xn, f"Xp{nm}", True)
        aqd = scaled(P.var(qd[i]), ax)
        aqdd = scaled(P.var(qdd[i]), ax) if qdd is not None else Z
        if kin.kind[i] == "revolute":
            wqn = vnode(b, wq, f"wq{nm}")
            vadd_into(wd, aqdd)
            cross_into(wd, wqn, aqd)
            w = [dict(wqn[c]) for c in range(3)]
            vadd_into(w, aqd)
            w_i = vnode(b, w, f"w{nm}")
        else:
            w_i = vnode(b, wq, f"w{nm}")
            vadd_into(vd, aqdd)
            cross_into(vd, w_i, aqd, 2.0)
        W.append(w_i)
        WD.append(vnode(b, wd, f"wd{nm}"))
        VD.append(vnode(b, vd, f"vd{nm}"))

    f_tot: list[Vec3 | None] = [None] * n
    n_tot: list[Vec3 | None] = [None] * n
    tau: list[Poly] = [{} for _ in range(off + n)]
    for i in reversed(range(n)):
        nm = str(i + 1)
        if i in spin:
            tau[off + i] = spin[i][1]
            continue
        F, N = _body_wrench(b, body_inertia(b, mech, i, symbolic_inertia), W[i], WD[i], VD[i],
                            nm)
        for c in mech.children(i):
            if c in spin:
                vadd_into(N, spin[c][0])
                continue
            _add_child(b, kin, F, N, c, f_tot[c], n_tot[c])  # type: ignore[arg-type]
            f_tot[c] = n_tot[c] = None
        f_i = vnode(b, F, f"f{nm}")
        n_i = vnode(b, N, f"n{nm}")
        f_tot[i], n_tot[i] = f_i, n_i
        src = n_i if kin.kind[i] == "revolute" else f_i
        ax = kin.axis[i]
        t: Poly = {}
        for c in range(3):
            if ax[c] != 0.0 and src[c]:
                P.add_into(t, src[c], float(ax[c]))
        tau[off + i] = t
    if base is not None:  # the floating base's wrench: its own plus its children's
        F, N = _body_wrench(b, body_inertia(b, mech, -1, symbolic_inertia), *base, "0")
        for c in mech.children(-1):
            if c in spin:
                vadd_into(N, spin[c][0])
                continue
            _add_child(b, kin, F, N, c, f_tot[c], n_tot[c])  # type: ignore[arg-type]
        for x in range(3):
            tau[x], tau[3 + x] = F[x], N[x]
    return tau


def _spin_leaf(b: GraphBuilder, mech: Mechanism, kin: Kinematics, i: int, symbolic: bool
               ) -> tuple[Rotation, Poly] | None:
    """(R_o, ZZ) of a revolute leaf about z whose (grouped) inertia is ZZ alone (a body
    symmetric about its axis, its YY, MZ and M grouped into the parent), else None."""
    rot = kin.rot[i]
    if (symbolic or kin.kind[i] != "revolute" or mech.children(i) or not rot.factors
            or not isinstance(rot.factors[-1], Turn) or rot.factors[-1].axis != 2
            or rot.factors[-1].constant):
        return None
    m, h, I = body_inertia(b, mech, i, False)
    if m or nonzero(h) or any(I[r][c] for r in range(3) for c in range(3) if (r, c) != (2, 2)):
        return None
    return Rotation(rot.factors[:-1]), I[2][2]


def _spin_wrench(b: GraphBuilder, head: Rotation, zz: Poly, w_p: Vec3, wd_p: Vec3, qd: int,
                 qdd: int | None, nm: str) -> tuple[Vec3, Poly]:
    """The moment about its origin, in its parent's axes, and τ of a leaf spinning about its
    axis z with inertia ZZ alone: with w = R_oᵀωₚ, ωz = w_z + q̇ and ω̇z = (R_oᵀω̇ₚ)_z + q̈,
    n = R_o ZZ (ωz w_y, −ωz w_x, ω̇z) and τ = ZZ ω̇z.  The joint's own turn cancels (the
    body is the same at every q), so the leaf's sin and cos are not needed."""
    w = vnode(b, head.apply(b, w_p, f"ws{nm}", True), f"ws{nm}")
    wz = b.node(P.add(w[2], P.var(qd)), f"w{nm}z")
    wdz_raw = dict(head.apply(b, wd_p, f"wds{nm}", True)[2])
    if qdd is not None:
        P.add_into(wdz_raw, P.var(qdd))
    wdz = b.node(wdz_raw, f"wd{nm}z")
    tau = P.mul(zz, wdz)
    kz = P.mul(zz, wz)
    n_own: list[Poly] = [P.mul(kz, w[1]), P.scale(P.mul(kz, w[0]), -1.0), dict(tau)]
    return vnode(b, head.apply(b, vnode(b, n_own, f"n{nm}"), f"n{nm}s", False), f"Qn{nm}"), tau


def omega_products(b: GraphBuilder, w: Vec3, nm: str) -> dict[tuple[int, int], Poly]:
    """The products ωₐω_b (a ≤ b) of the nonzero components of ω, as atoms ``ww{nm}ab``."""
    return {(a, c): b.node(P.mul(w[a], w[c]), f"ww{nm}{_XYZ[a]}{_XYZ[c]}")
            for a in range(3) for c in range(a, 3) if w[a] and w[c]}


def u_matrix(b: GraphBuilder, w: Vec3, wd: Vec3, nm: str) -> Mat3:
    """U = [ω̇]× + [ω]×[ω]× = [ω̇]× + ωωᵀ − |ω|²1 as atoms ``U{nm}rc`` (Khalil): U r is
    ω̇ × r + ω × (ω × r) for any r, with the six products ωₐω_b shared by every r."""
    p = omega_products(b, w, nm)
    wdx: list[list[Poly]] = [[{}, P.scale(wd[2], -1.0), dict(wd[1])],
                             [dict(wd[2]), {}, P.scale(wd[0], -1.0)],
                             [P.scale(wd[1], -1.0), dict(wd[0]), {}]]
    U: list[list[Poly]] = [[{}, {}, {}] for _ in range(3)]
    for r in range(3):
        for c in range(3):
            e = wdx[r][c]
            if r == c:
                for k in range(3):
                    if k != r and (k, k) in p:
                        P.add_into(e, p[(k, k)], -1.0)
            elif (min(r, c), max(r, c)) in p:
                P.add_into(e, p[(min(r, c), max(r, c))])
            U[r][c] = b.node(e, f"U{nm}{_XYZ[r]}{_XYZ[c]}") if e else {}
    return tuple(tuple(row) for row in U)  # type: ignore[return-value]


def _body_wrench(b: GraphBuilder, inertia: tuple[Poly, Vec3, Mat3], w_i: Vec3, wd_i: Vec3,
                 vd_i: Vec3, nm: str) -> tuple[list[Poly], list[Poly]]:
    """Fᵢ = m v̇ᵢ + U h,  Nᵢ = I_O ω̇ᵢ + ωᵢ × (I_O ωᵢ) + h × v̇ᵢ (U of :func:`u_matrix`).

    With (c, i, j) cyclic and pₐ_b = ωₐω_b, the rotational part is, per component,
        (I ω̇ + ω × I ω)_c = I_cc ω̇_c − I_ci U_jc + I_cj U_ic + I_ij (p_ii − p_jj)
                             + (I_jj − I_ii) p_ij
    (5 mul + 4 add with a general numeric I, against 8 mul + 6 add for I ω̇ + ω × (I ω))."""
    m, h, I = inertia
    F: list[Poly] = [{}, {}, {}]
    N: list[Poly] = [{}, {}, {}]
    if m:
        for c in range(3):
            if vd_i[c]:
                P.mul_into(F[c], m, vd_i[c])
    U = u_matrix(b, w_i, wd_i, nm)
    matvec_into(F, U, h, False)
    cross_into(N, h, vd_i)
    p = omega_products(b, w_i, nm)
    for c in range(3):
        i, j = (c + 1) % 3, (c + 2) % 3
        acc = N[c]
        if I[c][c] and wd_i[c]:
            P.mul_into(acc, I[c][c], wd_i[c])
        if I[c][i] and U[j][c]:
            P.mul_into(acc, I[c][i], U[j][c], -1.0)
        if I[c][j] and U[i][c]:
            P.mul_into(acc, I[c][j], U[i][c])
        d = P.sub(p.get((i, i), {}), p.get((j, j), {}))
        if I[i][j] and d:
            P.mul_into(acc, I[i][j], b.node(d, f"D{nm}{_XYZ[c]}"))
        dI = P.sub(I[j][j], I[i][i])
        if dI and (min(i, j), max(i, j)) in p:
            P.mul_into(acc, dI, p[(min(i, j), max(i, j))])
    return F, N


def _add_child(b: GraphBuilder, kin: Kinematics, F: list[Poly], N: list[Poly], c: int,
               f_c: Vec3, n_c: Vec3) -> None:
    """F += Q_c f_c,  N += Q_c n_c + r_c × Q_c f_c."""
    rot = kin.rot[c]
    fcn = vnode(b, rot.apply(b, f_c, f"Qf{c + 1}_", False), f"Qf{c + 1}")
    vadd_into(F, fcn)
    cross_into(N, kin.r[c], fcn)
    vadd_into(N, rot.apply(b, n_c, f"Qn{c + 1}_", False))


def _root_motion(b: GraphBuilder, root: RootInputs, grav: np.ndarray, accelerated: bool = True
                 ) -> tuple[Vec3, Vec3, Vec3]:
    """(ω₀, ω̇₀, v̇₀) of the floating base with the base twist as variables (``accelerated``
    False: v̇ of the base = 0, the bias of the forward dynamics)."""
    w0: Vec3 = (P.var(root.qd[3]), P.var(root.qd[4]), P.var(root.qd[5]))
    wd0: Vec3 = ((P.var(root.qdd[3]), P.var(root.qdd[4]), P.var(root.qdd[5])) if accelerated
                 else ({}, {}, {}))
    vd: list[Poly] = [P.var(root.qdd[c]) if accelerated else {} for c in range(3)]
    cross_into(vd, w0, (P.var(root.qd[0]), P.var(root.qd[1]), P.var(root.qd[2])))
    vadd_into(vd, gravity_in_base(b, root, grav))
    return w0, wd0, vnode(b, vd, "vd0")
