"""Derivatives of the dynamics: ∂P/∂q, ∂P/∂q̇ and, with the forward dynamics, ∂FD/∂q, ∂FD/∂q̇,
∂FD/∂τ, as elements of the calculating graph (``form --derivatives``).

Pure module; one hook in :func:`robosym.formation.newton_euler.form_graph` (``derivatives``),
called after P (and FD) are formed.

The quantities (n × n, row i = output i, column j = input j, the model's coordinate order;
Pinocchio's ``computeRNEADerivatives`` → ``dtau_dq``, ``dtau_dv`` and
``computeABADerivatives`` → ``ddq_dq``, ``ddq_dv``, ``Minv``):

* ``dP_dq`` = ∂P/∂q, ``dP_dqd`` = ∂P/∂q̇ (∂P/∂q̈ is H, not repeated);
* ``dFD_dq``, ``dFD_dqd``, ``dFD_dtau`` of q̈ = FD(q, q̇, τ) = H⁻¹(τ − bias(q, q̇)).
  Differentiating H(q) q̈ + bias(q, q̇) = τ along the solution:

      ∂q̈/∂q = −H⁻¹ ∂P/∂q |_{q̈ = FD},   ∂q̈/∂q̇ = −H⁻¹ ∂P/∂q̇,   ∂q̈/∂τ = H⁻¹.

  As ``FD`` itself, they are kept in factored form (docs/DESIGN.md §6): the graph holds the
  right-hand sides, −∂P/∂q (over the q̈ inputs), −∂P/∂q̇ and the identity (its diagonal
  constants 1), and evaluation and the printers apply H⁻¹ column by column after the
  graph, with the q̈ inputs of the dFD_dq right-hand side set to the solved FD (a two-stage
  evaluation: the graph part that does not read q̈, the LTDL solve, q̈ := FD, the part that
  reads q̈, the column solves).

How.  A tree without coupled mimic joints or closures (:func:`analytic`): ∂P/∂q, ∂P/∂q̇ by
the analytical recursion of :mod:`robosym.formation.rnea_derivatives` (0.66–0.95 × the
operations of what follows, BENCHMARKS.md), the friction's by what follows.  Otherwise
(the method of :func:`robosym.formation.regressor.form_Y`): forward-mode
differentiation of the graph that forms P, over the builder's variables in creation
(topological) order, restricted to what the P elements reach.  Seeds: ∂Sⱼ/∂qⱼ = Cⱼ,
∂Cⱼ/∂qⱼ = −Sⱼ, ∂qⱼ/∂qⱼ = 1 (prismatic), ∂q̇ⱼ/∂q̇ⱼ = 1; for x = Σ k·Πf,
∂x/∂u = Σ k Σⱼ (Π_{l≠j} f_l) ∂fⱼ/∂u over the factors that depend on u, each derivative
hash-consed into a variable; zero derivatives are never created.  On the recursive
Newton–Euler P this is the forward-mode RNEA derivative (O(n) per direction, O(n²) in all,
as Pinocchio's analytic derivatives).  The friction F = Fv q̇ + Fc sign(q̇) + Fo is
differentiated with it: ∂/∂q̇ of Fc·sign(q̇) is taken as 0 (true away from q̇ = 0, where it
is not differentiable), so ∂F/∂q̇ = Fv; the armature Ia q̈ has no q, q̇ derivative.

Floating base (Pinocchio's convention, the tangent space of the free-flyer): column j of the
base is ∂/∂vⱼ f(integrate(q, v)) at v = 0; the position does not enter P (zero columns), the
orientation quaternion u moves as u ⊗ (1, δω/2), so ∂u/∂ωₖ = ½ u ⊗ (eₖ, 0), a linear
polynomial of the quaternion inputs; ∂/∂q̇ of the base is ∂/∂v (the twist inputs).

Coupled mimic joints (:mod:`robosym.formation.mimic`, Pinocchio's ``mimic=True``): the
columns are the independent coordinates; the seeds are read off the builder's inputs
(:func:`_seeds`: sin/cos(k·qₐ) of kinds msin/mcos → ±k·cos/sin(k·qₐ), a mimic's q, q̇ are
expressions of qₐ, q̇ₐ), the rows are formed over the full coordinates and coupled as
P' = JᵀP by :func:`robosym.formation.mimic.couple_elements` (dFD_dtau's identity is in the
independent coordinates already).

Closed chains.  ``dP_dq``/``dP_dqd`` are the partial derivatives of P(q, q̇, q̈, σ) at fixed
σ.  The constrained FD solves [H B; Bᵀ 0][q̈; σ] = [τ − bias; −γ]; differentiated along the
solution (u = q, q̇ or τ):

    H ∂q̈/∂u + B ∂σ/∂u = −∂P/∂u |_{q̈ = FD, σ = FDsigma}  (+ 1 for τ),
    Bᵀ ∂q̈/∂u = −∂(Bᵀq̈ + γ)/∂u |_{q̈ = FD},

the same system, so each column is the same constrained solve, with the closure rows
``dFDgamma_dq`` (l, j) = ∂(Bᵀq̈ + γ)ₗ/∂qⱼ (over the q̈ inputs) and ``dFDgamma_dqd`` =
∂γₗ/∂q̇ⱼ (0 for τ) in the place of γ, and σ := FDsigma beside q̈ := FD in the second stage
(the σ inputs of ∂(Bσ)/∂q in −∂P/∂q).  These are the partial derivatives of the
constrained q̈(q, q̇, τ) at any state; along the loop (q closed, q̇ consistent) they are
those of the motion (Pinocchio's ``constraintDynamics`` differentiated along it).  ∂σ/∂u
(the solve's by-product) is not an output.

Nothing here is refused; the forward dynamics of a mechanism with both coupled mimic joints
and closures (only one built in memory can have both) is refused by its own former's check.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from robosym.core import poly as P
from robosym.core.graph import COORDINATE, Element, reachable
from robosym.core.mechanism import Mechanism
from robosym.formation.graph_builder import GraphBuilder, Poly, is_atom
from robosym.formation.kinematics import JointInputs, Kinematics
from robosym.formation.mimic import MIMIC_KINDS

P_QUANTITIES = ("dP_dq", "dP_dqd")
FD_QUANTITIES = ("dFD_dq", "dFD_dqd", "dFD_dtau")
QUANTITIES = P_QUANTITIES + FD_QUANTITIES


def _seeds(b: GraphBuilder, mech: Mechanism, inputs: JointInputs) -> dict[int, dict[int, Poly]]:
    """D[input] = {column: ∂input/∂u_column}: columns 0…nv−1 are q (tangent), nv…2nv−1 q̇,
    in the model's (independent) coordinates.  Read off the builder's type-2 inputs, so the
    inputs of coupled mimic joints (robosym.formation.mimic) are seeded as any: sin/cos(q_a)
    → ±cos/sin(q_a), sin/cos(k·q_a) (kinds msin/mcos, value k) → ±k·cos/sin(k·q_a), q_a → 1
    (also the q_a a prismatic mimic of a revolute source reads), q̇_a → 1; a mimic's
    q_m = k·q_a + o, q̇_m = k·q̇_a are expressions of these."""
    oq, off = mech.q_offset, mech.v_offset
    nv = mech.n_coordinates
    root = inputs.root
    skip = set(root.quat) if root is not None else set()
    found: dict[tuple[str, int, float | None], int] = {}
    for code, v in b.variables.items():
        if v.type == COORDINATE and v.input_kind is not None and code not in skip:
            found[(v.input_kind, int(v.input_index or 0), v.value)] = code
    partner = {"sin": "cos", "cos": "sin", "msin": "mcos", "mcos": "msin"}
    turn = {"sin": 1.0, "cos": -1.0, "msin": 1.0, "mcos": -1.0}
    D: dict[int, dict[int, Poly]] = {}
    for (kind, index, value), code in found.items():
        if kind in partner and index >= oq:
            k = turn[kind] * (value if kind in MIMIC_KINDS and value is not None else 1.0)
            D[code] = {off + index - oq: P.var(found[(partner[kind], index, value)], k)}
        elif kind == "q" and index >= oq:
            D[code] = {off + index - oq: P.const(1.0)}
        elif kind == "qd":
            D[code] = {nv + index: P.const(1.0)}
    if root is not None:
        x, y, z, w = root.quat
        u = (x, y, z)
        for k in range(3):  # ∂u/∂ω_k = ½ (w e_k + u × e_k), ∂w/∂ω_k = −½ u_k
            col = 3 + k
            for r in range(3):
                d: Poly = {}
                if r == k:
                    P.add_term_into(d, (w,), 0.5)
                # (u × e_k)_r = ε_{r a k} u_a
                a = ({0, 1, 2} - {r, k})
                if r != k:
                    (a_,) = a
                    sign = 1.0 if (r, a_, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
                    P.add_term_into(d, (u[a_],), 0.5 * sign)
                if d:
                    D.setdefault(u[r], {})[col] = d
            D.setdefault(w, {})[col] = P.var(u[k], -0.5)
    return D


def differentiate(b: GraphBuilder, seeds: Mapping[int, Mapping[int, Poly]],
                  roots: Iterable[int], names: Mapping[int, str]) -> dict[int, dict[int, Poly]]:
    """Forward-mode derivatives of the builder's variables that ``roots`` reach:
    {code: {column: atom}} (zero derivatives absent), from the ``seeds`` of the inputs;
    ``names``: the suffix of each column in the names of the new variables."""
    deps = {c: [x for mono in e for x in mono] for c, e in b.expr.items()}
    live = reachable(deps, list(roots))
    D: dict[int, dict[int, Poly]] = {c: dict(d) for c, d in seeds.items()}
    for code in sorted(live):
        expr = b.expr.get(code)
        if expr is None:
            continue
        acc: dict[int, Poly] = {}
        for mono, k in expr.items():
            for j, f in enumerate(mono):
                df = D.get(f)
                if not df:
                    continue
                rest = mono[:j] + mono[j + 1:]
                for c, d in df.items():
                    tgt = acc.setdefault(c, {})
                    for m2, k2 in d.items():
                        P.add_term_into(tgt, tuple(sorted(rest + m2)), k * k2)
        if not acc:
            continue
        out: dict[int, Poly] = {}
        vname = b.variables[code].name
        for c, p in acc.items():
            if p:
                out[c] = p if is_atom(p) else b.node(p, f"d{vname}_{names[c]}")
        if out:
            D[code] = out
    return D


def analytic(mech: Mechanism, inputs: JointInputs) -> bool:
    """Whether ∂P/∂q, ∂P/∂q̇ are formed by the analytical recursion
    (:mod:`robosym.formation.rnea_derivatives`: a tree, fixed or floating base, without
    coupled mimic joints or closures; measured 0.66–0.95 × the printed operations of
    forward mode on fixed-base arms, benchmarks/bench_derivatives.py, and 0.70–0.76 × the
    formed ones on solo12 and ANYmal C floating) rather than by forward mode."""
    return not mech.mimics and not mech.closures


def form_derivatives(b: GraphBuilder, mech: Mechanism, inputs: JointInputs,
                     elements: list[Element], forward_dynamics: bool = False,
                     spatial: tuple[Kinematics, np.ndarray, bool] | None = None) -> None:
    """Append the elements dP_dq, dP_dqd (i, j, 0) = ∂Pᵢ/∂qⱼ, ∂Pᵢ/∂q̇ⱼ, and with
    ``forward_dynamics`` the right-hand sides of dFD_dq, dFD_dqd (−∂Pᵢ/∂qⱼ, −∂Pᵢ/∂q̇ⱼ) and
    dFD_dtau (the diagonal constants 1); structural zeros are not stored.  ``spatial``: the
    joint kinematics, −gravity and whether the inertia is symbolic, for the analytical
    recursion where :func:`analytic` (else, and for the friction, forward mode)."""
    nv = mech.n_coordinates
    P_code = {e.i: e.code for e in elements if e.quantity == "P"}
    names = {j: f"q{j + 1}" for j in range(nv)} | {nv + j: f"qd{j + 1}" for j in range(nv)}
    closure = [e for e in elements if e.quantity in ("B", "gamma")] if forward_dynamics \
        else []
    if spatial is not None and analytic(mech, inputs):
        D = _analytic(b, mech, inputs, elements, spatial, P_code, names)
    else:
        D = differentiate(b, _seeds(b, mech, inputs), [*P_code.values(),
                                                        *(e.code for e in closure)], names)
    parts = (("dP_dq", 0, "dq"), ("dP_dqd", nv, "dqd"))
    for q, off, suffix in parts:
        for i in sorted(P_code):
            d = D.get(P_code[i], {})
            for j in range(nv):
                p = d.get(off + j)
                if p:
                    name = f"dP{i + 1}_{suffix}{j + 1}"
                    b.element(elements, q, (i, j, 0), p, name, name)
    if not forward_dynamics:
        return
    for q, off, suffix in (("dFD_dq", 0, "dq"), ("dFD_dqd", nv, "dqd")):
        for i in sorted(P_code):
            d = D.get(P_code[i], {})
            for j in range(nv):
                p = d.get(off + j)
                if p:
                    name = f"dFDb{i + 1}_{suffix}{j + 1}"
                    b.element(elements, q, (i, j, 0), P.scale(p, -1.0), name, name)
    one = b.constant(1.0)
    for i in range(nv):
        elements.append(Element("dFD_dtau", i, i, 0, one))
    if closure:
        form_closure_rows(b, inputs, closure, D, nv, elements)


def _analytic(b: GraphBuilder, mech: Mechanism, inputs: JointInputs, elements: list[Element],
              spatial: tuple[Kinematics, np.ndarray, bool], P_code: Mapping[int, int],
              names: Mapping[int, str]) -> dict[int, dict[int, Poly]]:
    """{P element's code: {column: ∂P/∂u}} by the analytical recursion, with the friction's
    ∂F/∂q̇ by forward mode over the F elements (columns as :func:`differentiate`'s)."""
    from robosym.formation.rnea_derivatives import rnea_derivatives

    nv = mech.n_coordinates
    kin, grav, symbolic = spatial
    dq, dqd = rnea_derivatives(b, mech, kin, inputs, grav, symbolic)
    F_code = {e.i: e.code for e in elements if e.quantity == "F"}
    DF = differentiate(b, _seeds(b, mech, inputs), F_code.values(), names) if F_code else {}
    rows: dict[int, dict[int, Poly]] = {i: {} for i in P_code}
    for off, entries in ((0, dq), (nv, dqd)):
        for (i, j), p in entries.items():
            rows[i][off + j] = dict(p)
    for i, code in F_code.items():
        for c, d in DF.get(code, {}).items():
            P.add_into(rows[i].setdefault(c, {}), d)
    return {P_code[i]: {c: p for c, p in r.items() if p} for i, r in rows.items()}


def form_closure_rows(b: GraphBuilder, inputs: JointInputs, closure: list[Element],
                      D: Mapping[int, Mapping[int, Poly]], nv: int,
                      elements: list[Element]) -> None:
    """The closure rows of the dFD right-hand sides of a closed chain: the elements
    dFDgamma_dq (l, j, 0) = ∂(Bᵀq̈ + γ)ₗ/∂qⱼ = Σᵢ q̈ᵢ ∂Bᵢₗ/∂qⱼ + ∂γₗ/∂qⱼ (over the q̈ inputs,
    evaluated at q̈ = FD as dFD_dq's) and dFDgamma_dqd (l, j, 0) = ∂γₗ/∂q̇ⱼ (B does not
    depend on q̇); ``D``: the derivatives of :func:`differentiate` over the B and gamma
    elements ``closure``."""
    acc: dict[tuple[str, int, int], Poly] = {}
    for e in closure:
        for c, d in D.get(e.code, {}).items():
            q, j = ("dFDgamma_dq", c) if c < nv else ("dFDgamma_dqd", c - nv)
            tgt = acc.setdefault((q, e.j if e.quantity == "B" else e.i, j), {})
            if e.quantity == "B":  # the column l = e.j, times q̈ of the row i = e.i
                P.mul_into(tgt, d, P.var(inputs.qdd[e.i]))
            else:
                P.add_into(tgt, d)
    for (q, l, j), p in sorted(acc.items()):
        if p:
            name = f"{q[:8]}{l + 1}_{q[9:]}{j + 1}"
            b.element(elements, q, (l, j, 0), p, name, name)
