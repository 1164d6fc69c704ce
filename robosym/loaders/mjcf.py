"""MJCF (MuJoCo XML) → :class:`Mechanism`, read through MuJoCo's own compiler.

The file is compiled by ``mujoco.MjModel.from_xml_path`` (optional extra ``mjcf``:
``pip install 'robosym[mjcf]'``), which resolves defaults, includes, frames, the orientation
forms, degrees/radians, ``inertiafromgeom``, ``settotalmass`` and meshes; this module reads
only the compiled model: the body frames in their parent (``body_pos``, ``body_quat``), the
inertias (``body_mass``, ``body_ipos``, ``body_iquat``, ``body_inertia``: principal moments in
the inertial frame), the joints (``jnt_type``, ``jnt_pos``, ``jnt_axis`` in the body frame,
``qpos0``) and the dof data (``dof_armature``, ``dof_damping``, ``dof_frictionloss``).  A file
MuJoCo refuses is an InputError carrying MuJoCo's message on one line.  MuJoCo's own warnings
(a deprecated attribute, …) become warnings of the mechanism.

Bodies and joints:

* Each hinge (revolute) or slide (prismatic) joint is one body of the mechanism, in MuJoCo's
  dof order (bodies depth first in file order, a body's joints in file order).  MuJoCo applies
  the joints of a body one after the other, each in the frame the previous ones left, about
  its anchor ``jnt_pos``: joint k's frame is ``before · Trans(p_k) · Rot(a_k, qpos − qpos0)
  · Trans(−p_k)``.  The mechanism body of joint k is the frame at its anchor after its motion
  (``before · Trans(p_k) · Rot(a_k, −qpos0) · J(q)``), so the ``ref`` of a joint is folded into
  its origin and **robosym's q of a hinge or slide joint is MuJoCo's qpos** (radians,
  metres).  A body with several joints becomes a chain of massless intermediate bodies, named
  ``BODY/JOINT``; the last one carries the MuJoCo body's name and its inertia.
* A body without a joint is welded to its parent: its inertia is merged into the body that
  carries the parent (parallel-axis theorem, the URDF loader's merging of fixed links), its
  children hang from that body with composed frames.  Bodies welded to the world (static
  bodies, mocap bodies) are the world and their inertia is dropped.
* Several kinematic trees under the world are one mechanism (bodies with parent -1).
* A free joint (on a body of the world, its only joint) is the floating base in the
  ``--floating`` convention of :mod:`robosym.formation.floating` (Pinocchio's free-flyer): that
  body, with the bodies welded to it, is the base.  State mapping from MuJoCo
  (:class:`~robosym.loaders.mjcf_state.Coordinates` does it):

  - q = (qpos[0:3], qpos[4], qpos[5], qpos[6], qpos[3], joints…): the position is the same,
    the quaternion is reordered from MuJoCo's (w, x, y, z) to (x, y, z, w);
  - v: MuJoCo's free-joint qvel is (linear velocity of the body origin in the world frame,
    angular velocity in the body frame); robosym's base twist is in the base frame, so
    v[0:3] = Rᵀ·qvel[0:3] (R = world←body from the quaternion), v[3:6] = qvel[3:6];
  - v̇[0:3] = Rᵀ·qacc[0:3] − ω × v[0:3] (the derivative of the base-frame velocity);
  - back to MuJoCo: with v = T·qvel, T = diag(Rᵀ, 1, …), MuJoCo's mass matrix is TᵀHT and
    its generalized forces Tᵀf (the base force rotated to world axes by R); its bias
    ``qfrc_bias`` (q̈_MuJoCo = 0) is Tᵀ(q̇ᵀCq̇ + hG + H·c) with c = (−ω × v[0:3], 0, …).

  A second free joint: a free body with nothing moving below it (a free object such as
  dm_control's ball, its dynamics uncoupled from the rest) is left out with a warning when
  another tree moves; any other second free joint, or a free tree beside another moving
  tree, is refused in one line (one floating base only).
* Ball joints are refused ("ball joint … is not formed yet"); a free joint below another
  body is refused.
* Names: bodies and joints keep their names in the file; an unnamed body is ``body{id}``
  (MuJoCo's body id), an unnamed joint ``{body}_joint{k}`` (its body's name and its position
  among that body's joints, from 1); a name taken twice gets ``~2``, ``~3``… .  The
  mechanism's name is the file's stem (MJCF model names are often absent or shared).

Joint properties: ``armature`` is the joint's armature (on H's diagonal, as in MuJoCo's mass
matrix), ``damping`` its viscous friction Fv, ``frictionloss`` its Coulomb friction Fc (the
quantity F, :mod:`robosym.formation.friction`; MuJoCo treats frictionloss as a soft constraint,
robosym as Fc·sign(q̇)); a disabled damper or frictionloss (``<flag damper/frictionloss/constraint
="disable">``) leaves them 0.  ``stiffness``/``springref``: the spring is left out (one
warning line).  Gravity is ``<option gravity>`` (0 with ``<flag gravity="disable">``), in
the world frame.  Left out with one warning line naming what: tendons, equality constraints,
actuators, contacts, joint limits, fluid forces, gravity compensation.  Armature, damping or
frictionloss of a free joint are left out with a warning (the base has none in robosym).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robosym.core.mechanism import Base, Body, Lin, Mechanism, snap_array
from robosym.errors import InputError
from robosym.loaders.common import (
    MAX_ABS,
    MAX_LINKS,
    check_inertia,
    numeric_tensor,
    structural_warnings,
)
from robosym.loaders.urdf import _combine, _move
from robosym.loaders.urdf_xml import Inertial

INSTALL_HINT = "MJCF input needs MuJoCo: pip install 'robosym[mjcf]'"

# MuJoCo's mjtJoint and mjtDisableBit values (stable since MuJoCo 2).
FREE, BALL, SLIDE, HINGE = 0, 1, 2, 3
DSBL_CONSTRAINT, DSBL_FRICTIONLOSS, DSBL_CONTACT = 1, 4, 16
DSBL_SPRING, DSBL_DAMPER, DSBL_GRAVITY = 32, 64, 128
OBJ_BODY, OBJ_JOINT = 1, 3

NumPose = tuple[np.ndarray, np.ndarray]  # (R, p): numeric rotation and translation


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise InputError(INSTALL_HINT) from None
    return mujoco


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def compile_path(path: str | Path) -> tuple[Any, list[str]]:
    """MuJoCo's compiled model of the file and MuJoCo's warnings; InputError (MuJoCo's
    message on one line) when MuJoCo refuses it."""
    return _compile(lambda mj: mj.MjModel.from_xml_path(str(path)))


def compile_text(text: str) -> tuple[Any, list[str]]:
    """As :func:`compile_path` for a document in memory (no include or asset files)."""
    return _compile(lambda mj: mj.MjModel.from_xml_string(text))


def _compile(make: Any) -> tuple[Any, list[str]]:
    mj = _mujoco()
    messages: list[str] = []
    previous = mj.get_mju_user_warning()
    mj.set_mju_user_warning(lambda msg: messages.append(_one_line(msg)))
    try:
        model = make(mj)
    except Exception as e:  # MuJoCo's ValueError / FatalError: bad input, one line
        raise InputError(f"MuJoCo refused it: {_one_line(str(e)) or type(e).__name__}"
                         ) from None
    finally:
        mj.set_mju_user_warning(previous)
    return model, [f"MuJoCo: {m}" for m in messages]


def root_tag(text: str) -> str | None:
    """The name of the root element of an XML document (None if none is found), skipping
    the declaration, comments, processing instructions and a DOCTYPE."""
    i, n = 0, len(text)
    if text.startswith("\ufeff"):
        i = 1
    while i < n:
        while i < n and text[i].isspace():
            i += 1
        for opening, closing in (("<?", "?>"), ("<!--", "-->"), ("<!", ">")):
            if text.startswith(opening, i):
                end = text.find(closing, i + len(opening))
                if end < 0:
                    return None
                i = end + len(closing)
                break
        else:
            if not text.startswith("<", i):
                return None
            j = i + 1
            while j < n and (text[j].isalnum() or text[j] in "_-.:"):
                j += 1
            return text[i + 1:j] or None
    return None


def xml_format(text: str) -> str:
    """'mjcf' for a ``<mujoco>`` root, 'urdf' for a ``<robot>`` root (a .xml file)."""
    tag = root_tag(text)
    if tag == "mujoco":
        return "mjcf"
    if tag == "robot":
        return "urdf"
    found = f"<{tag}>" if tag else "no root element"
    raise InputError(f"an .xml mechanism must be MJCF (root <mujoco>) or URDF (root <robot>); "
                     f"found {found}")


def load_mjcf(path: str | Path, text: str) -> Mechanism:
    """The mechanism of the MJCF file ``path`` (``text``: its contents, kept as the source;
    included files and meshes are read by MuJoCo from the file's directory)."""
    p = Path(path)
    _check_root(text)
    model, warnings = compile_path(p)
    return mechanism_from_model(model, p.stem, text, warnings)


def load_mjcf_text(text: str, name: str = "model.xml") -> Mechanism:
    """The mechanism of an MJCF document in memory (``name``: its file name, whose stem names
    the mechanism)."""
    _check_root(text)
    model, warnings = compile_text(text)
    return mechanism_from_model(model, Path(name).stem or "mjcf", text, warnings)


def _check_root(text: str) -> None:
    tag = root_tag(text)
    if tag != "mujoco":
        raise InputError(f"the root element is {f'<{tag}>' if tag else 'missing'}, not <mujoco>")


# ---------------------------------------------------------------------------------------------
# Reading the compiled model


def quat_matrix(q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Rotation matrix of the quaternion (w, x, y, z) (MuJoCo's order), normalized first."""
    w, x, y, z = (float(v) for v in q)
    s = math.sqrt(w * w + x * x + y * y + z * z)
    if not s > 0.0:
        return np.eye(3)
    w, x, y, z = w / s, x / s, y / s, z / s
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _axis_rotation(a: np.ndarray, t: float) -> np.ndarray:
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    R: np.ndarray = np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * (K @ K)
    return R


def _then(a: NumPose, b: NumPose) -> NumPose:
    return (a[0] @ b[0], a[0] @ b[1] + a[1])


IDENTITY: NumPose = (np.eye(3), np.zeros(3))


def _shift(p: np.ndarray) -> NumPose:
    return (np.eye(3), np.asarray(p, dtype=float))


def _names(model: Any) -> tuple[list[str], list[str]]:
    """Body and joint names: the file's, else ``body{id}`` / ``{body}_joint{k}``; a name
    taken twice gets ``~2``, ``~3``…"""
    mj = _mujoco()
    taken: set[str] = set()

    def unique(name: str) -> str:
        out, k = name, 1
        while out in taken:
            k += 1
            out = f"{name}~{k}"
        taken.add(out)
        return out

    bodies = [unique(mj.mj_id2name(model, OBJ_BODY, b) or f"body{b}")
              for b in range(model.nbody)]
    joints: list[str] = [""] * model.njnt
    named = {j: mj.mj_id2name(model, OBJ_JOINT, j) for j in range(model.njnt)}
    taken = {n for n in named.values() if n}
    for b in range(model.nbody):
        for k in range(int(model.body_jntnum[b])):
            j = int(model.body_jntadr[b]) + k
            joints[j] = named[j] or unique(f"{bodies[b]}_joint{k + 1}")
    return bodies, joints


@dataclass
class _Tree:
    root: int                      # MuJoCo body id of the tree's root (a child of the world)
    bodies: list[int]              # its bodies
    joints: list[int]              # its joints
    free: int | None               # the free joint of its root, if any

    @property
    def free_object(self) -> bool:
        """A free body with nothing moving below it."""
        return self.free is not None and len(self.joints) == 1


@dataclass
class _Plan:
    """What the compiled model becomes: the trees kept, the free joint (floating base), the
    free objects left out."""

    names: tuple[list[str], list[str]]
    kept: set[int] = field(default_factory=set)       # MuJoCo body ids of the kept trees
    free: int | None = None                            # the floating base's free joint
    left_out: list[_Tree] = field(default_factory=list)


def _plan(model: Any) -> _Plan:
    if model.njnt > MAX_LINKS:
        raise InputError(f"too many joints ({model.njnt} > {MAX_LINKS})")
    bodies, joints = _names(model)
    plan = _Plan((bodies, joints))
    trees: dict[int, _Tree] = {}
    for b in range(1, model.nbody):
        root = int(model.body_rootid[b])
        tree = trees.setdefault(root, _Tree(root, [], [], None))
        tree.bodies.append(b)
        for k in range(int(model.body_jntnum[b])):
            j = int(model.body_jntadr[b]) + k
            kind = int(model.jnt_type[j])
            where = f"joint {joints[j]!r} of body {bodies[b]!r}"
            if kind == BALL:
                raise InputError(f"ball {where} is not formed yet (hinge, slide and free "
                                 "joints are)")
            if kind == FREE:
                if b != root or int(model.body_jntnum[b]) != 1:
                    raise InputError(f"free {where}: a free joint is formed only as the one "
                                     "joint of a body of the world (the floating base)")
                tree.free = j
            elif kind not in (HINGE, SLIDE):
                raise InputError(f"{where}: unknown joint type {kind}")
            tree.joints.append(j)
    moving = [t for t in trees.values() if t.joints]
    if not moving:
        mocap = [bodies[b] for b in range(1, model.nbody) if int(model.body_mocapid[b]) >= 0]
        if mocap:
            raise InputError(
                "no degree of freedom: the only moving bodies are mocap bodies "
                f"({', '.join(map(repr, mocap[:5]))}), moved by data, not by joints")
        raise InputError("no degree of freedom: no body has a joint (nothing to model)")
    objects = [t for t in moving if t.free_object]
    others = [t for t in moving if not t.free_object]
    if objects and others:
        plan.left_out, moving = objects, others
    free = [t for t in moving if t.free is not None]
    if len(free) > 1:
        raise InputError(
            "several free joints (" + ", ".join(repr(joints[t.free]) for t in free
                                                 if t.free is not None)
            + "): one floating base is formed, a second free body is not supported")
    if free and len(moving) > 1:
        other = next(t for t in moving if t.free is None)
        raise InputError(
            f"the free joint {joints[free[0].free]!r} and the moving tree of body "  # type: ignore[index]
            f"{bodies[other.root]!r}: a floating base with other trees moving under the "
            "world is not supported")
    plan.free = free[0].free if free else None
    plan.kept = {b for t in moving for b in t.bodies}
    return plan


@dataclass
class _Draft:
    name: str
    joint: str
    kind: str
    parent: int
    origin: NumPose
    axis: np.ndarray
    dof: int
    parts: list[Inertial] = field(default_factory=list)
    welded: list[str] = field(default_factory=list)


def _body_inertial(model: Any, b: int, pose: NumPose) -> Inertial:
    """Body b's inertial data in a frame where b's frame has pose ``pose``."""
    R_i = quat_matrix(model.body_iquat[b])
    I = R_i @ np.diag(np.asarray(model.body_inertia[b], dtype=float)) @ R_i.T
    local = Inertial(float(model.body_mass[b]), np.asarray(model.body_ipos[b], dtype=float), I)
    return _move(local, pose[0], pose[1])


# The compiled arrays read, with the kind of object their rows belong to.
_READ = (("body_pos", OBJ_BODY), ("body_quat", OBJ_BODY), ("body_mass", OBJ_BODY),
         ("body_ipos", OBJ_BODY), ("body_iquat", OBJ_BODY), ("body_inertia", OBJ_BODY),
         ("jnt_pos", OBJ_JOINT), ("jnt_axis", OBJ_JOINT), ("dof_armature", None),
         ("dof_damping", None), ("dof_frictionloss", None), ("qpos0", None))


def _check_numbers(model: Any, plan: _Plan) -> None:
    """Refuse NaN, infinities and magnitudes over the loaders' limit (1e12) in what is read."""
    arrays = [(name, kind, np.asarray(getattr(model, name), dtype=float))
              for name, kind in _READ]
    arrays.append(("gravity", None, np.asarray(model.opt.gravity, dtype=float)))
    for name, kind, a in arrays:
        bad = ~np.isfinite(a) | (np.abs(np.nan_to_num(a)) > MAX_ABS)
        if bad.any():
            row = int(np.argwhere(bad)[0][0]) if a.ndim else 0
            value = float(a.reshape(-1)[int(np.argmax(bad.reshape(-1)))])
            who = ("" if kind is None else
                   f"body {plan.names[0][row]!r}: " if kind == OBJ_BODY else
                   f"joint {plan.names[1][row]!r}: ")
            raise InputError(f"{who}{name} holds {value:g}, not a finite number within "
                             f"{MAX_ABS:g}")


def mechanism_from_model(model: Any, name: str, text: str,
                         warnings: Sequence[str] = ()) -> Mechanism:
    """The mechanism of a compiled ``mujoco.MjModel`` (``text``: the source kept with it)."""
    warn = list(warnings)
    plan = _plan(model)
    _check_numbers(model, plan)
    bodies_n, joints_n = plan.names
    drafts: list[_Draft] = []
    base_parts: list[Inertial] = []
    base_welded: list[str] = []
    # per MuJoCo body: (mechanism body carrying it: index, -1 world/base; its frame there;
    # where its inertia goes: an index, "base" or "world")
    attach: dict[int, tuple[int, NumPose, int | str]] = {0: (-1, IDENTITY, "world")}
    opt_flags = int(model.opt.disableflags)
    for b in range(1, model.nbody):
        if b not in plan.kept:
            continue
        parent, ppose, owner = attach[int(model.body_parentid[b])]
        frame = (quat_matrix(model.body_quat[b]), np.asarray(model.body_pos[b], dtype=float))
        pose = _then(ppose, frame)
        jnum, jadr = int(model.body_jntnum[b]), int(model.body_jntadr[b])
        if jnum and int(model.jnt_type[jadr]) == FREE:
            attach[b] = (-1, IDENTITY, "base")
            base_parts.append(_body_inertial(model, b, IDENTITY))
            continue
        for k in range(jnum):
            j = jadr + k
            anchor = np.asarray(model.jnt_pos[j], dtype=float)
            axis = np.asarray(model.jnt_axis[j], dtype=float)
            norm = float(np.linalg.norm(axis))
            if not norm > 1e-9:
                raise InputError(f"joint {joints_n[j]!r}: zero axis")
            axis = axis / norm
            ref = float(model.qpos0[int(model.jnt_qposadr[j])])
            kind = "revolute" if int(model.jnt_type[j]) == HINGE else "prismatic"
            undo: NumPose = ((_axis_rotation(axis, -ref), np.zeros(3)) if kind == "revolute"
                             else (np.eye(3), -ref * axis))
            origin = _then(_then(pose, _shift(anchor)), undo)
            last = k == jnum - 1
            drafts.append(_Draft(bodies_n[b] if last else f"{bodies_n[b]}/{joints_n[j]}",
                                 joints_n[j], kind, parent, origin, axis,
                                 int(model.jnt_dofadr[j])))
            parent, pose = len(drafts) - 1, _shift(-anchor)
            owner = parent
        attach[b] = (parent, pose, owner)
        part = _body_inertial(model, b, pose)
        if owner == "base":
            base_parts.append(part)
            base_welded.append(bodies_n[b])
        elif isinstance(owner, int):
            drafts[owner].parts.append(part)
            if not jnum:
                drafts[owner].welded.append(bodies_n[b])
    if len(drafts) > MAX_LINKS:
        raise InputError(f"too many joints ({len(drafts)} > {MAX_LINKS})")
    finished = [_finish(model, d, opt_flags, warn) for d in drafts]
    floating = plan.free is not None
    base_inertial = _combine(base_parts) if floating else Inertial()
    base = Base(bodies_n[int(model.jnt_bodyid[plan.free])] if floating else "world",
                Lin.of(base_inertial.mass), _lin3(base_inertial.com),
                numeric_tensor(snap_array(base_inertial.inertia)))
    gravity = (np.zeros(3) if opt_flags & DSBL_GRAVITY
               else snap_array(np.asarray(model.opt.gravity, dtype=float)))
    _notes(model, plan, drafts, base_welded, opt_flags, warn)
    mech = Mechanism(name=name, bodies=finished, gravity=gravity, source_format="mjcf",
                     source_text=text, warnings=warn, floating=floating, base=base)
    if floating:
        warn.extend(check_inertia(base_inertial.inertia, f"base body {base.name!r} inertia"))
    warn.extend(structural_warnings(mech))
    return mech


def _lin3(v: np.ndarray) -> tuple[Lin, Lin, Lin]:
    return (Lin.of(float(v[0])), Lin.of(float(v[1])), Lin.of(float(v[2])))


def _finish(model: Any, d: _Draft, flags: int, warn: list[str]) -> Body:
    inertial = _combine(d.parts)
    where = f"body {d.name!r}"
    if d.welded:
        where += " (with the welded bodies " + ", ".join(map(repr, d.welded)) + " merged)"
    warn.extend(check_inertia(inertial.inertia, f"{where} inertia"))
    damping = 0.0 if flags & DSBL_DAMPER else float(model.dof_damping[d.dof])
    friction = (0.0 if flags & (DSBL_FRICTIONLOSS | DSBL_CONSTRAINT)
                else float(model.dof_frictionloss[d.dof]))
    return Body(
        name=d.name, joint_name=d.joint, joint_kind=d.kind, parent=d.parent,  # type: ignore[arg-type]
        origin_rotation=snap_array(d.origin[0]), origin_translation=_lin3(d.origin[1]),
        axis=snap_array(d.axis), mass=Lin.of(inertial.mass), com=_lin3(inertial.com),
        inertia=numeric_tensor(snap_array(inertial.inertia)),
        viscous=Lin.of(damping), coulomb=Lin.of(friction),
        armature=Lin.of(float(model.dof_armature[d.dof])))


def _summary(items: list[str]) -> str:
    return ", ".join(items[:5]) + (f" and {len(items) - 5} more" if len(items) > 5 else "")


def _count(k: int, noun: str) -> str:
    plural = noun[:-1] + "ies" if noun.endswith("y") else noun + "s"
    return f"{k} {noun if k == 1 else plural}"


def _notes(model: Any, plan: _Plan, drafts: list[_Draft], base_welded: list[str], flags: int,
           warn: list[str]) -> None:
    """The warning lines: what the model leaves out."""
    bodies_n, joints_n = plan.names
    for t in plan.left_out:
        assert t.free is not None
        warn.append(f"free body {bodies_n[t.root]!r} (free joint {joints_n[t.free]!r}, nothing "
                    "moving below it, uncoupled from the rest in H, C, G) is left out: its six "
                    "coordinates are not in the model")
    mocap = [repr(bodies_n[b]) for b in sorted(plan.kept)
             if int(model.body_parentid[b]) == 0 and int(model.body_mocapid[b]) >= 0]
    if mocap:
        warn.append(f"{'mocap body' if len(mocap) == 1 else 'mocap bodies'} "
                    f"{_summary(mocap)} with moving bodies below: welded to the world at the "
                    "pose in the file (MuJoCo moves mocap bodies by mocap_pos, mocap_quat)")
    welded = [f"{w!r} into {d.name!r}" for d in drafts for w in d.welded]
    welded += [f"{w!r} into the base" for w in base_welded]
    if welded:
        warn.append(f"{_count(len(welded), 'body')} without a joint welded to its parent: "
                    f"inertia merged ({_summary(welded)})")
    kept_joints = [j for j in range(model.njnt) if int(model.jnt_bodyid[j]) in plan.kept]
    if not flags & DSBL_SPRING:
        springs = [repr(plan.names[1][j]) for j in kept_joints
                   if float(model.jnt_stiffness[j]) != 0.0]
        if springs:
            warn.append(f"the joint springs (stiffness, springref) of "
                        f"{_count(len(springs), 'joint')} are left out: {_summary(springs)}")
    if plan.free is not None:
        d = int(model.jnt_dofadr[plan.free])
        data = [name for name, arr in (("armature", model.dof_armature),
                                       ("damping", model.dof_damping),
                                       ("frictionloss", model.dof_frictionloss))
                if np.any(np.asarray(arr[d:d + 6]) != 0.0)]
        if data:
            warn.append(f"the {', '.join(data)} of the free joint {joints_n[plan.free]!r} "
                        "is left out (the floating base has none)")
    poly = getattr(model, "dof_dampingpoly", None)
    out: list[str] = []
    if poly is not None and np.any(np.asarray(poly) != 0.0):
        out.append("nonlinear damping (dampingpoly)")
    for count, noun in ((model.ntendon, "tendon"), (model.neq, "equality constraint"),
                        (model.nu, "actuator")):
        if count:
            out.append(_count(int(count), noun))
    collide = np.any((np.asarray(model.geom_contype) != 0) | (np.asarray(model.geom_conaffinity)
                                                              != 0))
    if collide and not flags & (DSBL_CONTACT | DSBL_CONSTRAINT):
        out.append("contacts")
    if any(int(model.jnt_limited[j]) for j in kept_joints) and not flags & DSBL_CONSTRAINT:
        out.append("joint limits")
    if float(model.opt.density) or float(model.opt.viscosity):
        out.append("fluid forces (density, viscosity)")
    if np.any(np.asarray(model.body_gravcomp) != 0.0):
        out.append("gravity compensation (gravcomp)")
    if out:
        warn.append("left out of the model (not part of H, C, G, F): " + ", ".join(out))
