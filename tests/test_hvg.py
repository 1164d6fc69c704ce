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
from typing import Any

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


def printed_hvg(db: str, tmp_path: Path) -> tuple[str, Any, list[str]]:
    """`print --lang c --quantity H,V,G` of the model in ``db``, compiled into a shared
    object: (the code, the function, its argument names)."""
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
    return code, fn, args


def check_against_pinocchio(code: str, fn: Any, args: list[str],
                            model: pin.Model, seed: int, states: int = 20) -> None:
    """H vs crba, V vs nonLinearEffects − computeGeneralizedGravity, G vs
    computeGeneralizedGravity at random states, 1e-9 relative."""
    n = model.nv
    nominal = [float(v) for v in re.findall(r"param\[\d+\] = \w+ \(nominal ([^;)\s]+)", code)]
    data = model.createData()
    rng = np.random.default_rng(seed)
    dbl = ctypes.POINTER(ctypes.c_double)
    for _ in range(states):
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


@pytest.mark.skipif(GCC is None, reason="gcc is not installed")
def test_printed_c_of_H_V_G_equals_pinocchio(tmp_path: Path) -> None:
    db = str(tmp_path / "arm7.db")
    invoke("run", str(ARM7), "--db", db, "-o", str(tmp_path / "all.c"), "-q")
    code, fn, args = printed_hvg(db, tmp_path)
    mech = load_mechanism(str(ARM7))
    assert mech.n == 7
    check_against_pinocchio(code, fn, args, model_from_mechanism(mech), 44)


@pytest.mark.skipif(GCC is None, reason="gcc is not installed")
def test_printed_V_of_a_robot_with_friction_neither_computes_nor_subtracts_F(
        tmp_path: Path) -> None:
    """Pᵢ = τᵢ + Fᵢ as formed: V is printed from τ at q̈ = 0 minus G, so the printed H, V, G
    of a random 5-joint arm (general axes) with viscous, Coulomb and offset friction and
    armature on every joint has no friction in it (no F line, no sign of q̇) and still
    equals Pinocchio (armature in H)."""
    import dataclasses

    import robosym
    from robosym.core.mechanism import Lin
    from robosym.samples import random_mechanism

    mech = random_mechanism(3, 5, tree=False, prismatic_fraction=0.0)
    mech = dataclasses.replace(mech, bodies=[
        dataclasses.replace(b, viscous=Lin(0.5 + 0.1 * i), coulomb=Lin(0.3),
                            friction_offset=Lin(0.05), armature=Lin(0.1 * (i + 1)))
        for i, b in enumerate(mech.bodies)])
    db = str(tmp_path / "arm.db")
    with robosym.Model(db) as m:
        m.form(mech)
        with_f = m.print("c", ["H", "G", "P"])
    assert "sgn" in with_f  # the friction is in the model, and in P
    code, fn, args = printed_hvg(db, tmp_path)
    assert "from P at qdd = 0" in code
    assert "sgn" not in code and not re.search(r"/\* F\d+ \(code", code)
    model = model_from_mechanism(mech)
    model.armature = np.array([0.1 * (i + 1) for i in range(5)])
    check_against_pinocchio(code, fn, args, model, 45)
