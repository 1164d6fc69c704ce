"""URDF → :class:`Mechanism`.

The elements are read and checked by :mod:`robosym.loaders.urdf_xml` (``defusedxml``: DTDs,
entities and external references refused); this module builds the tree.  URDF already
uses robosym's convention: the pose of a child link in its parent link is
``Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll) · J(q)`` and the child link frame is the joint frame
after the motion.

* Joints ``revolute``, ``continuous`` (both revolute) and ``prismatic`` become bodies;
  ``fixed`` joints are merged: the child link is rigidly attached to the body that carries
  its parent link, its inertial data are added to that body's (parallel-axis theorem,
  ``I = Σ Iₖ + mₖ(|dₖ|² E − dₖdₖᵀ)``, ``dₖ`` = COM of k − combined COM), and the joints below
  it hang from that body with composed origins.  Links fixed to the root link belong to the
  base and their inertia is dropped, as Pinocchio does.
* A ``floating`` joint from the root link makes its child the floating base
  (:mod:`robosym.formation.floating`, Pinocchio's free-flyer): the child link and the links fixed
  to it are the base body; the root link and anything else fixed to it are the world, ignored as
  Pinocchio ignores them; the joint's origin (R_o, t_o) is Pinocchio's free-flyer placement:
  R_o turns gravity into R_oᵀ·(0, 0, −9.81), the frame the base pose q[0..6] is measured in,
  and ``Base.placement`` = (R_o, t_o) puts the frames, com, Jcom and Ag into the world (the
  translation does not enter the dynamics).  A floating joint anywhere else, or next to a
  moving joint of the root link, is refused; ``planar`` joints are refused.
* ``<mimic joint= multiplier= offset=>`` on a moving joint makes it follow its source joint,
  q = multiplier·q_source + offset (defaults 1 and 0; :class:`~robosym.core.mechanism.Mimic`,
  formed by :mod:`robosym.formation.mimic`).  A chain (a mimic of a mimic) is resolved into one
  coupling with the first independent joint, k = k₂k₁, offset = k₂o₁ + o₂; a cycle of mimics,
  an unknown source or a fixed source is refused.  A mimic tag on a fixed joint is ignored
  with a warning.
* Body order is Pinocchio's (``pin.buildModelFromUrdf(path).names[1:]``): depth first from the
  root link, the child joints of each link visited in increasing byte order of the joint name
  (urdfdom keeps joints in a ``std::map``), fixed joints traversed in place.
* Warnings, one line per kind however many links or joints it concerns (the first five
  named, then a count): links without ``<inertial>`` that move (massless, H may be
  singular; the root link and links fixed to it belong to the base, whose mass does not
  matter for a fixed base); links whose inertia is merged through fixed joints into a moving
  body (or a floating base); ``<limit>`` of moving joints (position, velocity and effort
  limits are not part of the dynamic model and are ignored).  A joint whose subtree then
  carries no mass gets a warning that H is structurally singular.
* A URDF with no moving joint loads; forming it with a fixed base is refused
  (:func:`robosym.formation.newton_euler.form_graph`: nothing to model), with a floating base it is
  a free body.
* The inertia checks (positive semi-definite, up to round-off with a warning; triangle
  inequality) are made on each body's inertia *after* the fixed links are merged into it, the
  data Pinocchio uses; links merged into the base are not checked (their inertia is dropped).
  A negative mass is refused on any link.
* ``<dynamics damping= friction=>`` of a moving joint: damping is the viscous friction Fv and
  friction the Coulomb friction Fc of the joint (:mod:`robosym.formation.friction`; the quantity F);
  negative values are refused.  URDF has no armature (rotor inertia); give it in YAML.
* URDF has no symbolic parameters; gravity is the default (0, 0, -9.81).
* Messages name links and joints by their URDF names (an element without a name is counted
  from 1 in document order, ``link #3``); where a joint number appears it is the number of the
  generalized coordinate, counted from 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.etree.ElementTree import Element

import numpy as np

from robosym.core.mechanism import Base, Body, Frame, Lin, Mechanism, Mimic, snap_array
from robosym.errors import InputError
from robosym.loaders.common import (
    MAX_LINKS,
    Pose,
    check_inertia,
    compose,
    invalid_inertia_warning,
    numeric_tensor,
    rotation,
    structural_warnings,
    translation,
)
from robosym.loaders.urdf_xml import (
    MOVING,
    Inertial,
    UrdfJoint,
    attribute,
    link_inertial,
    parse_xml,
    read_joint,
)


def _summary(what: str, items: list[str]) -> str:
    """One warning line for a kind: ``what`` and the first five items, then a count."""
    shown = ", ".join(items[:5]) + (f" and {len(items) - 5} more" if len(items) > 5 else "")
    return f"{what}: {shown}"


# ---------------------------------------------------------------------------------------------
# Tree


def _root(links: list[str], joints: list[UrdfJoint]) -> str:
    """The unique root link, with multiple parents, unknown links and cycles refused."""
    known = set(links)
    parent_joint: dict[str, str] = {}
    for j in joints:
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in known:
                raise InputError(f"joint {j.name!r}: unknown {role} link {link!r}")
        if j.child in parent_joint:
            raise InputError(
                f"link {j.child!r} is the child of joints {parent_joint[j.child]!r} and "
                f"{j.name!r}: a URDF must be a tree (loops cannot be declared in URDF)"
            )
        parent_joint[j.child] = j.name
    roots = [name for name in links if name not in parent_joint]
    if not roots:
        raise InputError("the joints form a cycle: no root link")
    if len(roots) > 1:
        raise InputError(
            f"several root links {', '.join(map(repr, roots))}: a URDF must be one tree"
        )
    reached = {roots[0]}
    frontier = [roots[0]]
    kids: dict[str, list[str]] = {}
    for j in joints:
        kids.setdefault(j.parent, []).append(j.child)
    while frontier:
        for c in kids.get(frontier.pop(), []):
            if c not in reached:
                reached.add(c)
                frontier.append(c)
    cycle = [name for name in links if name not in reached]
    if cycle:
        raise InputError(
            f"links {', '.join(map(repr, cycle))} form a cycle of joints "
            "(loops cannot be declared in URDF)"
        )
    return roots[0]


def _children(joints: list[UrdfJoint]) -> dict[str, list[UrdfJoint]]:
    """Child joints of each link in Pinocchio's order (by joint name, byte order)."""
    out: dict[str, list[UrdfJoint]] = {}
    for j in joints:
        out.setdefault(j.parent, []).append(j)
    for v in out.values():
        v.sort(key=lambda j: j.name.encode("utf-8"))
    return out


