"""URDF → :class:`Mechanism`.

Parsed with ``defusedxml`` (DTDs, entities and external references refused).  URDF already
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
  (:mod:`robosym.floating`, Pinocchio's free-flyer): the child link and the links fixed to it
  are the base body; the root link and anything else fixed to it are the world, ignored as
  Pinocchio ignores them; the joint's origin rotation R_o turns gravity into
  R_oᵀ·(0, 0, −9.81), the frame the quaternion is measured in (its translation does not
  enter the dynamics).  A floating joint anywhere else, or next to a moving joint of the
  root link, is refused; ``planar`` joints are refused.
* ``<mimic joint= multiplier= offset=>`` on a moving joint makes it follow its source joint,
  q = multiplier·q_source + offset (defaults 1 and 0; :class:`~robosym.mechanism.Mimic`,
  formed by :mod:`robosym.mimic`).  A chain (a mimic of a mimic) is resolved into one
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
  (:func:`robosym.newton_euler.form_graph`: nothing to model), with a floating base it is a
  free body.
* The inertia checks (positive semi-definite, up to round-off with a warning; triangle
  inequality) are made on each body's inertia *after* the fixed links are merged into it, the
  data Pinocchio uses; links merged into the base are not checked (their inertia is dropped).
  A negative mass is refused on any link.
* ``<dynamics damping= friction=>`` of a moving joint: damping is the viscous friction Fv and
  friction the Coulomb friction Fc of the joint (:mod:`robosym.friction`; the quantity F);
  negative values are refused.  URDF has no armature (rotor inertia); give it in YAML.
* URDF has no symbolic parameters; gravity is the default (0, 0, -9.81).
* Messages name links and joints by their URDF names (an element without a name is counted
  from 1 in document order, ``link #3``); where a joint number appears it is the number of the
  generalized coordinate, counted from 1.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from xml.etree.ElementTree import Element

import defusedxml
import defusedxml.ElementTree as DET
import numpy as np

from robosym.errors import InputError
from robosym.loaders.common import (
    MAX_LINKS,
    Pose,
    check_finite,
    check_inertia,
    check_mass,
    compose,
    numeric_tensor,
    rotation,
    rpy_matrix,
    structural_warnings,
    translation,
    unit_axis,
)
from robosym.mechanism import Base, Body, Lin, Mechanism, Mimic, snap_array

MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
REFUSED = {
    "planar": "planar joints are not supported; model them as two prismatic and one revolute joint",
}


@dataclass
class _Inertial:
    """Mass, COM and inertia about the COM, numeric, in some frame."""

    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    declared: bool = True  # False: the link has no <inertial> element


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    rotation: np.ndarray
    xyz: np.ndarray
    axis: np.ndarray
    dynamics: tuple[float, float] = (0.0, 0.0)  # <dynamics damping= friction=>: Fv, Fc
    mimic: tuple[str, float, float] | None = None  # (source joint, multiplier, offset)
    limit: bool = False  # a <limit> with a value (ignored: not part of the dynamic model)


# ---------------------------------------------------------------------------------------------
# XML


def parse_xml(text: str) -> Element:
    try:
        root: Element = DET.fromstring(text, forbid_dtd=True)
        return root
    except defusedxml.DefusedXmlException as e:
        raise InputError(
            f"URDF refused: {type(e).__name__} (DTDs and entities are not allowed)"
        ) from None
    except ET.ParseError as e:
        raise InputError(f"XML syntax error: {e}") from None


def _floats(text: str | None, n: int, default: tuple[float, ...], where: str) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    parts = text.split()
    if len(parts) != n:
        raise InputError(f"{where}: expected {n} numbers, got {text!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{where}: {text!r} is not a list of numbers") from None
    return np.array([check_finite(v, where) for v in values])


def _attr(el: Element, name: str, where: str) -> str:
    value = el.get(name)
    if value is None or not value.strip():
        raise InputError(f"{where}: missing attribute {name!r}")
    return value.strip()


def _origin(el: Element, where: str) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, xyz) of an ``<origin>`` child (identity when absent)."""
    o = el.find("origin")
    if o is None:
        return np.eye(3), np.zeros(3)
    xyz = _floats(o.get("xyz"), 3, (0.0, 0.0, 0.0), f"{where} origin xyz")
    rpy = _floats(o.get("rpy"), 3, (0.0, 0.0, 0.0), f"{where} origin rpy")
    return rpy_matrix(rpy), snap_array(xyz)


