"""Formation: the Newton–Euler method in closed form, into the calculating graph.

Pure module.  ``form_graph(mech)`` builds the model P = H(q)q̈ + q̇ᵀC(q)q̇ + hG(q) + B(q)σ as a
:class:`~robosym.graph.CalculatingGraph` whose every expression has the form of Eq. 2.

Closed form.  Every velocity, acceleration and force is carried as coefficients over the
*basis* {q̈ⱼ}, {q̇ⱼq̇ₖ, j ≤ k} and gravity ("g", coefficient 1): a vector quantity X is
``{basis key: (x, y, z)}``, and each component of each coefficient is one graph variable (or
an *atom*: a constant, or k·x of one variable, which needs no variable of its own).  Only
ancestors' coefficients ever exist, so the representation is sparse.

Frames are the body frames of :mod:`robosym.mechanism`: the pose of body i in its parent p is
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
is kept).  B comes from :mod:`robosym.closure`.  Finally Pᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σⱼ Cᵢⱼⱼq̇ⱼ² +
Σ_{j<k} 2Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ + Σₗ Bᵢₗσₗ is one variable over the element variables.

Stages (each a function below, with its equations): :func:`~robosym.kinematics.joint_inputs`
and :func:`~robosym.kinematics.joint_kinematics`, :func:`forward_recursion`,
:func:`backward_recursion` (τ over the basis), then the elements :func:`form_H`,
:func:`form_C`, :func:`form_G`, :func:`form_B` and :func:`form_P` (P by
:mod:`robosym.rnea_form` or by the formula), :func:`form_Cm` (the Coriolis matrix) and the
frames' poses and Jacobians (:func:`robosym.frame_kinematics.form_frames`).  The builder
is :mod:`robosym.graph_builder`.

Graph hygiene: identical expressions are hash-consed into one variable; nothing identically
zero is stored; atoms are never materialised during formation; levels are set on creation;
variables that no element reaches are pruned and codes renumbered 1…N in creation order
(which is topological).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

from . import poly as P
from .closure import form_closure_matrix
from .crba_form import crba_H
from .errors import InputError
from .frame_kinematics import form_frames
from .graph import CalculatingGraph, Element
from .graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    cvec,
    dot,
    matvec,
    nonzero,
    vadd_into,
)
from .kinematics import JointInputs, Kinematics, body_inertia, joint_inputs, joint_kinematics
from .mechanism import Mechanism, snap_array
from .mimic import MIMIC_MODES, couple_elements, independent, mimic_inputs
from .rnea_form import recursive_tau

Key = Hashable  # basis key: ("a", j) for q̈ⱼ, ("v", j, k) for q̇ⱼq̇ₖ (j <= k), "g"
BasisVec = dict[Key, Vec3]
GRAVITY: Key = "g"
Tau = list[dict[Key, Poly]]  # τᵢ over the basis


def _key_name(key: Key) -> str:
    if key == GRAVITY:
        return "g"
    if isinstance(key, int):  # angular velocity coefficient of q̇ⱼ
        return f"q{key + 1}"
    if key[0] == "a":  # type: ignore[index]
        return f"dd{key[1] + 1}"  # type: ignore[index]
    return f"d{key[1] + 1}d{key[2] + 1}"  # type: ignore[index]


# ---- basis vectors ------------------------------------------------------------------------
class _Acc:
    """Raw accumulation of a basis vector before its components become variables."""

    def __init__(self) -> None:
        self.d: dict[Key, list[Poly]] = {}

    def at(self, key: Key) -> list[Poly]:
        v = self.d.get(key)
        if v is None:
            v = self.d[key] = [{}, {}, {}]
        return v

    def add_vec(self, key: Key, v: Sequence[Poly], c: float = 1.0) -> None:
        vadd_into(self.at(key), v, c)

    def add_scaled(self, key: Key, s: Poly, v: Sequence[Poly], c: float = 1.0) -> None:
        """acc[key] += c·s·v for a scalar atom s."""
        if not s:
            return
        acc = self.at(key)
        for r in range(3):
            if v[r]:
                P.mul_into(acc[r], s, v[r], c)

    def add_cross(self, key: Key, u: Sequence[Poly], v: Sequence[Poly], c: float = 1.0) -> None:
        cross_into(self.at(key), u, v, c)

    def finish(self, b: GraphBuilder, name: str) -> BasisVec:
        out: BasisVec = {}
        for key, v in self.d.items():
            if nonzero(v):
                kn = _key_name(key)
                out[key] = tuple(b.node(v[r], f"{name}_{kn}{'xyz'[r]}")  # type: ignore[assignment]
                                 for r in range(3))
        return out


def _rotate(b: GraphBuilder, Q: Mat3, X: BasisVec, transpose: bool, name: str) -> BasisVec:
    out: BasisVec = {}
    for key, v in X.items():
        raw = matvec(Q, v, transpose)
        if nonzero(raw):
            kn = _key_name(key)
            out[key] = tuple(b.node(raw[r], f"{name}_{kn}{'xyz'[r]}")  # type: ignore[assignment]
                             for r in range(3))
    return out


def _pairs(w: BasisVec) -> list[tuple[int, int]]:
    js = sorted(w)  # type: ignore[type-var]
    return [(j, k) for a, j in enumerate(js) for k in js[a:]]


def _add_omega_omega_cross(b: GraphBuilder, acc: _Acc, w: BasisVec, r: Vec3, name: str) -> None:
    """acc += ω × (ω × r) over the q̇ⱼq̇ₖ basis, ω = Σⱼ wⱼ q̇ⱼ (w keyed by j):
    wⱼ × (wₖ × r) + wₖ × (wⱼ × r) = wₖ(wⱼ·r) + wⱼ(wₖ·r) − 2r(wⱼ·wₖ) for j < k."""
    if not w or not nonzero(r):
        return
    d = {j: b.node(dot(wj, r), f"{name}_dot{j + 1}") for j, wj in w.items()}
    for j, k in _pairs(w):
        e = b.node(dot(w[j], w[k]), f"{name}_ww{j + 1}_{k + 1}")
        key = ("v", j, k)
        if j == k:
            acc.add_scaled(key, d[j], w[j])
            acc.add_scaled(key, e, r, -1.0)
        else:
            acc.add_scaled(key, d[j], w[k])
            acc.add_scaled(key, d[k], w[j])
            acc.add_scaled(key, e, r, -2.0)


def _joint_term(b: GraphBuilder, w_i: BasisVec, a: Vec3, i: int, c: float, name: str
                ) -> BasisVec:
    """Σⱼ c·wⱼ × a over the keys ("v", j, i): the q̇ⱼq̇ᵢ terms of c·(Qᵀωₚ) × a q̇ᵢ."""
    out: BasisVec = {}
    for j, wj in w_i.items():
        acc: list[Poly] = [{}, {}, {}]
        cross_into(acc, wj, a, c)
        if nonzero(acc):
            out[("v", j, i)] = tuple(b.node(acc[x], f"{name}_d{j + 1}d{i + 1}{'xyz'[x]}")  # type: ignore[assignment]
                                     for x in range(3))
    return out


# ---- the two recursions -------------------------------------------------------------------
def forward_recursion(b: GraphBuilder, mech: Mechanism, kin: Kinematics, grav: np.ndarray
                      ) -> tuple[list[BasisVec], list[BasisVec], list[BasisVec]]:
    """(ω, ω̇, v̇) of every body, body axes, over the basis (ω keyed by j: coefficient of q̇ⱼ).

    The base has ω = ω̇ = 0 and v̇₀ = −gravity·"g" (``grav`` = −gravity); with p the parent,
    Q = ᵖRᵢ, r the origin of i in p and a the joint axis:

        ωᵢ  = Qᵀωₚ [+ a q̇ᵢ]                              (revolute)
        ω̇ᵢ  = Qᵀω̇ₚ [+ a q̈ᵢ + (Qᵀωₚ) × a q̇ᵢ]             (revolute)
        v̇ᵢ  = Qᵀ(v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r)) [+ a q̈ᵢ + 2 (Qᵀωₚ) × a q̇ᵢ]   (prismatic)

    The joint terms have keys of their own (i is no ancestor of p), so they are new entries.
    """
    W: list[BasisVec] = []   # ωᵢ keyed by joint j (coefficient of q̇ⱼ)
    WD: list[BasisVec] = []  # ω̇ᵢ over the basis
    VD: list[BasisVec] = []  # v̇ᵢ (body origin) over the basis
    for i, body in enumerate(mech.bodies):
        Q, r, a = kin.Q[i], kin.r[i], cvec(kin.axis[i])
        parent = body.parent
        if parent < 0:
            w_p: BasisVec = {}
            wd_p: BasisVec = {}
            vd_p: BasisVec = {GRAVITY: cvec(grav)} if np.any(grav) else {}
        else:
            w_p, wd_p, vd_p = W[parent], WD[parent], VD[parent]
        nm = str(i + 1)
        # X = v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r), parent axes, then rotated into body axes.
        X = _Acc()
        for key, v in vd_p.items():
            X.add_vec(key, v)
        for key, v in wd_p.items():
            X.add_cross(key, v, r)
        _add_omega_omega_cross(b, X, w_p, r, f"X{nm}")
        vd_i = _rotate(b, Q, X.finish(b, f"X{nm}"), True, f"vd{nm}")
        w_i = _rotate(b, Q, w_p, True, f"w{nm}")
        wd_i = _rotate(b, Q, wd_p, True, f"wd{nm}")
        if body.joint_kind == "revolute":
            wd_i[("a", i)] = a
            wd_i.update(_joint_term(b, w_i, a, i, 1.0, f"wd{nm}"))
            w_i[i] = a
        else:
            vd_i[("a", i)] = a
            vd_i.update(_joint_term(b, w_i, a, i, 2.0, f"vd{nm}"))
        W.append(w_i)
        WD.append(wd_i)
        VD.append(vd_i)
    return W, WD, VD


def backward_recursion(b: GraphBuilder, mech: Mechanism, kin: Kinematics, W: list[BasisVec],
                       WD: list[BasisVec], VD: list[BasisVec], symbolic_inertia: bool) -> Tau:
    """τᵢ over the basis, from the body wrenches about the body origins (leaves first).

    With m, h = m·c and I_O of :func:`~robosym.kinematics.body_inertia`:

        Fᵢ = m v̇ᵢ + ω̇ᵢ × h + ωᵢ × (ωᵢ × h)
        Nᵢ = I_O ω̇ᵢ + ωᵢ × (I_O ωᵢ) + h × v̇ᵢ
        fᵢ = Fᵢ + Σ_c Q_c f_c,   nᵢ = Nᵢ + Σ_c (Q_c n_c + r_c × Q_c f_c)   (c: children of i)
        τᵢ = a·nᵢ (revolute) or a·fᵢ (prismatic).

    ωᵢ × (I_O ωᵢ) over the q̇ⱼq̇ₖ basis: wⱼ × I wₖ + wₖ × I wⱼ for j < k, wⱼ × I wⱼ for j = k.
    """
    n = mech.n
    f_tot: list[BasisVec | None] = [None] * n
    n_tot: list[BasisVec | None] = [None] * n
    tau: Tau = [{} for _ in range(n)]
    for i in reversed(range(n)):
        nm = str(i + 1)
        m, h, I = body_inertia(b, mech, i, symbolic_inertia)
        w_i, wd_i, vd_i = W[i], WD[i], VD[i]
        F, N = _Acc(), _Acc()
        for key, v in vd_i.items():
            F.add_scaled(key, m, v)
            N.add_cross(key, h, v)
        for key, v in wd_i.items():
            F.add_cross(key, v, h)
            N.add_vec(key, matvec(I, v, False))
        _add_omega_omega_cross(b, F, w_i, h, f"F{nm}")
        if w_i and any(any(row) for row in I):
            Iw = {j: tuple(b.node(x, f"Iw{nm}_{j + 1}{'xyz'[c]}")
                           for c, x in enumerate(matvec(I, wj, False)))
                  for j, wj in w_i.items()}
            for j, k in _pairs(w_i):
                N.add_cross(("v", j, k), w_i[j], Iw[k])
                if j != k:
                    N.add_cross(("v", j, k), w_i[k], Iw[j])
        children = mech.children(i)
        for c in children:
            fc = _rotate(b, kin.Q[c], f_tot[c], False, f"Qf{c + 1}")  # type: ignore[arg-type]
            for key, v in fc.items():
                F.add_vec(key, v)
                N.add_cross(key, kin.r[c], v)
            for key, v in n_tot[c].items():  # type: ignore[union-attr]
                N.add_vec(key, matvec(kin.Q[c], v, False))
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
                tau[i][key] = t
        # Children's wrenches are no longer needed once folded into the parent.
        for c in children:
            f_tot[c] = n_tot[c] = None
    return tau


# ---- the elements -------------------------------------------------------------------------
def _element(b: GraphBuilder, elements: list[Element], quantity: str, ijk: tuple[int, int, int],
             p: Poly, name: str, label: str) -> int:
    """Define element ``quantity[ijk]`` = p (variable ``name``, renamed ``label``)."""
    code = b.define(p, name)
    b.rename(code, label)
    elements.append(Element(quantity, *ijk, code))
    return code


def form_H(b: GraphBuilder, tau: Tau, elements: list[Element],
           crba: dict[tuple[int, int], Poly] | None = None) -> dict[tuple[int, int], int]:
    """Hᵢⱼ = τᵢ[q̈ⱼ] for i <= j.  Of the two expressions τᵢ[q̈ⱼ] and τⱼ[q̈ᵢ] (equal by
    symmetry) the one of lower level is kept, τᵢ's on a tie.  ``crba``: Hᵢⱼ from the
    composite-rigid-body recursion instead (:func:`robosym.crba_form.crba_H`)."""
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
            H_code[(i, j)] = _element(b, elements, "H", (i, j, 0), best, f"H{i + 1}{j + 1}",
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
        for key, t in sorted((k, v) for k, v in tau[i].items() if k != GRAVITY and k[0] == "v"):  # type: ignore[index]
            _, j, k = key  # type: ignore[misc]
            if i == j == k:
                continue
            name = f"C{i + 1}_{j + 1}_{k + 1}"
            C_code[(i, j, k)] = _element(b, elements, "C", (i, j, k),
                                         t if j == k else P.scale(t, 0.5), name, name)
    return C_code


def form_G(b: GraphBuilder, tau: Tau, elements: list[Element]) -> dict[int, int]:
    """hGᵢ = Gᵢ = τᵢ["g"] (gravity enters through v̇₀ = −gravity)."""
    G_code: dict[int, int] = {}
    for i in range(len(tau)):
        t = tau[i].get(GRAVITY)
        if t:
            G_code[i] = _element(b, elements, "G", (i, 0, 0), t, f"G{i + 1}", f"G{i + 1}")
    return G_code


def form_B(b: GraphBuilder, kin: Kinematics, mech: Mechanism, elements: list[Element]
           ) -> dict[tuple[int, int], int]:
    """Bᵢₗ = Jₗᵢ, the transposed constraint Jacobian (:mod:`robosym.closure`)."""
    B_code: dict[tuple[int, int], int] = {}
    for i, l, t in form_closure_matrix(b, kin, mech):
        name = f"B{i + 1}_{l + 1}"
        B_code[(i, l)] = _element(b, elements, "B", (i, l, 0), t, name, name)
    return B_code


def form_Cm(b: GraphBuilder, inputs: JointInputs, C_code: dict[tuple[int, int, int], int],
            elements: list[Element]) -> None:
    """The Coriolis matrix Cmᵢⱼ = Σₖ Cᵢⱼₖ q̇ₖ over the C element variables (C stored for
    j <= k, so Cᵢⱼₖ is the element at (i, min(j, k), max(j, k))).  With C the Christoffel
    symbols, q̇ᵀCq̇ = Cm q̇ and Ḣ − 2Cm is skew-symmetric (Pinocchio's computeCoriolisMatrix)."""
    n = len(inputs.qd)
    for i in range(n):
        for j in range(n):
            p: Poly = {}
            for k in range(n):
                c = C_code.get((i, min(j, k), max(j, k)))
                if c is not None:
                    P.add_term_into(p, tuple(sorted((c, inputs.qd[k]))), 1.0)
            if p:
                name = f"Cm{i + 1}_{j + 1}"
                _element(b, elements, "Cm", (i, j, 0), p, name, name)


def form_P(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
           grav: np.ndarray, codes: tuple[dict, dict, dict, dict], symbolic_inertia: bool,
           p_form: str, elements: list[Element]) -> None:
    """Pᵢ = τᵢ + Σₗ Bᵢₗσₗ, one variable per i.

    "recursive": τᵢ by :func:`robosym.rnea_form.recursive_tau` (q̇, q̈ as variables);
    "formula":   τᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σⱼ Cᵢⱼⱼq̇ⱼ² + Σ_{j<k} 2Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ over the element
    variables (``codes`` = the H, C, G, B codes)."""
    H_code, C_code, G_code, B_code = codes
    qd, qdd, sigma = inputs.qd, inputs.qdd, inputs.sigma
    n = mech.n
    rtau = (recursive_tau(b, mech, kin, qd, qdd, grav, symbolic_inertia)
            if p_form == "recursive" else None)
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
        if p:
            _element(b, elements, "P", (i, 0, 0), p, f"P{i + 1}", f"P{i + 1}")


# ---- the method ---------------------------------------------------------------------------
P_FORMS = ("recursive", "formula")
H_FORMS = ("crba", "newton_euler")


def form_graph(mech: Mechanism, *, symbolic_inertia: bool = False,
               p_form: str = "recursive", mimic: str = "coupled",
               frames: Sequence[str | int] = (),
               coriolis_matrix: bool = False, h_form: str = "crba") -> CalculatingGraph:
    """Form P = H q̈ + q̇ᵀC q̇ + hG + Bσ of ``mech`` into a calculating graph.

    Type-2 inputs: S{i}, C{i} (revolute) or q{i} (prismatic), qd{i}, qdd{i}, sigma{l}.
    Type-1: the mechanism's parameters (nominal values); with ``symbolic_inertia`` the
    inertial data of body i are the parameters m{i}, MX{i}..MZ{i} (m·c) and XX{i}..ZZ{i}
    (about the body origin), which makes the model linear in them.  Elements (0-based):
    H (i <= j), C (j <= k), G, B (n × n_constraints), P.

    ``p_form``: "recursive" (default) forms Pᵢ by the recursive Newton–Euler algorithm with
    q̇ᵢ, q̈ᵢ as variables, plus Σₗ Bᵢₗσₗ (far fewer operations); "formula" forms
    Pᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σ Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ + Σₗ Bᵢₗσₗ over the element variables.
    H, C, G and B do not depend on it.

    ``h_form``: "crba" (default) forms H by the composite-rigid-body recursion
    (:mod:`robosym.crba_form`, fewer operations); "newton_euler" reads it off the closed-form
    Newton–Euler torques (the coefficients of q̈ⱼ).

    ``mimic`` (mechanisms with mimic joints, :mod:`robosym.mimic`): "coupled" (default) forms
    the model in the independent coordinates (the stages :func:`~robosym.mimic.mimic_inputs`
    instead of ``joint_inputs`` and :func:`~robosym.mimic.couple_elements` last: H' = JᵀHJ,
    C', G' = JᵀG, B' = JᵀB, P' = JᵀP); "independent" keeps every mimic joint a coordinate.

    Formed on request: the Coriolis matrix Cm (:func:`form_Cm`, with ``coriolis_matrix``;
    off by default so that the printed model, its signature and its operation count stay
    those of P = H q̈ + q̇ᵀC q̇ + hG + Bσ) and, for the links ``frames``
    (body names or 1-based numbers), their pose T:<link> and Jacobian J:<link>
    (:func:`robosym.frame_kinematics.form_frames`; see :mod:`robosym.quantities`).
    The on-request quantities are not formed for a mechanism with coupled mimic joints
    (their coupling to the independent coordinates is not written yet): refused.
    """
    if p_form not in P_FORMS:
        raise InputError(f"p_form must be one of {P_FORMS}, not {p_form!r}")
    if mimic not in MIMIC_MODES:
        raise InputError(f"mimic must be one of {MIMIC_MODES}, not {mimic!r}")
    if h_form not in H_FORMS:
        raise InputError(f"h_form must be one of {H_FORMS}, not {h_form!r}")
    if mimic == "independent":
        mech = independent(mech)
    b = GraphBuilder()
    inputs = mimic_inputs(b, mech) if mech.mimics else joint_inputs(b, mech)
    kin = joint_kinematics(b, mech, inputs.sc)
    grav = snap_array(-np.asarray(mech.gravity, dtype=float))
    W, WD, VD = forward_recursion(b, mech, kin, grav)
    tau = backward_recursion(b, mech, kin, W, WD, VD, symbolic_inertia)
    elements: list[Element] = []
    crba = crba_H(b, mech, kin, symbolic_inertia) if h_form == "crba" else None
    codes = (form_H(b, tau, elements, crba), form_C(b, tau, elements), form_G(b, tau, elements),
             form_B(b, kin, mech, elements))
    form_P(b, mech, kin, inputs, grav, codes, symbolic_inertia, p_form, elements)
    if mech.mimics and (coriolis_matrix or frames):
        raise InputError("the Coriolis matrix and frame poses/Jacobians are not formed for "
                         "a mechanism with coupled mimic joints yet; use --mimic independent")
    if coriolis_matrix:
        form_Cm(b, inputs, codes[1], elements)
    form_frames(b, mech, kin, frames, elements)
    if mech.mimics:
        elements = couple_elements(b, mech, elements)
    return b.graph(elements)
