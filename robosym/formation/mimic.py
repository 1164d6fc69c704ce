"""Mimic joints: the model in the independent coordinates (URDF ``<mimic>``).

Pure module.  A mimic joint m follows its source s: q_m = k·q_s + o (multiplier k, offset o;
chains are resolved by the loader, so s is independent).  The full coordinates
q_f (one per body, n_f) are then q_f = J·q + c, with q the independent coordinates (the
joints that are no mimic, in body order: Pinocchio's order for
``buildModelFromUrdf(path, mimic=True)``), J the constant n_f × n matrix with J[i, a] = 1 when
body i is independent coordinate a and J[m, a(s)] = k, and c the offsets.  So q̇_f = J q̇ and
q̈_f = J q̈, and with τ_f = H_f q̈_f + q̇_fᵀ C_f q̇_f + G_f + B_f σ the model in q is

    H' = Jᵀ H_f J,   C'ₐᵦ꜀ = Σᵢⱼₖ Jᵢₐ Jⱼᵦ Jₖ꜀ Cᵢⱼₖ,   G' = Jᵀ G_f,   B' = Jᵀ B_f,   P' = Jᵀ P_f

(J constant: no extra velocity term; H_f, C_f, G_f, B_f evaluated at q_f = Jq + c).

Two stages, called by :func:`robosym.formation.newton_euler.form_graph` around the unchanged
recursion:

* :func:`mimic_inputs` (instead of :func:`robosym.formation.kinematics.joint_inputs`): the type-2
  inputs are those of the independent coordinates, indexed 0…n−1; a mimic joint's sin/cos
  are inputs of kind ``msin``/``mcos`` with ``input_index`` = the source's coordinate and
  ``value`` = k, i.e. sin(k·q_a), cos(k·q_a) (:func:`robosym.evaluation.states.input_values` and the
  printers compute them), with the offset as constants:
  S_m = cos(o)·sin(kq_a) + sin(o)·cos(kq_a),  C_m = cos(o)·cos(kq_a) − sin(o)·sin(kq_a)
  (k = 1 and a revolute source reuse S_a, C_a).  A prismatic mimic's q_m = k·q_a + o is an
  expression of the input q_a.  q̇_m = k·q̇_a and q̈_m = k·q̈_a are expressions.
* :func:`couple_elements` (after the elements): the formulas above as graph addends, every
  element of H', C', G', B', P' one variable summing k-scaled full-coordinate elements (the
  element itself when the sum is one term with factor 1).  C'ₐₐₐ is stored when not zero
  (unlike a tree's own Cᵢᵢᵢ it need not vanish).  The forward dynamics' right-hand side
  FD' = τ' − Jᵀ(bias + F) and the rows of the derivatives (dP_dq, dP_dqd, dFD_dq, dFD_dqd:
  columns in the independent coordinates already) are coupled as P; FD's parent chains λ'
  are those of the elimination tree of H' (:func:`coupled_parents`).

``independent(mech)`` drops the couplings: each mimic joint is its own coordinate
(``form --mimic independent``, Pinocchio's default without ``mimic=True``).
"""

from __future__ import annotations

import dataclasses
import math

from robosym.core import poly as P
from robosym.core.graph import Element
from robosym.core.mechanism import Mechanism, snap
from robosym.formation.graph_builder import GraphBuilder, Poly
from robosym.formation.kinematics import JointInputs

MIMIC_KINDS = ("msin", "mcos")  # sin(k·q[index]), cos(k·q[index]); k = the variable's value
# quantities whose row i is coupled as P' = JᵀP (their column j kept: the derivatives' columns
# are the independent coordinates already)
ROW_COUPLED = ("G", "B", "P", "F", "dP_dq", "dP_dqd", "dFD_dq", "dFD_dqd")


def independent(mech: Mechanism) -> Mechanism:
    """The mechanism with every mimic joint an independent coordinate."""
    return dataclasses.replace(mech, mimics=[])


def jacobian(mech: Mechanism) -> list[list[tuple[int, float]]]:
    """J by rows: for each body i, the (coordinate a, Jᵢₐ) of its nonzero entries."""
    coord = {i: a for a, i in enumerate(mech.coordinates)}
    rows: list[list[tuple[int, float]]] = [[(coord[i], 1.0)] if i in coord else []
                                           for i in range(mech.n)]
    for m in mech.mimics:
        rows[m.joint] = [(coord[m.source], float(m.multiplier))]
    return rows


