"""robosym.interface.plot.plot_passes: a valid PNG, and a clear error without matplotlib."""

from __future__ import annotations

import builtins
import struct
from pathlib import Path

import pytest

from robosym.app.results import StepResult as PassResult
from robosym.core.opcount import OpCount
from robosym.errors import InputError
from robosym.interface.plot import MISSING, plot_passes

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _results() -> list:
    counts = [("redundant_operations", OpCount(1982, 1090, 10)),
              ("exp_form", OpCount(49969, 6561, 10)),
              ("trigonometric_ident", OpCount(2289, 692, 10)),
              ("extraction_of_monomes + exp_destruct", OpCount(740, 425, 10))]
    passes = [PassResult(m, m, "a", "b", OpCount(), c, 0.1, "") for m, c in counts]
    return [OpCount(1982, 1090, 10), *passes]


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    assert data[-12:-4] == b"\x00\x00\x00\x00IEND"
    return struct.unpack(">II", data[16:24])


def test_plot_passes_writes_a_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "passes.png"
    assert plot_passes(_results(), out) == out
    w, h = _png_size(out)
    assert w > 300 and h > 200


def test_plot_passes_accepts_labelled_pairs(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "small.png"
    plot_passes([("graph_form", OpCount(3, 2, 1)), ("redundant_operations", OpCount(2, 1, 1))],
                out)
    _png_size(out)


def test_plot_passes_without_matplotlib(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):  # type: ignore[no-untyped-def]
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(InputError) as exc:
        plot_passes(_results(), tmp_path / "x.png")
    assert str(exc.value) == MISSING
    assert not (tmp_path / "x.png").exists()
