"""The Coriolis matrix Cm(q, q̇) by a recursion over the composite inertias.

Pure module.  :func:`form_Cm` forms Cmᵢⱼ = Σₖ Cᵢⱼₖ q̇ₖ (C the Christoffel symbols of the
first kind of H, so Cm q̇ = q̇ᵀCq̇ and Ḣ − 2Cm is skew-symmetric) by the algorithm of
Echeandia & Wensing (2021), "Numerical methods to compute the Coriolis matrix and
Christoffel symbols for rigid-body systems" — the one Pinocchio's ``computeCoriolisMatrix``
implements in the world frame — written here in body frames, so that the joint motion
subspaces are the constant axes and the child-to-parent transforms keep the sparsity of
the joint rotations.  One forward pass (velocities), one backward pass (composites), and
each entry a dot product: O(n²) entries of O(1) work each, against the O(n³) sums over the
C tensor's elements.

Spatial vectors of body i, in its axes about its origin: a motion (ω, v) (v the velocity of
the point at the origin), a force (n, f) (n the moment about the origin), paired
(ω, v)·(n, f) = ω·n + v·f.  An inertia (m, h = m·c, I_O) acts as
I(ω, v) = (I_O ω + h × v, m v + ω × h); V ×* (n, f) = (ω × n + v × f, ω × f).

Forward pass (fixed base at rest; Q = ᵖRᵢ, r the origin of i in its parent p, a the axis):

    ωᵢ = Qᵀωₚ [+ a q̇ᵢ],   vᵢ = Qᵀ(vₚ + ωₚ × r) [+ a q̇ᵢ  (prismatic)]
    Sᵢ = (a, 0) (revolute) or (0, a) (prismatic),   Ṡᵢ = Vᵢ × Sᵢ = (ωᵢ × a, vᵢ × a) or (0, ωᵢ × a)
    ℓᵢ = Iᵢ Vᵢ (the momentum),   İᵢ = Vᵢ×* Iᵢ − Iᵢ Vᵢ×

İᵢ is an inertia of mass 0: first moment ḣ = m v + ω × h (ℓ's linear part) and
İ_O = [ω]×I_O − I_O[ω]× + 2(h·v)1 − v hᵀ − h vᵀ.

Backward pass, leaves first, the subtree of k in k's frame (children shifted as
:func:`robosym.formation.crba_form.fold_into_parent`, wrenches by
:func:`robosym.formation.kinematics.wrench_to_parent`): Iᶜₖ
(:func:`~robosym.formation.crba_form.composite_inertias`),
Dᶜₖ = Σ İ (mass 0) and ℓᶜₖ = Σ ℓ.  With Bᶜ = ½Dᶜ + ½ ℓᶜ×̄* ((ℓ×̄*) V = V ×* ℓ, a skew
operator, so Bᶜᵀ = ½Dᶜ − ½ ℓᶜ×̄*):

    uₖ = ½ Dᶜₖ Sₖ,   wₖ = ½ Sₖ ×* ℓᶜₖ      (½Dᶜ and ½ℓᶜ are what is summed: the halves fold
                                         into each body's inertial constants)
    Fₖ = Iᶜₖ Ṡₖ + Bᶜₖ Sₖ = Iᶜₖ Ṡₖ + uₖ + wₖ,   Aₖ = Iᶜₖ Sₖ,   Eₖ = Bᶜₖᵀ Sₖ = uₖ − wₖ

carried to every ancestor j of k and paired there with Sⱼ and Ṡⱼ:

    Cm[j, k] = Sⱼ · Fₖ   (j = k or j an ancestor of k),
    Cm[k, j] = Ṡⱼ · Aₖ + Sⱼ · Eₖ   (j a strict ancestor of k),

and Cm[j, k] = 0 when neither is an ancestor of the other (a joint of several columns pairs
its own columns by the first rule).  Closed chains: the Cm of the tree coordinates (the cut
joints enter through B).  A floating base (Pinocchio's free-flyer,
:mod:`robosym.formation.floating`) is the root body, V₀ = (v₃…v₅, v₀…v₂), with the six columns of S
= 1₆ and Ṡ = V₀ × S; Cm is then ``computeCoriolisMatrix`` of the free-flyer (C's base rows are no
Christoffel symbols, Cm v = vᵀCv still holds).  Symbolic inertia: every formula is
linear in (m, h, I_O), so Cm is linear in the parameters.
"""

from __future__ import annotations

from collections.abc import Sequence

from robosym.core import poly as P
from robosym.core.graph import Element
from robosym.core.mechanism import Mechanism
from robosym.formation.crba_form import base_composite, composite_inertias, fold_into_parent
from robosym.formation.floating import unit
from robosym.formation.graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    cvec,
    dot,
    matvec,
    scaled,
    vadd_into,
    vnode,
)
from robosym.formation.joint_rotation import sym_node
from robosym.formation.kinematics import JointInputs, Kinematics, body_inertia, wrench_to_parent

