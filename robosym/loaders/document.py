"""YAML and JSON mechanism documents (``schemas/mechanism.schema.json``) → :class:`Mechanism`.

The robosym body frame is the frame *after* the joint motion, and the pose of body ``i`` in its
parent is ``T(origin)·J(q_i)`` (see :mod:`robosym.mechanism`).  Per geometry:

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

import json
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import yaml

from robosym.errors import InputError
from robosym.loaders.common import (
    MAX_LINKS,
    ZERO_VEC,
    LinTensor,
    LinVec,
    Pose,
    axis_angle_matrix,
    check_finite,
    check_inertia,
    check_mass,
    compose,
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
from robosym.mechanism import Body, Closure, Lin, Mechanism, lin_matvec, lin_rotate_tensor

SCHEMA_NAME = "mechanism.schema.json"
# The schema lives in the repository's schemas/; an installed package may carry a copy in
# robosym/schemas/ (pyproject's package data).
SCHEMA_CANDIDATES = (
    Path(__file__).resolve().parents[2] / "schemas" / SCHEMA_NAME,
    Path(__file__).resolve().parents[1] / "schemas" / SCHEMA_NAME,
)
MAX_NODES = 1_000_000
MAX_COLLECTIONS = 50_000  # lists and mappings: a link needs fewer than ten
MAX_DEPTH = 64  # nesting of a mechanism document is < 10; a recursive alias is infinite
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
_REFERENCE = re.compile(
    r"^\s*(?P<sign>[+-])?\s*(?:(?P<coef>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)\s*\*\s*)?"
    r"(?P<name>[A-Za-z_][A-Za-z0-9_]*)\s*$"
)


# ---------------------------------------------------------------------------------------------
# Parsing and the value scan


class _SafeLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """``yaml.SafeLoader`` (no object construction; libyaml's C parser when PyYAML has it,
    which parses a large document an order of magnitude faster) that also reads YAML 1.2
    floats such as ``1e5`` and ``2.5E3``, which YAML 1.1 (and so PyYAML) would read as
    strings."""


_SafeLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _check_yaml_events(text: str) -> None:
    """Walk the parser's event stream (flat, no recursion) before composing: refuse nesting
    deeper than MAX_DEPTH — libyaml's composer recurses in C and would overflow the stack —
    and more than MAX_NODES nodes, before any tree is built."""
    depth = collections = 0
    starts = (yaml.SequenceStartEvent, yaml.MappingStartEvent)
    ends = (yaml.SequenceEndEvent, yaml.MappingEndEvent)
    for count, event in enumerate(yaml.parse(text, Loader=_SafeLoader), start=1):
        if count > 2 * MAX_NODES:
            raise InputError(f"document has more than {MAX_NODES} values")
        if isinstance(event, starts):
            depth += 1
            collections += 1
            if collections > MAX_COLLECTIONS:
                raise InputError(
                    f"document has more than {MAX_COLLECTIONS} lists and mappings "
                    f"(a mechanism has at most {MAX_LINKS} links)")
            if depth > MAX_DEPTH:
                raise InputError(f"document is nested more than {MAX_DEPTH} levels deep")
        elif isinstance(event, ends):
            depth -= 1


def parse_yaml(text: str) -> Any:
    """Safe YAML loading with syntax errors turned into one-line :class:`InputError`."""
    try:
        _check_yaml_events(text)
        return yaml.load(text, Loader=_SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown place"
        raise InputError(f"YAML syntax error at {where}: {e.problem or e.context}") from None
    except yaml.YAMLError as e:
        raise InputError(f"YAML error: {e}") from None


def parse_json(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(
            f"JSON syntax error at line {e.lineno}, column {e.colno}: {e.msg}"
        ) from None
    except RecursionError:
        raise InputError("JSON document nested too deeply") from None


def format_path(path: Sequence[Any]) -> str:
    """``['links', 2, 'mass']`` → ``links[2].mass`` (``document`` for the root): the internal,
    0-based spelling; every message shows :func:`human_path` of it."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "document"


_PATH = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\]|\.[A-Za-z_][A-Za-z0-9_]*)*$")
_TOKEN = re.compile(r"\.?([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")
_COMPONENTS = {
    "com": ("x", "y", "z"),
    "xyz": ("x", "y", "z"),
    "axis": ("x", "y", "z"),
    "gravity": ("x", "y", "z"),
    "rpy": ("roll", "pitch", "yaw"),
}


def _entry_name(doc: Any, key: str, i: int) -> str | None:
    items = doc.get(key) if isinstance(doc, dict) else None
    if isinstance(items, list) and i < len(items) and isinstance(items[i], dict):
        name = items[i].get("name")
        if isinstance(name, str) and name.strip() and len(name) <= 100:
            return name
    return None


