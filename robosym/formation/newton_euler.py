"""Formation: the Newton–Euler method in closed form, into the calculating graph.

Pure module.  ``form_graph(mech)`` builds the model P = H(q)q̈ + q̇ᵀC(q)q̇ + hG(q) + B(q)σ as a
:class:`~robosym.core.graph.CalculatingGraph` whose every expression has the form of Eq. 2.

Closed form.  Every velocity, acceleration and force is carried as coefficients over the
*basis* {q̈ⱼ}, {q̇ⱼq̇ₖ, j ≤ k} and gravity ("g", coefficient 1): a vector quantity X is
``{basis key: (x, y, z)}``, and each component of each coefficient is one graph variable (or
an *atom*: a constant, or k·x of one variable, which needs no variable of its own).  Only
ancestors' coefficients ever exist, so the representation is sparse.

Frames are the body frames of :mod:`robosym.core.mechanism`: the pose of body i in its parent p is
T(origin)·J(qᵢ).  With ``Q = ᵖRᵢ`` and ``r`` the origin of i in p (both in p's axes):

* revolute about the unit axis a:  J = I + S[a]× + (1 − C)[a]×²  (entries linear in S, C, 1);
* prismatic along a:  Q = R_origin and r = t + R_origin·a·qᵢ.

Forward recursion (body axes; the base has ω = ω̇ = 0 and v̇₀ = −gravity·"g", which puts
gravity into every body's acceleration):

    ωᵢ  = Qᵀωₚ + a q̇ᵢ                                     (revolute only: + a q̇ᵢ)
    ω̇ᵢ  = Qᵀω̇ₚ + a q̈ᵢ + (Qᵀωₚ) × a q̇ᵢ                    (revolute)
    v̇ᵢ  = Qᵀ(v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r)) [+ a q̈ᵢ + 2 ωᵢ × a q̇ᵢ   (prismatic)]

with ω × (ω × r) over ω = Σⱼ wⱼ q̇ⱼ written through dots, wⱼ × (wₖ × r) = wₖ(wⱼ·r) − r(wⱼ·wₖ).
Body wrench about the body origin, with m, h = m·c and I_O = I_c + m(|c|²1 − c cᵀ):

    Fᵢ = m v̇ᵢ + ω̇ᵢ × h + ωᵢ × (ωᵢ × h)
    Nᵢ = I_O ω̇ᵢ + ωᵢ × (I_O ωᵢ) + h × v̇ᵢ

Backward recursion:  fᵢ = Fᵢ + Σ_c Q_c f_c,  nᵢ = Nᵢ + Σ_c (Q_c n_c + r_c × Q_c f_c),
and τᵢ = a·nᵢ (revolute) or a·fᵢ (prismatic).  Reading off the basis,

    τᵢ = Σⱼ Hᵢⱼ q̈ⱼ + Σ_{j≤k} Dᵢʲᵏ q̇ⱼq̇ₖ + Gᵢ,    hG = G,   Cᵢⱼⱼ = Dᵢʲʲ,  Cᵢⱼₖ = Cᵢₖⱼ = Dᵢʲᵏ/2.

H is stored once per i ≤ j (of the two expressions τᵢ[q̈ⱼ] and τⱼ[q̈ᵢ] the one of lower level
is kept).  B comes from :mod:`robosym.formation.closure`.  Finally Pᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σⱼ Cᵢⱼⱼq̇ⱼ² +
Σ_{j<k} 2Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ + Σₗ Bᵢₗσₗ is one variable over the element variables.

Stages (each a function below, with its equations):
:func:`~robosym.formation.kinematics.joint_inputs` and
:func:`~robosym.formation.kinematics.joint_kinematics`, :func:`forward_recursion`,
:func:`backward_recursion` (τ over the basis), then the elements :func:`form_H`,
:func:`form_C`, :func:`form_G`, :func:`form_B` and :func:`form_P` (P by
:mod:`robosym.formation.rnea_form` or by the formula), the Coriolis matrix
(:func:`robosym.formation.coriolis_form.form_Cm`, a recursion of its own) and the frames' poses and
Jacobians (:func:`robosym.formation.frame_kinematics.form_frames`).  The builder is
:mod:`robosym.formation.graph_builder`.

A numeric mechanism is first re-described in Khalil's customised frames
(:func:`robosym.formation.link_frames.customised_frames`: z along each joint axis, x along the
common normal), which leaves the torques unchanged and makes the joint rotations cheap; the link
poses and Jacobians are formed in the given frames.

Graph hygiene: identical expressions are hash-consed into one variable; nothing identically
zero is stored; atoms are never materialised during formation; levels are set on creation;
variables that no element reaches are pruned and codes renumbered 1…N in creation order
(which is topological).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robosym.core import poly as P
from robosym.core.graph import CalculatingGraph, Element
from robosym.core.mechanism import Mechanism, snap_array
from robosym.core.options import FormOptions
from robosym.errors import InputError
from robosym.formation import friction
from robosym.formation.basis import (
    GRAVITY,
    BasisAcc,
    BasisVec,
    OmegaVec,
    Tau,
    add_child_wrench,
    add_omega_omega_cross,
    body_wrench,
    joint_term,
    rotate,
)
from robosym.formation.closure import form_closure_matrix
from robosym.formation.crba_form import crba_H
from robosym.formation.floating import RootInputs, gravity_in_base, root_inputs, unit
from robosym.formation.formers import Formation, chosen
from robosym.formation.graph_builder import (
    GraphBuilder,
    Poly,
    cvec,
    nonzero,
)
from robosym.formation.kinematics import (
    JointInputs,
    Kinematics,
    body_inertia,
    joint_inputs,
    joint_kinematics,
)
from robosym.formation.link_frames import customised_frames
from robosym.formation.mimic import couple_elements, independent, mimic_inputs
from robosym.formation.rnea_form import recursive_tau

# the codes of the H (i, j), C (i, j, k), G (i) and B (i, l) element variables
ElementCodes = tuple[dict[tuple[int, int], int], dict[tuple[int, int, int], int],
                     dict[int, int], dict[tuple[int, int], int]]




# ---- the two recursions -------------------------------------------------------------------
def forward_recursion(b: GraphBuilder, mech: Mechanism, kin: Kinematics, grav: np.ndarray,
                      root: RootInputs | None = None
                      ) -> tuple[list[OmegaVec], list[BasisVec], list[BasisVec]]:
    """(ω, ω̇, v̇) of every body, body axes, over the basis (ω keyed by j: coefficient of q̇ⱼ).

    The base has ω = ω̇ = 0 and v̇₀ = −gravity·"g" (``grav`` = −gravity); with p the parent,
    Q = ᵖRᵢ, r the origin of i in p and a the joint axis:

        ωᵢ  = Qᵀωₚ [+ a q̇ᵢ]                              (revolute)
        ω̇ᵢ  = Qᵀω̇ₚ [+ a q̈ᵢ + (Qᵀωₚ) × a q̇ᵢ]             (revolute)
        v̇ᵢ  = Qᵀ(v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r)) [+ a q̈ᵢ + 2 (Qᵀωₚ) × a q̇ᵢ]   (prismatic)

    The joint terms have keys of their own (i is no ancestor of p), so they are new entries.
    With a floating base (``root``) the base motion is :func:`root_motion`'s and joint i's
    keys are 6 + i (:mod:`robosym.formation.floating`).
    """
    W: list[OmegaVec] = []   # ωᵢ keyed by joint j (coefficient of q̇ⱼ)
    WD: list[BasisVec] = []  # ω̇ᵢ over the basis
    VD: list[BasisVec] = []  # v̇ᵢ (body origin) over the basis
    off = mech.v_offset
    base = root_motion(b, root, grav) if root is not None else None
    for i, body in enumerate(mech.bodies):
        Q, r, a = kin.Q[i], kin.r[i], cvec(kin.axis[i])
        parent = body.parent
        w_p: OmegaVec
        wd_p: BasisVec
        vd_p: BasisVec
        if parent < 0 and base is not None:
            w_p, wd_p, vd_p = base
        elif parent < 0:
            w_p = {}
            wd_p = {}
            vd_p = {GRAVITY: cvec(grav)} if np.any(grav) else {}
        else:
            w_p, wd_p, vd_p = W[parent], WD[parent], VD[parent]
        nm = str(i + 1)
        # X = v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r), parent axes, then rotated into body axes.
        X = BasisAcc()
        for key, v in vd_p.items():
            X.add_vec(key, v)
        for key, v in wd_p.items():
            X.add_cross(key, v, r)
        add_omega_omega_cross(b, X, w_p, r, f"X{nm}")
        vd_i = rotate(b, Q, X.finish(b, f"X{nm}"), True, f"vd{nm}")
        w_i = rotate(b, Q, w_p, True, f"w{nm}")
        wd_i = rotate(b, Q, wd_p, True, f"wd{nm}")
        if body.joint_kind == "revolute":
            wd_i[("a", off + i)] = a
            wd_i.update(joint_term(b, w_i, a, off + i, 1.0, f"wd{nm}"))
            w_i[off + i] = a
        else:
            vd_i[("a", off + i)] = a
            vd_i.update(joint_term(b, w_i, a, off + i, 2.0, f"vd{nm}"))
        W.append(w_i)
        WD.append(wd_i)
        VD.append(vd_i)
    return W, WD, VD


def backward_recursion(b: GraphBuilder, mech: Mechanism, kin: Kinematics, W: list[OmegaVec],
                       WD: list[BasisVec], VD: list[BasisVec], symbolic_inertia: bool,
                       root: RootInputs | None = None, grav: np.ndarray | None = None) -> Tau:
    """τᵢ over the basis, from the body wrenches about the body origins (leaves first).

    With m, h = m·c and I_O of :func:`~robosym.formation.kinematics.body_inertia`:

        Fᵢ = m v̇ᵢ + ω̇ᵢ × h + ωᵢ × (ωᵢ × h)
        Nᵢ = I_O ω̇ᵢ + ωᵢ × (I_O ωᵢ) + h × v̇ᵢ
        fᵢ = Fᵢ + Σ_c Q_c f_c,   nᵢ = Nᵢ + Σ_c (Q_c n_c + r_c × Q_c f_c)   (c: children of i)
        τᵢ = a·nᵢ (revolute) or a·fᵢ (prismatic).

    ωᵢ × (I_O ωᵢ) over the q̇ⱼq̇ₖ basis: wⱼ × I wₖ + wₖ × I wⱼ for j < k, wⱼ × I wⱼ for j = k.
    With a floating base (``root``) τᵢ is at 6 + i and τ₀…τ₅ are the base's
    (:func:`root_tau`).
    """
    n = mech.n
    off = mech.v_offset
    f_tot: list[BasisVec | None] = [None] * n
    n_tot: list[BasisVec | None] = [None] * n
    tau: Tau = [{} for _ in range(off + n)]
    for i in reversed(range(n)):
        nm = str(i + 1)
        m, h, I = body_inertia(b, mech, i, symbolic_inertia)
        F, N = body_wrench(b, m, h, I, W[i], WD[i], VD[i], nm)
        children = mech.children(i)
        for c in children:
            f_c, n_c = f_tot[c], n_tot[c]
            if f_c is None or n_c is None:  # children come after their parent
                raise RuntimeError(f"body {c + 1} is not after its parent {i + 1}")
            add_child_wrench(b, kin, F, N, c, f_c, n_c)
        f_i = F.finish(b, f"f{nm}")
        n_i = N.finish(b, f"n{nm}")
        f_tot[i], n_tot[i] = f_i, n_i
        src = n_i if kin.kind[i] == "revolute" else f_i
        ax = kin.axis[i]
        for key, v in src.items():
            t: Poly = {}
            for c in range(3):
                if ax[c] != 0.0 and v[c]:
                    P.add_into(t, v[c], float(ax[c]))
            if t:
                tau[off + i][key] = t
        # Children's wrenches are no longer needed once folded into the parent.
        for c in children:
            f_tot[c] = n_tot[c] = None
    if root is not None:
        assert grav is not None
        root_tau(b, mech, kin, root, grav, f_tot, n_tot, symbolic_inertia, tau)
    return tau


def add_armature(tau: Tau, terms: list[friction.JointTerms], offset: int = 0) -> None:
    """τᵢ[q̈ᵢ] += Iaᵢ: the armature (rotor inertia, :mod:`robosym.formation.friction`) on the
    diagonal of H (joint i is coordinate ``offset`` + i: 6 + i with a floating base)."""
    for j, (ia, _, _, _) in enumerate(terms):
        i = offset + j
        if ia:
            entry = tau[i].setdefault(("a", i), {})
            P.add_into(entry, ia)
            if not entry:
                del tau[i][("a", i)]


# ---- the floating root (robosym.formation.floating)
# -------------------------------------------------
def root_motion(b: GraphBuilder, root: RootInputs, grav: np.ndarray
                ) -> tuple[OmegaVec, BasisVec, BasisVec]:
    """(ω₀, ω̇₀, v̇₀) of a floating base over the basis, base axes (keys 0…5 = v₀…v₅):
    ω₀ = Σₖ eₖ v₃₊ₖ,  ω̇₀ = Σₖ eₖ v̇₃₊ₖ,  v̇₀ = Σⱼ eⱼ v̇ⱼ + ω₀ × (v₀, v₁, v₂) + Rᵀ(−g)."""
    W0: OmegaVec = {3 + k: cvec(unit(k)) for k in range(3)}
    WD0: BasisVec = {("a", 3 + k): cvec(unit(k)) for k in range(3)}
    VD0: BasisVec = {("a", j): cvec(unit(j)) for j in range(3)}
    for j in range(3):
        for k in range(3):
            e = np.cross(unit(k), unit(j))
            if np.any(e):
                VD0[("v", j, 3 + k)] = cvec(e)
    g = gravity_in_base(b, root, grav)
    if nonzero(g):
        VD0[GRAVITY] = g
    return W0, WD0, VD0


def root_tau(b: GraphBuilder, mech: Mechanism, kin: Kinematics, root: RootInputs,
             grav: np.ndarray, f_tot: list[BasisVec | None], n_tot: list[BasisVec | None],
             symbolic_inertia: bool, tau: Tau) -> None:
    """τ₀…τ₅ = (f₀, n₀): the base's own wrench (inertia of the root link, body 0) plus its
    children's, about the base origin in base axes — the free-flyer's joint torque."""
    m, h, I = body_inertia(b, mech, -1, symbolic_inertia)
    W0, WD0, VD0 = root_motion(b, root, grav)
    F, N = body_wrench(b, m, h, I, W0, WD0, VD0, "0")
    for c in mech.children(-1):
        f_c, n_c = f_tot[c], n_tot[c]
        if f_c is None or n_c is None:
            raise RuntimeError(f"body {c + 1} has no wrench for the base")
        add_child_wrench(b, kin, F, N, c, f_c, n_c)
    for off, acc in ((0, F), (3, N)):
        for key, v in acc.d.items():
            for r in range(3):
                if v[r]:
                    tau[off + r][key] = v[r]


# ---- the elements -------------------------------------------------------------------------
def form_H(b: GraphBuilder, tau: Tau, elements: list[Element],
           crba: dict[tuple[int, int], Poly] | None = None) -> dict[tuple[int, int], int]:
    """Hᵢⱼ = τᵢ[q̈ⱼ] for i <= j.  Of the two expressions τᵢ[q̈ⱼ] and τⱼ[q̈ᵢ] (equal by
    symmetry) the one of lower level is kept, τᵢ's on a tie.  ``crba``: Hᵢⱼ from the
    composite-rigid-body recursion instead (:func:`robosym.formation.crba_form.crba_H`)."""
    n = len(tau)
    H_code: dict[tuple[int, int], int] = {}
    for i in range(n):
        for j in range(i, n):
            if crba is not None:
                cands = [crba[(i, j)]] if crba.get((i, j)) else []
            else:
                cands = [t for t in (tau[i].get(("a", j)), tau[j].get(("a", i))) if t]
            if not cands:
                continue
            best = min(cands, key=b.level_of)  # stable: τᵢ's on a tie
            H_code[(i, j)] = b.element(elements, "H", (i, j, 0), best, f"H{i + 1}{j + 1}",
                                      f"H{i + 1}_{j + 1}")
    return H_code


def form_C(b: GraphBuilder, tau: Tau, elements: list[Element]
           ) -> dict[tuple[int, int, int], int]:
    """Cᵢⱼⱼ = τᵢ[q̇ⱼ²] and Cᵢⱼₖ = Cᵢₖⱼ = τᵢ[q̇ⱼq̇ₖ]/2 (j < k), stored for j <= k.

    Cᵢᵢᵢ = ½ ∂Hᵢᵢ/∂qᵢ = 0 in any tree (Hᵢᵢ is the composite inertia of the subtree of i seen
    along its own axis, which qᵢ does not move); the recursion leaves S·C − C·S round-off
    there, so the element is structurally zero and not stored."""
    C_code: dict[tuple[int, int, int], int] = {}
    for i in range(len(tau)):
        vel = sorted((key[1], key[2], t) for key, t in tau[i].items()
                     if key != GRAVITY and key[0] == "v" and len(key) == 3)
        for j, k, t in vel:
            if i == j == k:
                continue
            name = f"C{i + 1}_{j + 1}_{k + 1}"
            C_code[(i, j, k)] = b.element(elements, "C", (i, j, k),
                                         t if j == k else P.scale(t, 0.5), name, name)
    return C_code


def form_G(b: GraphBuilder, tau: Tau, elements: list[Element],
           crba: dict[int, Poly] | None = None) -> dict[int, int]:
    """hGᵢ = Gᵢ = τᵢ["g"] (gravity enters through v̇₀ = −gravity); ``crba``: Gᵢ from the
    composite first moments instead (:func:`robosym.formation.crba_form.composite_G`)."""
    G_code: dict[int, int] = {}
    for i in range(len(tau)):
        t = crba.get(i) if crba is not None else tau[i].get(GRAVITY)
        if t:
            G_code[i] = b.element(elements, "G", (i, 0, 0), t, f"G{i + 1}", f"G{i + 1}")
    return G_code


def form_B(b: GraphBuilder, kin: Kinematics, mech: Mechanism, elements: list[Element]
           ) -> dict[tuple[int, int], int]:
    """Bᵢₗ = Jₗᵢ, the transposed constraint Jacobian (:mod:`robosym.formation.closure`)."""
    B_code: dict[tuple[int, int], int] = {}
    for i, l, t in form_closure_matrix(b, kin, mech):
        name = f"B{i + 1}_{l + 1}"
        B_code[(i, l)] = b.element(elements, "B", (i, l, 0), t, name, name)
    return B_code


def form_P(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
           grav: np.ndarray, codes: ElementCodes, symbolic_inertia: bool,
           p_form: str, elements: list[Element], extra: list[Poly] | None = None) -> None:
    """Pᵢ = τᵢ + Σₗ Bᵢₗσₗ (+ ``extra[i]``: F and the armature, :mod:`robosym.formation.friction`),
    one variable per i.

    "recursive": τᵢ by :func:`robosym.formation.rnea_form.recursive_tau` (q̇, q̈ as variables);
    "formula":   τᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σⱼ Cᵢⱼⱼq̇ⱼ² + Σ_{j<k} 2Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ over the element
    variables (``codes`` = the H, C, G, B codes)."""
    H_code, C_code, G_code, B_code = codes
    qd, qdd, sigma = inputs.qd, inputs.qdd, inputs.sigma
    root = inputs.root
    rtau = (recursive_tau(b, mech, kin, qd, qdd, grav, symbolic_inertia, root)
            if p_form == "recursive" else None)
    # the velocities of the floating base come first (robosym.formation.floating)
    if root is not None:
        qd, qdd = root.qd + qd, root.qdd + qdd
    n = mech.v_offset + mech.n
    for i in range(n):
        p: Poly = {}
        if rtau is not None:
            P.add_into(p, rtau[i])
        else:
            for j in range(n):
                c = H_code.get((min(i, j), max(i, j)))
                if c is not None:
                    P.add_term_into(p, tuple(sorted((c, qdd[j]))), 1.0)
            for (ii, j, k), c in C_code.items():
                if ii == i:
                    P.add_term_into(p, tuple(sorted((c, qd[j], qd[k]))), 1.0 if j == k else 2.0)
            if i in G_code:
                P.add_term_into(p, (G_code[i],), 1.0)
        for (ii, l), c in B_code.items():
            if ii == i:
                P.add_term_into(p, tuple(sorted((c, sigma[l]))), 1.0)
        if extra is not None and extra[i]:
            P.add_into(p, extra[i])
        if p:
            b.element(elements, "P", (i, 0, 0), p, f"P{i + 1}", f"P{i + 1}")


# ---- the method ---------------------------------------------------------------------------
P_FORMS = ("recursive", "formula")
H_FORMS = ("crba", "newton_euler")


def form_graph(mech: Mechanism, options: FormOptions | None = None, *,
               p_form: str = "recursive", h_form: str = "crba", **choices: Any
               ) -> CalculatingGraph:
    """Form P = H q̈ + q̇ᵀC q̇ + hG + Bσ of ``mech`` into a calculating graph.

    Type-2 inputs: S{i}, C{i} (revolute) or q{i} (prismatic), qd{i}, qdd{i}, sigma{l}.
    Type-1: the mechanism's parameters (nominal values); with ``symbolic_inertia`` the
    inertial data of body i are the parameters M{i}, MX{i}..MZ{i} (m·c) and XX{i}..ZZ{i}
    (about the body origin), which makes the model linear in them.  Elements (0-based):
    H (i <= j), C (j <= k), G, B (n × n_constraints), P.

    ``p_form``: "recursive" (default) forms Pᵢ by the recursive Newton–Euler algorithm with
    q̇ᵢ, q̈ᵢ as variables, plus Σₗ Bᵢₗσₗ (far fewer operations); "formula" forms
    Pᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σ Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ + Σₗ Bᵢₗσₗ over the element variables.
    H, C, G and B do not depend on it.

    ``h_form``: "crba" (default) forms H by the composite-rigid-body recursion
    (:mod:`robosym.formation.crba_form`, fewer operations); "newton_euler" reads it off the
    closed-form Newton–Euler torques (the coefficients of q̈ⱼ).

    ``mimic`` (mechanisms with mimic joints, :mod:`robosym.formation.mimic`): "coupled" (default)
    forms the model in the independent coordinates (the stages
    :func:`~robosym.formation.mimic.mimic_inputs` instead of ``joint_inputs`` and
    :func:`~robosym.formation.mimic.couple_elements` last: H' = JᵀHJ, C', G' = JᵀG, B' = JᵀB,
    P' = JᵀP); "independent" keeps every mimic joint a coordinate.

    ``options`` (:class:`~robosym.core.options.FormOptions`, or its fields as keywords
    ``choices``): the formation choices; ``numeric`` and ``floating`` act on the mechanism
    before it comes here (:func:`robosym.app.options.prepare_mechanism`).

    Formed on request, by the formers of :mod:`robosym.formation.formers` in their order:
    the Coriolis matrix Cm (:func:`robosym.formation.coriolis_form.form_Cm`, with
    ``coriolis_matrix``; off by default so that the printed model, its signature and its
    operation count stay those of P = H q̈ + q̇ᵀC q̇ + hG + Bσ) and, for the links ``frames``
    (body names or 1-based numbers), their pose T:<link> and Jacobian J:<link>
    (:func:`robosym.formation.frame_kinematics.form_frames`; see :mod:`robosym.core.quantities`),
    and with ``forward_dynamics`` the inputs τ and the right-hand side FD = τ − q̇ᵀCq̇ − hG − F of the
    forward dynamics (:func:`robosym.formation.forward_dynamics.form_FD`); with ``centroidal``
    the centre of mass com, its Jacobian Jcom and the centroidal momentum map Ag
    (:mod:`robosym.formation.centroidal`).

    Joint friction and armature (:mod:`robosym.formation.friction`): the quantity F and Iaᵢ on Hᵢᵢ,
    whenever the mechanism has them.  ``identification`` (:mod:`robosym.formation.regressor`): the
    ten standard inertial parameters of every link and Ia, Fv, Fc, Fo of every joint are type-1
    parameters (``symbolic_inertia`` is its inertial half), and the regressor Y is formed.
    With coupled mimic joints FD and the derivatives are formed (coupled by
    :func:`~robosym.formation.mimic.couple_elements`); Y, Cm, the frames and the centroidal
    quantities are not (their coupling is not written yet): refused.

    A floating base (``mech.floating``, :mod:`robosym.formation.floating`) adds the root stage: the
    free-flyer inputs (:func:`~robosym.formation.floating.root_inputs`), the base motion
    (:func:`root_motion`) and the base wrench (:func:`root_tau`); the model is then in
    Pinocchio's free-flyer coordinates (H is (6+n)×(6+n)); Cm's base is the root body of its
    recursion, the frames' Jacobians and Ag get the base's six columns and FD's LTDL the
    base coordinates as a chain.  Closures are refused for it.

    ``derivatives``: dP_dq, dP_dqd (and with ``forward_dynamics`` dFD_dq, dFD_dqd,
    dFD_dtau) by the analytical recursion of :mod:`robosym.formation.rnea_derivatives` or
    forward-mode differentiation of the graph
    (:func:`robosym.formation.derivatives.form_derivatives`).
    """
    opts = FormOptions.of(options, **choices)
    if p_form not in P_FORMS:
        raise InputError(f"p_form must be one of {P_FORMS}, not {p_form!r}")
    if h_form not in H_FORMS:
        raise InputError(f"h_form must be one of {H_FORMS}, not {h_form!r}")
    if opts.mimic == "independent":
        mech = independent(mech)
    symbolic_inertia = opts.symbolic_inertia
    if not mech.bodies and not mech.floating:
        below = f" below the root link {mech.base.name!r}" if mech.base else ""
        raise InputError(f"no moving joint (revolute, continuous or prismatic){below}: a fixed "
                         "base has nothing to model; form it with --floating to model the "
                         "root link as a free body")
    if mech.floating and mech.closures:
        raise InputError("closed chains are not formed for a floating base yet")
    formers = chosen(mech, opts)  # every refusal before anything is formed
    b = GraphBuilder()
    root = root_inputs(b) if mech.floating else None
    inputs = mimic_inputs(b, mech) if mech.mimics else joint_inputs(b, mech)
    inputs.root = root
    # Formation in Khalil's customised frames (robosym.formation.link_frames): z along each
    # joint axis, x along the common normal; the torques do not depend on the frames, the
    # poses and Jacobians of the links (form_frames) do, so those keep the given frames.
    given = mech
    if not symbolic_inertia:
        mech = customised_frames(mech)
    kin = joint_kinematics(b, mech, inputs.sc)
    grav = snap_array(-np.asarray(mech.gravity, dtype=float))
    W, WD, VD = forward_recursion(b, mech, kin, grav, root)
    tau = backward_recursion(b, mech, kin, W, WD, VD, symbolic_inertia, root, grav)
    joint = friction.joint_terms(b, mech, opts.identification)
    add_armature(tau, joint, mech.v_offset)
    elements: list[Element] = []
    # H by the composite-rigid-body recursion (robosym.formation.crba_form), with its root
    # stage for a floating base (whose acceleration at rest, Rᵀ(−g), gives its G)
    off = mech.v_offset  # joint j is coordinate off + j (6 + j with a floating base)
    crba, crba_g = (crba_H(b, mech, kin, symbolic_inertia, grav,
                           gravity_in_base(b, root, grav) if root is not None else None)
                    if h_form == "crba" else (None, None))
    if crba is not None:  # the armature on H's diagonal (add_armature put it in the torques)
        for j, (ia, _, _, _) in enumerate(joint):
            if ia:
                entry = crba.setdefault((off + j, off + j), {})
                P.add_into(entry, ia)
    codes: ElementCodes = (form_H(b, tau, elements, crba), form_C(b, tau, elements),
                           form_G(b, tau, elements, crba_g), form_B(b, kin, mech, elements))
    F_code = friction.form_F(b, mech, inputs, joint, elements, off)
    extra: list[Poly] = [{} for _ in range(off)]
    extra += friction.p_terms(inputs, joint, {j - off: c for j, c in F_code.items()},
                              p_form == "recursive")
    form_P(b, mech, kin, inputs, grav, codes, symbolic_inertia, p_form, elements, extra)
    formation = Formation(b, mech, given, kin, inputs, grav, opts, elements, codes[3], F_code)
    for former in formers:
        former.form(formation)
    if mech.mimics:
        elements = couple_elements(b, mech, elements)
    return b.graph(elements)
