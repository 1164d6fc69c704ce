"""What the command line needs beside click: the one progress line of a job on a terminal,
writing an output file (or stdout, a device, a FIFO) — eval's streamed JSON and NumPy
outputs among them — and parsing command-line values."""

from __future__ import annotations

import contextlib
import io
import json
import os
import stat
import sys
import tempfile
import threading
import time
import zipfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import click
import numpy as np
import orjson

from robosym.errors import InputError


class Progress:
    """One progress line on a terminal for a whole job: ``step … 12.3 s`` (the step running
    and the seconds since the job started), rewritten in place every half second, cleared
    before anything else is printed and at the end.  Silent when
    stderr is not a terminal or with --quiet.

    ``stdout_is_product``: the command writes its product (the printed code) to standard
    output, which then carries nothing else: every line :meth:`echo` prints (the report)
    goes to stderr."""

    def __init__(self, quiet: bool, stdout_is_product: bool = False) -> None:
        self.enabled = not quiet and sys.stderr.isatty()
        self.stdout_is_product = stdout_is_product
        self.label = ""
        self.t0 = time.monotonic()
        self._shown = 0
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> Progress:
        if self.enabled:
            self._thread = threading.Thread(target=self._tick, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._done.set()
        if self._thread is not None:
            self._thread.join()
        self.clear()

    def set(self, label: str) -> None:
        """Show ``label`` (the step now running) with the time since the job started."""
        with self._lock:
            self.label = label

    def clear(self) -> None:
        with self._lock:
            if self._shown:
                sys.stderr.write("\r" + " " * self._shown + "\r")
                sys.stderr.flush()
                self._shown = 0

    def echo(self, line: str = "", err: bool = False) -> None:
        """Print a line (stdout; stderr when ``err`` or when stdout carries the product) with
        the progress line cleared."""
        self.clear()
        click.echo(line, err=err or self.stdout_is_product)

    def _tick(self) -> None:
        while not self._done.wait(0.5):
            with self._lock:
                if not self.label or time.monotonic() - self.t0 < 0.5:
                    continue
                text = f"{self.label} … {time.monotonic() - self.t0:5.1f} s"
                pad = max(self._shown - len(text), 0)
                sys.stderr.write("\r" + text + " " * pad)
                sys.stderr.flush()
                self._shown = len(text)


def write_output(path: str, text: str) -> str:
    """Write ``text`` to ``path`` and return where it went (see :func:`open_output`)."""
    with open_output(path) as fh:
        fh.write(text)
    return "standard output" if path == "-" else path


@contextlib.contextmanager
def open_output(path: str, binary: bool = False) -> Iterator[IO[Any]]:
    """A file object that writes ``path``.  ``-`` is standard output.  A regular file (new
    or existing) is written through a temporary file beside it and renamed when the block
    ends, so a killed or failed write never leaves half a file; it keeps an existing file's
    mode, and a new file gets the usual mode (0666 less the umask).  Anything else (a
    device, a FIFO) is opened and written."""
    if path == "-":
        yield sys.stdout.buffer if binary else sys.stdout
        return
    mode = "wb" if binary else "w"
    target = Path(path)
    try:
        st = target.stat() if target.exists() else None
        if st is not None and not stat.S_ISREG(st.st_mode):
            if stat.S_ISDIR(st.st_mode):
                raise InputError(f"cannot write {path}: it is a directory")
            fh = open(target, mode)  # noqa: SIM115 (closed below)
        else:
            if st is not None:
                keep = stat.S_IMODE(st.st_mode)
            else:
                umask = os.umask(0)
                os.umask(umask)
                keep = 0o666 & ~umask
            fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent or ".")
            fh = os.fdopen(fd, mode)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    if st is not None and not stat.S_ISREG(st.st_mode):
        with fh:
            yield fh
        return
    try:
        with fh:
            yield fh
        os.chmod(tmp, keep)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# -- eval --states: the outputs streamed, one piece of states at a time ----------------------

ARRAY_SUFFIXES = (".npz", ".npy")


JSON_STATES = 256  # states serialised at a time (about 1.5 MB of text with all outputs)