def mimic_inputs(b: GraphBuilder, mech: Mechanism) -> JointInputs:
    """The inputs of formation over the full coordinates, fed by the independent ones.

    Independent coordinate a (body i): S{a+1}, C{a+1} (revolute) or q{a+1} (prismatic),
    then qd{a+1}, qdd{a+1} for every a, then sigma{l}.  Mimic body m of source coordinate a,
    q_m = k·q_a + o: revolute, (S_m, C_m) from the inputs sin(k·q_a), cos(k·q_a) (kinds
    msin/mcos, value k) rotated by o; prismatic, q_m = k·q_a + o over the input q_a.
    q̇_m = k·q̇_a, q̈_m = k·q̈_a.  The returned lists are indexed by body (full coordinates).
    """
    coords = mech.coordinates
    coord = {i: a for a, i in enumerate(coords)}
    # a floating base comes first (robosym.formation.floating)
    oq, ov = mech.q_offset, mech.v_offset
    sc: list[tuple[int, int] | int | None] = [None] * mech.n
    q_in: dict[int, int] = {}  # coordinate -> its "q" input (prismatic, or a mimic needs it)
    for a, i in enumerate(coords):
        body = mech.bodies[i]
        if body.joint_kind == "revolute":
            x = oq + a
            sc[i] = (b.input("sin", x, f"S{x + 1}"), b.input("cos", x, f"C{x + 1}"))
        else:
            sc[i] = q_in[a] = b.input("q", oq + a, f"q{oq + a + 1}")
    trig: dict[tuple[int, float], tuple[int, int]] = {}
    for m in mech.mimics:
        a, k, o = coord[m.source], float(m.multiplier), float(m.offset)
        nm = str(m.joint + 1)
        if mech.bodies[m.joint].joint_kind == "prismatic":
            if a not in q_in:
                q_in[a] = b.input("q", oq + a, f"q{oq + a + 1}")
            p: Poly = {}
            P.add_term_into(p, (q_in[a],), k)
            P.add_term_into(p, (), o)
            sc[m.joint] = b.define(p, f"qm{nm}")
            continue
        if k == 1.0 and mech.bodies[m.source].joint_kind == "revolute":
            s, c = sc[m.source]  # type: ignore[misc]
        else:
            if (a, k) not in trig:
                trig[(a, k)] = (b.input("msin", oq + a, f"Sm{nm}", value=k),
                                b.input("mcos", oq + a, f"Cm{nm}", value=k))
            s, c = trig[(a, k)]
        if o == 0.0:
            sc[m.joint] = (s, c)
            continue
        co, so = snap(math.cos(o)), snap(math.sin(o))
        ps: Poly = {}
        P.add_term_into(ps, (s,), co)
        P.add_term_into(ps, (c,), so)
        pc: Poly = {}
        P.add_term_into(pc, (c,), co)
        P.add_term_into(pc, (s,), -so)
        sc[m.joint] = (b.define(ps, f"SO{nm}"), b.define(pc, f"CO{nm}"))
    n = len(coords)
    qd_in = [b.input("qd", ov + a, f"qd{ov + a + 1}") for a in range(n)]
    qdd_in = [b.input("qdd", ov + a, f"qdd{ov + a + 1}") for a in range(n)]
    sigma = [b.input("sigma", l, f"sigma{l + 1}") for l in range(mech.n_constraints)]
    J = jacobian(mech)
    qd, qdd = [], []
    for i in range(mech.n):
        (a, k), = J[i]
        qd.append(qd_in[a] if k == 1.0 else b.define(P.var(qd_in[a], k), f"qdm{i + 1}"))
        qdd.append(qdd_in[a] if k == 1.0 else b.define(P.var(qdd_in[a], k), f"qddm{i + 1}"))
    return JointInputs(sc, qd, qdd, sigma)  # type: ignore[arg-type]


