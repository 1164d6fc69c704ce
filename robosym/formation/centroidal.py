"""The centre of mass and the centroidal momentum map: the quantities com, Jcom and Ag.

Pure module; one hook in :func:`robosym.formation.newton_euler.form_graph` (``centroidal``).
For a fixed or a floating base (Pinocchio's ``centerOfMass``, ``jacobianCenterOfMass`` and
``computeCentroidalMap``; the bodies' inertias, not the fixed base's):

* ``com`` (3): the centre of mass G = Σ mᵢcᵢ / M in the world (base) frame;
* ``Jcom`` (3 × nv): ĠG = Jcom v;
* ``Ag`` (6 × nv): the centroidal momentum (linear, then angular about G, world-aligned
  axes) h_G = Ag v.  Jcom = Ag[0:3] / M.

Method (O(n), one column per coordinate, no walk over the ancestors): the composite inertia
(mᶜ, hᶜ = mᶜ·cᶜ, Iᶜ about the origin, body axes) of every subtree, by the child-to-parent
shift of :func:`robosym.formation.crba_form.fold_into_parent`, and of the whole robot in the
base frame (m₀ᶜ = M, h₀ᶜ, I₀ᶜ); the world pose (Rᵢ, pᵢ) of every body
(:func:`robosym.formation.frame_kinematics.world_poses`; a floating base at
(R(quaternion), q[0..2])).  Then G = p₀ + R₀h₀ᶜ/M and for the column of joint j (body j,
axis a in its axes), the momentum of its subtree moving with the joint at unit rate, about
body j's origin in its axes,

    revolute:   ℓ = a × hᶜⱼ,   k = Iᶜⱼ a;        prismatic:   ℓ = mᶜⱼ a,   k = hᶜⱼ × a,

moved to the world and to G:  Ag[0:3, j] = Rⱼℓ,  Ag[3:6, j] = Rⱼk + (pⱼ − G) × Rⱼℓ.  The
floating base's columns (the base twist in base axes): linear Ag[0:3, k] = M R₀eₖ with
Ag[3:6, k] = 0 (a translation carries no momentum about G); angular
Ag[0:3, 3+k] = R₀(eₖ × h₀ᶜ), Ag[3:6, 3+k] = R₀ I_G eₖ with I_G = I₀ᶜ − (|h₀ᶜ|²1 − h₀ᶜh₀ᶜᵀ)/M
the whole robot's inertia about G in base axes.

The inertial data are the bodies' own (Khalil's grouping of
:mod:`robosym.formation.inertia_grouping` keeps the Lagrangian, not the centre of mass, so it
is not used here).  The division by M is by a number: a model whose total mass is symbolic
(``--identification``, symbolic masses in a document) is refused.
"""

from __future__ import annotations

from robosym.core import poly as P
from robosym.core.graph import Element
from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.formation.crba_form import fold_into_parent
from robosym.formation.floating import RootInputs
from robosym.formation.frame_kinematics import root_pose, world_poses
from robosym.formation.graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    matvec,
    matvec_into,
    vnode,
)
from robosym.formation.joint_rotation import sym_node
from robosym.formation.kinematics import Kinematics, body_inertia, inertial_polys

QUANTITIES = ("com", "Jcom", "Ag")


def _inertia(b: GraphBuilder, mech: Mechanism, i: int, symbolic: bool
             ) -> tuple[Poly, list[Poly], list[list[Poly]]]:
    """(m, h, I_O) of body i (−1: the floating base) as raw polynomials, ungrouped."""
    if symbolic:
        m, h, I = body_inertia(b, mech, i, True)
        return dict(m), [dict(x) for x in h], [[dict(x) for x in row] for row in I]
    body = mech.base if i < 0 else mech.bodies[i]
    if body is None:
        return {}, [{}, {}, {}], [[{}, {}, {}] for _ in range(3)]
    return inertial_polys(body, lambda x: b.lin(x, mech.parameters))


def composites(b: GraphBuilder, mech: Mechanism, kin: Kinematics, symbolic: bool
               ) -> tuple[list[tuple[Poly, Vec3, Mat3]], tuple[Poly, Vec3, Mat3]]:
    """(mᶜ, hᶜ, Iᶜ) of every body's subtree about its origin in its axes, and of the whole
    robot in the base frame (the floating base's own inertia included; a fixed base's not)."""
    n = mech.n
    raw = [_inertia(b, mech, i, symbolic) for i in range(n)]
    base = (_inertia(b, mech, -1, symbolic) if mech.floating
            else ({}, [{}, {}, {}], [[{}, {}, {}] for _ in range(3)]))
    out: list[tuple[Poly, Vec3, Mat3] | None] = [None] * n
    for i in reversed(range(n)):
        nm = str(i + 1)
        m, h, I = raw[i]
        mc = b.node(m, f"cm_m{nm}")
        hc = vnode(b, h, f"cm_h{nm}")
        Ic = sym_node(b, I, f"cm_I{nm}")
        out[i] = (mc, hc, Ic)
        parent = mech.bodies[i].parent
        pm, ph, pI = raw[parent] if parent >= 0 else base
        fold_into_parent(b, kin.rot[i], kin.r[i], mc, hc, Ic, pm, ph, pI,
                         f"cm_hq{nm}", f"cm_Iq{nm}")
    m0, h0, I0 = base
    whole = (b.node(m0, "cm_M"), vnode(b, h0, "cm_h0"), sym_node(b, I0, "cm_I0"))
    return [x for x in out if x is not None], whole