def write_states_json(fh: IO[bytes], joints: list[str],
                      pieces: Iterable[Mapping[str, np.ndarray]]) -> int:
    """``{"samples":[{"joints":[...],"H":...,...},...]}`` written ``JSON_STATES`` states at a
    time (the keys in the order of the pieces; compact, each float the shortest text that
    reads back to the same float64, by orjson from the arrays themselves, no Python list
    between); returns the number of states."""
    fh.write(b'{"samples":[')
    count = 0
    for piece in pieces:
        keys = ["joints", *piece]
        arrays = [np.ascontiguousarray(v, dtype=np.float64) for v in piece.values()]
        m = len(arrays[0]) if arrays else 0
        for s in range(0, m, JSON_STATES):
            text = orjson.dumps([dict(zip(keys, (joints, *(a[i] for a in arrays)), strict=True))
                                 for i in range(s, min(s + JSON_STATES, m))],
                                option=orjson.OPT_SERIALIZE_NUMPY)
            if count:
                fh.write(b",")
            fh.write(memoryview(text)[1:-1])
            count += min(JSON_STATES, m - s)
    fh.write(b"]}\n")
    return count


def write_arrays(path: str, joints: list[str], count: int,
                 pieces: Iterable[Mapping[str, np.ndarray]]) -> list[str]:
    """The pieces' arrays into ``path`` without holding them whole; returns the keys.

    ``.npy``: one quantity's array (count, ...), its header first, then each piece's rows
    appended.  ``.npz``: one ``KEY.npy`` member per quantity (``np.load(path)["H"]``) and
    ``joints.npy``; each member is written piece by piece into a temporary .npy beside the
    output, then the members are copied into the (uncompressed) zip, which is renamed into
    place at the end."""
    binary = Path(path).suffix.lower()
    if binary not in ARRAY_SUFFIXES:
        raise InputError(f"{path}: NumPy output is .npz or .npy")
    keys: list[str] = []
    with open_output(path, binary=True) as out, \
            tempfile.TemporaryDirectory(dir=Path(path).parent or ".") as tmp:
        files: dict[str, IO[bytes]] = {}
        try:
            for piece in pieces:
                if not keys:
                    keys = list(piece)
                    if binary == ".npy" and len(keys) != 1:
                        raise InputError(f"{path}: a .npy file holds one quantity; choose one "
                                         f"with --quantity (this would be {', '.join(keys)}) "
                                         "or write .npz")
                for key, arr in piece.items():
                    fh = files.get(key)
                    if fh is None:
                        fh = out if binary == ".npy" else \
                            open(Path(tmp) / f"m{len(files)}.npy", "wb")  # noqa: SIM115
                        files[key] = fh
                        np.lib.format.write_array_header_1_0(fh, {
                            "descr": "<f8", "fortran_order": False,
                            "shape": (count, *arr.shape[1:])})
                    fh.write(np.ascontiguousarray(arr, dtype="<f8").tobytes())
        finally:
            for fh in files.values():
                if fh is not out:
                    fh.close()
        if binary == ".npz":
            with zipfile.ZipFile(out, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
                for n, key in enumerate(files):
                    zf.write(Path(tmp) / f"m{n}.npy", arcname=f"{key}.npy")
                buf = io.BytesIO()
                np.save(buf, np.array(joints))
                zf.writestr("joints.npy", buf.getvalue())
    return keys


def parse_params(items: tuple[str, ...]) -> dict[str, float]:
    """NAME=VALUE pairs from the command line."""
    out = {}
    for item in items:
        name, sep, val = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--param wants NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = float(val)
        except ValueError as exc:
            raise InputError(f"--param {name}: {val!r} is not a number") from exc
    return out


def load_json_arg(text: str, name: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{name} is not valid JSON: {exc.msg}") from exc


STATE_KEYS = ("q", "qd", "qdd", "sigma", "tau")
STATES_BLOCK = 1 << 20  # bytes of the states file parsed at a time


def read_states(path: str) -> tuple[int, dict[str, Any]]:
    """``eval --states FILE``: the number of states and each input's column (q, qd, qdd,
    sigma, tau: an (N, width) float64 array, or the list of what the states give when it is
    no such array, for :func:`robosym.evaluation.states.make_state` to refuse in one line;
    None when no state gives it).  InputError for an unreadable file, a file that is not a
    non-empty list of objects, or an input given for some states but not all.

    The file is parsed ``STATES_BLOCK`` bytes at a time (every object up to the last ``}``
    of the block, each block's columns into arrays), so memory is bounded by a block and the
    arrays, not by the file's Python objects; a file that this cannot split into whole
    objects (nested objects, strings holding braces, ragged or non-numeric lists, NaN) is
    parsed whole instead, which gives the same values or the one-line error."""
    try:
        with open(path, "rb") as fh:
            fast = _read_states_blocks(fh)
            if fast is not None:
                return fast
            fh.seek(0)
            data = orjson.loads(fh.read())
    except (OSError, orjson.JSONDecodeError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from exc
    if not isinstance(data, list) or not data or not all(isinstance(x, dict) for x in data):
        raise InputError(f"{path} must hold a non-empty list of {{q, qd, qdd}} objects")
    cols: dict[str, Any] = {}
    for key in STATE_KEYS:
        have = [key in x for x in data]
        if any(have) and not all(have):
            raise InputError(f"{path}: '{key}' is given for some states but not all")
        cols[key] = [x[key] for x in data] if any(have) else None
    return len(data), cols


def _read_states_blocks(fh: IO[bytes]) -> tuple[int, dict[str, Any]] | None:
    """:func:`read_states`'s block-wise parse: None when the file is not a plain list of
    objects of numeric lists with the same keys and widths (the caller parses it whole)."""
    head = fh.read(STATES_BLOCK)
    body = head.lstrip()
    if not body.startswith(b"["):
        return None
    rest, count, first = body[1:], 0, True
    parts: dict[str, list[np.ndarray]] = {}
    keys: tuple[str, ...] | None = None
    while True:
        more = fh.read(STATES_BLOCK)
        text = rest + more
        cut = text.rfind(b"}") + 1 if more else len(text)
        piece, rest = text[:cut].strip(), text[cut:]
        if not more:  # the end: what follows the last object is the list's ']'
            if not piece.endswith(b"]"):
                return None
            piece = piece[:-1].rstrip()
        if not first and piece:  # a comma, then at least one more object
            if not piece.startswith(b","):
                return None
            piece = piece[1:].lstrip()
            if not piece:
                return None
        if piece:
            try:
                objs = orjson.loads(b"[" + piece + b"]")
            except orjson.JSONDecodeError:
                return None
            if not objs or not all(isinstance(x, dict) for x in objs):
                return None
            got = tuple(k for k in STATE_KEYS if k in objs[0])
            if keys is None:
                keys = got
            if got != keys or any(tuple(k for k in STATE_KEYS if k in x) != keys for x in objs):
                return None
            for k in keys:
                try:
                    a = np.array([x[k] for x in objs], dtype=np.float64)
                except (TypeError, ValueError):
                    return None
                if a.ndim != 2 or not np.all(np.isfinite(a)):
                    return None
                parts.setdefault(k, []).append(a)
            count += len(objs)
            first = False
        if not more:
            break
    if not count or keys is None or any(len({a.shape[1] for a in parts[k]}) != 1 for k in keys):
        return None
    # one column at a time, its blocks dropped as it is joined (no second copy of all)
    return count, {k: np.concatenate(parts.pop(k)) if k in parts else None for k in STATE_KEYS}


def parse_complete(text: str) -> tuple[Any, Any]:
    """``eval --complete JSON``: its q and independent joints (checked by the Model)."""
    req = load_json_arg(text, "--complete")
    if not isinstance(req, dict) or set(req) != {"q", "independent"}:
        raise InputError('--complete wants {"q": [...], "independent": [1-based joints]}')
    return req["q"], req["independent"]


def load_state_args(q: str, qd: str | None, qdd: str | None, sigma: str | None
                    ) -> tuple[Any, Any, Any, Any]:
    """``eval --q --qd --qdd --sigma``: one state's JSON lists (None where not given)."""
    qv = load_json_arg(q, "--q")
    if not isinstance(qv, list) or (qv and isinstance(qv[0], list)):
        raise InputError("--q must be one list of joint positions (use --states for many)")
    qdv, qddv, sigmav = (None if text is None else load_json_arg(text, name)
                         for text, name in ((qd, "--qd"), (qdd, "--qdd"), (sigma, "--sigma")))
    return qv, qdv, qddv, sigmav