Spatial = tuple[Vec3, Vec3]  # a motion (ω, v) or a force (n, f), atoms
Raw = tuple[list[Poly], list[Poly]]
ZERO: Vec3 = ({}, {}, {})


def inertia_times(m: Poly, h: Sequence[Poly], I: Mat3, x: Spatial) -> Raw:
    """I(ω, v) = (I_O ω + h × v, m v + ω × h) as raw polynomials (``m`` = {}: mass 0)."""
    w, v = x
    n = matvec(I, w, False)
    cross_into(n, h, v)
    f: list[Poly] = [{}, {}, {}]
    if m:
        for c in range(3):
            if v[c]:
                P.mul_into(f[c], m, v[c])
    cross_into(f, w, h)
    return n, f


def cross_star(s: Spatial, x: Spatial) -> Raw:
    """s ×* (n, f) = (s_ω × n + s_v × f, s_ω × f)."""
    n: list[Poly] = [{}, {}, {}]
    f: list[Poly] = [{}, {}, {}]
    cross_into(n, s[0], x[0])
    cross_into(n, s[1], x[1])
    cross_into(f, s[0], x[1])
    return n, f


def motion_cross(x: Spatial, y: Spatial) -> Raw:
    """x × y = (ω_x × ω_y, ω_x × v_y + v_x × ω_y) as raw polynomials."""
    w: list[Poly] = [{}, {}, {}]
    v: list[Poly] = [{}, {}, {}]
    cross_into(w, x[0], y[0])
    cross_into(v, x[0], y[1])
    cross_into(v, x[1], y[0])
    return w, v


def pair(m: Spatial, x: Spatial) -> Poly:
    """(ω, v)·(n, f) = ω·n + v·f."""
    return P.add_into(dot(m[0], x[0]), dot(m[1], x[1]))


def combine(b: GraphBuilder, parts: Sequence[tuple[Raw, float]], name: str) -> Spatial:
    """Σ c·part as a force of atoms (variables ``name``n, ``name``f)."""
    n: list[Poly] = [{}, {}, {}]
    f: list[Poly] = [{}, {}, {}]
    for (pn, pf), c in parts:
        vadd_into(n, pn, c)
        vadd_into(f, pf, c)
    return vnode(b, n, f"{name}n"), vnode(b, f, f"{name}f")


def velocities(b: GraphBuilder, mech: Mechanism, kin: Kinematics, qd: list[int],
               root: Spatial | None = None, parents: list[Spatial] | None = None
               ) -> list[Spatial]:
    """Vᵢ = (ωᵢ, vᵢ) of every body in its axes (ωᵢ the same variables as
    :func:`robosym.formation.rnea_form.recursive_tau`'s); ``root``: the floating base's V₀;
    ``parents``: if given, receives V_λ of every body in its axes (its parent's velocity
    before the joint's own motion, as atoms ``wq``, ``vl``)."""
    V: list[Spatial] = []
    for i, body in enumerate(mech.bodies):
        nm = str(i + 1)
        rot, r = kin.rot[i], kin.r[i]
        if body.parent >= 0:
            w_p, v_p = V[body.parent]
        else:
            w_p, v_p = root if root is not None else (ZERO, ZERO)
        u: list[Poly] = [dict(x) for x in v_p]
        cross_into(u, w_p, r)
        v = rot.apply(b, vnode(b, u, f"vo{nm}"), f"vop{nm}", True)
        aqd = scaled(P.var(qd[i]), kin.axis[i])
        wq = rot.apply(b, w_p, f"wp{nm}", True)
        vl = [dict(x) for x in v]  # the parent's linear velocity in i's axes
        if kin.kind[i] == "revolute":
            w = [dict(x) for x in vnode(b, wq, f"wq{nm}")]
            vadd_into(w, aqd)
        else:
            w = wq
            vadd_into(v, aqd)
        V.append((vnode(b, w, f"w{nm}"), vnode(b, v, f"v{nm}")))
        if parents is not None:
            parents.append((vnode(b, wq, f"wq{nm}"), vnode(b, vl, f"vl{nm}")))
    return V


