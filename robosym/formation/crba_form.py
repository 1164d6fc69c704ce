"""H by the composite-rigid-body algorithm (CRBA) in the calculating graph.

Pure module.  :func:`crba_H` is the third recursion of formation (beside the closed-form
Newton–Euler of :mod:`robosym.formation.newton_euler`, whose coefficients of q̈ⱼ are H's columns, and
the plain recursion of :mod:`robosym.formation.rnea_form` for P): the inertia matrix from the
composite inertias of the subtrees, which needs far fewer operations than reading H off the
Newton–Euler wrenches over the basis when the joint axes are general.  Same frames and
inertial data (:func:`robosym.formation.kinematics.body_inertia`: m, h = m·c and I_O about the body
origin, body axes); the joint axis passes through the body origin.

Composite inertia of the subtree of i about i's origin, in i's axes (leaves first), with
Q = ᶦR_c and r the origin of child c in i's axes:

    mᶜᵢ = mᵢ + Σ_c mᶜ_c,     hᶜᵢ = hᵢ + Σ_c (h′ + mᶜ_c r),     h′ = Q hᶜ_c,
    Iᶜᵢ = I_Oᵢ + Σ_c (Q Iᶜ_c Qᵀ + mᶜ_c(|r|²1 − r rᵀ) + 2(r·h′)1 − h′rᵀ − r h′ᵀ).

(The last terms are −mᶜ[r]×² − [r]×[h′]× − [h′]×[r]×, the parallel-axis shift of a body
of mass mᶜ and first moment h′.)  The wrench of a unit acceleration of joint j on its
subtree, about j's origin: revolute about a:  f = a × hᶜⱼ, n = Iᶜⱼ a;  prismatic along a:
f = mᶜⱼ a, n = hᶜⱼ × a.  Carried to each ancestor i (f ← Q f, n ← Q n + r × Q f, child to
parent) it gives Hᵢⱼ = a_i·n (revolute i) or a_i·f (prismatic i); Hⱼⱼ at j itself.

G from the same composites (:func:`composite_G`): Gᵢ = aᵢ·(hᶜᵢ × v̇ᵢ), v̇ᵢ = −gravity in i's
axes.  Rotations go through :class:`robosym.formation.joint_rotation.Rotation` (turns in the
customised frames of :mod:`robosym.formation.link_frames`).

A floating base adds the root stage (:func:`crba_H`): the wrenches carried on to the base
are the base rows, the whole robot's composite is the 6 × 6 root block.

Closed chains: H is the tree's (the cut joints enter through B).  Numeric inertia folds
mᶜ(|r|²1 − r rᵀ) into constants; only the congruence Q Iᶜ Qᵀ and the products with h′ cost
operations.
"""

from __future__ import annotations

import numpy as np

from robosym.core import poly as P
from robosym.core.mechanism import Mechanism
from robosym.formation.graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    cvec,
    dot,
    matvec_into,
    vnode,
)
from robosym.formation.joint_rotation import Rotation, sym_node
from robosym.formation.kinematics import Kinematics, body_inertia, wrench_to_parent


def fold_into_parent(b: GraphBuilder, rot: Rotation, r: Vec3, m: Poly, h: Vec3, I: Mat3,
                     pm: Poly | None, ph: list[Poly], pI: list[list[Poly]], name_h: str,
                     name_I: str) -> None:
    """Add the composite (m, h, I) of a child, about its origin in its axes, to its
    parent's raw sums (pm, ph, pI) about the parent's origin in the parent's axes:
    pm += m,  ph += h′ + m r,  pI += Q I Qᵀ + m(|r|²1 − r rᵀ) + 2(r·h′)1 − h′rᵀ − r h′ᵀ,
    h′ = Q h (Q = ᵖR_c applied as ``rot``'s turns, r the child's origin in the parent).
    ``m`` = {} (``pm`` None): the same shift of a mass-free (h, I), the time derivative of
    an inertia (:mod:`robosym.formation.coriolis_form`).  ``name_h``, ``name_I``: names of h′'s and
    the congruence's variables."""
    hpn = vnode(b, rot.apply(b, h, f"{name_h}_", False), name_h)
    if pm is not None:
        P.add_into(pm, m)
    for c in range(3):
        if hpn[c]:
            P.add_into(ph[c], hpn[c])
        if r[c] and m:
            P.mul_into(ph[c], m, r[c])
    QIQ = rot.congruence(b, I, name_I)
    rr = dot(r, r)
    rh = dot(r, hpn)
    for a in range(3):
        for c in range(a, 3):
            e = pI[a][c]
            P.add_into(e, QIQ[a][c])
            if a == c:
                if rr and m:
                    P.mul_into(e, m, rr)
                if rh:
                    P.add_into(e, rh, 2.0)
            if r[a] and r[c] and m:
                P.mul_into(e, m, P.mul(r[a], r[c]), -1.0)
            if hpn[a] and r[c]:
                P.mul_into(e, hpn[a], r[c], -1.0)
            if r[a] and hpn[c]:
                P.mul_into(e, r[a], hpn[c], -1.0)
            if a != c:
                pI[c][a] = e


