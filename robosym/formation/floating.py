"""Floating base: the root link moved by Pinocchio's free-flyer joint (``form --floating``).

Pure module.  Layout of the state, as ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``:

* q (nq = 7 + n): the base position in the world (3, not read by H, C, G, P), the base
  orientation as a unit quaternion in Pinocchio's order (x, y, z, w), then the joints;
* v (nv = 6 + n): the base twist in the base frame, linear velocity of the base origin then
  angular velocity (as ``pin.JointModelFreeFlyer``), then the joint rates; q̈ likewise;
* H is (6+n)×(6+n), C (6+n)³ with Σⱼₖ Cᵢⱼₖ vⱼvₖ the velocity-product forces, G and P have
  6+n entries, the first six being the wrench on the base (force, then torque about the base
  origin, base axes).

The graph stays polynomial in its inputs: the quaternion components are type-2 inputs of kind
"q" (q[3..6]), and the rotation matrix world←base is the polynomial
R(x, y, z, w) of Eigen's ``Quaternion::toRotationMatrix`` (1 − 2(y² + z²), 2(xy − zw), …),
which Pinocchio uses; gravity enters in base axes as Rᵀ·(−g).  The joint inputs keep their
kinds with the indices of their positions in q and v (a joint's S, C read q[7 + a], its
q̇ v[6 + a]), so printers and evaluators read the free-flyer arrays unchanged.

Root stage of formation (:mod:`robosym.formation.newton_euler`,
:mod:`robosym.formation.rnea_form`): the base has ω₀ = (v₃, v₄, v₅), ω̇₀ = (v̇₃, v̇₄, v̇₅) and the
classical acceleration of its origin v̇₀ = (v̇₀, v̇₁, v̇₂) + ω₀ × (v₀, v₁, v₂) + Rᵀ(−g); its wrench
(the root link's own Newton–Euler wrench plus its children's) is τ₀…τ₅.  The base velocity keys of
the basis are 0…5 and joint j's are 6 + j.

Not formed for a floating base yet (refused with one line): closed chains (B).  The Coriolis
matrix Cm (:mod:`robosym.formation.coriolis_form`) takes the base as the root body of its
recursion, with the six columns of S = 1₆; the frames and the centroidal quantities
(:mod:`robosym.formation.frame_kinematics`, :mod:`robosym.formation.centroidal`) start from the
base's world pose (:func:`~robosym.formation.frame_kinematics.root_pose`, placed by
``Base.placement`` when a URDF floating joint has an origin).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from robosym.core import poly as P
from robosym.core.mechanism import Base, Mechanism
from robosym.errors import InputError
from robosym.formation.graph_builder import GraphBuilder, Poly, Vec3

QUATERNION = ("x", "y", "z", "w")  # q[3..6], Pinocchio's (Eigen's coefficient) order


@dataclass
class RootInputs:
    """Codes of the free-flyer inputs: the quaternion (x, y, z, w), v[0..5], v̇[0..5]."""

    quat: tuple[int, int, int, int]
    qd: list[int]
    qdd: list[int]
    pos: list[int] = dataclasses.field(default_factory=list)  # q[0..2], on first use


def base_position(b: GraphBuilder, root: RootInputs) -> list[int]:
    """The inputs q[0..2] of the base position, created on first use (only the frames and
    the centre of mass read them)."""
    if not root.pos:
        root.pos = [b.input("q", k, f"base_{c}") for k, c in enumerate("xyz")]
    return root.pos


def floating(mech: Mechanism) -> Mechanism:
    """The mechanism with a floating base: its root link (``mech.base``, massless when it
    has no data), with the inertia checks of a moving body."""
    from robosym.loaders.common import check_inertia

    if mech.closures:
        raise InputError("a floating base is not formed for closed chains yet")
    if mech.floating:
        return mech
    base = mech.base or Base("base")
    warnings = list(mech.warnings)
    nominal = np.array([[x.value(mech.parameters) for x in row] for row in base.inertia])
    warnings.extend(check_inertia(nominal, f"base link {base.name!r} inertia"))
    return dataclasses.replace(mech, floating=True, base=base, warnings=warnings)


def root_inputs(b: GraphBuilder) -> RootInputs:
    """The quaternion inputs q[3..6] and the base twist inputs v[0..5], v̇[0..5]."""
    quat = tuple(b.input("q", 3 + k, f"quat_{c}") for k, c in enumerate(QUATERNION))
    qd = [b.input("qd", k, f"qd{k + 1}") for k in range(6)]
    qdd = [b.input("qdd", k, f"qdd{k + 1}") for k in range(6)]
    return RootInputs(quat, qd, qdd)  # type: ignore[arg-type]


def rotation_polys(quat: tuple[int, int, int, int]) -> list[list[Poly]]:
    """R = world←base as polynomials of the quaternion codes (Eigen's formula)."""
    x, y, z, w = quat

    def p(*terms: tuple[float, tuple[int, ...]]) -> Poly:
        out: Poly = {}
        for c, mono in terms:
            P.add_term_into(out, tuple(sorted(mono)), c)
        return out

    return [
        [p((1.0, ()), (-2.0, (y, y)), (-2.0, (z, z))), p((2.0, (x, y)), (-2.0, (z, w))),
         p((2.0, (x, z)), (2.0, (y, w)))],
        [p((2.0, (x, y)), (2.0, (z, w))), p((1.0, ()), (-2.0, (x, x)), (-2.0, (z, z))),
         p((2.0, (y, z)), (-2.0, (x, w)))],
        [p((2.0, (x, z)), (-2.0, (y, w))), p((2.0, (y, z)), (2.0, (x, w))),
         p((1.0, ()), (-2.0, (x, x)), (-2.0, (y, y)))],
    ]


def gravity_in_base(b: GraphBuilder, root: RootInputs, grav: np.ndarray) -> Vec3:
    """Rᵀ·grav (``grav`` = −gravity, world axes) as atoms: the gravity term of v̇₀."""
    R = rotation_polys(root.quat)
    out: list[Poly] = []
    for i in range(3):
        acc: Poly = {}
        for j in range(3):
            if grav[j] != 0.0:
                P.add_into(acc, R[j][i], float(grav[j]))
        out.append(b.node(acc, f"gb{'xyz'[i]}") if acc else {})
    return (out[0], out[1], out[2])


def unit(k: int) -> np.ndarray:
    e = np.zeros(3)
    e[k] = 1.0
    return e