def form_centroidal(b: GraphBuilder, mech: Mechanism, kin: Kinematics,
                    root: RootInputs | None, symbolic_inertia: bool,
                    elements: list[Element]) -> None:
    """The elements com (r, 0, 0), Jcom (r, c, 0) and Ag (r, c, 0) (module docstring)."""
    comp, (M, h0, I0) = composites(b, mech, kin, symbolic_inertia)
    if not M or any(mono for mono in M):
        raise InputError("the centre of mass is not formed for a symbolic total mass (com "
                         "divides by it): form with numeric masses (--numeric, no "
                         "--identification)")
    mass = float(M[()])
    if mass <= 0.0:
        raise InputError("the centre of mass is not formed: the robot has no mass")
    inv = 1.0 / mass
    pose = world_poses(b, mech, kin, range(mech.n), root_pose(b, mech, root))
    if root is not None:
        R0, p0 = pose[-1]
    else:
        R0 = tuple(tuple(P.const(1.0) if r == c else {} for c in range(3))  # type: ignore[assignment]
                   for r in range(3))
        p0 = ({}, {}, {})
    # G = p0 + R0 h0 / M
    raw = matvec(R0, h0, False)
    Rh0 = vnode(b, raw, "cm_Rh0")
    G = [P.add(p0[r], P.scale(Rh0[r], inv)) if Rh0[r] else dict(p0[r]) for r in range(3)]
    Gn = vnode(b, G, "com")
    for r in range(3):
        if Gn[r]:
            b.element(elements, "com", (r, 0, 0), Gn[r], f"com{r + 1}")
    off = mech.v_offset

    def column(c: int, lin: Vec3, ang: list[Poly]) -> None:
        for r in range(3):
            if lin[r]:
                b.element(elements, "Ag", (r, c, 0), lin[r], f"Ag{r + 1}_{c + 1}")
                b.element(elements, "Jcom", (r, c, 0), P.scale(lin[r], inv),
                          f"Jcom{r + 1}_{c + 1}")
            if ang[r]:
                b.element(elements, "Ag", (3 + r, c, 0), ang[r], f"Ag{4 + r}_{c + 1}")

    if root is not None:
        for k in range(3):
            column(k, tuple(P.scale(R0[r][k], mass) for r in range(3)), [{}, {}, {}])  # type: ignore[arg-type]
        hh = P.total(P.mul(x, x) for x in h0 if x)
        IG: list[list[Poly]] = [[{} for _ in range(3)] for _ in range(3)]
        for a in range(3):
            for c in range(a, 3):
                e = dict(I0[a][c])
                if a == c and hh:
                    P.add_into(e, hh, -inv)
                if h0[a] and h0[c]:
                    P.mul_into(e, h0[a], h0[c], inv)
                IG[a][c] = IG[c][a] = e
        IGn = sym_node(b, IG, "cm_IG")
        for k in range(3):
            unit: list[Poly] = [{}, {}, {}]
            unit[k] = P.const(1.0)
            lb: list[Poly] = [{}, {}, {}]
            cross_into(lb, unit, h0)
            lin = vnode(b, matvec(R0, vnode(b, lb, f"cm_l0{k}"), False), f"cm_L0{k}")
            ang = matvec(R0, [IGn[r][k] for r in range(3)], False)
            column(3 + k, lin, ang)
    for j in range(mech.n):
        nm = str(j + 1)
        mc, hc, Ic = comp[j]
        axis: list[Poly] = [P.const(float(x)) if x != 0.0 else {} for x in kin.axis[j]]
        lb = [{}, {}, {}]
        kb: list[Poly] = [{}, {}, {}]
        if kin.kind[j] == "revolute":
            cross_into(lb, axis, hc)
            matvec_into(kb, Ic, axis, False)
        else:
            lb = [P.mul(mc, axis[r]) if mc and axis[r] else {} for r in range(3)]
            cross_into(kb, hc, axis)
        Rj, pj = pose[j]
        lin = vnode(b, matvec(Rj, vnode(b, lb, f"cm_l{nm}"), False), f"cm_L{nm}")
        ang = matvec(Rj, vnode(b, kb, f"cm_k{nm}"), False)
        d = vnode(b, [P.sub(pj[r], Gn[r]) for r in range(3)], f"cm_d{nm}")
        cross_into(ang, d, lin)
        column(off + j, lin, ang)