def human_path(raw: str, doc: Any = None) -> str:
    """The internal path ``links[1].com[2]`` as a person reads it, everything counted from 1:
    ``link 2 ('b'): com.z``; ``closures[0].a.rpy[0]`` → ``closure 1: a.rpy.roll``; inertia
    entries ``inertia[0][1]`` → ``inertia row 1 column 2``.  Anything else is unchanged."""
    if not _PATH.match(raw):
        return raw
    tokens = [(k, None if i is None or i == "" else int(i)) for k, i in _TOKEN.findall(raw)]
    head = ""
    if len(tokens) >= 2 and tokens[0][0] in ("links", "closures") and tokens[1][1] is not None:
        key, entry = tokens[0][0], tokens[1][1]
        name = _entry_name(doc, key, entry)
        head = f"{'link' if key == 'links' else 'closure'} {entry + 1}"
        head += f" ({name!r})" if name is not None else ""
        tokens = tokens[2:]
    parts: list[str] = []
    last = ""
    for key, i in tokens:
        if i is None:
            parts.append(key)
            last = key
        elif last in _COMPONENTS and i < 3:
            parts[-1] += "." + _COMPONENTS[last][i]
            last = ""
        elif last == "inertia":
            parts[-1] += f" row {i + 1}"
            last = "inertia row"
        elif last == "inertia row":
            parts[-1] += f" column {i + 1}"
            last = ""
        else:
            parts[-1 if parts else 0:] = [(parts[-1] if parts else "") + f" item {i + 1}"]
            last = ""
    body = ".".join(parts)
    if head:
        return f"{head}: {body}" if body else head
    return body or raw


def humanize(message: str, doc: Any = None) -> str:
    """A message whose leading field path (before the first ': ') is made 1-based."""
    head, sep, rest = message.partition(": ")
    return f"{human_path(head, doc)}{sep}{rest}" if sep else human_path(message, doc)


def scan_values(doc: Any) -> None:
    """Refuse non-finite or absurd numbers, non-string keys and strings that are not valid
    Unicode (a JSON lone surrogate) anywhere in the document.

    Iterative, with a node budget (YAML aliases can make a small text a huge tree) and a depth
    limit (a recursive alias makes an infinitely deep one); a node's path is kept as a
    parent link and only spelled out for an error message.
    """
    Path_ = tuple[Any, Any] | None  # (parent path, key)

    def spelled(p: Path_) -> str:
        keys: list[Any] = []
        while p is not None:
            p, k = p
            keys.append(k)
        return format_path(keys[::-1])

    def check_text(x: str, p: Path_) -> None:
        try:
            x.encode("utf-8")
        except UnicodeEncodeError:
            raise InputError(f"{spelled(p)}: text is not valid Unicode "
                             "(a lone surrogate such as \\ud800)") from None

    stack: list[tuple[Any, Path_, int]] = [(doc, None, 0)]
    visited = 0
    while stack:
        node, path, depth = stack.pop()
        visited += 1
        if visited > MAX_NODES:
            raise InputError(f"document has more than {MAX_NODES} values")
        if depth > MAX_DEPTH:
            raise InputError(f"{spelled(path)}: nested more than {MAX_DEPTH} levels deep "
                             "(a recursive YAML alias?)")
        if isinstance(node, dict):
            for k, v in node.items():
                if not isinstance(k, str):
                    raise InputError(f"{spelled(path)}: key {k!r} is not a string")
                check_text(k, path)
                stack.append((v, (path, k), depth + 1))
        elif isinstance(node, list):
            stack.extend((v, (path, i), depth + 1) for i, v in enumerate(node))
        elif isinstance(node, str):
            check_text(node, path)
        elif isinstance(node, (int, float)) and not isinstance(node, bool):
            check_finite(float(node), spelled(path))


@lru_cache(maxsize=1)
def _validator() -> jsonschema.Draft202012Validator:
    path = next((p for p in SCHEMA_CANDIDATES if p.is_file()), SCHEMA_CANDIDATES[0])
    schema = json.loads(path.read_text(encoding="utf-8"))
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _short(x: Any, limit: int = 80) -> str:
    s = repr(x)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def _allowed_keys(schema: Any) -> list[str]:
    """The property names a schema (and the definition it ``$ref``s) allows."""
    keys: list[str] = []
    while isinstance(schema, dict):
        keys += [k for k in schema.get("properties", {}) if k not in keys]
        ref = schema.get("$ref", "")
        schema = _validator().schema.get("$defs", {}).get(ref.rpartition("/")[2]) if ref else None
    return keys


def _branch_errors(error: jsonschema.ValidationError) -> list[list[jsonschema.ValidationError]]:
    """The errors of each oneOf/anyOf branch whose type fits the instance."""
    branches: dict[Any, list[jsonschema.ValidationError]] = {}
    for e in error.context or []:
        branches.setdefault(e.schema_path[0] if e.schema_path else None, []).append(e)
    return [
        errs for errs in branches.values()
        if not any(e.validator == "type" and not e.relative_path for e in errs)
    ]


