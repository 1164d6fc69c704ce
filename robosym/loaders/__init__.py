"""Mechanism input: YAML / JSON documents, URDF and MJCF files →
:class:`robosym.core.mechanism.Mechanism`.

``load_mechanism(path)`` picks the format by extension (``.yaml``/``.yml``, ``.json``,
``.urdf``, ``.mjcf``; a ``.xml`` file by its root element: ``<mujoco>`` is MJCF, read by
MuJoCo's compiler (:mod:`robosym.loaders.mjcf`), ``<robot>`` URDF);
``load_mechanism_text(text, fmt, name)`` does the same for text already read.
Every failure is a :class:`robosym.errors.InputError` whose message is one line starting
with the source name, e.g. ``puma.yaml: link 3 ('l3'): mass: -1 is less than the minimum of
0`` (links, joints and closures are counted from 1 in every message).  Warnings (nothing is
printed) are collected in :attr:`Mechanism.warnings`.
Conventions of each format are in :mod:`robosym.loaders.document` and
:mod:`robosym.loaders.urdf`.
"""

from __future__ import annotations

from pathlib import Path

from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.loaders.common import MAX_BYTES
from robosym.loaders.document import load_json_text, load_yaml_text
from robosym.loaders.urdf import load_urdf_text

__all__ = ["FORMATS", "format_of", "load_mechanism", "load_mechanism_text"]

FORMATS = {".yaml": "yaml", ".yml": "yaml", ".json": "json", ".urdf": "urdf", ".xml": "xml",
           ".mjcf": "mjcf"}
_LOADERS = {"yaml": load_yaml_text, "json": load_json_text, "urdf": load_urdf_text}
_XML_FORMATS = ("xml", "mjcf")  # read by robosym.loaders.mjcf (a .xml file may be URDF)
# Failures of the parsers and of our own conversion that mean "bad input", never a traceback.
_INPUT_FAILURES = (ValueError, TypeError, KeyError, IndexError, ArithmeticError, RecursionError)


def _one_line(message: str) -> str:
    return " ".join(message.split())


def format_of(path: str | Path) -> str:
    """'yaml', 'json', 'urdf', 'mjcf' or 'xml' (MJCF or URDF by its root element) from the
    file extension."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise InputError(
            f"{Path(path).name}: unknown mechanism format {suffix or '(no extension)'!r}; "
            "expected .yaml, .yml, .json, .urdf, .xml or .mjcf"
        )
    return FORMATS[suffix]


def load_mechanism(path: str | Path, accept_invalid_inertia: bool = False) -> Mechanism:
    """Read and convert a mechanism file (format chosen by extension).
    ``accept_invalid_inertia``: inertia tensors that are not positive semi-definite are
    loaded as given, with one warning (as Pinocchio loads them), instead of refused."""
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p} is a directory, not a mechanism file")
    if not p.exists():
        raise InputError(f"{p}: no such file")
    fmt = format_of(p)
    try:
        size = p.stat().st_size
        if size > MAX_BYTES:
            raise InputError(f"{p.name}: file is {size} bytes, more than the limit of {MAX_BYTES}")
        text = p.read_text(encoding="utf-8")
    except InputError:
        raise
    except UnicodeDecodeError:
        raise InputError(f"{p.name}: not UTF-8 text") from None
    except OSError as e:
        raise InputError(f"{p.name}: cannot read ({e.strerror or e})") from None
    if fmt in _XML_FORMATS:
        return _load_xml(text, fmt, p.name, p, accept_invalid_inertia)
    return load_mechanism_text(text, fmt, p.name, accept_invalid_inertia)


def _load_xml(text: str, fmt: str, name: str, path: Path | None,
              accept_invalid_inertia: bool = False) -> Mechanism:
    """A .xml (MJCF or URDF by its root element) or .mjcf document; MJCF from ``path`` when
    given (MuJoCo reads its includes and meshes beside it), else from the text."""
    from robosym.loaders import mjcf

    try:
        if fmt == "xml" and mjcf.xml_format(text) == "urdf":
            return load_mechanism_text(text, "urdf", name, accept_invalid_inertia)
        return mjcf.load_mjcf(path, text) if path is not None else mjcf.load_mjcf_text(text, name)
    except InputError as e:
        msg = _one_line(str(e))
        raise InputError(msg if msg.startswith(f"{name}: ") else f"{name}: {msg}") from None
    except _INPUT_FAILURES as e:
        raise InputError(
            _one_line(f"{name}: invalid MJCF input ({type(e).__name__}: {e})")) from None


def load_mechanism_text(text: str, fmt: str, name: str,
                        accept_invalid_inertia: bool = False) -> Mechanism:
    """Convert ``text`` in format ``fmt`` ('yaml', 'json', 'urdf', 'mjcf' or 'xml'); ``name``
    (usually the file name) starts every error message.  ``accept_invalid_inertia``: as for
    :func:`load_mechanism` (MJCF: MuJoCo's compiler checks the inertias itself)."""
    if fmt not in _LOADERS and fmt not in _XML_FORMATS:
        raise InputError(f"{name}: unknown mechanism format {fmt!r}; expected yaml, json, urdf "
                         "or mjcf")
    if len(text.encode("utf-8", errors="replace")) > MAX_BYTES:
        raise InputError(f"{name}: document larger than the limit of {MAX_BYTES} bytes")
    if fmt in _XML_FORMATS:
        return _load_xml(text, fmt, name, None, accept_invalid_inertia)
    try:
        return _LOADERS[fmt](text, accept_invalid_inertia)
    except InputError as e:
        raise InputError(_one_line(f"{name}: {e}")) from None
    except _INPUT_FAILURES as e:
        raise InputError(
            _one_line(f"{name}: invalid {fmt} input ({type(e).__name__}: {e})")
        ) from None
