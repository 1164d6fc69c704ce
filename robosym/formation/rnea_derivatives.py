"""∂P/∂q and ∂P/∂q̇ of a tree (fixed or floating base) by the analytical recursion over the
composites.

Pure module.  :func:`rnea_derivatives` gives the entries of ``dP_dq`` and ``dP_dqd`` (the
rigid-body part: no friction, no closure forces) by the derivative algorithm of Singh, Russell
and Wensing (2022), "Efficient analytical derivatives of rigid-body dynamics using spatial
vector algebra" — the structure of Carpentier and Mansard's (2018), which Pinocchio's
``computeRNEADerivatives`` implements in the world frame — written in body frames with the
machinery of :mod:`robosym.formation.coriolis_form`: one forward pass (velocities and
accelerations), one backward pass (composites), four force vectors per joint carried to its
ancestors and each entry a dot product.  Forward-mode differentiation of the recursive P
(:func:`robosym.formation.derivatives.differentiate`) carries a motion and a wrench per
(ancestor, descendant) pair through every link instead.

Spatial notation as :mod:`robosym.formation.coriolis_form` (motions (ω, v), forces (n, f)
about the body's origin in its axes, V × the motion cross product, ×* its dual).  For joint
k (axis Sₖ, parent λ): Ψ̇ₖ = V_λ × Sₖ (= Ṡₖ, since Sₖ × Sₖ = 0), Ψ̈ₖ = a_λ × Sₖ + V_λ × Ψ̇ₖ,
with a the spatial accelerations (a₀ = (0, −g): gravity as a base acceleration) and V_λ, a_λ
the parent's in k's axes.  Perturbing qₖ turns the subtree of k rigidly about Sₖ and adds
δV = Ψ̇ₖ, δa = Ψ̈ₖ + Ψ̇ₖ × V to each of its bodies, so that, with the composites of the
subtree of j (Iᶜⱼ, Bᶜⱼ = ½Dᶜⱼ + ½ℓᶜⱼ×̄* as in coriolis_form, fᶜⱼ the sum of the bodies'
forces fᵢ = Iᵢaᵢ + Vᵢ ×* IᵢVᵢ, τⱼ = Sⱼ·fᶜⱼ):

    ∂τⱼ/∂qₖ = Sⱼ · Fqₖ,        Fqₖ = Sₖ ×* fᶜₖ + Iᶜₖ Ψ̈ₖ + 2Bᶜₖ Ψ̇ₖ   (j = k or j ≺ k)
    ∂τₖ/∂qⱼ = Aₖ · Ψ̈ⱼ + 2Eₖ · Ψ̇ⱼ,  Aₖ = Iᶜₖ Sₖ,  Eₖ = Bᶜₖᵀ Sₖ        (j ≺ k)
    ∂τⱼ/∂q̇ₖ = 2 Sⱼ · Fₖ,       Fₖ = Iᶜₖ Ψ̇ₖ + Bᶜₖ Sₖ                  (j = k or j ≺ k)
    ∂τₖ/∂q̇ⱼ = 2 (Aₖ · Ψ̇ⱼ + Eₖ · Sⱼ)                                   (j ≺ k)

and 0 where neither joint is an ancestor of the other (∂P/∂q̇ = 2 Cm: F, A, E are
coriolis_form's, the same variables when both are formed).  At j = k the two rules of ∂τ/∂q
agree (Sₖ · (Sₖ ×* f) = 0).

A floating base (Pinocchio's free-flyer) is the root body with the six columns S = 1₆ of
coriolis_form, attached to the base: perturbing its tangent coordinate x turns (or shifts)
the whole tree rigidly, so Ψ̇ₓ = 0 (its parent, the world, is at rest), Ψ̈ₓ = (0, Rᵀ(−g)) × Sₓ,
and Ṡₓ = V₀ × Sₓ ≠ Ψ̇ₓ.  In general ∂τₖ/∂q̇ⱼ = Aₖ · (Ṡⱼ + Ψ̇ⱼ) + 2Eₖ · Sⱼ, and within the
base's own block (y, x both base columns) the rule of a descendant applies:
∂τ_y/∂qₓ = A_y · Ψ̈ₓ, ∂τ_y/∂q̇ₓ = A_y · Ṡₓ + 2E_y · Sₓ.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robosym.core import poly as P
from robosym.core.mechanism import Mechanism
from robosym.formation.coriolis_form import (
    ZERO,
    RateComposites,
    Spatial,
    columns,
    combine,
    cross_star,
    inertia_times,
    motion_cross,
    pair,
    root_columns,
    velocities,
)
from robosym.formation.crba_form import base_composite, composite_inertias
from robosym.formation.floating import gravity_in_base
from robosym.formation.graph_builder import (
    GraphBuilder,
    Poly,
    cross_into,
    cvec,
    vadd_into,
    vnode,
)
from robosym.formation.kinematics import JointInputs, Kinematics, wrench_to_parent

Entries = dict[tuple[int, int], Poly]


def _accelerations(b: GraphBuilder, mech: Mechanism, kin: Kinematics, V: Sequence[Spatial],
                   qd: Sequence[int], qdd: Sequence[int], a0: Spatial
                   ) -> tuple[list[Spatial], list[Spatial]]:
    """Per body k, in its axes: a_λ (the parent's spatial acceleration; the base's ``a0``,
    fixed: (0, −g)) and aₖ = a_λ + Sₖq̈ₖ + Ṡₖq̇ₖ."""
    Ap: list[Spatial] = []
    A: list[Spatial] = []
    for i, body in enumerate(mech.bodies):
        nm = str(i + 1)
        rot, r = kin.rot[i], kin.r[i]
        al_p, a_p = A[body.parent] if body.parent >= 0 else a0
        u: list[Poly] = [dict(x) for x in a_p]
        cross_into(u, al_p, r)
        ap = (vnode(b, rot.apply(b, al_p, f"alp{nm}", True), f"alq{nm}") if any(al_p) else ZERO,
              vnode(b, rot.apply(b, vnode(b, u, f"ao{nm}"), f"aop{nm}", True), f"aq{nm}"))
        Ap.append(ap)
        al = [dict(x) for x in ap[0]]
        a = [dict(x) for x in ap[1]]
        ax = cvec(kin.axis[i])
        Sd = columns(b, kin, i, 0, V[i])[0][2]
        tgt = al if kin.kind[i] == "revolute" else a
        for c in range(3):
            if ax[c]:
                P.mul_into(tgt[c], ax[c], P.var(qdd[i]))
        vadd_into(al, [P.mul(x, P.var(qd[i])) for x in Sd[0]])
        vadd_into(a, [P.mul(x, P.var(qd[i])) for x in Sd[1]])
        A.append((vnode(b, al, f"al{nm}"), vnode(b, a, f"a{nm}")))
    return Ap, A


# One column of a joint: (coordinate, S, Ṡ, Ψ̇, Ψ̈).  A joint's column has Ψ̇ = Ṡ; the
# floating base's (its parent the world at rest) Ψ̇ = 0 and Ψ̈ = a₀ × S.
Column = tuple[int, Spatial, Spatial, Spatial, Spatial]


def rnea_derivatives(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
                     grav: np.ndarray, symbolic_inertia: bool) -> tuple[Entries, Entries]:
    """({(i, j): ∂Pᵢ/∂qⱼ}, {(i, j): ∂Pᵢ/∂q̇ⱼ}) of the rigid bodies of the tree ``mech``
    (coordinates as the model's; entries absent where structurally 0) as raw polynomials
    (module docstring).  A floating base (``inputs.root``, Pinocchio's free-flyer) is the
    root body n with the six columns S = 1₆ (coordinates 0…5), in the tangent convention of
    Pinocchio's integrate: its qⱼ columns turn and shift the whole tree rigidly."""
    n = mech.n
    off = mech.v_offset
    root = inputs.root
    V0: Spatial | None = None
    a0: Spatial = (ZERO, cvec(grav))
    if root is not None:
        V0 = ((P.var(root.qd[3]), P.var(root.qd[4]), P.var(root.qd[5])),
              (P.var(root.qd[0]), P.var(root.qd[1]), P.var(root.qd[2])))
        gb = gravity_in_base(b, root, grav)  # Rᵀ(−g), atoms
        lin = [P.add(P.var(root.qdd[c]), gb[c]) for c in range(3)]
        a0 = ((P.var(root.qdd[3]), P.var(root.qdd[4]), P.var(root.qdd[5])),
              vnode(b, lin, "ab"))
    Vp: list[Spatial] = []  # V_λ of every body in its axes
    V = velocities(b, mech, kin, inputs.qd, V0, Vp)
    Ap, Acc = _accelerations(b, mech, kin, V, inputs.qd, inputs.qdd, a0)
    base = n if V0 is not None else -1
    parent = [x.parent if x.parent >= 0 else base for x in mech.bodies] + [-1]
    cols: list[list[Column]] = []
    for k in range(n):  # Ψ̈ₖ = a_λ × Sₖ + V_λ × Ψ̇ₖ
        ((x, S, Sd),) = columns(b, kin, k, off + k, V[k])
        w1, v1 = motion_cross(Ap[k], S)
        w2, v2 = motion_cross(Vp[k], Sd)
        vadd_into(w1, w2)
        vadd_into(v1, v2)
        cols.append([(x, S, Sd, Sd, (vnode(b, w1, f"Psw{k + 1}"), vnode(b, v1, f"Psv{k + 1}")))])
    mc, hc, Ic = composite_inertias(b, mech, kin, symbolic_inertia)
    rates = RateComposites(b, mech, V, V0, symbolic_inertia)
    Fn: list[list[Poly]] = []  # fᶜ, raw sums (children folded in as they finish)
    Ff: list[list[Poly]] = []
    for i, (m, h, I) in enumerate(rates.inertia):  # fᵢ = Iᵢaᵢ + Vᵢ ×* ℓᵢ (ℓ = 2·½ℓ)
        Vi, Ai = (V[i], Acc[i]) if i < n else (V0, a0)
        fn, ff = inertia_times(m, h, I, Ai)
        vn, vf = cross_star(Vi, rates.ell[i])  # type: ignore[arg-type]
        vadd_into(fn, vn, 2.0)
        vadd_into(ff, vf, 2.0)
        Fn.append(fn)
        Ff.append(ff)
    if V0 is not None:  # the base: its six columns and its composite inertia
        rc: list[Column] = []
        for x, S, Sd in root_columns(b, V0):
            # Ψ̈ = (0, Rᵀ(−g)) × S (the world's acceleration in base axes): (0, g_b × e) for
            # an angular column (e, 0), 0 for a linear one
            psi: list[Poly] = [{}, {}, {}]
            cross_into(psi, gb, S[0])
            rc.append((x, S, Sd, (ZERO, ZERO), (ZERO, vnode(b, psi, f"Psv0{x}"))))
        cols.append(rc)
        m0, h0, I0 = base_composite(b, mech, kin, mc, hc, Ic, symbolic_inertia)
        mc.append(m0)
        hc.append(h0)
        Ic.append(I0)
    dq: Entries = {}
    dqd: Entries = {}
    for k in [*reversed(range(n)), *([n] if V0 is not None else [])]:  # leaves first
        nm = str(k + 1) if k < n else "0"
        p = parent[k]
        e, J, ell = rates.finish(kin, k, p, nm)
        fc = (vnode(b, Fn[k], f"fcn{nm}"), vnode(b, Ff[k], f"fcf{nm}"))
        if p >= 0:
            fq, nq = wrench_to_parent(b, kin, k, fc[1], fc[0], f"fcq{nm}")
            vadd_into(Fn[p], nq)
            vadd_into(Ff[p], fq)
        own: list[tuple[int, Spatial, Spatial, Spatial, Spatial, Spatial]] = []
        for x, S, Sd, Psd, Psdd in cols[k]:
            tag = f"{x + 1}_{x + 1}"
            u = inertia_times({}, e, J, S)  # ½Dᶜ S
            w = cross_star(S, ell)  # S ×* ½ℓᶜ
            A = combine(b, [(inertia_times(mc[k], hc[k], Ic[k], S), 1.0)], f"CA{tag}")
            E = combine(b, [(u, 1.0), (w, -1.0)], f"CE{tag}")
            if len(cols[k]) > 1:  # the base: no ancestor; its own block by the A, E rule
                own.append((x, S, Sd, Psdd, A, E))
                continue
            F = combine(b, [(inertia_times(mc[k], hc[k], Ic[k], Sd), 1.0), (u, 1.0),
                             (w, 1.0)], f"CF{tag}")
            Fq = combine(b, [(cross_star(S, fc), 1.0),
                              (inertia_times(mc[k], hc[k], Ic[k], Psdd), 1.0),
                              (inertia_times({}, e, J, Psd), 2.0),
                              (cross_star(Psd, ell), 2.0)], f"DF{tag}")
            dq[(x, x)] = pair(S, Fq)
            dqd[(x, x)] = P.scale(pair(S, F), 2.0)
            j = k
            while (p := parent[j]) >= 0:
                at = f"{p + 1 if p < n else 0}_{x + 1}"
                carried: list[Spatial] = []
                for z, name in ((F, "CF"), (A, "CA"), (E, "CE"), (Fq, "DF")):
                    fq, nq = wrench_to_parent(b, kin, j, z[1], z[0], f"{name}{at}f")
                    carried.append((vnode(b, nq, f"{name}{at}n"), fq))
                F, A, E, Fq = carried
                j = p
                for y, Sy, Sdy, Psdy, Psddy in cols[j]:
                    dq[(y, x)] = pair(Sy, Fq)
                    dqd[(y, x)] = P.scale(pair(Sy, F), 2.0)
                    dq[(x, y)] = P.add_into(pair(Psddy, A), pair(Psdy, E), 2.0)
                    # A·(Ṡ + Ψ̇) + 2E·S (a joint's column: Ψ̇ = Ṡ)
                    d = P.add_into(pair(Sdy, A), pair(Sy, E), 2.0)
                    dqd[(x, y)] = P.add_into(d, pair(Psdy, A))
        for y, _, _, _, Ay, Ey in own:
            for x, S, Sd, Psdd, _, _ in own:  # Ψ̇ = 0
                dq[(y, x)] = pair(Psdd, Ay)
                dqd[(y, x)] = P.add_into(pair(Sd, Ay), pair(S, Ey), 2.0)
    return ({ij: p for ij, p in dq.items() if p}, {ij: p for ij, p in dqd.items() if p})
