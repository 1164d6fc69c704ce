"""A fresh machine, a pipe and a reader: what stdout carries, the friction and inertia
choices of form and run, the velocity torques V printed, the help texts.

Each test goes through the command line (click's CliRunner or a subprocess) and reopens what
it left — the database, the printed file, the stdout — and compares numbers with Pinocchio
or a physical identity."""

from __future__ import annotations

import importlib.util
import json
import os
import re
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
from tests.conftest import EXAMPLES, ROBOTS, ROOT
from tests.pinref import model_from_mechanism

ENV = {k: v for k, v in os.environ.items() if k not in ("ROBOSYM_DB", "ROBOSYM_MODEL")}
ENV.update({"PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"})
CMD = [sys.executable, "-m", "robosym"]
P2R = str(EXAMPLES / "planar_2r.yaml")
PUMA = str(EXAMPLES / "puma560.yaml")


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


# -- 2. --no-friction: the textbook rigid-body P ---------------------------------------------

Z1 = ROBOTS / "z1_description" / "urdf" / "z1.urdf"  # <dynamics damping friction> on 7 joints
needs_z1 = pytest.mark.skipif(not Z1.exists(), reason="example-robot-data's z1.urdf is missing")


def random_states(n: int, count: int, seed: int) -> list[dict[str, list[float]]]:
    rng = np.random.default_rng(seed)
    return [{"q": rng.uniform(-2, 2, n).tolist(), "qd": rng.normal(size=n).tolist(),
             "qdd": rng.normal(size=n).tolist()} for _ in range(count)]


def eval_states(db: str, states: list[dict[str, list[float]]], tmp_path: Path,
                *extra: str) -> list[dict[str, list]]:
    f = tmp_path / "states.json"
    f.write_text(json.dumps(states))
    code, out, err = invoke("eval", "--db", db, "--states", str(f), "--json", *extra)
    assert code == 0, err
    return json.loads(out)["samples"]


@needs_z1
def test_no_friction_gives_pinocchio_rnea_and_the_default_adds_the_file_friction(
        tmp_path: Path) -> None:
    db = str(tmp_path / "z1.db")
    code, out, err = invoke("form", str(Z1), "--db", db)
    assert code == 0, err
    assert "friction: 7 of 7 joints carry friction from the file (--no-friction leaves it " \
           "out)" in out
    code, out, err = invoke("form", str(Z1), "--db", db, "--model", "rigid", "--no-friction")
    assert code == 0, err
    assert "friction: left out (--no-friction); 7 of 7 joints" in out
    model = pin.buildModelFromUrdf(str(Z1))
    data = model.createData()
    assert np.all(model.damping > 0) and np.all(model.friction > 0)
    states = random_states(7, 3, seed=21)
    with_f = eval_states(db, states, tmp_path, "--model", "z1_description")
    rigid = eval_states(db, states, tmp_path, "--model", "rigid")
    for s, a, b in zip(states, with_f, rigid, strict=True):
        q, qd, qdd = (np.array(s[k]) for k in ("q", "qd", "qdd"))
        rnea = pin.rnea(model, data, q, qd, qdd)
        assert np.allclose(b["P"], rnea, atol=1e-9)
        assert np.allclose(a["P"], rnea + model.damping * qd + model.friction * np.sign(qd),
                           atol=1e-9)
        assert "F" not in b and np.allclose(b["H"], a["H"], atol=1e-12)
    from robosym.app.model import Model

    with Model(db, model="rigid") as m:  # the library's friction=False, reopened
        assert m.info().options.get("friction") is False
        assert {e.quantity for e in m.graph().elements} == {"H", "C", "G", "P"}
    with Model(str(tmp_path / "lib.db")) as m:
        r = m.form(str(Z1), friction=False)
        assert (r.friction_joints, r.file_joints, r.friction) == (7, 7, False)
    code, _, err = invoke("form", str(Z1), "--db", str(tmp_path / "id.db"), "--no-friction",
                          "--identification")
    assert code == 2 and err.count("\n") == 1 and "--identification" in err


