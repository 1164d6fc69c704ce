"""What the command line needs beside click: the one progress line of a job on a terminal,
writing an output file (or stdout, a device, a FIFO) and parsing command-line values."""

from __future__ import annotations

import json
import os
import stat
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import click

from robosym.errors import InputError


class Progress:
    """One progress line on a terminal for a whole job: ``step … 12.3 s`` (the step running
    and the seconds since the job started), rewritten in place every half second, cleared
    before anything else is printed and at the end.  Silent when
    stderr is not a terminal or with --quiet."""

    def __init__(self, quiet: bool) -> None:
        self.enabled = not quiet and sys.stderr.isatty()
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
        """Print a line (stdout, or stderr when ``err``) with the progress line cleared."""
        self.clear()
        click.echo(line, err=err)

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
    """Write ``text`` to ``path`` and return where it went.  ``-`` is standard output.  A
    regular file (new or existing) is written through a temporary file and a rename, so a
    killed write never leaves half a program; it keeps an existing file's mode, and a new
    file gets the usual mode (0666 less the umask).  Anything else (a device, a FIFO) is
    opened and written."""
    if path == "-":
        click.echo(text, nl=False)
        return "standard output"
    target = Path(path)
    try:
        st = target.stat() if target.exists() else None
        if st is not None and not stat.S_ISREG(st.st_mode):
            if stat.S_ISDIR(st.st_mode):
                raise InputError(f"cannot write {path}: it is a directory")
            with open(target, "w") as fh:
                fh.write(text)
            return path
        if st is not None:
            mode = stat.S_IMODE(st.st_mode)
        else:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent or ".")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            os.chmod(tmp, mode)
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    return path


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
