"""The identification model: the standard parameter vector π and the regressor Y, P = Y π.

Pure module; one hook in :func:`robosym.formation.newton_euler.form_graph` (``identification``).

The standard parameters, 14 per joint j (numbered from 1), in this order (Khalil's
notation; the inertia tensor about the **link frame origin**, h = m·c the first moments):

    XXj XYj XZj YYj YZj ZZj  MXj MYj MZj Mj  Iaj Fvj Fcj Foj

so π = (π₁, …, πₙ), πⱼ the 14 of joint j, p = 14 n.  A floating base
(:mod:`robosym.formation.floating`) puts its root link's ten first (XX0 … M0; no joint terms):
p = 10 + 14 n, and Y's elements carry p in ``k`` (a fixed base's carry 0: Y is n × 14n).
:func:`parameter_names` lists them.
With them type-1 parameters, P = H q̈ + q̇ᵀCq̇ + hG + F is linear in π (the kinematics do not
depend on π), and Y(q, q̇, q̈) = ∂P/∂π (n × p) exactly.

How Y is formed (docs/DESIGN.md §6): by forward-mode differentiation of the calculating graph
that forms P, with respect to each parameter variable.  Variables are visited in creation
order (which is topological); for a variable x = Σ k·Πf, ∂x/∂π = Σ k·Σⱼ (Π_{l≠j} f_l)·∂fⱼ/∂π
over the factors that depend on π, each derivative an atom (a variable of the builder,
hash-consed).  Applied to the recursive Newton–Euler P this is the per-link Newton–Euler
regressor: the derivative of link k's wrench is the body's 6 × 10 linear map of (ω, ω̇, v̇),
and of a parent's wrench the child's rotated and carried over, so no second formation is
needed and one mechanism of the graph serves both.  Y's elements are computed variables of
the same graph, reduced, evaluated and printed like the others.

Closed chains are refused (P holds Bσ with unknown reactions σ); so are coupled mimic joints
(form with ``--mimic independent``).
"""

from __future__ import annotations

from robosym.core.graph import PARAMETER, Element
from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.formation.derivatives import differentiate
from robosym.formation.graph_builder import GraphBuilder

INERTIAL_PARAMETERS: tuple[str, ...] = ("XX", "XY", "XZ", "YY", "YZ", "ZZ",
                                         "MX", "MY", "MZ", "M")
JOINT_PARAMETERS: tuple[str, ...] = ("Ia", "Fv", "Fc", "Fo")
PER_JOINT = len(INERTIAL_PARAMETERS) + len(JOINT_PARAMETERS)  # 14


def parameter_names(n: int, floating: bool = False) -> list[str]:
    """π's names in order: XX1 … M1 Ia1 Fv1 Fc1 Fo1, XX2, … (n joints); a floating base
    first: its root link's ten XX0 … M0 (it has no joint: no Ia0 … Fo0)."""
    base = [f"{k}0" for k in INERTIAL_PARAMETERS] if floating else []
    return base + [f"{k}{j + 1}" for j in range(n)
                   for k in INERTIAL_PARAMETERS + JOINT_PARAMETERS]


def check_identifiable(mech: Mechanism) -> None:
    """Refuse what the identification model is not formed for: closures, coupled mimics."""
    if mech.closures:
        raise InputError("--identification is not formed for a closed chain: its torques hold "
                         "the closure reactions sigma, unknown in an experiment (identify the "
                         "tree without the closure, or the chain's actuated equivalent)")
    if mech.mimics:
        raise InputError("--identification is not formed with coupled mimic joints yet; use "
                         "--mimic independent")


def form_Y(b: GraphBuilder, mech: Mechanism, elements: list[Element]) -> None:
    """Append the elements Y[i, c] = ∂Pᵢ/∂π_c (structural zeros not stored)."""
    by_name = {v.name: c for c, v in b.variables.items() if v.type == PARAMETER}
    names = parameter_names(mech.n, mech.floating)
    width = len(names) if mech.floating else 0  # Y's k: its width, 10 + 14 n when floating
    missing = [x for x in names if x not in by_name]
    if missing:
        raise RuntimeError(f"identification parameters not formed: {missing[:3]}")
    col = {by_name[x]: c for c, x in enumerate(names)}
    # Derivatives D[x] = {column: atom}, for every variable P depends on through π
    # (robosym.formation.derivatives: the one forward-mode differentiation of the graph).
    P_codes = [e.code for e in elements if e.quantity == "P"]
    D = differentiate(b, {code: {c: {(): 1.0}} for code, c in col.items()}, P_codes,
                      dict(enumerate(names)))
    for e in [e for e in elements if e.quantity == "P"]:
        for c, p in sorted(D.get(e.code, {}).items()):
            label = f"Y{e.i + 1}_{c + 1}"
            b.element(elements, "Y", (e.i, c, width), p, label)
