"""YAML and JSON mechanism documents (``schemas/mechanism.schema.json``) → :class:`Mechanism`.

The robosym body frame is the frame *after* the joint motion, and the pose of body ``i`` in its
parent is ``T(origin)·J(q_i)`` (see :mod:`robosym.core.mechanism`).  Per geometry:

* ``dh`` (standard DH): ``T(i-1,i) = Rz(q+θ0) Tz(d) Tx(a) Rx(α) = [Tz(d) Rz(θ0)]·Rz(q)·F_i``
  with ``F_i = Tx(a_i) Rx(α_i)`` (prismatic: ``Tz(q+d0)`` in place of ``Tz(d)``; the two
  factors commute).  Hence ``origin_i = F_parent · Tz(d_i) Rz(θ_i)`` (``F_base = I``), axis z,
  and DH frame ``i`` = body frame · ``F_i``: the inertial data and closure frames given in DH
  frame ``i`` are moved into the body frame by ``F_i`` (``com_b = R_F com + p_F``,
  ``I_b = R_F I R_Fᵀ``).
* ``mdh`` (modified DH, Khalil–Kleinfinger):
  ``origin_i = Rz(γ) Tz(b) Rx(α) Tx(a) Rz(θ0) Tz(d0)``, axis z; frame ``i`` is the body
  frame.
* ``frame`` (as URDF): ``origin_i = Trans(xyz) Rot(rpy) · J(offset)``, axis as given;
  the link frame is the body frame.

Quantities (lengths, masses, centres of mass, inertias) are numbers or parameter references
``[sign] [factor '*'] name``; angles must be numbers.  Validation happens in three layers:
a scan of every value (finite, ``|x| ≤ 1e12``, string keys), the JSON Schema (draft 2020-12;
messages name the field, e.g. ``link 3 ('l3'): mass``), then semantic checks (names, parents,
cycles, order, parameters, inertia).  Every failure is an :class:`InputError` with one line;
links and closures are counted from 1 and vector components named (``com.y``,
``rpy.roll``, ``inertia row 1 column 2``), see :func:`human_path`.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from robosym.core.mechanism import (
    Base,
    Body,
    Closure,
    Lin,
    Mechanism,
    lin_matvec,
    lin_rotate_tensor,
)
from robosym.errors import InputError
from robosym.loaders.common import (
    ZERO_VEC,
    LinTensor,
    LinVec,
    Pose,
    axis_angle_matrix,
    check_inertia,
    check_mass,
    compose,
    invalid_inertia_warning,
    rot_x,
    rot_z,
    rotation,
    rpy_matrix,
    structural_warnings,
    tensor3,
    translation,
    unit_axis,
    vec_add,
)
from robosym.loaders.document_validation import (
    format_path,
    human_path,
    humanize,
    parse_json,
    parse_yaml,
    scan_values,
    validate_schema,
)

# The reading and validation names stay importable from here.
__all__ = [
    "format_path",
    "human_path",
    "humanize",
    "load_json_text",
    "load_yaml_text",
    "mechanism_from_document",
    "parse_json",
    "parse_yaml",
    "scan_values",
    "validate_schema",
]

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
_REFERENCE = re.compile(
    r"^\s*(?P<sign>[+-])?\s*(?:(?P<coef>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)\s*\*\s*)?"
    r"(?P<name>[A-Za-z_][A-Za-z0-9_]*)\s*$"
)


# ---------------------------------------------------------------------------------------------
# Quantities


@dataclass(frozen=True)
class _Context:
    """What turning a document value into a Lin needs: the declared parameters; and where
    the indefinite inertia tensors accepted as given go (None: they are refused)."""

    parameters: Mapping[str, float]
    invalid_inertia: list[str] | None = None

    def quantity(self, value: Any, where: str) -> Lin:
        """A number or a parameter reference ``[sign] [factor *] name`` as a Lin."""
        if not isinstance(value, str):
            return Lin.of(float(value))
        m = _REFERENCE.match(value)
        if m is None:  # the schema's pattern should have caught it
            raise InputError(f"{where}: {value!r} is neither a number nor a parameter name")
        name = m["name"]
        if name not in self.parameters:
            raise InputError(f"{where}: unknown parameter {name!r} (declare it under 'parameters')")
        coef = float(m["coef"]) if m["coef"] else 1.0
        if m["sign"] == "-":
            coef = -coef
        return Lin.combine([(coef, Lin.of(name))])

    def nominal(self, x: Lin) -> float:
        return x.value(self.parameters)

    def vector(self, values: Sequence[Any] | None, where: str) -> LinVec:
        if values is None:
            return ZERO_VEC
        a, b, c = (self.quantity(v, f"{where}[{i}]") for i, v in enumerate(values))
        return (a, b, c)

    def tensor(self, value: Any, where: str) -> LinTensor:
        """Inertia as a 3×3 matrix or {xx, yy, zz, xy, xz, yz}; zero when absent."""
        if value is None:
            rows = [[Lin()] * 3 for _ in range(3)]
        elif isinstance(value, dict):
            q = {k: self.quantity(v, f"{where}.{k}") for k, v in value.items()}
            z = Lin()
            xy, xz, yz = q.get("xy", z), q.get("xz", z), q.get("yz", z)
            rows = [[q["xx"], xy, xz], [xy, q["yy"], yz], [xz, yz, q["zz"]]]
        else:
            rows = [
                [self.quantity(v, f"{where}[{i}][{j}]") for j, v in enumerate(row)]
                for i, row in enumerate(value)
            ]
            for i in range(3):
                for j in range(i + 1, 3):
                    if rows[i][j].terms != rows[j][i].terms:
                        raise InputError(
                            f"{where}: inertia tensor is not symmetric "
                            f"([{i}][{j}] and [{j}][{i}] differ)"
                        )
        return tensor3(rows)

    def numeric_tensor(self, I: LinTensor) -> np.ndarray:
        return np.array([[self.nominal(x) for x in row] for row in I])


# ---------------------------------------------------------------------------------------------
# Names, parents and order


@dataclass(frozen=True)
class _Link:
    index: int
    data: Mapping[str, Any]
    where: str
    name: str
    joint: str
    kind: str
    parent: int  # 0-based index, -1 for the base


def _check_unique(names: Sequence[str], what: str, path: str, reserve_base: bool) -> None:
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if reserve_base and name == "base":
            raise InputError(f"{path}[{i}]: the {what} name 'base' is reserved for the fixed base")
        if name in seen:
            raise InputError(
                f"{path}[{i}]: duplicate {what} name {name!r} (also that of link {seen[name] + 1})"
            )
        seen[name] = i


def _resolve_links(raw: Sequence[Mapping[str, Any]]) -> list[_Link]:
    """Names, joint names and parent indices, with duplicates, unknown parents, cycles and
    parents listed after their children refused."""
    names = [str(d["name"]) for d in raw]
    _check_unique(names, "link", "links", reserve_base=True)
    joints = [str(d.get("joint", f"joint{i + 1}")) for i, d in enumerate(raw)]
    _check_unique(joints, "joint", "links", reserve_base=False)
    index = {n: i for i, n in enumerate(names)}
    parents: list[int] = []
    for i, d in enumerate(raw):
        parent = d.get("parent", names[i - 1] if i > 0 else "base")
        if parent == "base":
            parents.append(-1)
        elif parent in index:
            parents.append(index[parent])
        else:
            raise InputError(f"links[{i}].parent: unknown link {parent!r}")
    _check_acyclic(names, parents)
    for i, p in enumerate(parents):
        if p > i:
            raise InputError(
                f"links[{i}]: link {names[i]!r} is listed before its parent {names[p]!r}; "
                "list every parent before its children"
            )
    return [
        _Link(i, d, f"links[{i}]", names[i], joints[i], str(d.get("type", "revolute")), parents[i])
        for i, d in enumerate(raw)
    ]


def _check_acyclic(names: Sequence[str], parents: Sequence[int]) -> None:
    """Every chain of parents must reach the base."""
    reaches_base = [False] * len(names)
    for start in range(len(names)):
        path: list[int] = []
        on_path: set[int] = set()
        i = start
        while i >= 0 and not reaches_base[i]:
            if i in on_path:
                loop = path[path.index(i) :]
                raise InputError(
                    "links: parents form a cycle "
                    + " -> ".join(repr(names[k]) for k in [*loop, i])
                    + "; a loop must be cut and declared under 'closures'"
                )
            path.append(i)
            on_path.add(i)
            i = parents[i]
        for k in path:
            reaches_base[k] = True


# ---------------------------------------------------------------------------------------------
# Geometry per convention


@dataclass(frozen=True)
class _Placement:
    """Joint origin in the parent's body frame, joint axis, and the pose of the document's
    link frame in the body frame (where inertial data and closure frames are given)."""

    origin: Pose
    axis: np.ndarray
    link_frame: Pose


Z_AXIS = np.array([0.0, 0.0, 1.0])
IDENTITY: Pose = (np.eye(3), ZERO_VEC)


def _tz(d: Lin) -> Pose:
    return translation((Lin(), Lin(), d))


def _tx(a: Lin) -> Pose:
    return translation((a, Lin(), Lin()))


def _placement_dh(link: _Link, ctx: _Context, parent_frame: Pose) -> _Placement:
    d = link.data
    w = link.where
    origin = compose(
        parent_frame,
        _tz(ctx.quantity(d.get("d", 0.0), f"{w}.d")),
        rotation(rot_z(d.get("theta", 0.0))),
    )
    frame = compose(
        _tx(ctx.quantity(d.get("a", 0.0), f"{w}.a")), rotation(rot_x(d.get("alpha", 0.0)))
    )
    return _Placement(origin, Z_AXIS, frame)


def _placement_mdh(link: _Link, ctx: _Context) -> _Placement:
    d = link.data
    w = link.where
    origin = compose(
        rotation(rot_z(d.get("gamma", 0.0))),
        _tz(ctx.quantity(d.get("b", 0.0), f"{w}.b")),
        rotation(rot_x(d.get("alpha", 0.0))),
        _tx(ctx.quantity(d.get("a", 0.0), f"{w}.a")),
        rotation(rot_z(d.get("theta", 0.0))),
        _tz(ctx.quantity(d.get("d", 0.0), f"{w}.d")),
    )
    return _Placement(origin, Z_AXIS, IDENTITY)


def _placement_frame(link: _Link, ctx: _Context) -> _Placement:
    d = link.data
    w = link.where
    axis = unit_axis(d["axis"], f"{w}.axis")
    offset = d.get("offset", 0.0)
    if link.kind == "revolute":
        if isinstance(offset, str):
            raise InputError(
                f"{w}.offset: a revolute offset is an angle and must be a number, got {offset!r}"
            )
        motion = rotation(axis_angle_matrix(axis, float(offset)))
    else:
        o = ctx.quantity(offset, f"{w}.offset")
        motion = translation(tuple(o.scale(float(c)) for c in axis))
    origin = compose(
        translation(ctx.vector(d.get("xyz"), f"{w}.xyz")),
        rotation(rpy_matrix(d.get("rpy", (0.0, 0.0, 0.0)))),
        motion,
    )
    return _Placement(origin, axis, IDENTITY)


def _placements(geometry: str, links: Sequence[_Link], ctx: _Context) -> list[_Placement]:
    out: list[_Placement] = []
    for link in links:
        if geometry == "dh":
            parent_frame = IDENTITY if link.parent < 0 else out[link.parent].link_frame
            out.append(_placement_dh(link, ctx, parent_frame))
        elif geometry == "mdh":
            out.append(_placement_mdh(link, ctx))
        else:
            out.append(_placement_frame(link, ctx))
    return out


# ---------------------------------------------------------------------------------------------
# Bodies and closures


def _body(link: _Link, place: _Placement, ctx: _Context, warnings: list[str]) -> Body:
    d = link.data
    w = link.where
    mass = ctx.quantity(d["mass"], f"{w}.mass")
    check_mass(ctx.nominal(mass), f"{w}.mass")
    com = ctx.vector(d.get("com"), f"{w}.com")
    inertia = ctx.tensor(d.get("inertia"), f"{w}.inertia")
    warnings.extend(check_inertia(ctx.numeric_tensor(inertia), f"{w}.inertia",
                                  ctx.invalid_inertia))
    R_F, p_F = place.link_frame
    R0, p0 = place.origin
    fr = d.get("friction") or {}
    armature = ctx.quantity(d.get("armature", 0.0), f"{w}.armature")
    viscous = ctx.quantity(fr.get("viscous", 0.0), f"{w}.friction.viscous")
    coulomb = ctx.quantity(fr.get("coulomb", 0.0), f"{w}.friction.coulomb")
    for x, what in ((armature, "armature"), (viscous, "friction.viscous"),
                    (coulomb, "friction.coulomb")):
        if ctx.nominal(x) < 0:
            raise InputError(f"{w}.{what}: {ctx.nominal(x):g} is negative")
    return Body(
        name=link.name,
        joint_name=link.joint,
        joint_kind="prismatic" if link.kind == "prismatic" else "revolute",
        parent=link.parent,
        origin_rotation=R0,
        origin_translation=p0,
        axis=place.axis,
        mass=mass,
        com=vec_add(lin_matvec(R_F, com), p_F),
        inertia=lin_rotate_tensor(R_F, inertia),  # type: ignore[arg-type]
        viscous=viscous,
        coulomb=coulomb,
        friction_offset=ctx.quantity(fr.get("offset", 0.0), f"{w}.friction.offset"),
        armature=armature,
    )


def _closure_end(
    end: Mapping[str, Any],
    where: str,
    index: Mapping[str, int],
    places: Sequence[_Placement],
    ctx: _Context,
) -> tuple[int, Pose]:
    body = end["body"]
    if body == "base":
        i = -1
    elif body in index:
        i = index[body]
    else:
        raise InputError(f"{where}.body: unknown link {body!r}")
    local = compose(
        translation(ctx.vector(end.get("xyz"), f"{where}.xyz")),
        rotation(rpy_matrix(end.get("rpy", (0.0, 0.0, 0.0)))),
    )
    frame = IDENTITY if i < 0 else places[i].link_frame
    return i, compose(frame, local)


def _closures(
    raw: Sequence[Mapping[str, Any]],
    links: Sequence[_Link],
    places: Sequence[_Placement],
    ctx: _Context,
) -> list[Closure]:
    index = {link.name: link.index for link in links}
    names = [str(c.get("name", f"closure{k + 1}")) for k, c in enumerate(raw)]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError(f"closures: duplicate closure name {dup!r}")
    out = []
    for k, c in enumerate(raw):
        w = f"closures[{k}]"
        a, (Ra, pa) = _closure_end(c["a"], f"{w}.a", index, places, ctx)
        b, (Rb, pb) = _closure_end(c["b"], f"{w}.b", index, places, ctx)
        if a == b:
            raise InputError(f"{w}: both ends are on the same body {c['a']['body']!r}")
        out.append(Closure(names[k], c["type"], a, Ra, pa, b, Rb, pb))
    return out


def _used_parameters(bodies: Sequence[Body], closures: Sequence[Closure]) -> set[str]:
    def lins() -> Iterator[Lin]:
        for b in bodies:
            yield from b.origin_translation
            yield b.mass
            yield from b.com
            for row in b.inertia:
                yield from row
            yield from b.joint_terms
        for c in closures:
            yield from c.translation_a
            yield from c.translation_b

    return {name for x in lins() for name, _ in x.terms}


def mechanism_from_document(doc: Any, source_format: str, source_text: str,
                            accept_invalid_inertia: bool = False) -> Mechanism:
    """Validate a parsed document and convert it (see the module docstring).  Messages and
    warnings count links and closures from 1 (:func:`human_path`).  ``accept_invalid_inertia``:
    indefinite inertia tensors are loaded as given, with one warning."""
    try:
        mech = _mechanism_from_document(doc, source_format, source_text,
                                        accept_invalid_inertia)
    except InputError as e:
        raise InputError(humanize(str(e), doc)) from None
    mech.warnings[:] = [humanize(w, doc) for w in mech.warnings]
    return mech


def _mechanism_from_document(doc: Any, source_format: str, source_text: str,
                             accept_invalid_inertia: bool = False) -> Mechanism:
    scan_values(doc)
    validate_schema(doc)
    parameters = {str(k): float(v) for k, v in doc.get("parameters", {}).items()}
    ctx = _Context(parameters, [] if accept_invalid_inertia else None)
    links = _resolve_links(doc["links"])
    places = _placements(doc["geometry"], links, ctx)
    warnings: list[str] = []
    bodies = [_body(link, place, ctx, warnings) for link, place in zip(links, places, strict=True)]
    closures = _closures(doc.get("closures", []), links, places, ctx)
    base_doc = doc.get("base", {})
    base = _base(base_doc, ctx, warnings)
    warnings.extend(invalid_inertia_warning(ctx.invalid_inertia or []))
    used = _used_parameters(bodies, closures)
    if base_doc.get("floating"):
        used |= {n for x in (base.mass, *base.com, *(y for r in base.inertia for y in r))
                 for n, _ in x.terms}
    unused = sorted(set(parameters) - used)
    if unused:
        warnings.append(f"parameters: {', '.join(unused)} not used")
    mech = Mechanism(
        name=str(doc["name"]),
        bodies=bodies,
        gravity=np.array([float(g) for g in doc.get("gravity", DEFAULT_GRAVITY)]),
        parameters=parameters,
        closures=closures,
        source_format=source_format,
        source_text=source_text,
        warnings=warnings,
        floating=bool(base_doc.get("floating", False)),
        base=base,
    )
    if mech.floating and mech.closures:
        raise InputError("base.floating: a floating base is not formed for closed chains yet")
    warnings.extend(structural_warnings(mech))
    return mech


def _base(d: Mapping[str, Any], ctx: _Context, warnings: list[str]) -> Base:
    """The base's inertial data (``base:``; zero when absent), used when it floats."""
    mass = ctx.quantity(d.get("mass", 0.0), "base.mass")
    check_mass(ctx.nominal(mass), "base.mass")
    inertia = ctx.tensor(d.get("inertia"), "base.inertia")
    if d.get("floating"):
        warnings.extend(check_inertia(ctx.numeric_tensor(inertia), "base.inertia",
                                      ctx.invalid_inertia))
    return Base("base", mass, ctx.vector(d.get("com"), "base.com"), inertia)


def load_yaml_text(text: str, accept_invalid_inertia: bool = False) -> Mechanism:
    return mechanism_from_document(parse_yaml(text), "yaml", text, accept_invalid_inertia)


def load_json_text(text: str, accept_invalid_inertia: bool = False) -> Mechanism:
    return mechanism_from_document(parse_json(text), "json", text, accept_invalid_inertia)
