"""Link poses and Jacobians in the base frame, formed into the graph (quantities T and J).

Pure module.  From the joint kinematics of :func:`robosym.formation.kinematics.joint_kinematics`
(per body i with parent p: Q = ᵖRᵢ and r = origin of i in p, p's axes), for the links the
user asks for (and their ancestors):

    R₀ᵢ = R₀ₚ Qᵢ,        p₀ᵢ = p₀ₚ + R₀ₚ rᵢ          (base: R₀ = 1, p₀ = 0)

and the Jacobian of body i in Pinocchio's LOCAL_WORLD_ALIGNED convention, [v; ω] = J q̇ with
v the velocity of i's origin and ω its angular velocity, both in base axes.  Column j, for
joint j on the path from the root to i (itself included), with zⱼ = R₀ⱼ aⱼ the joint axis in
base axes (aⱼ in body j's axes; the joint's own motion leaves its axis fixed):

    revolute:   [zⱼ × (p₀ᵢ − p₀ⱼ);  zⱼ]          prismatic:  [zⱼ;  0]

and 0 for every other joint.  Elements (see :mod:`robosym.core.quantities`):
``T:<link>`` (r, c, b) = [R₀ᵦ | p₀ᵦ] and ``J:<link>`` (r, j, b), b the 0-based body index.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robosym.core import poly as P
from robosym.core.graph import Element
from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.formation.graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    matvec,
    vnode,
)
from robosym.formation.kinematics import Kinematics

MAX_LINK_NAME = 200  # model_element.quantity holds "T:" + the name (String(210))


def resolve_frames(mech: Mechanism, frames: Sequence[str | int]) -> list[int]:
    """0-based body indices of the links asked for: a body name, or its 1-based number
    (an int, or a string of digits that is no body's name); duplicates dropped, the
    mechanism's order kept.  InputError for an unknown link or a name too long to store."""
    names = [b.name for b in mech.bodies]
    chosen: set[int] = set()
    for f in frames:
        text = str(f).strip()
        if isinstance(f, str) and text in names:
            chosen.add(names.index(text))
        elif text.isdigit() and 1 <= int(text) <= mech.n:
            chosen.add(int(text) - 1)
        else:
            raise InputError(f"unknown link {text!r} for --frame; the links are: "
                             + ", ".join(f"{i + 1}:{nm}" for i, nm in enumerate(names)))
    for i in chosen:
        if len(names[i]) > MAX_LINK_NAME or not names[i]:
            raise InputError(f"link {i + 1}: its name must have 1..{MAX_LINK_NAME} "
                             "characters to be a frame")
    if len(set(names)) != len(names):
        dup = sorted({nm for nm in names if names.count(nm) > 1} & {names[i] for i in chosen})
        if dup:
            raise InputError(f"two links are named {dup[0]!r}; ask for the frame by number")
    return sorted(chosen)


def _matmul(b: GraphBuilder, A: Mat3, B: Mat3, name: str) -> Mat3:
    """A·B with entries as atoms (variables where needed)."""
    rows = []
    for r in range(3):
        row = []
        for c in range(3):
            e: Poly = {}
            for m in range(3):
                if A[r][m] and B[m][c]:
                    P.mul_into(e, A[r][m], B[m][c])
            row.append(b.node(e, f"{name}_{r + 1}{c + 1}") if e else {})
        rows.append(tuple(row))
    return tuple(rows)  # type: ignore[return-value]


def world_poses(b: GraphBuilder, mech: Mechanism, kin: Kinematics, bodies: Sequence[int]
                ) -> dict[int, tuple[Mat3, Vec3]]:
    """(R₀ᵢ, p₀ᵢ) of the bodies and all their ancestors: R₀ᵢ = R₀ₚQᵢ, p₀ᵢ = p₀ₚ + R₀ₚrᵢ."""
    need: set[int] = set()
    for i in bodies:
        while i >= 0 and i not in need:
            need.add(i)
            i = mech.bodies[i].parent
    out: dict[int, tuple[Mat3, Vec3]] = {}
    for i in sorted(need):  # parents come first
        p = mech.bodies[i].parent
        if p < 0:
            out[i] = (kin.Q[i], kin.r[i])
            continue
        Rp, pp = out[p]
        R = _matmul(b, Rp, kin.Q[i], f"R0{i + 1}")
        raw = matvec(Rp, kin.r[i], False)
        for c in range(3):
            if pp[c]:
                P.add_into(raw[c], pp[c])
        out[i] = (R, vnode(b, raw, f"p0{i + 1}"))
    return out


def form_frames(b: GraphBuilder, mech: Mechanism, kin: Kinematics, frames: Sequence[str | int],
                elements: list[Element]) -> None:
    """Elements T:<link> and J:<link> of the links ``frames`` (names or 1-based numbers)."""

    bodies = resolve_frames(mech, frames)
    if not bodies:
        return
    pose = world_poses(b, mech, kin, bodies)
    for i in bodies:
        link = mech.bodies[i].name
        R, p = pose[i]
        tq, jq = f"T:{link}", f"J:{link}"
        for r in range(3):
            for c in range(4):
                e = R[r][c] if c < 3 else p[r]
                if e:
                    b.element(elements, tq, (r, c, i), e, f"T{i + 1}_{r + 1}{c + 1}",
                             f"T{i + 1}_{r + 1}{c + 1}")
        j = i
        while j >= 0:
            Rj, pj = pose[j]
            a = np.asarray(kin.axis[j], dtype=float)
            z = [P.total(P.scale(Rj[r][m], float(a[m])) for m in range(3)
                         if a[m] != 0.0 and Rj[r][m]) for r in range(3)]
            z = list(vnode(b, z, f"z{j + 1}"))
            col: list[Poly] = [{} for _ in range(6)]
            if kin.kind[j] == "revolute":
                d = [P.sub(p[r], pj[r]) if j != i else {} for r in range(3)]
                d = list(vnode(b, d, f"d{i + 1}_{j + 1}"))
                lin: list[Poly] = [{}, {}, {}]
                cross_into(lin, z, d)
                col[:3] = lin
                col[3:] = z
            else:
                col[:3] = z
            for r in range(6):
                if col[r]:
                    name = f"J{i + 1}_{r + 1}_{j + 1}"
                    b.element(elements, jq, (r, j, i), col[r], name, name)
            j = mech.bodies[j].parent