ARM = """\
name: rubbing_arm
geometry: frame
gravity: [0, 0, -9.81]
links:
  - {name: l1, joint: q1, xyz: [0, 0, 0.3], axis: [0, 0, 1], mass: 2.0, com: [0.1, 0, 0.05],
     inertia: {xx: 0.02, yy: 0.03, zz: 0.025}, armature: 0.4,
     friction: {viscous: 0.8, coulomb: 0.5, offset: 0.1}}
  - {name: l2, joint: q2, xyz: [0.4, 0, 0], axis: [0, 1, 0], mass: 1.5, com: [0.2, 0, 0],
     inertia: {xx: 0.01, yy: 0.02, zz: 0.02}, armature: 0.3}
"""


def arm_reference(path: Path, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    model = model_from_mechanism(load_mechanism(path, accept_invalid_inertia=True))
    model.armature = np.array([0.4, 0.3])
    return pin.rnea(model, model.createData(), q, qd, qdd)


def arm_friction(qd: np.ndarray) -> np.ndarray:
    """F of ARM: Fv q̇ + Fc sign(q̇) + Fo on joint 1, none on joint 2."""
    return np.array([0.8 * qd[0] + 0.5 * np.sign(qd[0]) + 0.1, 0.0])


def test_run_no_friction_is_another_model_and_keeps_the_armature(tmp_path: Path) -> None:
    arm = tmp_path / "arm.yaml"
    arm.write_text(ARM)
    db = str(tmp_path / "m.db")
    code, out, err = invoke("run", str(arm), "--db", db, "--lang", "python",
                            "-o", str(tmp_path / "with.py"))
    assert code == 0, err
    assert "friction: 1 of 2 joints carries friction from the file" in out
    code, _, err = invoke("run", str(arm), "--db", db, "--lang", "python", "--no-friction",
                          "-o", str(tmp_path / "rigid.py"))
    assert code == 2 and "already holds the model of 'rubbing_arm'" in err  # another model
    assert not (tmp_path / "rigid.py").exists()
    code, out, err = invoke("run", str(arm), "--db", db, "--lang", "python", "--no-friction",
                            "--model", "rigid", "-o", str(tmp_path / "rigid.py"))
    assert code == 0, err
    code, out, err = invoke("run", str(arm), "--db", db, "--lang", "python",
                            "--no-friction", "--model", "rigid", "-o", "-")
    assert code == 0 and "the model was already reduced" in err  # the same choice resumes
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, qd, qdd = rng.uniform(-2, 2, 2), rng.normal(size=2), rng.normal(size=2)
        ref = arm_reference(arm, q, qd, qdd)  # with the armature
        rigid = load_module(tmp_path / "rigid.py").rubbing_arm(q, qd, qdd)["P"]
        full = load_module(tmp_path / "with.py").rubbing_arm(q, qd, qdd)["P"]
        assert np.allclose(rigid, ref, atol=1e-9)
        assert np.allclose(full, ref + arm_friction(qd), atol=1e-9)
    out_dir = tmp_path / "many"
    code, out, err = invoke("run-many", str(arm), "--db", str(tmp_path / "many.db"),
                            "--no-friction", "--lang", "python", "-o", str(out_dir))
    assert code == 0, err
    q, qd, qdd = rng.uniform(-2, 2, 2), rng.normal(size=2), rng.normal(size=2)
    many = load_module(out_dir / "rubbing_arm.py").rubbing_arm(q, qd, qdd)["P"]
    assert np.allclose(many, arm_reference(arm, q, qd, qdd), atol=1e-9)


def test_no_friction_on_a_file_without_friction_is_the_same_model(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Leaving out a friction the file does not have changes nothing: run resumes the
    model (and the file is read once per run)."""
    import robosym.loaders as loaders

    db = str(tmp_path / "m.db")
    puma = str(EXAMPLES / "puma560.yaml")
    code, out, err = invoke("run", puma, "--db", db, "--lang", "python",
                            "-o", str(tmp_path / "a.py"))
    assert code == 0, err
    reads: list[str] = []
    real = loaders.load_mechanism

    def counting(path: str, *args: object) -> object:
        reads.append(path)
        return real(path, *args)

    monkeypatch.setattr(loaders, "load_mechanism", counting)
    code, out, err = invoke("run", puma, "--db", db, "--lang", "python", "--no-friction",
                            "-o", "-")
    monkeypatch.undo()
    assert code == 0 and "the model was already reduced" in err, err
    assert reads == [puma]
    q, qd, qdd = np.linspace(-1, 1, 6), np.linspace(0.5, -0.5, 6), np.linspace(1, 2, 6)
    P = load_module(tmp_path / "a.py").puma560(q, qd, qdd)["P"]
    model = model_from_mechanism(load_mechanism(puma))
    data = model.createData()
    assert np.allclose(P, pin.rnea(model, data, q, qd, qdd), atol=1e-9)


# -- 3. --accept-invalid-inertia ---------------------------------------------------------------

ROMEO = ROBOTS / "romeo_description" / "urdf" / "romeo_laas_small.urdf"


@pytest.mark.skipif(not ROMEO.exists(), reason="example-robot-data's romeo is missing")
def test_accept_invalid_inertia_loads_what_pinocchio_loads(tmp_path: Path) -> None:
    db = str(tmp_path / "r.db")
    code, out, err = invoke("form", str(ROMEO), "--db", db)
    assert code == 2 and err.count("\n") == 1
    assert "not positive semi-definite" in err and "--accept-invalid-inertia" in err
    assert not Path(db).exists()
    code, out, err = invoke("form", str(ROMEO), "--db", db, "--accept-invalid-inertia")
    assert code == 0, err
    lines = [ln for ln in err.splitlines() if "not positive semi-definite" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning: 2 inertia tensors")
    model = pin.buildModelFromUrdf(str(ROMEO))
    data = model.createData()
    from robosym.app.model import Model

    with Model(db) as m:
        names = m.info().joint_names
    assert names == list(model.names)[1:]
    states = random_states(model.nv, 2, seed=8)
    for s, got in zip(states, eval_states(db, states, tmp_path, "--quantity", "H,G,P"),
                      strict=True):
        q, qd, qdd = (np.array(s[k]) for k in ("q", "qd", "qdd"))
        H = pin.crba(model, data, q)
        assert np.allclose(got["H"], np.triu(H) + np.triu(H, 1).T, atol=1e-9)
        assert np.allclose(got["G"], pin.computeGeneralizedGravity(model, data, q), atol=1e-9)
        assert np.allclose(got["P"], pin.rnea(model, data, q, qd, qdd), atol=1e-9)


BAD_ARM = ARM.replace("inertia: {xx: 0.01, yy: 0.02, zz: 0.02}",
                      "inertia: {xx: 0.01, yy: 0.02, zz: 0.02, xy: 0.05}")


def test_run_and_run_many_accept_invalid_inertia(tmp_path: Path) -> None:
    arm = tmp_path / "arm.yaml"
    arm.write_text(BAD_ARM)
    code, _, err = invoke("run", str(arm), "--db", str(tmp_path / "a.db"), "-o", "-")
    assert code == 2 and "--accept-invalid-inertia" in err
    code, out, err = invoke("run", str(arm), "--db", str(tmp_path / "a.db"), "--lang",
                            "python", "-o", str(tmp_path / "a.py"), "--accept-invalid-inertia")
    assert code == 0, err
    assert sum("not positive semi-definite" in ln for ln in err.splitlines()) == 1
    code, out, err = invoke("run-many", str(arm), "--db", str(tmp_path / "m.db"))
    assert code == 1 and "--accept-invalid-inertia" in out
    code, out, err = invoke("run-many", str(arm), "--db", str(tmp_path / "m.db"), "--lang",
                            "python", "-o", str(tmp_path / "many"), "--accept-invalid-inertia")
    assert code == 0, out + err
    rng = np.random.default_rng(9)
    q, qd, qdd = rng.uniform(-2, 2, 2), rng.normal(size=2), rng.normal(size=2)
    ref = arm_reference(arm, q, qd, qdd) + arm_friction(qd)
    for printed in (tmp_path / "a.py", tmp_path / "many" / "rubbing_arm.py"):
        assert np.allclose(load_module(printed).rubbing_arm(q, qd, qdd)["P"], ref, atol=1e-9)


# -- 4. the PUMA's two warnings, explained ---------------------------------------------------


def test_puma_warnings_are_the_two_examples_readme_explains(tmp_path: Path) -> None:
    """The warnings `form examples/puma560.yaml` gives are the ones examples/README.md
    quotes; and what it says of link 1 holds: only I_yy of link 1 enters the dynamics, so a
    triangle-consistent inertia diag(0.2, 0.35, 0.15) there gives Pinocchio's torques of the file."""
    code, _, err = invoke("form", PUMA, "--db", str(tmp_path / "p.db"))
    assert code == 0
    warnings = [ln for ln in err.splitlines() if ln.startswith("warning:")]
    readme = (EXAMPLES / "README.md").read_text()
    assert len(warnings) == 2 and all(w in readme for w in warnings)
    assert "link 1" in warnings[0] and "link 3" in warnings[1]
    physical = tmp_path / "puma_physical.yaml"
    physical.write_text((EXAMPLES / "puma560.yaml").read_text().replace(
        "inertia: {xx: 0, yy: 0.35, zz: 0}", "inertia: {xx: 0.2, yy: 0.35, zz: 0.15}", 1))
    db = str(tmp_path / "q.db")
    code, _, err = invoke("form", str(physical), "--db", db)
    assert code == 0 and "link 1" not in err and "link 3" in err
    states = random_states(6, 3, seed=4)
    for s, got in zip(states, eval_states(db, states, tmp_path), strict=True):
        ref = puma_reference(*(np.array(s[k]) for k in ("q", "qd", "qdd")))
        for key in ("H", "G", "V", "P"):
            assert np.allclose(got[key], ref[key], atol=1e-9), key


# -- 5. V, the velocity torques, printed in every language ---------------------------------

GXX = shutil.which("g++")
GCC = shutil.which("gcc")
OCTAVE = shutil.which("octave-cli")
V_MODELS = ["puma560", "planar_2r", "fourbar", "rubbing_arm"]


@pytest.fixture(scope="module")
def v_models(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[str, Path]]:
    """(database, mechanism file) of: the PUMA reduced (run), planar_2r (symbolic
    parameters), the four-bar (a closed chain) and ARM (friction) formed."""
    tmp = tmp_path_factory.mktemp("v")
    (tmp / "rubbing_arm.yaml").write_text(ARM)
    out = {}
    for which in V_MODELS:
        path = tmp / "rubbing_arm.yaml" if which == "rubbing_arm" else EXAMPLES / f"{which}.yaml"
        db = str(tmp / f"{which}.db")
        args = ["run", str(path), "-o", str(tmp / f"{which}.c")] if which == "puma560" \
            else ["form", str(path)]
        code, _, err = invoke(*args, "--db", db, "-q")
        assert code == 0, err
        out[which] = (db, path)
    return out


def v_reference(path: Path, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Pinocchio's nonLinearEffects − computeGeneralizedGravity (of the spanning tree)."""
    model = model_from_mechanism(load_mechanism(path))
    data = model.createData()
    return pin.nonLinearEffects(model, data, q, qd) - pin.computeGeneralizedGravity(
        model, data, q)


def printed(db: str, lang: str, tmp_path: Path, *quantity: str) -> str:
    target = tmp_path / f"v_{lang}.{ {'c': 'c', 'cpp': 'hpp', 'matlab': 'm'}.get(lang, 'py')}"
    code, out, err = invoke("print", "--db", db, "--lang", lang, "--quantity",
                            ",".join(quantity or ("V",)), "-o", str(target))
    assert code == 0, err
    return target.read_text()


def nominal_parameters(code: str) -> list[float]:
    """The param vector's nominal values, from the C/C++ header lines `param[0] = x (nominal
    1.5)`."""
    import re

    return [float(v) for v in re.findall(r"param[\[(]\d+[\])] = \w+ \(nominal ([^;)\s]+)",
                                         code)]


def run_text_v(code: str, n: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    import re

    ns: dict[str, object] = {"sin": np.sin, "cos": np.cos, "V": {}}
    line = re.search(r"^# parameters: (.*)$", code, re.M)
    if line:
        ns.update({k: float(v) for k, v in re.findall(r"(\w+) = (\S+?)(?:,|$)", line[1])})
    for i in range(n):
        ns[f"q{i + 1}"], ns[f"qd{i + 1}"], ns[f"qdd{i + 1}"] = q[i], qd[i], 0.0
    exec(code, ns)
    V = np.zeros(n)
    for i, v in ns["V"].items():  # type: ignore[attr-defined]
        V[i - 1] = v
    return V


def run_sympy_v(code: str, name: str, n: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    import sympy

    ns: dict[str, object] = {}
    exec(code, ns)
    V = ns[name]()["V"]  # type: ignore[operator]
    subs = {sympy.Symbol(k, real=True): v for k, v in ns["PARAMETERS"].items()}  # type: ignore[attr-defined]
    subs.update({sympy.Symbol(f"q{i + 1}", real=True): q[i] for i in range(n)})
    subs.update({sympy.Symbol(f"qd{i + 1}", real=True): qd[i] for i in range(n)})
    return np.array([float(x) for x in V.subs(subs)])


def run_c_v(code: str, name: str, n: int, k: int, states: list[tuple[np.ndarray, np.ndarray]],
            tmp_path: Path) -> list[np.ndarray]:
    import ctypes

    from tests.test_printing import compile_c

    fn = getattr(compile_c(code, tmp_path, name), name)
    fn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    param = np.array(nominal_parameters(code) or [0.0])
    out = []
    for q, qd in states:
        V = np.full(n, np.nan)  # every entry must be written
        args = [q, qd, np.zeros(n), np.zeros(max(k, 1)), param, V]
        fn(*[np.ascontiguousarray(a).ctypes.data_as(ptr) for a in args[:5]],
           V.ctypes.data_as(ptr))
        out.append(V)
    return out


def run_cpp_v(code: str, name: str, n: int, k: int, states: list[tuple[np.ndarray, np.ndarray]],
              tmp_path: Path) -> list[np.ndarray]:
    from tests.test_printers import EIGEN

    (tmp_path / f"{name}.hpp").write_text(code)
    par = nominal_parameters(code)
    vec = ", ".join
    calls = "\n".join(
        f"    {{ Vn q; q << {vec(repr(float(x)) for x in q)}; Vn qd; qd << "
        f"{vec(repr(float(x)) for x in qd)}; {name}(q, qd, Vn::Zero(), sigma, param, V); "
        f"for (int i = 0; i < {n}; ++i) std::printf(\"%.17g \", V(i)); std::printf(\"\\n\"); }}"
        for q, qd in states)
    main = f"""#include "{name}.hpp"
#include <cstdio>
typedef Eigen::Matrix<double, {n}, 1> Vn;
int main()
{{
    Eigen::Matrix<double, {k}, 1> sigma = Eigen::Matrix<double, {k}, 1>::Zero();
    Eigen::Matrix<double, {len(par)}, 1> param;
    {"param << " + vec(repr(x) for x in par) + ";" if par else ""}
    Vn V;
{calls}
    return 0;
}}
"""
    (tmp_path / "main.cpp").write_text(main)
    assert GXX is not None and EIGEN is not None
    subprocess.run([GXX, "-std=c++17", "-Wall", "-Wextra", "-Werror", "-isystem", str(EIGEN),
                    "-I", str(tmp_path), str(tmp_path / "main.cpp"), "-o",
                    str(tmp_path / "main")], check=True, capture_output=True, timeout=300)
    run = subprocess.run([str(tmp_path / "main")], capture_output=True, text=True, check=True)
    return [np.array([float(x) for x in line.split()]) for line in run.stdout.splitlines()]


@pytest.mark.parametrize("which", V_MODELS)
def test_printed_V_is_pinocchios_velocity_torques_in_every_language(
        v_models: dict[str, tuple[str, Path]], which: str, tmp_path: Path) -> None:
    from tests.test_printers import EIGEN
    from tests.test_printing import count_operators, header_count

    db, path = v_models[which]
    mech = load_mechanism(path)
    n, k = mech.n, mech.n_constraints
    rng = np.random.default_rng(31)
    states = [(rng.uniform(-3, 3, n), rng.normal(size=n)) for _ in range(3)]
    refs = [v_reference(path, q, qd) for q, qd in states]
    for lang in ("text", "python", "c", "sympy", "cpp", "matlab"):
        code = printed(db, lang, tmp_path)
        assert "V = qd' C qd, the velocity torques" in code
        if lang in ("text", "python", "c"):
            assert count_operators(code) == header_count(code), lang
        if lang == "text":
            got = [run_text_v(code, n, q, qd) for q, qd in states]
        elif lang == "python":
            mod_path = tmp_path / f"{which}_v.py"
            mod_path.write_text(code)
            fn = getattr(load_module(mod_path), which)
            got = [fn(q, qd)["V"] for q, qd in states]
            assert list(fn(*states[0])) == ["V"]
        elif lang == "sympy":
            got = [run_sympy_v(code, which, n, q, qd) for q, qd in states]
        elif lang == "c":
            if GCC is None:
                continue
            got = run_c_v(code, which, n, k, states, tmp_path)
        elif lang == "cpp":
            if GXX is None or EIGEN is None:
                continue
            got = run_cpp_v(code, which, n, k, states, tmp_path)
        else:
            assert code.startswith(f"function [V] = {which}(q, qd, qdd, sigma, param)")
            if OCTAVE is None:
                continue
            got = refs  # run below, in the Octave test
        for g, r in zip(got, refs, strict=True):
            assert np.allclose(g, r, atol=1e-9), (lang, g, r)
    if GCC is None or GXX is None:
        pytest.skip("gcc or g++ not installed: the printed C or C++ V was not run")


@pytest.mark.skipif(OCTAVE is None, reason="octave-cli not on PATH (.ci/run installs it)")
def test_printed_V_in_octave(v_models: dict[str, tuple[str, Path]], tmp_path: Path) -> None:
    db, path = v_models["puma560"]
    (tmp_path / "puma560.m").write_text(printed(db, "matlab", tmp_path))
    rng = np.random.default_rng(32)
    q, qd = rng.uniform(-3, 3, 6), rng.normal(size=6)
    m = "[" + ", ".join(repr(float(x)) for x in q) + "]", \
        "[" + ", ".join(repr(float(x)) for x in qd) + "]"
    assert OCTAVE is not None
    res = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--no-init-file", "--eval",
                          f"V = puma560({m[0]}, {m[1]}, zeros(1, 6)); printf('%.17g ', V)"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=300, check=True)
    assert np.allclose([float(x) for x in res.stdout.split()], v_reference(path, q, qd),
                       atol=1e-9)


def test_V_beside_the_other_quantities_and_eval_quantity_V(
        v_models: dict[str, tuple[str, Path]], tmp_path: Path) -> None:
    db, path = v_models["puma560"]
    code = printed(db, "python", tmp_path, "H", "C", "G", "V", "P")
    (tmp_path / "all.py").write_text(code)
    fn = load_module(tmp_path / "all.py").puma560
    states = random_states(6, 3, seed=33)
    for s in states:
        q, qd, qdd = (np.array(s[k]) for k in ("q", "qd", "qdd"))
        out, ref = fn(q, qd, qdd), puma_reference(q, qd, qdd)
        assert list(out) == ["H", "C", "G", "V", "P"]
        for key in ("H", "G", "V", "P"):
            assert np.allclose(out[key], ref[key], atol=1e-9), key
        assert np.allclose(np.einsum("ijk,j,k->i", out["C"], qd, qd), ref["V"], atol=1e-9)
    f = tmp_path / "states.json"
    f.write_text(json.dumps(states))
    code, out, err = invoke("eval", "--db", db, "--states", str(f), "--quantity", "V",
                            "-o", str(tmp_path / "V.npy"))
    assert code == 0, err
    V = np.load(tmp_path / "V.npy")
    for s, v in zip(states, V, strict=True):
        assert np.allclose(v, puma_reference(*(np.array(s[k]) for k in ("q", "qd", "qdd")))["V"],
                           atol=1e-9)
    code, _, err = invoke("print", "--db", db, "--quantity", "W")
    assert code == 2 and "unknown quantity 'W'" in err and "_W_" not in err
    assert "H, C, G, V, P" in err


# -- 6. help texts, the simulation's plot, where the URDF files are ---------------------------


def test_help_names_the_six_languages_and_the_defaults() -> None:
    top = shell("--help", cwd=ROOT)
    assert top.returncode == 0
    line = " ".join(top.stdout.split("\n  print ", 1)[1].split("\n  reduce ")[0].split())
    assert all(x in line for x in ("text", "Python", "C,", "C++", "MATLAB", "SymPy")), line
    run = " ".join(shell("run", "--help", cwd=ROOT).stdout.split())
    lang = run.split("--lang [text|python|c|sympy|matlab|cpp]", 1)[1].split(" -o,", 1)[0]
    assert "the printed language" in lang and "[default: c]" in lang
    assert "MODEL.c" in run and "--no-friction" in run and "--accept-invalid-inertia" in run
    assert "armature" in run  # --no-friction says the armature stays


def test_simulate_writes_its_plot_where_it_is_told_or_into_out(tmp_path: Path) -> None:
    """examples/simulate.py, run from another directory, leaves nothing there: its plot goes
    to --png FILE (its folder made), by default to out/ of the repository, which git
    ignores; the trajectory it prints matches pinocchio.aba's."""
    spec = importlib.util.spec_from_file_location("simulate", EXAMPLES / "simulate.py")
    assert spec is not None and spec.loader is not None
    sim = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(sim)
    assert sim.DEFAULT_PNG == ROOT / "out" / "simulate_puma560.png"
    assert "/out/" in (ROOT / ".gitignore").read_text().split()
    png = tmp_path / "plots" / "q.png"
    p = subprocess.run([sys.executable, str(EXAMPLES / "simulate.py"), "--duration", "0.01",
                        "--png", str(png)], env=ENV, cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    diff = float(p.stdout.split("max |q - q_pin| = ")[1].split()[0])
    assert diff < 1e-10
    left = sorted(x.name for x in tmp_path.iterdir())
    if importlib.util.find_spec("matplotlib") is None:
        assert left == [] or left == ["plots"]
        pytest.skip("matplotlib is not installed: no plot was drawn")
    assert left == ["plots"] and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_readme_says_where_the_example_robot_data_urdfs_are() -> None:
    readme = (ROOT / "README.md").read_text()
    assert "site-packages/cmeel.prefix/share/example-robot-data/robots" in readme
    line = next(ln for ln in readme.splitlines() if ln.startswith('python -c "import pinocchio'))
    p = subprocess.run(line, shell=True, capture_output=True, text=True, env=ENV, cwd=ROOT)
    robots = Path(p.stdout.strip())
    assert robots == ROBOTS and (robots / "ur_description/urdf/ur5_robot.urdf").is_file()


def test_benchmarks_md_is_a_reference_with_a_command_per_section() -> None:
    """BENCHMARKS.md: at most 600 lines, no journal words (work periods, ticket numbers),
    and every measured section names the command that regenerates it, one of
    benchmarks/run_all.py's sections (whose --list prints every command it runs)."""
    text = (ROOT / "BENCHMARKS.md").read_text()
    assert len(text.splitlines()) <= 600
    assert not re.search(r"\b[Ss]ession \d|\b[Ii]ssue \d", text)
    marked = re.findall(r"<!-- run_all: ([\w-]+) -->", text)
    listing = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run_all.py"), "--list"],
                             capture_output=True, text=True, check=True, cwd=ROOT).stdout
    for name in (m for m in marked if m != "machine"):
        assert f"run_all.py --quick --section {name}`" in text, name
        assert name in listing, name
    for title in re.findall(r"^## (.+)$", text, re.M):
        if title != "Tried and dropped":
            body = text.split(f"## {title}\n", 1)[1].split("\n## ", 1)[0]
            assert "python benchmarks/" in body, title
