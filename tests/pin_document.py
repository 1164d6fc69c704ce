"""An independent Pinocchio model built straight from a mechanism document (a dict).

This does not use robosym's conversion: it places Pinocchio joints with a *different* split
of each link transform, so agreement with ``pinref.model_from_mechanism(load(...))`` checks
the loaders' frame and inertia conversions.

* ``dh``: ``T(i-1,i) = Rz(θ0) · J(q) · X_i`` with ``X_i = Tz(d) Tx(a) Rx(α)``, J = Rz(q)
  (revolute) or Tz(q) (prismatic, d is then the offset d0).  The Pinocchio joint frame is DH
  frame i-1 turned by Rz(θ0) and moved by J; DH frame i is joint frame · X_i.  Child
  placement = X_parent · Rz(θ0_child); the inertia given in DH frame i is ``X_i.act(I)``.
* ``mdh``: ``T = P · J(q) · X`` with ``P = Rz(γ) Tz(b) Rx(α) Tx(a)``, ``X = Rz(θ0) Tz(d0)``.
* ``frame``: ``T = Trans(xyz) Rot(rpy) · Offset · J(q)`` with the joint axis as given.

Parameter references ('l1', '-d3', '0.5*l2') are evaluated with the nominal values.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

Frame = tuple[int, pin.SE3]


def _num(x: Any, params: Mapping[str, float]) -> float:
    if isinstance(x, str):
        return float(eval(x, {"__builtins__": {}}, dict(params)))  # test helper, trusted input
    return float(x)


def _vec(v: Any, params: Mapping[str, float]) -> np.ndarray:
    return np.zeros(3) if v is None else np.array([_num(x, params) for x in v])


def _rx(t: float) -> pin.SE3:
    return pin.SE3(pin.utils.rotate("x", t), np.zeros(3))


def _rz(t: float) -> pin.SE3:
    return pin.SE3(pin.utils.rotate("z", t), np.zeros(3))


def _tr(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z]))


def _inertia(link: Mapping[str, Any], params: Mapping[str, float]) -> pin.Inertia:
    raw = link.get("inertia")
    if raw is None:
        I = np.zeros((3, 3))
    elif isinstance(raw, dict):
        g = {k: _num(raw.get(k, 0.0), params) for k in ("xx", "yy", "zz", "xy", "xz", "yz")}
        I = np.array(
            [[g["xx"], g["xy"], g["xz"]], [g["xy"], g["yy"], g["yz"]], [g["xz"], g["yz"], g["zz"]]]
        )
    else:
        I = np.array([[_num(x, params) for x in row] for row in raw])
    return pin.Inertia(_num(link["mass"], params), _vec(link.get("com"), params), I)


def _split(
    geometry: str, link: Mapping[str, Any], params: Mapping[str, float]
) -> tuple[pin.SE3, pin.JointModel, pin.SE3]:
    """(P, joint model, X) with T(parent link frame, link frame) = P · J(q) · X."""
    prismatic = link.get("type", "revolute") == "prismatic"
    g = lambda k: _num(link.get(k, 0.0), params)  # noqa: E731
    if geometry == "dh":
        P = _rz(g("theta"))
        X = _tr(0, 0, g("d")) * _tr(g("a"), 0, 0) * _rx(g("alpha"))
        return P, pin.JointModelPZ() if prismatic else pin.JointModelRZ(), X
    if geometry == "mdh":
        P = _rz(g("gamma")) * _tr(0, 0, g("b")) * _rx(g("alpha")) * _tr(g("a"), 0, 0)
        X = _rz(g("theta")) * _tr(0, 0, g("d"))
        return P, pin.JointModelPZ() if prismatic else pin.JointModelRZ(), X
    axis = np.array(link["axis"], dtype=float)
    axis /= np.linalg.norm(axis)
    rpy = link.get("rpy", [0.0, 0.0, 0.0])
    P = pin.SE3(pin.rpy.rpyToMatrix(*map(float, rpy)), _vec(link.get("xyz"), params))
    offset = _num(link.get("offset", 0.0), params)
    if prismatic:
        P = P * pin.SE3(np.eye(3), offset * axis)
        joint = pin.JointModelPrismaticUnaligned(axis)
    else:
        P = P * pin.SE3(pin.AngleAxis(offset, axis).matrix(), np.zeros(3))
        joint = pin.JointModelRevoluteUnaligned(axis)
    return P, joint, pin.SE3.Identity()


def file_model(path: str | Path) -> pin.Model:
    """Pinocchio's model of a mechanism file: ``buildModelFromUrdf`` for a URDF, this
    module's independent conversion of a YAML/JSON document otherwise."""
    path = Path(path)
    if path.suffix == ".urdf":
        return pin.buildModelFromUrdf(str(path.resolve()))
    import yaml

    return build_model(yaml.safe_load(path.read_text()))[0]


def build_model(doc: Mapping[str, Any]) -> tuple[pin.Model, list[tuple[str, Frame, Frame]]]:
    """The Pinocchio model of a document and its closures as (kind, frame a, frame b), each
    frame a (Pinocchio joint id, placement in that joint's frame) pair (joint id 0: universe)."""
    params = {str(k): float(v) for k, v in doc.get("parameters", {}).items()}
    geometry = doc["geometry"]
    model = pin.Model()
    model.gravity = pin.Motion(np.array(doc.get("gravity", [0.0, 0.0, -9.81]), float), np.zeros(3))
    ids: dict[str, int] = {"base": 0}
    X_of: dict[str, pin.SE3] = {"base": pin.SE3.Identity()}
    base = doc.get("base", {})
    if base.get("floating"):  # the base floats: Pinocchio's free-flyer, its own inertia
        ids["base"] = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(),
                                     "root_joint")
        model.appendBodyToJoint(ids["base"], _inertia(base, params), pin.SE3.Identity())
    previous = "base"
    for k, link in enumerate(doc["links"]):
        parent = link.get("parent", previous)
        P, joint, X = _split(geometry, link, params)
        jid = model.addJoint(
            ids[parent], joint, X_of[parent] * P, str(link.get("joint", f"joint{k + 1}"))
        )
        model.appendBodyToJoint(jid, X.act(_inertia(link, params)), pin.SE3.Identity())
        ids[link["name"]] = jid
        X_of[link["name"]] = X
        previous = link["name"]
    closures = []
    for c in doc.get("closures", []):
        ends = []
        for end in (c["a"], c["b"]):
            rpy = end.get("rpy", [0.0, 0.0, 0.0])
            local = pin.SE3(pin.rpy.rpyToMatrix(*map(float, rpy)), _vec(end.get("xyz"), params))
            ends.append((ids[end["body"]], X_of[end["body"]] * local))
        closures.append((c["type"], ends[0], ends[1]))
    return model, closures


def rnea_gravity_inertia(
    model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(H(q) symmetric, hG(q), rnea(q, v, a))."""
    data = model.createData()
    H = pin.crba(model, data, q).copy()
    H = np.triu(H) + np.triu(H, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    tau = pin.rnea(model, data, q, v, a).copy()
    return H, g, tau