Composites = tuple[list[Poly], list[Vec3], list[Mat3]]


def composite_inertias(b: GraphBuilder, mech: Mechanism, kin: Kinematics,
                       symbolic_inertia: bool) -> Composites:
    """(mᶜ, hᶜ, Iᶜ) of the subtree of every body, about its origin in its axes, as atoms."""
    n = mech.n
    mc: list[Poly] = [{} for _ in range(n)]
    hc: list[Vec3] = [({}, {}, {}) for _ in range(n)]
    raw_m: list[Poly] = []
    raw_h: list[list[Poly]] = []
    raw_I: list[list[list[Poly]]] = []
    for i in range(n):
        m, h, I = body_inertia(b, mech, i, symbolic_inertia)
        raw_m.append(dict(m))
        raw_h.append([dict(x) for x in h])
        raw_I.append([[dict(I[r][c]) for c in range(3)] for r in range(3)])
    out_I: list[Mat3 | None] = [None] * n
    for i in reversed(range(n)):
        nm = str(i + 1)
        mc[i] = b.node(raw_m[i], f"mc{nm}")
        hc[i] = vnode(b, raw_h[i], f"hc{nm}")
        out_I[i] = Ii = sym_node(b, raw_I[i], f"Ic{nm}")
        parent = mech.bodies[i].parent
        if parent >= 0:
            fold_into_parent(b, kin.rot[i], kin.r[i], mc[i], hc[i], Ii,
                             raw_m[parent], raw_h[parent], raw_I[parent], f"hq{nm}", f"Ic{nm}q")
    Ic: list[Mat3] = []
    for x in out_I:
        if x is None:
            raise RuntimeError("composite inertia not formed")
        Ic.append(x)
    return mc, hc, Ic


def base_composite(b: GraphBuilder, mech: Mechanism, kin: Kinematics, mc: list[Poly],
                   hc: list[Vec3], Ic: list[Mat3], symbolic_inertia: bool
                   ) -> tuple[Poly, Vec3, Mat3]:
    """(M, h₀ᶜ, I₀ᶜ) of a floating base: the root link's inertia and its children's
    composites folded in, about the base origin in base axes, as atoms (the root block of
    H, and the base body of :mod:`robosym.formation.coriolis_form`)."""
    m0, h0, I0 = body_inertia(b, mech, -1, symbolic_inertia)
    pm, ph = dict(m0), [dict(x) for x in h0]
    pI = [[dict(I0[r][c]) for c in range(3)] for r in range(3)]
    for c in mech.children(-1):
        fold_into_parent(b, kin.rot[c], kin.r[c], mc[c], hc[c], Ic[c], pm, ph, pI,
                         f"hq{c + 1}", f"Ic{c + 1}q")
    return b.node(pm, "mc0"), vnode(b, ph, "hc0"), sym_node(b, pI, "Ic0")


