"""What a controller calls: `robosym run` then `print --lang c --quantity H,V,G`, compiled
with gcc and called through ctypes, equals Pinocchio's crba, nonLinearEffects −
computeGeneralizedGravity and computeGeneralizedGravity at random states (examples/arm7.urdf,
7 joints, friction-free URDF; benchmarks/bench_hvg.py times the same function)."""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests.conftest import EXAMPLES
from tests.pinref import model_from_mechanism

GCC = shutil.which("gcc")
ARM7 = EXAMPLES / "arm7.urdf"


def invoke(*args: str) -> str:
    res = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    assert res.exit_code == 0, res.stderr
    return res.stdout


@pytest.mark.skipif(GCC is None, reason="gcc is not installed")
def test_printed_c_of_H_V_G_equals_pinocchio(tmp_path: Path) -> None:
    db = str(tmp_path / "arm7.db")
    invoke("run", str(ARM7), "--db", db, "-o", str(tmp_path / "all.c"), "-q")
    src = tmp_path / "hvg.c"
    invoke("print", "--db", db, "--lang", "c", "--quantity", "H,V,G", "--name", "hvg",
           "-o", str(src))
    code = src.read_text()
    assert "quantities: H, G, V" in code and "V = qd' C qd, the velocity torques" in code
    sig = re.search(r"^void hvg\((.*)\)$", code, re.M)
    assert sig is not None
    args = [a.split("*")[-1].strip() for a in sig.group(1).split(",")]
    assert args[-3:] == ["H", "G", "V"] and "param" in args
    lib = tmp_path / "hvg.so"
    assert GCC is not None
    subprocess.run([GCC, "-std=c99", "-O2", "-Wall", "-Werror", "-shared", "-fPIC", str(src),
                    "-o", str(lib), "-lm"], check=True)
    fn = ctypes.CDLL(str(lib)).hvg
    fn.restype = None

    mech = load_mechanism(str(ARM7))
    n = mech.n
    assert n == 7
    nominal = [float(v) for v in re.findall(r"param\[\d+\] = \w+ \(nominal ([^;)\s]+)", code)]
    model = model_from_mechanism(mech)
    data = model.createData()
    rng = np.random.default_rng(44)
    dbl = ctypes.POINTER(ctypes.c_double)
    for _ in range(20):
        q, qd = rng.uniform(-np.pi, np.pi, n), rng.normal(scale=2.0, size=n)
        out = {k: np.zeros(n * n if k == "H" else n) for k in ("H", "G", "V")}
        ins = {"q": q, "qd": qd, "qdd": None, "sigma": None,
               "param": np.array(nominal or [0.0])}
        call = []
        for a in args:
            arr = out[a] if a in out else ins[a]
            call.append(None if arr is None else arr.ctypes.data_as(dbl))
        fn(*call)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        v = pin.nonLinearEffects(model, data, q, qd) - g
        for got, ref in ((out["H"].reshape(n, n), M), (out["V"], v), (out["G"], g)):
            assert np.abs(got - ref).max() <= 1e-9 * max(1.0, np.abs(ref).max())