def _deepest(error: jsonschema.ValidationError) -> jsonschema.ValidationError:
    """Descend through oneOf/anyOf into the one branch that fits the instance's type."""
    while error.validator in ("oneOf", "anyOf") and error.context:
        fitting = _branch_errors(error)
        if len(fitting) != 1:
            break
        errs = fitting[0]
        unknown = [
            e for e in errs if e.validator in ("additionalProperties", "unevaluatedProperties")
        ]
        error = unknown[0] if unknown else jsonschema.exceptions.best_match(errs)
    return error


def _message(error: jsonschema.ValidationError) -> str:
    """What is wrong, in words, for the error kinds a person makes most."""
    schema = error.schema if isinstance(error.schema, dict) else {}
    instance = error.instance
    if error.validator in ("oneOf", "anyOf") and schema.get("$comment") == "inertia":
        return (
            f"{_short(instance)} is neither a 3×3 matrix (a list of 3 rows of 3 numbers) nor "
            "a mapping {xx, yy, zz, xy, xz, yz}"
        )
    if error.validator in ("additionalProperties", "unevaluatedProperties") and isinstance(
        instance, dict
    ):
        allowed = _allowed_keys(schema)
        unknown = [k for k in instance if k not in allowed]
        if unknown:
            keys = ", ".join(map(repr, unknown))
            return (
                f"unknown key{'s' if len(unknown) > 1 else ''} {keys}; "
                f"the keys allowed here are {', '.join(allowed)}"
            )
    if error.validator in ("minItems", "maxItems") and isinstance(instance, list):
        n = schema.get("minItems") if schema.get("minItems") == schema.get("maxItems") else None
        if n is not None:
            return f"{error.message} ({len(instance)} items, expected {n})"
    if error.validator == "type" and schema.get("$comment") == "quantity":
        return f"{_short(instance)} is not a number (nor a parameter reference)"
    if error.validator == "pattern" and schema.get("$comment") == "quantity":
        return (
            f"{_short(instance)} is neither a number nor a parameter reference "
            "('name', '-name' or 'k*name')"
        )
    return str(error.message)


def validate_schema(doc: Any) -> None:
    """JSON Schema validation; the most relevant error, prefixed by its field path."""
    links = doc.get("links") if isinstance(doc, dict) else None
    if isinstance(links, list) and len(links) > MAX_LINKS:
        raise InputError(f"links: too many links ({len(links)} > {MAX_LINKS})")
    error = jsonschema.exceptions.best_match(_validator().iter_errors(doc))
    if error is None:
        return
    error = _deepest(error)
    path = format_path(list(error.absolute_path))
    if (
        error.validator == "type"
        and isinstance(error.schema, dict)
        and error.schema.get("$comment") == "angle"
        and isinstance(error.instance, str)
    ):
        raise InputError(
            f"{path}: angles and axes must be numbers, got {_short(error.instance)} "
            "(rotations are numeric; a parameter cannot be used here)"
        )
    message = _message(error)
    if len(message) > 240:
        message = message[:237] + "..."
    raise InputError(f"{path}: {message}")


# ---------------------------------------------------------------------------------------------
# Quantities


@dataclass(frozen=True)
class _Context:
    """What turning a document value into a Lin needs: the declared parameters."""

    parameters: Mapping[str, float]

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
    warnings.extend(check_inertia(ctx.numeric_tensor(inertia), f"{w}.inertia"))
    R_F, p_F = place.link_frame
    R0, p0 = place.origin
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
        for c in closures:
            yield from c.translation_a
            yield from c.translation_b

    return {name for x in lins() for name, _ in x.terms}


def mechanism_from_document(doc: Any, source_format: str, source_text: str) -> Mechanism:
    """Validate a parsed document and convert it (see the module docstring).  Messages and
    warnings count links and closures from 1 (:func:`human_path`)."""
    try:
        mech = _mechanism_from_document(doc, source_format, source_text)
    except InputError as e:
        raise InputError(humanize(str(e), doc)) from None
    mech.warnings[:] = [humanize(w, doc) for w in mech.warnings]
    return mech


def _mechanism_from_document(doc: Any, source_format: str, source_text: str) -> Mechanism:
    scan_values(doc)
    validate_schema(doc)
    parameters = {str(k): float(v) for k, v in doc.get("parameters", {}).items()}
    ctx = _Context(parameters)
    links = _resolve_links(doc["links"])
    places = _placements(doc["geometry"], links, ctx)
    warnings: list[str] = []
    bodies = [_body(link, place, ctx, warnings) for link, place in zip(links, places, strict=True)]
    closures = _closures(doc.get("closures", []), links, places, ctx)
    unused = sorted(set(parameters) - _used_parameters(bodies, closures))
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
    )
    warnings.extend(structural_warnings(mech))
    return mech


def load_yaml_text(text: str) -> Mechanism:
    return mechanism_from_document(parse_yaml(text), "yaml", text)


def load_json_text(text: str) -> Mechanism:
    return mechanism_from_document(parse_json(text), "json", text)