def _link_inertial(link: Element, where: str) -> _Inertial:
    """The inertial data of a link in the link frame (checked once merged, see _finish)."""
    el = link.find("inertial")
    if el is None:
        return _Inertial(declared=False)
    R, xyz = _origin(el, f"{where} inertial")
    m_el = el.find("mass")
    mass = (
        0.0
        if m_el is None
        else float(_floats(_attr(m_el, "value", f"{where} mass"), 1, (), f"{where} mass")[0])
    )
    check_mass(mass, f"{where} mass")
    i_el = el.find("inertia")
    I = np.zeros((3, 3))
    if i_el is not None:
        v = {
            k: float(_floats(i_el.get(k, "0"), 1, (), f"{where} inertia {k}")[0])
            for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
        }
        I = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
    return _Inertial(mass, xyz, R @ I @ R.T)


def _joint(el: Element, where: str) -> _Joint:
    name = _attr(el, "name", where)
    where = f"joint {name!r}"
    kind = _attr(el, "type", where)
    if kind in REFUSED:
        raise InputError(f"{where}: {REFUSED[kind]}")
    if kind not in MOVING and kind not in ("fixed", "floating"):
        raise InputError(f"{where}: unknown joint type {kind!r}")
    mimic = None
    mimic_el = el.find("mimic")
    if mimic_el is not None:
        source = _attr(mimic_el, "joint", f"{where} mimic")
        k = float(_floats(mimic_el.get("multiplier"), 1, (1.0,), f"{where} mimic multiplier")[0])
        o = float(_floats(mimic_el.get("offset"), 1, (0.0,), f"{where} mimic offset")[0])
        if k == 0.0 and kind in MOVING:
            raise InputError(f"{where}: mimic multiplier 0 makes the joint fixed; declare it "
                             "fixed")
        mimic = (source, k, o)
    parent, child = el.find("parent"), el.find("child")
    if parent is None or child is None:
        raise InputError(f"{where}: needs <parent link=...> and <child link=...>")
    R, xyz = _origin(el, where)
    axis_el = el.find("axis")
    raw_axis = _floats(
        None if axis_el is None else axis_el.get("xyz"), 3, (1.0, 0.0, 0.0), f"{where} axis"
    )
    axis = unit_axis(raw_axis, where) if kind in MOVING else np.array([1.0, 0.0, 0.0])
    if kind == "floating" and mimic is not None:
        raise InputError(f"{where}: a floating joint cannot mimic another")
    return _Joint(
        name, kind, _attr(parent, "link", where), _attr(child, "link", where), R, xyz, axis,
        _dynamics(el, where) if kind in MOVING else (0.0, 0.0), mimic,
        _has_limit(el) if kind in MOVING else False,
    )


def _has_limit(el: Element) -> bool:
    lim = el.find("limit")
    return lim is not None and any(lim.get(k) is not None
                                   for k in ("lower", "upper", "effort", "velocity"))


def _summary(what: str, items: list[str]) -> str:
    """One warning line for a kind: ``what`` and the first five items, then a count."""
    shown = ", ".join(items[:5]) + (f" and {len(items) - 5} more" if len(items) > 5 else "")
    return f"{what}: {shown}"


def _dynamics(el: Element, where: str) -> tuple[float, float]:
    """``<dynamics damping=.. friction=..>``: (viscous Fv, Coulomb Fc), absent values 0."""
    d = el.find("dynamics")
    if d is None:
        return (0.0, 0.0)
    out = []
    for k in ("damping", "friction"):
        v = d.get(k)
        x = 0.0 if v is None else float(_floats(v.strip(), 1, (), f"{where} dynamics {k}")[0])
        if x < 0:
            raise InputError(f"{where}: <dynamics {k}={v}> is negative")
        out.append(x)
    return (out[0], out[1])


# ---------------------------------------------------------------------------------------------
# Tree


def _root(links: list[str], joints: list[_Joint]) -> str:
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


def _children(joints: list[_Joint]) -> dict[str, list[_Joint]]:
    """Child joints of each link in Pinocchio's order (by joint name, byte order)."""
    out: dict[str, list[_Joint]] = {}
    for j in joints:
        out.setdefault(j.parent, []).append(j)
    for v in out.values():
        v.sort(key=lambda j: j.name.encode("utf-8"))
    return out


def _combine(parts: list[_Inertial]) -> _Inertial:
    """Parallel-axis sum of inertial data given in one frame."""
    mass = sum(p.mass for p in parts)
    if mass <= 0.0:
        return _Inertial(0.0, np.zeros(3), sum((p.inertia for p in parts), np.zeros((3, 3))))
    com = sum((p.mass * p.com for p in parts), np.zeros(3)) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - com
        inertia += p.inertia + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return _Inertial(mass, com, inertia)