def crba_H(b: GraphBuilder, mech: Mechanism, kin: Kinematics, symbolic_inertia: bool,
           grav: np.ndarray | None = None, root_acc: Vec3 | None = None
           ) -> tuple[dict[tuple[int, int], Poly], dict[int, Poly]]:
    """{(i, j): Hᵢⱼ} for i ≤ j (0-based coordinates, only the nonzero ones) as raw
    polynomials over the builder's atoms (the caller defines the elements), and with
    ``grav`` (−gravity in the base frame) {i: Gᵢ} from the same composites
    (:func:`composite_G`), else {}.

    A floating base (``mech.floating``; joint j is coordinate 6 + j) adds the root stage:
    the unit-acceleration wrench of joint j carried to the base origin, base axes, is
    column 6 + j of the base rows (force, then torque: the free-flyer's convention), and the
    root block is the whole robot's composite (M, h₀ᶜ, I₀ᶜ) of :func:`base_composite`:
    H[0:3, 0:3] = M·1, H[0:3, 3 + k] = eₖ × h₀ᶜ, H[3:6, 3:6] = I₀ᶜ.  Its G needs
    ``root_acc``, the base's acceleration at rest Rᵀ(−gravity) in base axes."""
    n = mech.n
    off = mech.v_offset
    mc, hc, Ic = composite_inertias(b, mech, kin, symbolic_inertia)
    H: dict[tuple[int, int], Poly] = {}
    for j in range(n):
        aj = [P.const(float(x)) if x != 0.0 else {} for x in kin.axis[j]]
        Icj = Ic[j]
        f: list[Poly] = [{}, {}, {}]
        nn: list[Poly] = [{}, {}, {}]
        if kin.kind[j] == "revolute":
            cross_into(f, aj, hc[j])
            matvec_into(nn, Icj, aj, False)
        else:
            for c in range(3):
                if aj[c] and mc[j]:
                    P.mul_into(f[c], mc[j], aj[c])
            cross_into(nn, hc[j], aj)
        i = j
        while True:
            nm = f"{i + 1}_{j + 1}"
            fv = vnode(b, f, f"Fc{nm}")
            nv = vnode(b, nn, f"Nc{nm}")
            src = nv if kin.kind[i] == "revolute" else fv
            t = dot(src, [P.const(float(x)) if x != 0.0 else {} for x in kin.axis[i]])
            if t:
                H[(off + i, off + j)] = t
            parent = mech.bodies[i].parent
            if parent < 0 and not mech.floating:
                break
            fq, nn = wrench_to_parent(b, kin, i, fv, nv, f"Fq{nm}", f"Nq{nm}")
            f = [dict(x) for x in fq]
            if parent < 0:  # the base's rows: force, then torque about its origin
                for r in range(3):
                    for row, e in ((r, f[r]), (3 + r, nn[r])):
                        if e:
                            H[(row, off + j)] = e
                break
            i = parent
    G: dict[int, Poly] = {}
    if mech.floating:
        M, h0, I0 = base_composite(b, mech, kin, mc, hc, Ic, symbolic_inertia)
        for r in range(3):
            if M:
                H[(r, r)] = dict(M)
            for a in range(r, 3):
                if I0[r][a]:
                    H[(3 + r, 3 + a)] = dict(I0[r][a])
        for k in range(3):  # H[0:3, 3 + k] = eₖ × h₀ᶜ
            col: list[Poly] = [{}, {}, {}]
            cross_into(col, cvec(np.eye(3)[k]), h0)
            for r in range(3):
                if col[r]:
                    H[(r, 3 + k)] = col[r]
        if grav is not None:
            if root_acc is None:
                raise ValueError("a floating base's G needs the base's acceleration at rest")
            G = composite_G(b, mech, kin, mc, hc, grav, root_acc)
            t0: list[Poly] = [{}, {}, {}]
            cross_into(t0, h0, root_acc)
            for r in range(3):
                if M and root_acc[r]:
                    G[r] = P.mul(M, root_acc[r])
                if t0[r]:
                    G[3 + r] = t0[r]
    elif grav is not None:
        G = composite_G(b, mech, kin, mc, hc, grav)
    return H, G


def composite_G(b: GraphBuilder, mech: Mechanism, kin: Kinematics, mc: list[Poly],
                hc: list[Vec3], grav: np.ndarray, root_acc: Vec3 | None = None
                ) -> dict[int, Poly]:
    """Gᵢ from the composites: at rest every body of the subtree of i has the acceleration
    v̇ = −gravity, so the wrench about i's origin is (mᶜᵢ v̇, hᶜᵢ × v̇) and
    Gᵢ = aᵢ·(hᶜᵢ × v̇ᵢ) (revolute) or mᶜᵢ aᵢ·v̇ᵢ (prismatic), v̇ᵢ = Qᵢᵀ v̇ₚ in i's axes
    (keys 0-based coordinates: 6 + i with a floating base, whose acceleration at rest in
    base axes is ``root_acc``)."""
    acc: list[Vec3] = []
    G: dict[int, Poly] = {}
    off = mech.v_offset
    base = root_acc if root_acc is not None else cvec(grav)
    for i, body in enumerate(mech.bodies):
        nm = str(i + 1)
        vp = base if body.parent < 0 else acc[body.parent]
        v = vnode(b, kin.rot[i].apply(b, vp, f"g{nm}_", True), f"g{nm}")
        acc.append(v)
        a = [P.const(float(x)) if x != 0.0 else {} for x in kin.axis[i]]
        if kin.kind[i] == "revolute":
            t: list[Poly] = [{}, {}, {}]
            cross_into(t, hc[i], v)
            g = dot(t, a)
        else:
            g = P.mul(mc[i], dot(a, v)) if mc[i] else {}
        if g:
            G[off + i] = g
    return G
