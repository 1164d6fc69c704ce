"""Reading and validating a YAML or JSON mechanism document, for
:mod:`robosym.loaders.document` (which converts the valid document into a Mechanism).

Safe parsing with limits on size and nesting (:func:`parse_yaml`, :func:`parse_json`), the
scan of every value (:func:`scan_values`), the JSON Schema (:func:`validate_schema`) and the
one-line messages that name the field (:func:`human_path`, :func:`humanize`).  Every failure
is an :class:`InputError`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from robosym.errors import InputError
from robosym.loaders.common import MAX_LINKS, check_finite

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
