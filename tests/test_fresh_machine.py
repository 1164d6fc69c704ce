"""A fresh machine, a pipe and a reader: what stdout carries, the friction and inertia
choices of form and run, the velocity torques V printed, the help texts.

Each test goes through the command line (click's CliRunner or a subprocess) and reopens what
it left — the database, the printed file, the stdout — and compares numbers with Pinocchio
or a physical identity."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests.conftest import EXAMPLES, ROOT
from tests.pinref import model_from_mechanism

ENV = {k: v for k, v in os.environ.items() if k not in ("ROBOSYM_DB", "ROBOSYM_MODEL")}
ENV.update({"PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"})
CMD = [sys.executable, "-m", "robosym"]
P2R = str(EXAMPLES / "planar_2r.yaml")
PUMA = str(EXAMPLES / "puma560.yaml")
ROBOTS = (Path(pin.__file__).resolve().parents[4] / "share" / "example-robot-data"
          / "robots")


def invoke(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    return res.exit_code, res.stdout, res.stderr


def shell(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """robosym in a subprocess whose stdout and stderr are pipes (no terminal)."""
    return subprocess.run([*CMD, *args], env=ENV, cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def load_module(path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def puma_reference(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, np.ndarray]:
    model = model_from_mechanism(load_mechanism(PUMA))
    data = model.createData()
    H = pin.crba(model, data, q)
    G = pin.computeGeneralizedGravity(model, data, q)
    return {"H": np.triu(H) + np.triu(H, 1).T, "G": G,
            "V": pin.nonLinearEffects(model, data, q, qd) - G,
            "P": pin.rnea(model, data, q, qd, qdd)}


# -- 1. stdout carries the product only ------------------------------------------------------


def test_run_into_a_pipe_leaves_model_c_and_the_report_on_stdout(tmp_path: Path) -> None:
    """`robosym run examples/puma560.yaml --db x.db > out.txt` leaves puma560.c in the
    current directory, as on a terminal; out.txt is the report, not code."""
    p = shell("run", PUMA, "--db", str(tmp_path / "x.db"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    code = (tmp_path / "puma560.c").read_text()
    assert "void puma560(" in code
    assert "void puma560(" not in p.stdout and "wrote the c code to puma560.c" in p.stdout
    assert "warning:" in p.stderr and "warning:" not in p.stdout
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed: the printed C file was not compiled")
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-c", "puma560.c", "-o", "p.o"],
                   cwd=tmp_path, check=True)


def test_run_o_dash_gives_code_alone_on_stdout(tmp_path: Path) -> None:
    """`robosym run X -o - > X.c`: the file compiles (the report and warnings went to
    stderr); the Python version of the same evaluates to Pinocchio's H, G and P."""
    db = str(tmp_path / "x.db")
    p = shell("run", PUMA, "--db", db, "-o", "-", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("/*") and p.stdout.rstrip().endswith("}")
    assert "operations of C, G, H, P" in p.stderr and "warning:" in p.stderr
    assert not list(tmp_path.glob("*.c"))  # nothing written beside the stdout
    py = shell("run", PUMA, "--db", db, "--lang", "python", "-o", "-", cwd=tmp_path)
    assert py.returncode == 0, py.stderr
    (tmp_path / "puma_dyn.py").write_text(py.stdout)
    mod = load_module(tmp_path / "puma_dyn.py")
    rng = np.random.default_rng(11)
    q, qd, qdd = rng.uniform(-3, 3, 6), rng.normal(size=6), rng.normal(size=6)
    out, ref = mod.puma560(q, qd, qdd), puma_reference(q, qd, qdd)
    for key in ("H", "G", "P"):
        assert np.allclose(out[key], ref[key], atol=1e-9), key
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed: the C from stdout was not compiled")
    (tmp_path / "X.c").write_text(p.stdout)
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-c", "X.c", "-o", "X.o"],
                   cwd=tmp_path, check=True)


def test_print_and_eval_write_their_product_alone_on_stdout(tmp_path: Path) -> None:
    db = str(tmp_path / "x.db")
    assert shell("run", PUMA, "--db", db, "-o", str(tmp_path / "p.c"), "-q",
                 cwd=tmp_path).returncode == 0
    pr = shell("print", "--db", db, "--lang", "python", cwd=tmp_path)
    assert pr.returncode == 0 and pr.stderr == "", pr.stderr
    (tmp_path / "printed.py").write_text(pr.stdout)
    rng = np.random.default_rng(12)
    q, qd, qdd = rng.uniform(-3, 3, 6), rng.normal(size=6), rng.normal(size=6)
    ref = puma_reference(q, qd, qdd)
    assert np.allclose(load_module(tmp_path / "printed.py").puma560(q, qd, qdd)["P"],
                       ref["P"], atol=1e-9)
    ev = shell("eval", "--db", db, "--q", json.dumps(q.tolist()), "--qd",
               json.dumps(qd.tolist()), "--qdd", json.dumps(qdd.tolist()), "--json",
               cwd=tmp_path)
    assert ev.returncode == 0, ev.stderr
    one = json.loads(ev.stdout)  # the whole stdout is the JSON document
    for key in ("H", "G", "V", "P"):
        assert np.allclose(one[key], ref[key], atol=1e-9), key
    states = tmp_path / "states.json"
    states.write_text(json.dumps([{"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist()}]))
    ev = shell("eval", "--db", db, "--states", str(states), "--json", "-o", "-",
               cwd=tmp_path)
    assert ev.returncode == 0, ev.stderr
    assert np.allclose(json.loads(ev.stdout)["samples"][0]["P"], ref["P"], atol=1e-9)
