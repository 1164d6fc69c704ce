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

import difflib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robosym.core import poly as P
from robosym.core.graph import Element
from robosym.core.mechanism import Frame, Lin, Mechanism
from robosym.core.quantities import frame_names
from robosym.errors import InputError
from robosym.formation.floating import RootInputs, base_position, rotation_polys
from robosym.formation.graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    cvec,
    matvec,
    vadd_into,
    vnode,
)
from robosym.formation.joint_rotation import Rotation, const_matrix
from robosym.formation.kinematics import Kinematics

MAX_LINK_NAME = 200  # model_element.quantity holds "T:" + the name (String(210))


@dataclass(frozen=True)
class FrameRef:
    """A frame asked for: the link ``name``, the body it is fixed to (0-based, -1 = the
    base), its placement in that body (``placement`` None: the body's own frame) and the
    number its elements carry in ``k``: the body index for a body's own link, −1 − (its
    position in ``mech.frames``) for a link merged into another (or the root link)."""

    name: str
    body: int
    placement: tuple[np.ndarray, tuple[float, float, float]] | None
    carry: int


def _extra_frames(mech: Mechanism) -> dict[str, Frame]:
    """The links without a body of their own: ``mech.frames``, and the root link (base)."""
    out = dict(mech.frames)
    if mech.base is not None and mech.base.name and mech.base.name not in out:
        out[mech.base.name] = Frame(-1, np.eye(3), (Lin(), Lin(), Lin()))
    return out


def resolve_frames(mech: Mechanism, frames: Sequence[str | int]) -> list[FrameRef]:
    """The frames of the links asked for: a body name, a link fixed to a body (merged on
    input, :class:`~robosym.core.mechanism.Frame`), or a body's 1-based number (an int, or
    a string of digits that is no link's name); duplicates dropped, bodies first in the
    mechanism's order, then the other links in file order.  InputError for an unknown link
    (the nearest names given), a name too long to store, or a link fixed to a fixed base
    (its pose is constant and its Jacobian zero)."""
    names = [b.name for b in mech.bodies]
    extra = _extra_frames(mech)
    extra_names = [nm for nm in extra if nm not in names]
    chosen: set[int] = set()
    chosen_extra: set[str] = set()
    for f in frames:
        text = str(f).strip()
        if isinstance(f, str) and text in names:
            chosen.add(names.index(text))
        elif isinstance(f, str) and text in extra:
            chosen_extra.add(text)
        elif text.isdigit() and 1 <= int(text) <= mech.n:
            chosen.add(int(text) - 1)
        else:
            near = difflib.get_close_matches(text, names + extra_names, n=5, cutoff=0.4)
            hint = ("the nearest link names: " + ", ".join(near) if near else
                    "the links are: " + ", ".join(f"{i + 1}:{nm}" for i, nm in
                                                  enumerate(names[:20])))
            raise InputError(f"unknown link {text!r} for --frame; {hint}")
    for nm in [names[i] for i in chosen] + sorted(chosen_extra):
        if len(nm) > MAX_LINK_NAME or not nm:
            raise InputError(f"link {nm[:40]!r}: its name must have 1..{MAX_LINK_NAME} "
                             "characters to be a frame")
    if len(set(names)) != len(names):
        dup = sorted({nm for nm in names if names.count(nm) > 1} & {names[i] for i in chosen})
        if dup:
            raise InputError(f"two links are named {dup[0]!r}; ask for the frame by number")
    out = [FrameRef(names[i], i, None, i) for i in sorted(chosen)]
    order = list(extra)
    for nm in sorted(chosen_extra, key=order.index):
        fr = extra[nm]
        if fr.body < 0 and not mech.floating:
            raise InputError(f"link {nm!r} is fixed to the fixed base: its pose is constant "
                             "and its Jacobian zero (form with --floating to move the base)")
        tx, ty, tz = (x.value(mech.parameters) for x in fr.translation)
        out.append(FrameRef(nm, fr.body, (np.asarray(fr.rotation, dtype=float), (tx, ty, tz)),
                            -1 - order.index(nm)))
    return out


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


def root_pose(b: GraphBuilder, mech: Mechanism, root: RootInputs | None
              ) -> tuple[Mat3, Vec3] | None:
    """The pose of a floating base in the world, (R(quaternion), q[0..2]) as atoms (the
    rotation's entries variables of the quaternion, Eigen's formula), placed by the base's
    ``placement`` (a URDF floating joint's <origin>: (A R, A q[0..2] + t)); None for a fixed
    base."""
    if root is None:
        return None
    R = rotation_polys(root.quat)
    pos = base_position(b, root)
    p: Vec3 = (P.var(pos[0]), P.var(pos[1]), P.var(pos[2]))
    placement = mech.base.placement if mech.base is not None else None
    A = const_matrix(placement[0] if placement is not None else np.eye(3))
    if placement is not None:
        raw = matvec(A, p, False)
        vadd_into(raw, cvec(placement[1]))
        p = vnode(b, raw, "p0")
    return _matmul(b, A, R, "R0"), p  # type: ignore[arg-type]