def _move(part: _Inertial, R: np.ndarray, p: np.ndarray) -> _Inertial:
    """Inertial data expressed in a frame where the original frame has pose (R, p)."""
    return _Inertial(part.mass, R @ part.com + p, R @ part.inertia @ R.T)


def _numeric_pose(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    R, p = pose
    return R, np.array([x.const for x in p])


def mechanism_from_urdf(root_el: Element, text: str) -> Mechanism:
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
    inertials: dict[str, _Inertial] = {}
    for k, el in enumerate(link_els):
        lname = _attr(el, "name", f"link #{k + 1}")
        if lname in inertials:
            raise InputError(f"duplicate link name {lname!r}")
        links.append(lname)
        inertials[lname] = _link_inertial(el, f"link {lname!r}")
    joints = [_joint(el, f"joint #{k + 1}") for k, el in enumerate(root_el.findall("joint"))]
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
    bodies, parts, (base_links, base_parts) = _walk(root, children, inertials)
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
    finished = [_finish(b, _combine(p), warnings) for b, p in zip(bodies, parts, strict=True)]
    mech = Mechanism(
        name=name,
        bodies=finished,
        source_format="urdf",
        source_text=text,
        warnings=warnings,
        mimics=_mimics(joints, [b.joint.name for b in bodies], warnings),
        base=_base(root, _combine(base_parts)),
        gravity=gravity,
        floating=free is not None,
    )
    if free is not None:
        warnings.extend(check_inertia(_combine(base_parts).inertia,
                                      f"base link {root!r} inertia"))
    warnings.extend(structural_warnings(mech))
    return mech


def _count(k: int, noun: str) -> str:
    return f"{k} {noun}" + ("" if k == 1 else "s")


def _carries_mass(part: _Inertial) -> bool:
    return part.mass > 0.0 or bool(np.any(part.inertia))


def _floating_joint(root: str, joints: list[_Joint], children: dict[str, list[_Joint]]
                    ) -> _Joint | None:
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


def _mimics(joints: list[_Joint], moving: list[str], warnings: list[str]) -> list[Mimic]:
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
    joint: _Joint
    parent: int
    origin: Pose
    links: list[str] = field(default_factory=list)  # its link, then the links fixed to it


def _walk(
    root: str, children: dict[str, list[_Joint]], inertials: dict[str, _Inertial]
) -> tuple[list[_Draft], list[list[_Inertial]], tuple[list[str], list[_Inertial]]]:
    """Depth-first walk in Pinocchio's order; moving joints are numbered as they are reached,
    fixed joints merge their child link into the body that carries their parent link."""
    identity: Pose = (np.eye(3), (Lin(), Lin(), Lin()))
    bodies: list[_Draft] = []
    parts: list[list[_Inertial]] = []
    base_parts: list[_Inertial] = [inertials[root]]  # the root link and the links fixed to it
    base_links: list[str] = [root]
    # (joint, body carrying the joint's parent link (-1: base), pose of that link in the body)
    stack: list[tuple[_Joint, int, Pose]] = [
        (j, -1, identity) for j in reversed(children.get(root, []))
    ]
    while stack:
        j, body, pose = stack.pop()
        xyz = (Lin.of(float(j.xyz[0])), Lin.of(float(j.xyz[1])), Lin.of(float(j.xyz[2])))
        jpose = compose(pose, translation(xyz), rotation(j.rotation))
        if j.kind == "fixed":
            child_body, child_pose = body, jpose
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
    return bodies, parts, (base_links, base_parts)


def _finish(draft: _Draft, inertial: _Inertial, warnings: list[str]) -> Body:
    where = f"link {draft.name!r}"
    if len(draft.links) > 1:
        where += " (with the fixed links " + ", ".join(map(repr, draft.links[1:])) + " merged)"
    warnings.extend(check_inertia(inertial.inertia, f"{where} inertia"))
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


def _base(name: str, inertial: _Inertial) -> Base:
    """The root link's merged inertial data (used when the base floats)."""
    return Base(name, Lin.of(inertial.mass), (
        Lin.of(float(inertial.com[0])), Lin.of(float(inertial.com[1])),
        Lin.of(float(inertial.com[2]))), numeric_tensor(snap_array(inertial.inertia)))


def load_urdf_text(text: str) -> Mechanism:
    return mechanism_from_urdf(parse_xml(text), text)