def half_inertia_rate(b: GraphBuilder, m: Poly, h: Vec3, I: Mat3, V: Spatial, nm: str
                       ) -> tuple[Spatial, list[Poly], list[list[Poly]]]:
    """½ℓ = ½ I V (atoms) and ½İ = (½ḣ, ½İ_O) raw (½ḣ = ½ℓ's linear part).  The halves of
    Bᶜ = ½Dᶜ + ½ℓᶜ×̄* are taken here, where they fold into the inertia's constants."""
    w, v = V
    ln, lf = inertia_times(m, h, I, V)
    ell = (vnode(b, [P.scale(x, 0.5) for x in ln], f"ln{nm}"),
           vnode(b, [P.scale(x, 0.5) for x in lf], f"lf{nm}"))
    # [ω]×I_O − I_O[ω]× = M + Mᵀ with M = [ω]×I_O (column c: ω × I_O[:, c])
    M: list[list[Poly]] = [[{}, {}, {}] for _ in range(3)]
    for c in range(3):
        col: list[Poly] = [{}, {}, {}]
        cross_into(col, w, (I[0][c], I[1][c], I[2][c]), 0.5)
        for a in range(3):
            M[a][c] = col[a]
    hv = b.node(dot(h, v), f"hv{nm}")
    J: list[list[Poly]] = [[{}, {}, {}] for _ in range(3)]
    for a in range(3):
        for c in range(a, 3):
            e = P.add(M[a][c], M[c][a])
            if a == c and hv:
                P.add_into(e, hv)
            if v[a] and h[c]:
                P.mul_into(e, v[a], h[c], -0.5)
            if h[a] and v[c]:
                P.mul_into(e, h[a], v[c], -0.5)
            J[a][c] = J[c][a] = e
    return ell, [dict(x) for x in ell[1]], J


Column = tuple[int, Spatial, Spatial]  # (coordinate, S, Ṡ) of one column of a joint


def columns(b: GraphBuilder, kin: Kinematics, i: int, coordinate: int, V: Spatial
             ) -> list[Column]:
    """Joint i's one column: S = (a, 0) and Ṡ = (ω × a, v × a) (revolute) or S = (0, a)
    and Ṡ = (0, ω × a) (prismatic)."""
    a = cvec(kin.axis[i])
    w, v = V
    wa: list[Poly] = [{}, {}, {}]
    cross_into(wa, w, a)
    if kin.kind[i] == "revolute":
        va: list[Poly] = [{}, {}, {}]
        cross_into(va, v, a)
        Sd = (vnode(b, wa, f"Sdw{i + 1}"), vnode(b, va, f"Sdv{i + 1}"))
        return [(coordinate, (a, ZERO), Sd)]
    return [(coordinate, (ZERO, a), (ZERO, vnode(b, wa, f"Sdv{i + 1}")))]


def root_columns(b: GraphBuilder, V0: Spatial) -> list[Column]:
    """The free-flyer's six columns (S = 1₆ in Pinocchio's order: linear, then angular)
    with Ṡ = V₀ × S: (0, ω₀ × eₖ) for the linear ones, (ω₀ × eₖ, v₀ × eₖ) the angular."""
    cols: list[Column] = []
    for c in range(6):
        e = cvec(unit(c % 3))
        we: list[Poly] = [{}, {}, {}]
        cross_into(we, V0[0], e)
        if c < 3:
            cols.append((c, (ZERO, e), (ZERO, vnode(b, we, f"Sdv0{'xyz'[c]}"))))
        else:
            ve: list[Poly] = [{}, {}, {}]
            cross_into(ve, V0[1], e)
            cols.append((c, (e, ZERO), (vnode(b, we, f"Sdw0{'xyz'[c - 3]}"),
                                        vnode(b, ve, f"Sdv0{'xyz'[c - 3]}"))))
    return cols


class RateComposites:
    """The raw sums ½Dᶜ (½ḣ, ½İ_O) and ½ℓᶜ (n, f) of every body's subtree (bodies 0…n−1 and,
    floating, the base as body n), each body's own terms from :func:`half_inertia_rate`,
    children folded in as they finish (:meth:`finish`, leaves first)."""

    def __init__(self, b: GraphBuilder, mech: Mechanism, V: Sequence[Spatial],
                 V0: Spatial | None, symbolic_inertia: bool) -> None:
        n = mech.n
        self.b = b
        self.De: list[list[Poly]] = []
        self.DJ: list[list[list[Poly]]] = []
        self.Ln: list[list[Poly]] = []
        self.Lf: list[list[Poly]] = []
        self.inertia: list[tuple[Poly, Vec3, Mat3]] = []  # each body's own (m, h, I_O)
        self.ell: list[Spatial] = []  # each body's own ½ℓ = ½ I V, atoms
        for i in range(n + 1 if V0 is not None else n):
            m, h, I = body_inertia(b, mech, i if i < n else -1, symbolic_inertia)
            self.inertia.append((m, h, I))
            ell, dh, dI = half_inertia_rate(b, m, h, I, V[i] if i < n else V0,  # type: ignore[arg-type]
                                            str(i + 1) if i < n else "0")
            self.ell.append(ell)
            self.De.append(dh)
            self.DJ.append(dI)
            self.Ln.append([dict(x) for x in ell[0]])
            self.Lf.append([dict(x) for x in ell[1]])

    def finish(self, kin: Kinematics, k: int, p: int, nm: str) -> tuple[Vec3, Mat3, Spatial]:
        """Body k's sums complete (its children folded in): ½Dᶜ as (½ḣ, ½İ_O) atoms and ½ℓᶜ,
        folded into the parent ``p`` (−1: none)."""
        b = self.b
        e = vnode(b, self.De[k], f"De{nm}")
        J = sym_node(b, self.DJ[k], f"DJ{nm}")
        ell = (vnode(b, self.Ln[k], f"Ln{nm}"), vnode(b, self.Lf[k], f"Lf{nm}"))
        if p >= 0:
            fold_into_parent(b, kin.rot[k], kin.r[k], {}, e, J, None, self.De[p], self.DJ[p],
                             f"Deq{nm}", f"DJ{nm}q")
            fq, nq = wrench_to_parent(b, kin, k, ell[1], ell[0], f"Lq{nm}")
            vadd_into(self.Ln[p], nq)
            vadd_into(self.Lf[p], fq)
        return e, J, ell