def world_poses(b: GraphBuilder, mech: Mechanism, kin: Kinematics, bodies: Sequence[int],
                root: tuple[Mat3, Vec3] | None = None) -> dict[int, tuple[Mat3, Vec3]]:
    """(R₀ᵢ, p₀ᵢ) of the bodies and all their ancestors: R₀ᵢ = R₀ₚQᵢ, p₀ᵢ = p₀ₚ + R₀ₚrᵢ;
    ``root``: the pose of a floating base (:func:`root_pose`), which is then entry −1."""
    need: set[int] = set()
    for i in bodies:
        while i >= 0 and i not in need:
            need.add(i)
            i = mech.bodies[i].parent
    out: dict[int, tuple[Mat3, Vec3]] = {}
    if root is not None:
        out[-1] = root
    for i in sorted(need):  # parents come first
        p = mech.bodies[i].parent
        if p < 0 and root is None:
            out[i] = (kin.Q[i], kin.r[i])
            continue
        out[i] = _compose(b, out[p], kin.Q[i], kin.r[i], str(i + 1), kin.rot[i])
    return out


def _compose(b: GraphBuilder, pose: tuple[Mat3, Vec3], Q: Mat3, r: Sequence[Poly], nm: str,
             rot: Rotation | None = None) -> tuple[Mat3, Vec3]:
    """(R Q, p + R r) with entries as atoms; ``rot``: Q as its factors, applied to the rows
    of R (row r of RQ = (Qᵀ R[r])ᵀ: cheap turns instead of a dense product)."""
    Rp, pp = pose
    if rot is None:
        R = _matmul(b, Rp, Q, f"R0{nm}")
    else:
        R = tuple(vnode(b, rot.apply(b, Rp[r], f"R0{nm}_{r + 1}_", True), f"R0{nm}_{r + 1}")
                  for r in range(3))  # type: ignore[assignment]
    raw = matvec(Rp, r, False)
    for c in range(3):
        if pp[c]:
            P.add_into(raw[c], pp[c])
    return R, vnode(b, raw, f"p0{nm}")


def _placed(b: GraphBuilder, pose: tuple[Mat3, Vec3], R: np.ndarray,
            t: Sequence[float], nm: str) -> tuple[Mat3, Vec3]:
    """A fixed placement (numeric R, t) composed onto a pose."""
    Q = tuple(tuple(P.const(float(R[r, c])) if R[r, c] != 0.0 else {} for c in range(3))
              for r in range(3))
    tr = [P.const(float(x)) if x != 0.0 else {} for x in t]
    return _compose(b, pose, Q, tr, nm)  # type: ignore[arg-type]


def form_frames(b: GraphBuilder, mech: Mechanism, kin: Kinematics, frames: Sequence[str | int],
                elements: list[Element], root: RootInputs | None = None) -> None:
    """Elements T:<link> and J:<link> of the links ``frames`` (names or 1-based numbers),
    links merged into their body included; ``root``: the inputs of a floating base, whose
    six columns come first (coordinate of joint j: 6 + j)."""

    refs = resolve_frames(mech, frames)
    if not refs:
        return
    pose = world_poses(b, mech, kin, [f.body for f in refs if f.body >= 0],
                       root_pose(b, mech, root))
    off = mech.v_offset
    for f in refs:
        i = f.body
        nm = str(i + 1) if f.placement is None else f"f{-f.carry}"
        R, p = pose[i] if f.placement is None else _placed(b, pose[i], *f.placement, nm)
        tq, jq = frame_names(f.name)
        for r in range(3):
            for c in range(4):
                e = R[r][c] if c < 3 else p[r]
                if e:
                    b.element(elements, tq, (r, c, f.carry), e, f"T{nm}_{r + 1}{c + 1}")
        # (coordinate, kind, body j or −1 − k for the base's column k); z made per column
        cols: list[tuple[int, str, int]] = []
        j = i
        while j >= 0:
            cols.append((off + j, kin.kind[j], j))
            j = mech.bodies[j].parent
        if root is not None:
            cols += [(k, "prismatic" if k < 3 else "revolute", -1 - k) for k in range(6)]
        for coord, kind, j in cols:
            if j >= 0:
                Rj, pj = pose[j]
                a = np.asarray(kin.axis[j], dtype=float)
                z = vnode(b, [P.total(P.scale(Rj[r][m], float(a[m])) for m in range(3)
                                      if a[m] != 0.0 and Rj[r][m]) for r in range(3)],
                          f"z{j + 1}")
            else:  # the base twist in base axes: the columns of R0
                R0, pj = pose[-1]
                z = (R0[0][(-1 - j) % 3], R0[1][(-1 - j) % 3], R0[2][(-1 - j) % 3])
            col: list[Poly] = [{} for _ in range(6)]
            if kind == "revolute":
                same = f.placement is None and coord == off + i
                d = [{} if same else P.sub(p[r], pj[r]) for r in range(3)]
                d = list(vnode(b, d, f"d{nm}_{coord + 1}"))
                lin: list[Poly] = [{}, {}, {}]
                cross_into(lin, z, d)
                col[:3] = lin
                col[3:] = z
            else:
                col[:3] = z
            for r in range(6):
                if col[r]:
                    name = f"J{nm}_{r + 1}_{coord + 1}"
                    b.element(elements, jq, (r, coord, f.carry), col[r], name)
