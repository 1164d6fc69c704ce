"""URDF XML → plain records: each ``<link>``'s inertial data (:class:`Inertial`) and each
``<joint>`` (:class:`UrdfJoint`), checked one element at a time; :mod:`robosym.loaders.urdf`
builds the tree and the :class:`~robosym.core.mechanism.Mechanism` from them.

Parsed with ``defusedxml`` (DTDs, entities and external references refused).  Messages name
links and joints by their URDF names.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from xml.etree.ElementTree import Element

import defusedxml
import defusedxml.ElementTree as DET
import numpy as np

from robosym.core.mechanism import snap_array
from robosym.errors import InputError
from robosym.loaders.common import check_finite, check_mass, rpy_matrix, unit_axis

MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
REFUSED = {
    "planar": "planar joints are not supported; model them as two prismatic and one revolute joint",
}


@dataclass
class Inertial:
    """Mass, COM and inertia about the COM, numeric, in some frame."""

    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    declared: bool = True  # False: the link has no <inertial> element


@dataclass(frozen=True)
class UrdfJoint:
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


def attribute(el: Element, name: str, where: str) -> str:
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


def link_inertial(link: Element, where: str) -> Inertial:
    """The inertial data of a link in the link frame (checked once merged, see _finish)."""
    el = link.find("inertial")
    if el is None:
        return Inertial(declared=False)
    R, xyz = _origin(el, f"{where} inertial")
    m_el = el.find("mass")
    mass = (
        0.0
        if m_el is None
        else float(_floats(attribute(m_el, "value", f"{where} mass"), 1, (), f"{where} mass")[0])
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
    return Inertial(mass, xyz, R @ I @ R.T)


def read_joint(el: Element, where: str) -> UrdfJoint:
    name = attribute(el, "name", where)
    where = f"joint {name!r}"
    kind = attribute(el, "type", where)
    if kind in REFUSED:
        raise InputError(f"{where}: {REFUSED[kind]}")
    if kind not in MOVING and kind not in ("fixed", "floating"):
        raise InputError(f"{where}: unknown joint type {kind!r}")
    mimic = None
    mimic_el = el.find("mimic")
    if mimic_el is not None:
        source = attribute(mimic_el, "joint", f"{where} mimic")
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
    return UrdfJoint(
        name, kind, attribute(parent, "link", where), attribute(child, "link", where), R, xyz, axis,
        _dynamics(el, where) if kind in MOVING else (0.0, 0.0), mimic,
        _has_limit(el) if kind in MOVING else False,
    )


def _has_limit(el: Element) -> bool:
    lim = el.find("limit")
    return lim is not None and any(lim.get(k) is not None
                                   for k in ("lower", "upper", "effort", "velocity"))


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