def form_Cm(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
            symbolic_inertia: bool, elements: list[Element]) -> None:
    """Define the elements Cm[i, j] (0-based coordinates, every nonzero one) of the tree
    ``mech`` (module docstring).  A floating base (``inputs.root``, Pinocchio's free-flyer)
    is one more body, the root of the tree, with the six columns of S = 1₆ (coordinates
    0…5; joint i is coordinate 6 + i)."""
    n = mech.n
    off = mech.v_offset
    root = inputs.root
    V0: Spatial | None = None
    if root is not None:
        V0 = ((P.var(root.qd[3]), P.var(root.qd[4]), P.var(root.qd[5])),
              (P.var(root.qd[0]), P.var(root.qd[1]), P.var(root.qd[2])))
    V = velocities(b, mech, kin, inputs.qd, V0)
    # bodies 0…n−1, and the floating base as body n (the parent of the root's children)
    base = n if V0 is not None else -1
    parent = [x.parent if x.parent >= 0 else base for x in mech.bodies] + [-1]
    cols = [columns(b, kin, i, off + i, V[i]) for i in range(n)]
    mc, hc, Ic = composite_inertias(b, mech, kin, symbolic_inertia)
    rates = RateComposites(b, mech, V, V0, symbolic_inertia)
    if V0 is not None:  # the base's composite inertia: its own and its children's
        cols.append(root_columns(b, V0))
        m0, h0, I0 = base_composite(b, mech, kin, mc, hc, Ic, symbolic_inertia)
        mc.append(m0)
        hc.append(h0)
        Ic.append(I0)
    Cm: dict[tuple[int, int], Poly] = {}
    for k in [*reversed(range(n)), *([n] if V0 is not None else [])]:  # leaves first
        e, J, ell = rates.finish(kin, k, parent[k], str(k + 1) if k < n else "0")
        for x, S, Sd in cols[k]:
            tag = f"{x + 1}_{x + 1}"
            u = inertia_times({}, e, J, S)
            w = cross_star(S, ell)
            F = combine(b, [(inertia_times(mc[k], hc[k], Ic[k], Sd), 1.0), (u, 1.0),
                             (w, 1.0)], f"CF{tag}")
            A = combine(b, [(inertia_times(mc[k], hc[k], Ic[k], S), 1.0)], f"CA{tag}")
            E = combine(b, [(u, 1.0), (w, -1.0)], f"CE{tag}")
            for y, Sy, _ in cols[k]:  # the joint's own block: Cm[y, x] = S_y · F_x
                Cm[(y, x)] = pair(Sy, F)
            j = k
            while (p := parent[j]) >= 0:
                at = f"{p + 1 if p < n else 0}_{x + 1}"
                carried: list[Spatial] = []
                for z, name in ((F, "F"), (A, "A"), (E, "E")):
                    fq, nq = wrench_to_parent(b, kin, j, z[1], z[0], f"C{name}{at}f")
                    carried.append((vnode(b, nq, f"C{name}{at}n"), fq))
                F, A, E = carried
                j = p
                for y, Sy, Sdy in cols[j]:
                    Cm[(y, x)] = pair(Sy, F)
                    Cm[(x, y)] = P.add_into(pair(Sdy, A), pair(Sy, E))
    for (i, j) in sorted(Cm):
        if Cm[(i, j)]:
            name = f"Cm{i + 1}_{j + 1}"
            b.element(elements, "Cm", (i, j, 0), Cm[(i, j)], name, name)
