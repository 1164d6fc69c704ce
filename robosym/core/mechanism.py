"""Description of a robotic mechanism, independent of any method that forms its equations.

Pure module: no database, no file formats.  The loaders in :mod:`robosym.loaders` turn DH,
modified DH, general-frame (YAML/JSON) and URDF documents into one :class:`Mechanism`; the
Newton–Euler formation reads only this.

Conventions (see docs/DESIGN.md section 4):

* Bodies are numbered 1..n in everything a person reads; ``Mechanism.bodies[i-1]`` is moved
  by joint ``i``.  Every body has exactly one joint (fixed joints are merged on input), and a
  body's parent comes before it (``parent`` is a 0-based index into ``bodies``, or -1 for the
  fixed base).
* The frame of body ``i`` is the joint frame *after* the joint motion: the pose of body ``i``
  relative to its parent's frame is ``T(origin) · J(q_i)``, where ``J`` is a rotation by
  ``q_i`` about ``axis`` (revolute) or a translation by ``q_i`` along ``axis`` (prismatic),
  exactly as URDF composes ``<origin>`` and ``<axis>``.
* Rotations are numeric (3×3 NumPy arrays, snapped so that entries within 1e-12 of 0 and ±1
  are exact).  Lengths, masses, centres of mass and inertias are :class:`Lin` values: a
  constant plus a linear combination of named parameters, so any of them can be kept symbolic
  (type-1 variables of the calculating graph).
* Inertial data are given in the body frame: ``mass``, ``com`` (centre of mass) and
  ``inertia`` (tensor about the centre of mass, axes of the body frame).  SI units.
* Gravity is a numeric vector in the base frame, default (0, 0, -9.81).
* Floating base (``floating``, :mod:`robosym.formation.floating`): the base is a free body, the
  root link with inertial data ``base`` (the links fixed to it merged), moved by a free-flyer
  joint in Pinocchio's convention: q = (base position 3, base orientation quaternion x, y, z,
  w, joints), v = (base twist in the base frame: linear 3, angular 3, joint rates).  Gravity
  is then a vector in the world frame.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from robosym.core.numeric import ZERO_TOL

JointKind = Literal["revolute", "prismatic"]
CutKind = Literal["revolute", "prismatic", "spherical", "rigid"]

SNAP_TOLERANCE = ZERO_TOL  # the package's one tolerance (robosym.core.numeric)


def snap(x: float) -> float:
    """Return ``x`` with values within 1e-12 of 0, 1 or -1 made exact (cos(pi/2) -> 0)."""
    for target in (0.0, 1.0, -1.0):
        if abs(x - target) <= SNAP_TOLERANCE:
            return target
    return float(x)


def snap_array(a: np.ndarray) -> np.ndarray:
    """Element-wise :func:`snap` of a float array (returns a new array)."""
    out = np.array(a, dtype=float)
    flat = out.reshape(-1)
    for i, v in enumerate(flat):
        flat[i] = snap(v)
    return out


@dataclass(frozen=True)
class Lin:
    """A scalar that is a constant plus a linear combination of named parameters.

    ``Lin(0.4318)`` is a number; ``Lin(0.0, (("a2", 1.0),))`` is the parameter ``a2``;
    ``Lin(0.1, (("d3", -0.5),))`` is ``0.1 - 0.5*d3``.  Terms are sorted by name and never
    have a zero coefficient, so equal values compare equal.
    """

    const: float = 0.0
    terms: tuple[tuple[str, float], ...] = ()

    @staticmethod
    def of(x: float | str | Lin) -> Lin:
        if isinstance(x, Lin):
            return x
        if isinstance(x, str):
            return Lin(0.0, ((x, 1.0),))
        return Lin(snap(float(x)))

    @staticmethod
    def combine(pairs: Sequence[tuple[float, Lin]]) -> Lin:
        """Σ c·x over ``(c, x)`` pairs, with exact zero terms dropped."""
        const = 0.0
        acc: dict[str, float] = {}
        for c, x in pairs:
            const += c * x.const
            for name, k in x.terms:
                acc[name] = acc.get(name, 0.0) + c * k
        terms = tuple(sorted((n, snap(k)) for n, k in acc.items() if snap(k) != 0.0))
        return Lin(snap(const), terms)

    def __add__(self, other: Lin) -> Lin:
        return Lin.combine([(1.0, self), (1.0, other)])

    def scale(self, c: float) -> Lin:
        return Lin.combine([(c, self)])

    @property
    def is_zero(self) -> bool:
        return self.const == 0.0 and not self.terms

    @property
    def is_numeric(self) -> bool:
        return not self.terms

    def value(self, params: Mapping[str, float]) -> float:
        """Numeric value with ``params`` (name -> value) substituted."""
        return self.const + sum(k * params[n] for n, k in self.terms)


def lin_vector(values: Sequence[float | str | Lin]) -> tuple[Lin, Lin, Lin]:
    a, b, c = (Lin.of(v) for v in values)
    return (a, b, c)


def lin_matvec(R: np.ndarray, v: Sequence[Lin]) -> tuple[Lin, Lin, Lin]:
    """R·v for a numeric 3×3 R and a vector of Lin."""
    return tuple(Lin.combine([(float(R[i, j]), v[j]) for j in range(3)]) for i in range(3))  # type: ignore[return-value]


def lin_rotate_tensor(R: np.ndarray, I: Sequence[Sequence[Lin]]) -> tuple[tuple[Lin, ...], ...]:
    """R·I·Rᵀ for a numeric rotation R and a 3×3 tensor of Lin."""
    return tuple(
        tuple(
            Lin.combine([(float(R[i, a] * R[j, b]), I[a][b]) for a in range(3) for b in range(3)])
            for j in range(3)
        )
        for i in range(3)
    )


@dataclass(frozen=True)
class Body:
    """One body of the mechanism and the joint that moves it relative to its parent.

    ``origin_rotation`` (3×3) and ``origin_translation`` (3 Lin) place the joint frame in the
    parent's frame at q = 0; ``axis`` is the unit joint axis in the body (joint) frame.
    """

    name: str
    joint_name: str
    joint_kind: JointKind
    parent: int
    origin_rotation: np.ndarray
    origin_translation: tuple[Lin, Lin, Lin]
    axis: np.ndarray
    mass: Lin
    com: tuple[Lin, Lin, Lin]
    inertia: tuple[tuple[Lin, Lin, Lin], tuple[Lin, Lin, Lin], tuple[Lin, Lin, Lin]]
    # Joint friction and rotor inertia (docs/DESIGN.md §4, robosym.formation.friction): the joint
    # torque gains F = Fv·q̇ + Fc·sign(q̇) + Fo, and Ia is added to H[i,i].
    viscous: Lin = Lin()
    coulomb: Lin = Lin()
    friction_offset: Lin = Lin()
    armature: Lin = Lin()

    @property
    def joint_terms(self) -> tuple[Lin, Lin, Lin, Lin]:
        """(Ia, Fv, Fc, Fo): armature, viscous, Coulomb and offset friction of the joint."""
        return (self.armature, self.viscous, self.coulomb, self.friction_offset)


@dataclass(frozen=True)
class Base:
    """The inertial data of the root link (with the links fixed to it merged), in its frame:
    used when the base floats (:mod:`robosym.formation.floating`), ignored for a fixed base."""

    name: str
    mass: Lin = Lin()
    com: tuple[Lin, Lin, Lin] = (Lin(), Lin(), Lin())
    inertia: tuple[tuple[Lin, Lin, Lin], tuple[Lin, Lin, Lin], tuple[Lin, Lin, Lin]] = (
        (Lin(), Lin(), Lin()), (Lin(), Lin(), Lin()), (Lin(), Lin(), Lin()))
    # The frame the floating base moves in, placed in the world (numeric R, p): a URDF
    # floating joint's <origin>, as Pinocchio's free-flyer joint placement.  q's base pose
    # is in that frame; the frames, com, Jcom and Ag are given in the world.  None: the world.
    placement: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True)
class Frame:
    """A link that is no body of its own (fixed links, merged on input, and the root link):
    rigidly attached to body ``body`` (0-based, -1 = the base), placed in that body's frame by
    ``rotation`` (numeric 3×3) and ``translation`` (3 Lin).  ``Mechanism.frames`` keeps them by
    link name, so their poses and Jacobians (``--frame``) can be formed although the link is
    merged into its body."""

    body: int
    rotation: np.ndarray
    translation: tuple[Lin, Lin, Lin]


FREE_FLYER_NAMES = ("base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz")


@dataclass(frozen=True)
class Closure:
    """A cut joint closing a loop: the frames ``frame_a`` on body ``body_a`` and ``frame_b``
    on body ``body_b`` (0-based indices, -1 = base; rotation numeric, translation Lin, both in
    that body's frame) coincide when the loop is closed, up to the motion the cut joint
    allows: rotation about the common z axis (revolute), translation along it (prismatic),
    any rotation (spherical) or none (rigid).

    The constrained directions, in the order of the columns of B, are those of
    :func:`constrained_directions`, expressed in ``frame_a``.
    """

    name: str
    kind: CutKind
    body_a: int
    rotation_a: np.ndarray
    translation_a: tuple[Lin, Lin, Lin]
    body_b: int
    rotation_b: np.ndarray
    translation_b: tuple[Lin, Lin, Lin]


def constrained_directions(kind: CutKind) -> tuple[str, ...]:
    """The relative-motion directions a cut joint forbids, as B's columns are ordered:
    'vx','vy','vz' (translation along the axes of frame_a) and 'wx','wy','wz' (rotation)."""
    return {
        "revolute": ("vx", "vy", "vz", "wx", "wy"),
        "prismatic": ("vx", "vy", "wx", "wy", "wz"),
        "spherical": ("vx", "vy", "vz"),
        "rigid": ("vx", "vy", "vz", "wx", "wy", "wz"),
    }[kind]


@dataclass(frozen=True)
class Mimic:
    """Joint ``joint`` (0-based body index) follows joint ``source``:
    q_joint = multiplier·q_source + offset (URDF ``<mimic>``, chains already resolved, so the
    source is never itself a mimic joint)."""

    joint: int
    source: int
    multiplier: float
    offset: float


@dataclass
class Mechanism:
    """A serial chain, tree or closed chain ready for formation.

    ``parameters`` maps every symbolic parameter name used in any :class:`Lin` to its nominal
    value.  ``source_format`` is 'yaml', 'json', 'urdf' or 'mjcf'; ``source_text`` the
    document as read.  ``mimics``: the joints that follow another (see
    :mod:`robosym.formation.mimic`); the model is then in the independent coordinates, the
    joints that are no mimic in body order.
    """

    name: str
    bodies: list[Body]
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    parameters: dict[str, float] = field(default_factory=dict)
    closures: list[Closure] = field(default_factory=list)
    source_format: str = "yaml"
    source_text: str = ""
    warnings: list[str] = field(default_factory=list)
    mimics: list[Mimic] = field(default_factory=list)
    floating: bool = False
    base: Base | None = None
    # links without a body of their own (fixed links, the root link): link name -> Frame
    frames: dict[str, Frame] = field(default_factory=dict)

    @property
    def v_offset(self) -> int:
        """Position of the first joint rate in v (6 with a floating base, else 0)."""
        return 6 if self.floating else 0

    @property
    def q_offset(self) -> int:
        """Position of the first joint coordinate in q (7 with a floating base, else 0)."""
        return 7 if self.floating else 0

    @property
    def nq(self) -> int:
        """Length of the configuration q (n_coordinates, + 1 for the base quaternion)."""
        return self.n_coordinates + (1 if self.floating else 0)

    @property
    def n(self) -> int:
        """Number of joints (bodies); the generalized coordinates when no joint is a mimic."""
        return len(self.bodies)

    @property
    def coordinates(self) -> list[int]:
        """0-based body indices of the independent joints (not mimic), in body order: the
        generalized coordinates of the model (Pinocchio's order with ``mimic=True``)."""
        mimic = {m.joint for m in self.mimics}
        return [i for i in range(self.n) if i not in mimic]

    @property
    def n_coordinates(self) -> int:
        """Number of generalized velocities of the model (joints less mimic joints, plus the
        six of a floating base): the size of H."""
        return self.v_offset + self.n - len(self.mimics)

    @property
    def coordinate_names(self) -> list[str]:
        base = list(FREE_FLYER_NAMES) if self.floating else []
        return base + [self.bodies[i].joint_name for i in self.coordinates]

    @property
    def coordinate_kinds(self) -> list[str]:
        base = ["floating"] * 6 if self.floating else []
        return base + [self.bodies[i].joint_kind for i in self.coordinates]

    @property
    def joint_names(self) -> list[str]:
        return [b.joint_name for b in self.bodies]

    @property
    def n_constraints(self) -> int:
        """Number of columns of B (constrained directions over all closures)."""
        return sum(len(constrained_directions(c.kind)) for c in self.closures)

    def friction_joints(self) -> int:
        """The number of joints whose friction (viscous, Coulomb or offset) is not
        structurally zero: the friction the file gives."""
        return sum(1 for b in self.bodies
                   if not (b.viscous.is_zero and b.coulomb.is_zero and b.friction_offset.is_zero))

    def without_friction(self) -> Mechanism:
        """A copy without joint friction (``form --no-friction``): every joint's Fv, Fc and
        Fo are 0, so P is the textbook rigid-body model.  The armature Ia (rotor inertia,
        part of H) is no friction and stays."""
        bodies = [replace(b, viscous=Lin(), coulomb=Lin(), friction_offset=Lin())
                  for b in self.bodies]
        return replace(self, bodies=bodies)

    def numeric(self) -> Mechanism:
        """A copy with every parameter replaced by its nominal value (``form --numeric``)."""
        p = self.parameters

        def num(x: Lin) -> Lin:
            return Lin(snap(x.value(p)))

        def vec(v: Sequence[Lin]) -> tuple[Lin, Lin, Lin]:
            return (num(v[0]), num(v[1]), num(v[2]))

        bodies = [
            replace(
                b,
                origin_translation=vec(b.origin_translation),
                mass=num(b.mass),
                com=vec(b.com),
                inertia=(vec(b.inertia[0]), vec(b.inertia[1]), vec(b.inertia[2])),
                viscous=num(b.viscous),
                coulomb=num(b.coulomb),
                friction_offset=num(b.friction_offset),
                armature=num(b.armature),
            )
            for b in self.bodies
        ]
        closures = [
            Closure(
                c.name, c.kind, c.body_a, c.rotation_a, vec(c.translation_a),
                c.body_b, c.rotation_b, vec(c.translation_b),
            )
            for c in self.closures
        ]
        base = None if self.base is None else Base(
            self.base.name, num(self.base.mass), vec(self.base.com),
            (vec(self.base.inertia[0]), vec(self.base.inertia[1]), vec(self.base.inertia[2])),
            self.base.placement)
        return Mechanism(
            self.name, bodies, self.gravity.copy(), {}, closures,
            self.source_format, self.source_text, list(self.warnings), list(self.mimics),
            self.floating, base,
            {k: Frame(f.body, f.rotation, vec(f.translation)) for k, f in self.frames.items()},
        )

    def children(self, i: int) -> list[int]:
        """0-based indices of the bodies whose parent is body ``i`` (-1: the base)."""
        return [k for k, b in enumerate(self.bodies) if b.parent == i]

    def closure_paths(self, cl: Closure) -> tuple[int, list[int], list[int]]:
        """(closest common ancestor of the cut's two bodies or -1, body a's path below it,
        body b's path below it), root first."""
        anc_a = self.ancestors(cl.body_a) if cl.body_a >= 0 else []
        anc_b = self.ancestors(cl.body_b) if cl.body_b >= 0 else []
        L = 0
        while min(len(anc_a), len(anc_b)) > L and anc_a[L] == anc_b[L]:
            L += 1
        return (anc_a[L - 1] if L else -1), anc_a[L:], anc_b[L:]

    def ancestors(self, i: int) -> list[int]:
        """0-based indices of body ``i`` and every body between it and the base, root first."""
        chain = []
        while i >= 0:
            chain.append(i)
            i = self.bodies[i].parent
        return chain[::-1]
