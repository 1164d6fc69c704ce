"""Joint friction and rotor inertia (armature): the quantity F and the armature's share of H.

Pure module; small hooks in :func:`robosym.formation.newton_euler.form_graph`.  Per joint i
(numbered from 1 in names), with the data of :class:`~robosym.core.mechanism.Body`
(``joint_terms``):

    Fᵢ = Fvᵢ·q̇ᵢ + Fcᵢ·sign(q̇ᵢ) + Foᵢ          (viscous, Coulomb, offset)
    Hᵢᵢ += Iaᵢ                               (armature, rotor inertia seen at the joint)

so that P = H q̈ + q̇ᵀCq̇ + hG + F + Bσ, with H including the armature (as Pinocchio's crba
and rnea do with ``model.armature``) and F a quantity of its own (forward dynamics subtracts
it: q̈ = H⁻¹(τ − q̇ᵀCq̇ − hG − F)).

sign(q̇ᵢ) is not a polynomial: it is a type-2 input of the graph (input kind ``"sgn"``,
named ``sgn{i}``), like sin qᵢ and cos qᵢ, computed by :mod:`robosym.evaluation.evaluate` and by
each printer's prologue.  **sign(0) = 0** (NumPy's and C's ``(x > 0) - (x < 0)``): a joint at rest
has no Coulomb torque in this model (the static friction of a joint at rest is not modelled).
It is created only for joints whose Fc is not structurally zero.

Numeric data are polynomials over the mechanism's parameters (``GraphBuilder.lin``); with
``symbolic`` (identification) they are the type-1 parameters ``Ia{i}``, ``Fv{i}``, ``Fc{i}``,
``Fo{i}`` of every joint with their nominal values, kept even when 0 (the model is linear in
them, and the regressor Y has their columns).
"""

from __future__ import annotations

from robosym.core import poly as P
from robosym.core.graph import Element
from robosym.core.mechanism import Mechanism
from robosym.formation.graph_builder import GraphBuilder, Poly
from robosym.formation.kinematics import JointInputs
from robosym.formation.mimic import jacobian

JOINT_PARAMETERS: tuple[str, ...] = ("Ia", "Fv", "Fc", "Fo")

JointTerms = tuple[Poly, Poly, Poly, Poly]  # (Ia, Fv, Fc, Fo) of one joint as atoms


def joint_terms(b: GraphBuilder, mech: Mechanism, symbolic: bool) -> list[JointTerms]:
    """(Ia, Fv, Fc, Fo) of every joint: numeric (over the mechanism's parameters) or the
    type-1 parameters Ia{i}, Fv{i}, Fc{i}, Fo{i} (``symbolic``)."""
    params = mech.parameters
    out: list[JointTerms] = []
    for i, body in enumerate(mech.bodies):
        if symbolic:
            polys = [P.var(b.parameter(f"{name}{i + 1}", x.value(params), keep=True))
                     for name, x in zip(JOINT_PARAMETERS, body.joint_terms, strict=True)]
        else:
            polys = [b.lin(x, params) for x in body.joint_terms]
        out.append((polys[0], polys[1], polys[2], polys[3]))
    return out


def form_F(b: GraphBuilder, mech: Mechanism, inputs: JointInputs, terms: list[JointTerms],
           elements: list[Element], offset: int = 0) -> dict[int, int]:
    """The elements Fᵢ = Fvᵢ q̇ᵢ + Fcᵢ sign(q̇ᵢ) + Foᵢ over the bodies' joints (structural
    zeros not stored); the sign inputs sgn{a} are created for the coordinates that need
    them.  A mimic joint m (q̇ₘ = k q̇ₐ, :mod:`robosym.formation.mimic`) has sign(q̇ₘ) = sign(k)·sgnₐ;
    :func:`~robosym.formation.mimic.couple_elements` then makes F' = JᵀF.  Joint i is coordinate
    ``offset`` + i (6 + i with a floating base); the returned codes are keyed by coordinate."""
    codes: dict[int, int] = {}
    sgn: dict[int, int] = {}
    J = jacobian(mech)
    for i, (_, fv, fc, fo) in enumerate(terms):
        p: Poly = {}
        if fv:
            P.mul_into(p, fv, P.var(inputs.qd[i]))
        if fc:
            (a, k), = J[i] or [(0, 0.0)]
            if k != 0.0:
                if a not in sgn:
                    sgn[a] = b.input("sgn", offset + a, f"sgn{offset + a + 1}")
                P.mul_into(p, fc, P.var(sgn[a]), 1.0 if k > 0 else -1.0)
        if fo:
            P.add_into(p, fo)
        if p:
            codes[offset + i] = b.element(elements, "F", (offset + i, 0, 0), p, f"F{i + 1}")
    return codes


def p_terms(inputs: JointInputs, terms: list[JointTerms], F_code: dict[int, int],
            recursive: bool) -> list[Poly]:
    """What each Pᵢ gains: + Fᵢ, and + Iaᵢ q̈ᵢ when P is recursive (the formula form reads
    H, which holds the armature already)."""
    out: list[Poly] = []
    for i, (ia, _, _, _) in enumerate(terms):
        p: Poly = {}
        if i in F_code:
            P.add_term_into(p, (F_code[i],), 1.0)
        if recursive and ia:
            P.mul_into(p, ia, P.var(inputs.qdd[i]))
        out.append(p)
    return out