def couple_elements(b: GraphBuilder, mech: Mechanism, elements: list[Element]
                    ) -> list[Element]:
    """The elements of H', C', G', B', P' (module docstring) from the full-coordinate
    ``elements`` (H stored for i ≤ j, C for j ≤ k; the sums run over both halves):

        H'ₐᵦ = Σᵢⱼ Jᵢₐ Jⱼᵦ Hᵢⱼ (a ≤ b),  C'ₐᵦ꜀ = Σᵢⱼₖ Jᵢₐ Jⱼᵦ Jₖ꜀ Cᵢⱼₖ (b ≤ c),
        G'ₐ = Σᵢ Jᵢₐ Gᵢ,  B'ₐₗ = Σᵢ Jᵢₐ Bᵢₗ,  P'ₐ = Σᵢ Jᵢₐ Pᵢ.
    With a floating base the six base velocities come first, J's identity there."""
    off = mech.v_offset
    J = [[(k, 1.0)] for k in range(off)] + [[(off + a, k) for a, k in row]
                                            for row in jacobian(mech)]
    acc: dict[tuple[str, int, int, int], Poly] = {}
    passed: list[Element] = []
    lam: list[int] = []

    def add(key: tuple[str, int, int, int], code: int, c: float) -> None:
        P.add_term_into(acc.setdefault(key, {}), (code,), c)

    for e in elements:
        q = e.quantity
        if q == "H":
            for r, s in {(e.i, e.j), (e.j, e.i)}:
                for a, ka in J[r]:
                    for bb, kb in J[s]:
                        if a <= bb:
                            add(("H", a, bb, 0), e.code, ka * kb)
        elif q == "C":
            for j, k in {(e.j, e.k), (e.k, e.j)}:
                for a, ka in J[e.i]:
                    for bb, kb in J[j]:
                        for cc, kc in J[k]:
                            if bb <= cc:
                                add(("C", a, bb, cc), e.code, ka * kb * kc)
        elif q in ROW_COUPLED:  # G, P, F; B; the derivatives' rows (their columns: q')
            for a, ka in J[e.i]:
                add((q, a, e.j, 0), e.code, ka)
        elif q == "FD":
            lam = lam or coupled_parents(mech)
            for a, ka in J[e.i]:
                add(("FD", a, 0, lam[a] + 1), e.code, ka)
        else:  # dFD_dtau: the identity in the independent coordinates already
            passed.append(e)
    out: list[Element] = []
    order = {name: n for n, name in enumerate(("H", "C", *ROW_COUPLED, "FD"))}
    for (qty, i, j, k), p in sorted(acc.items(), key=lambda kv: (order[kv[0][0]], kv[0][1:])):
        if not p:
            continue
        label = {"H": f"H{i + 1}_{j + 1}", "C": f"C{i + 1}_{j + 1}_{k + 1}",
                 "B": f"B{i + 1}_{j + 1}", "FD": f"FDb{i + 1}",
                 "dP_dq": f"dP{i + 1}_dq{j + 1}", "dP_dqd": f"dP{i + 1}_dqd{j + 1}",
                 "dFD_dq": f"dFDb{i + 1}_dq{j + 1}",
                 "dFD_dqd": f"dFDb{i + 1}_dqd{j + 1}"}.get(qty, f"{qty}{i + 1}")
        b.element(out, qty, (i, j, k), p, label)
    return out + passed


def coupled_parents(mech: Mechanism) -> list[int]:
    """λ' of H' = JᵀHJ for the forward dynamics' LTDL solve: the elimination tree of its
    structural nonzeros (H'ₐᵦ ≠ 0 when a body of a is an ancestor of, or is, a body of b),
    so that the factorization's entries and fill-in stay on the parent chains; with no
    mimic joint it is the tree's own λ.  A floating base's six coordinates are a chain."""
    off = mech.v_offset
    J = [[k] for k in range(off)] + [[off + a for a, _ in row] for row in jacobian(mech)]
    up = list(range(-1, off - 1)) + [off + b.parent if b.parent >= 0 else off - 1
                                     for b in mech.bodies]
    n = mech.n_coordinates
    below: list[set[int]] = [set() for _ in range(n)]  # row a: the nonzero columns < a
    for c in range(off + mech.n):
        d = c
        while d >= 0:
            for x in J[c]:
                for y in J[d]:
                    if x != y:
                        below[max(x, y)].add(min(x, y))
            d = up[d]
    lam = [-1] * n
    for k in reversed(range(n)):
        if below[k]:
            lam[k] = max(below[k])
            below[lam[k]] |= below[k] - {lam[k]}
    return lam