def _combine(parts: list[Inertial]) -> Inertial:
    """Parallel-axis sum of inertial data given in one frame."""
    mass = sum(p.mass for p in parts)
    if mass <= 0.0:
        return Inertial(0.0, np.zeros(3), sum((p.inertia for p in parts), np.zeros((3, 3))))
    com = sum((p.mass * p.com for p in parts), np.zeros(3)) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - com
        inertia += p.inertia + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return Inertial(mass, com, inertia)


def _move(part: Inertial, R: np.ndarray, p: np.ndarray) -> Inertial:
    """Inertial data expressed in a frame where the original frame has pose (R, p)."""
    return Inertial(part.mass, R @ part.com + p, R @ part.inertia @ R.T)


def _numeric_pose(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    R, p = pose
    return R, np.array([x.const for x in p])


def mechanism_from_urdf(root_el: Element, text: str,
                        accept_invalid_inertia: bool = False) -> Mechanism:
    if root_el.tag != "robot":
        raise InputError(f"the root element is <{root_el.tag}>, not <robot>")
    name = root_el.get("name") or "robot"
    warnings: list[str] = []
    link_els = root_el.findall("link")
    if not link_els:
        raise InputError("the <robot> has no <link> (is it an unexpanded xacro file?)")
    if len(link_els) > MAX_LINKS:
        raise InputError(f"too many links ({len(link_els)} > {MAX_LINKS})")
    links: list[str] = []
    inertials: dict[str, Inertial] = {}
    for k, el in enumerate(link_els):
        lname = attribute(el, "name", f"link #{k + 1}")
        if lname in inertials:
            raise InputError(f"duplicate link name {lname!r}")
        links.append(lname)
        inertials[lname] = link_inertial(el, f"link {lname!r}")
    joints = [read_joint(el, f"joint #{k + 1}") for k, el in enumerate(root_el.findall("joint"))]
    seen: set[str] = set()
    for j in joints:
        if j.name in seen:
            raise InputError(f"duplicate joint name {j.name!r}")
        seen.add(j.name)
    root = _root(links, joints)
    children = _children(joints)
    gravity = np.array([0.0, 0.0, -9.81])
    free = _floating_joint(root, joints, children)
    if free is not None:  # the child of the floating joint is the base; the root the world
        root = free.child
        gravity = snap_array(free.rotation.T @ gravity)
    bodies, parts, (base_links, base_parts), frames = _walk(root, children, inertials)
    massless = [f"{link!r} (moved by joint {b.joint.name!r})" for b in bodies
                for link in b.links if not inertials[link].declared]
    if massless:
        warnings.append(_summary(
            f"{_count(len(massless), 'link')} without <inertial>, so massless (H may be rank-"
            "deficient)", massless))
    merged = [f"{link!r} into {b.name!r}" for b in bodies for link in b.links[1:]
              if _carries_mass(inertials[link])]
    if free is not None:
        merged += [f"{link!r} into the base {root!r}" for link in base_links[1:]
                   if _carries_mass(inertials[link])]
    if merged:
        warnings.append(_summary(
            f"{_count(len(merged), 'link')} fixed to another: inertia merged through the fixed "
            "joints (as Pinocchio does)", merged))
    limited = [repr(b.joint.name) for b in bodies if b.joint.limit]
    if limited:
        warnings.append(_summary(
            f"<limit> of {_count(len(limited), 'joint')} ignored (position, velocity and "
            "effort limits are not part of the dynamic model)", limited))
    invalid: list[str] | None = [] if accept_invalid_inertia else None
    finished = [_finish(b, _combine(p), warnings, invalid)
                for b, p in zip(bodies, parts, strict=True)]
    mech = Mechanism(
        name=name,
        bodies=finished,
        source_format="urdf",
        source_text=text,
        warnings=warnings,
        mimics=_mimics(joints, [b.joint.name for b in bodies], warnings),
        base=_base(root, _combine(base_parts), free),
        gravity=gravity,
        floating=free is not None,
        frames=frames,
    )
    if free is not None:
        warnings.extend(check_inertia(_combine(base_parts).inertia,
                                      f"base link {root!r} inertia", invalid))
    warnings.extend(invalid_inertia_warning(invalid or []))
    warnings.extend(structural_warnings(mech))
    return mech


def _count(k: int, noun: str) -> str:
    return f"{k} {noun}" + ("" if k == 1 else "s")


def _carries_mass(part: Inertial) -> bool:
    return part.mass > 0.0 or bool(np.any(part.inertia))


def _floating_joint(root: str, joints: list[UrdfJoint], children: dict[str, list[UrdfJoint]]
                    ) -> UrdfJoint | None:
    """The floating joint of the root link, if any (one at most, no other moving joint
    below the root link outside it)."""
    free = [j for j in joints if j.kind == "floating"]
    if not free:
        return None
    j = free[0]
    if len(free) > 1 or j.parent != root:
        bad = free[1] if j.parent == root else j
        raise InputError(f"joint {bad.name!r}: a floating joint must join the root link to "
                         "the base, and there can be one only")
    stack = [c for c in children.get(root, []) if c is not j]
    while stack:
        c = stack.pop()
        if c.kind in MOVING:
            raise InputError(f"joint {c.name!r} moves relative to the root link {root!r}, "
                             f"which the floating joint {j.name!r} makes the world: refused")
        stack.extend(children.get(c.child, []))
    return j


def _mimics(joints: list[UrdfJoint], moving: list[str], warnings: list[str]) -> list[Mimic]:
    """The mimic couplings of the moving joints (``moving``: joint names in body order).

    A chain m → s → t (m mimics s, s mimics t) is resolved:
    q_m = k_m(k_s q_t + o_s) + o_m = (k_m k_s) q_t + (k_m o_s + o_m)."""
    by_name = {j.name: j for j in joints}
    body_of = {name: i for i, name in enumerate(moving)}
    out: list[Mimic] = []
    for j in joints:
        if j.mimic is not None and j.kind == "fixed":
            warnings.append(f"joint {j.name!r}: <mimic> on a fixed joint is ignored")
    for i, name in enumerate(moving):
        j = by_name[name]
        if j.mimic is None:
            continue
        k, o, seen, src = 1.0, 0.0, [name], j
        while src.mimic is not None:
            sname, ks, os_ = src.mimic
            if sname not in by_name:
                raise InputError(f"joint {name!r}: mimic of unknown joint {sname!r}")
            if sname in seen:
                raise InputError(f"joint {name!r}: the mimic joints "
                                 f"{' -> '.join(map(repr, [*seen, sname]))} form a cycle")
            if by_name[sname].kind == "fixed":
                raise InputError(f"joint {name!r}: mimic of the fixed joint {sname!r}")
            k, o = k * ks, k * os_ + o
            seen.append(sname)
            src = by_name[sname]
        out.append(Mimic(i, body_of[src.name], k, o))
    return out


@dataclass
class _Draft:
    """A body before its merged inertial data are known."""

    name: str
    joint: UrdfJoint
    parent: int
    origin: Pose
    links: list[str] = field(default_factory=list)  # its link, then the links fixed to it


def _walk(
    root: str, children: dict[str, list[UrdfJoint]], inertials: dict[str, Inertial]
) -> tuple[list[_Draft], list[list[Inertial]], tuple[list[str], list[Inertial]],
           dict[str, Frame]]:
    """Depth-first walk in Pinocchio's order; moving joints are numbered as they are reached,
    fixed joints merge their child link into the body that carries their parent link (its
    placement in that body kept as a :class:`~robosym.core.mechanism.Frame`, as is the root
    link's)."""
    identity: Pose = (np.eye(3), (Lin(), Lin(), Lin()))
    frames: dict[str, Frame] = {root: Frame(-1, np.eye(3), identity[1])}
    bodies: list[_Draft] = []
    parts: list[list[Inertial]] = []
    base_parts: list[Inertial] = [inertials[root]]  # the root link and the links fixed to it
    base_links: list[str] = [root]
    # (joint, body carrying the joint's parent link (-1: base), pose of that link in the body)
    stack: list[tuple[UrdfJoint, int, Pose]] = [
        (j, -1, identity) for j in reversed(children.get(root, []))
    ]
    while stack:
        j, body, pose = stack.pop()
        xyz = (Lin.of(float(j.xyz[0])), Lin.of(float(j.xyz[1])), Lin.of(float(j.xyz[2])))
        jpose = compose(pose, translation(xyz), rotation(j.rotation))
        if j.kind == "fixed":
            child_body, child_pose = body, jpose
            frames[j.child] = Frame(body, jpose[0], jpose[1])
        else:
            child_body, child_pose = len(bodies), identity
            bodies.append(_Draft(j.child, j, body, jpose))
            parts.append([])
        R, p = _numeric_pose(child_pose)
        if child_body >= 0:
            bodies[child_body].links.append(j.child)
            parts[child_body].append(_move(inertials[j.child], R, p))
        else:
            base_links.append(j.child)
            base_parts.append(_move(inertials[j.child], R, p))
        stack.extend((c, child_body, child_pose) for c in reversed(children.get(j.child, [])))
    if len(bodies) > MAX_LINKS:
        raise InputError(f"too many links ({len(bodies)} moving joints > {MAX_LINKS})")
    return bodies, parts, (base_links, base_parts), frames


def _finish(draft: _Draft, inertial: Inertial, warnings: list[str],
            invalid: list[str] | None = None) -> Body:
    where = f"link {draft.name!r}"
    if len(draft.links) > 1:
        where += " (with the fixed links " + ", ".join(map(repr, draft.links[1:])) + " merged)"
    warnings.extend(check_inertia(inertial.inertia, f"{where} inertia", invalid))
    R, p = draft.origin
    return Body(
        name=draft.name,
        joint_name=draft.joint.name,
        joint_kind="prismatic" if MOVING[draft.joint.kind] == "prismatic" else "revolute",
        parent=draft.parent,
        origin_rotation=R,
        origin_translation=p,
        axis=draft.joint.axis,
        mass=Lin.of(inertial.mass),
        com=(
            Lin.of(float(inertial.com[0])),
            Lin.of(float(inertial.com[1])),
            Lin.of(float(inertial.com[2])),
        ),
        inertia=numeric_tensor(snap_array(inertial.inertia)),
        viscous=Lin.of(draft.joint.dynamics[0]),
        coulomb=Lin.of(draft.joint.dynamics[1]),
    )


def _base(name: str, inertial: Inertial, free: UrdfJoint | None = None) -> Base:
    """The root link's merged inertial data (used when the base floats), and the placement
    of the floating joint ``free`` (its <origin>; None when it is the identity)."""
    placement = None
    if free is not None and (np.any(free.xyz != 0.0)
                             or not np.array_equal(free.rotation, np.eye(3))):
        placement = (snap_array(free.rotation), snap_array(free.xyz))
    return Base(name, Lin.of(inertial.mass), (
        Lin.of(float(inertial.com[0])), Lin.of(float(inertial.com[1])),
        Lin.of(float(inertial.com[2]))), numeric_tensor(snap_array(inertial.inertia)),
        placement)


def load_urdf_text(text: str, accept_invalid_inertia: bool = False) -> Mechanism:
    return mechanism_from_urdf(parse_xml(text), text, accept_invalid_inertia)
