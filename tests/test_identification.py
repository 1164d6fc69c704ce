"""Issue 12: joint friction and armature (F, H), the regressor Y, the base parameters.

References: Pinocchio 4.1 (``model.armature`` in crba and rnea; ``computeJointTorqueRegressor``;
the URDF parser's ``model.damping`` / ``model.friction``); the friction law
F = Fv q̇ + Fc sign(q̇) + Fo evaluated here with NumPy, independently of the graph.
"""

from __future__ import annotations

import copy
import ctypes
import json
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym import samples
from robosym.app.model import Model
from robosym.core.graph import PARAMETER
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.evaluation.states import State
from robosym.formation.base_parameters import base_parameters, stacked
from robosym.formation.newton_euler import form_graph
from robosym.formation.regressor import parameter_names
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism, load_mechanism_text
from robosym.printing import PrintHeader, print_graph
from tests.conftest import ROBOTS
from tests.pin_document import build_model
from tests.pinref import model_from_mechanism, pin_configuration
from tests.test_printing import (
    GCC,
    c_parameters,
    c_signature,
    compile_c,
    require_gcc,
    run_python,
)

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
TOL = 1e-9

# SCARA (RRPR) with friction and armature on every joint; Fv of joint 2 a named parameter.
FRICTION = [
    {"armature": 0.05, "friction": {"viscous": 0.8, "coulomb": 1.5, "offset": -0.2}},
    {"armature": 0.03, "friction": {"viscous": "fv2", "coulomb": 0.9}},
    {"armature": 0.4, "friction": {"viscous": 12.0, "coulomb": 7.0, "offset": 3.0}},
    {"friction": {"coulomb": 0.1}},
]


def scara_with_friction() -> dict:
    doc = yaml.safe_load((EXAMPLES / "scara.yaml").read_text())
    doc["parameters"] = {**doc.get("parameters", {}), "fv2": 0.6}
    for link, extra in zip(doc["links"], FRICTION, strict=True):
        link.update(copy.deepcopy(extra))
    return doc


def joint_arrays(doc: dict) -> tuple[np.ndarray, ...]:
    p = doc["parameters"]

    def num(x: object) -> float:
        return float(p[x]) if isinstance(x, str) else float(x)  # type: ignore[arg-type]

    ia = np.array([num(e.get("armature", 0.0)) for e in FRICTION])
    fv, fc, fo = (np.array([num(e["friction"].get(k, 0.0)) for e in FRICTION])
                  for k in ("viscous", "coulomb", "offset"))
    return ia, fv, fc, fo


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (count, n))
    qd = rng.normal(size=(count, n))
    qd[0, 1] = 0.0  # sign(0) = 0: no Coulomb torque on a joint at rest
    return q, qd, rng.normal(size=(count, n))


@pytest.mark.parametrize("p_form", ["recursive", "formula"])
def test_friction_and_armature_match_pinocchio(p_form: str) -> None:
    doc = scara_with_friction()
    mech = load_mechanism_text(yaml.safe_dump(doc), "yaml", "scara_friction.yaml")
    assert mech.warnings == []
    graph = form_graph(mech, p_form=p_form)
    model, _ = build_model(doc)
    ia, fv, fc, fo = joint_arrays(doc)
    model.armature = ia
    data = model.createData()
    n = mech.n
    q, qd, qdd = states(n, 4, 3)
    out = evaluate_graph(graph, n, 0, q, qd, qdd)
    for s in range(len(q)):
        friction = fv * qd[s] + fc * np.sign(qd[s]) + fo
        assert rel_err(out["F"][s], friction) <= TOL
        assert rel_err(out["H"][s], pin.crba(model, data, q[s])) <= TOL
        ref = pin.rnea(model, data, q[s], qd[s], qdd[s]) + friction
        assert rel_err(out["P"][s], ref) <= TOL
    # G and C do not see friction or armature
    model.armature = np.zeros(n)
    for s in range(len(q)):
        assert rel_err(out["G"][s], pin.computeGeneralizedGravity(model, data, q[s])) <= TOL
    # the named parameter acts: Fv2 doubled doubles the viscous term of joint 2
    two = evaluate_graph(graph, n, 0, q, qd, qdd, params={"fv2": 1.2})
    assert rel_err(two["F"][:, 1] - out["F"][:, 1], 0.6 * qd[:, 1]) <= TOL


def test_no_friction_no_F_and_no_sign_input() -> None:
    graph = form_graph(samples.puma560())
    assert not any(e.quantity == "F" for e in graph.elements)
    assert not any(v.input_kind == "sgn" for v in graph.variables)


def test_negative_friction_is_refused() -> None:
    doc = scara_with_friction()
    doc["links"][0]["friction"]["viscous"] = -1.0
    with pytest.raises(Exception, match="viscous"):
        load_mechanism_text(yaml.safe_dump(doc), "yaml", "bad.yaml")


@pytest.mark.skipif(not ROBOTS.is_dir(), reason="example-robot-data not installed")
def test_urdf_dynamics_is_pinocchios_damping_and_friction() -> None:
    path = ROBOTS / "z1_description" / "urdf" / "z1.urdf"
    mech = load_mechanism(str(path))
    model = pin.buildModelFromUrdf(str(path))
    assert np.any(model.damping) and np.any(model.friction)
    assert [b.viscous.const for b in mech.bodies] == pytest.approx(list(model.damping))
    assert [b.coulomb.const for b in mech.bodies] == pytest.approx(list(model.friction))
    graph = form_graph(mech)
    n = mech.n
    q, qd, qdd = states(n, 2, 5)
    out = evaluate_graph(graph, n, 0, q, qd, qdd)
    data = model.createData()
    for s in range(2):
        friction = model.damping * qd[s] + model.friction * np.sign(qd[s])
        ref = pin.rnea(model, data, q[s], qd[s], qdd[s]) + friction
        assert rel_err(out["P"][s], ref) <= TOL


def run_printed_c(code: str, tmp: Path, shapes: dict[str, tuple[int, ...]],
                  st: State) -> dict[str, np.ndarray]:
    """Compile printed C (strict flags) and call it per state; outputs by ``shapes``."""
    lib = compile_c(code, tmp, "ident")
    name, args = c_signature(code)
    fn = getattr(lib, name)
    fn.restype = None
    param = np.array([v for _, v in c_parameters(code)])
    outs: dict[str, list[np.ndarray]] = {a: [] for a in args if a in shapes}
    dbl = ctypes.POINTER(ctypes.c_double)
    for s in range(st.count):
        inputs = {"q": st.q[s], "qd": st.qd[s], "qdd": st.qdd[s], "sigma": None,
                  "param": param}
        call: list[object] = []
        keep: list[np.ndarray] = []
        for a in args:
            if a in shapes:
                arr = np.full(shapes[a], np.nan)
                outs[a].append(arr)
            elif inputs[a] is None or inputs[a].size == 0:  # type: ignore[union-attr]
                call.append(None)
                continue
            else:
                arr = np.ascontiguousarray(inputs[a], dtype=float)
            keep.append(arr)
            call.append(arr.ctypes.data_as(dbl))
        fn(*call)
    return {a: np.array(v) for a, v in outs.items()}


def test_printed_python_and_c_compute_sign_and_friction(tmp_path: Path) -> None:
    """The sign(q̇) input in each printer's prologue: Python (NumPy) and C agree with the
    friction law and Pinocchio, with sign(0) = 0."""
    doc = scara_with_friction()
    mech = load_mechanism_text(yaml.safe_dump(doc), "yaml", "scara_friction.yaml")
    graph, header = form_graph(mech), PrintHeader.from_mechanism(mech)
    model, _ = build_model(doc)
    ia, fv, fc, fo = joint_arrays(doc)
    model.armature = ia
    data = model.createData()
    n = mech.n
    q, qd, qdd = states(n, 3, 8)
    st = State(q, qd, qdd)
    friction = fv * qd + fc * np.sign(qd) + fo
    ref_p = np.array([pin.rnea(model, data, q[s], qd[s], qdd[s]) for s in range(3)]) + friction
    py = run_python(print_graph(graph, header, "python", ["F", "P"]), st)
    assert rel_err(py["F"], friction) <= TOL and rel_err(py["P"], ref_p) <= TOL
    for lang in ("text", "matlab", "cpp", "sympy"):
        assert "sgn2" in print_graph(graph, header, lang, ["F"])
    if GCC is None:
        pytest.skip("gcc not on PATH")
    c = print_graph(graph, header, "c", ["F", "P"])
    assert "(double)((qd[0] > 0.0) - (qd[0] < 0.0))" in c
    out = run_printed_c(c, tmp_path, {"F": (n,), "P": (n,)}, st)
    assert rel_err(out["F"], friction) <= TOL and rel_err(out["P"], ref_p) <= TOL


# ---- the regressor Y ------------------------------------------------------------------------
# Pinocchio's per-body order (about the joint frame origin) and ours (regressor.py)
PIN_ORDER = {"M": 0, "MX": 1, "MY": 2, "MZ": 3, "XX": 4, "XY": 5, "YY": 6, "XZ": 7, "YZ": 8,
             "ZZ": 9}
REGRESSOR_CASES = {
    "puma560": lambda: load_mechanism(str(EXAMPLES / "puma560.yaml")),       # serial
    "stanford_arm": lambda: load_mechanism(str(EXAMPLES / "stanford_arm.yaml")),  # prismatic
    "scara": lambda: load_mechanism(str(EXAMPLES / "scara.yaml")),           # prismatic
    "torso_two_arms": lambda: load_mechanism(str(EXAMPLES / "torso_two_arms.yaml")),  # tree
    "random_tree": lambda: samples.random_mechanism(4, 5, tree=True),
}


def random_pi(model: pin.Model, rng: np.random.Generator, n: int) -> tuple[np.ndarray, dict]:
    """Random physically consistent inertias put into ``model``, and the matching standard
    parameters (our names) with random Ia, Fv, Fc, Fo."""
    params: dict[str, float] = {}
    for j in range(n):
        A = rng.normal(size=(3, 3))
        inertia = pin.Inertia(float(rng.uniform(0.5, 3.0)), rng.normal(scale=0.2, size=3),
                              A @ A.T + 0.1 * np.eye(3))
        model.inertias[j + 1] = inertia
        dyn = inertia.toDynamicParameters()  # m, mc, I about the joint origin (pin order)
        for name, k in PIN_ORDER.items():
            params[f"{name}{j + 1}"] = float(dyn[k])
        for name in ("Ia", "Fv", "Fc", "Fo"):
            params[f"{name}{j + 1}"] = float(rng.uniform(0.0, 1.0))
    model.armature = np.array([params[f"Ia{j + 1}"] for j in range(n)])
    return np.array([params[x] for x in parameter_names(n)]), params


@pytest.mark.parametrize("case", sorted(REGRESSOR_CASES))
def test_regressor_matches_pinocchio(case: str) -> None:
    mech = REGRESSOR_CASES[case]()
    n = mech.n
    graph = form_graph(mech, identification=True)
    names = parameter_names(n)
    formed = {v.name for v in graph.variables if v.type == PARAMETER}
    assert set(names) <= formed  # all 14 per joint, zero nominal values included
    model = model_from_mechanism(mech)
    data = model.createData()
    rng = np.random.default_rng(11)
    pi, params = random_pi(model, rng, n)
    q, qd, qdd = states(n, 3, 12)
    out = evaluate_graph(graph, n, 0, q, qd, qdd, params=params)
    nominal = evaluate_graph(graph, n, 0, q, qd, qdd)
    assert out["Y"].shape == (3, n, 14 * n)
    assert rel_err(out["Y"], nominal["Y"]) <= 1e-12  # Y does not depend on π
    for s in range(len(q)):
        Y = out["Y"][s]
        Yp = pin.computeJointTorqueRegressor(model, data, q[s], qd[s], qdd[s])
        for j in range(n):
            for name, k in PIN_ORDER.items():
                assert rel_err(Y[:, names.index(f"{name}{j + 1}")], Yp[:, 10 * j + k]) <= TOL
            cols = [names.index(f"{x}{j + 1}") for x in ("Ia", "Fv", "Fc", "Fo")]
            e = np.eye(n)[:, j]
            for col, want in zip(cols, (qdd[s, j], qd[s, j], np.sign(qd[s, j]), 1.0),
                                 strict=True):
                assert rel_err(Y[:, col], want * e) <= TOL
        fv, fc, fo = (np.array([params[f"{x}{j + 1}"] for j in range(n)])
                      for x in ("Fv", "Fc", "Fo"))
        ref = (pin.rnea(model, data, q[s], qd[s], qdd[s])
               + fv * qd[s] + fc * np.sign(qd[s]) + fo)
        assert rel_err(Y @ pi, ref) <= TOL
        assert rel_err(out["P"][s], ref) <= TOL


def test_identification_refuses_a_closed_chain() -> None:
    with pytest.raises(InputError, match="closed chain"):
        form_graph(load_mechanism(str(EXAMPLES / "fourbar.yaml")), identification=True)


# ---- base parameters ------------------------------------------------------------------------
BASE_CASES = {
    "puma560": lambda: load_mechanism(str(EXAMPLES / "puma560.yaml")),
    "stanford_arm": lambda: load_mechanism(str(EXAMPLES / "stanford_arm.yaml")),
    "scara": lambda: load_mechanism(str(EXAMPLES / "scara.yaml")),
    "planar_2r": lambda: load_mechanism(str(EXAMPLES / "planar_2r.yaml")),
    "ur5": lambda: load_mechanism(str(ROBOTS / "ur_description" / "urdf" / "ur5_robot.urdf")),
    "torso_two_arms": lambda: load_mechanism(str(EXAMPLES / "torso_two_arms.yaml")),
    "random_serial": lambda: samples.random_mechanism(21, 4, tree=False),
    "random_tree": lambda: samples.random_mechanism(22, 5, tree=True),
}


def pinocchio_rank(model: pin.Model, n: int, count: int, seed: int) -> int:
    """Rank (SVD, NumPy's default tolerance) of Pinocchio's regressor stacked over random
    states, with the columns of Ia, Fv, Fc, Fo per joint (q̈ⱼ, q̇ⱼ, sign q̇ⱼ, 1 in row j)."""
    data = model.createData()
    q, qd, qdd = states(n, count, seed)
    rows = []
    for s in range(count):
        Yp = pin.computeJointTorqueRegressor(model, data, q[s], qd[s], qdd[s])
        extra = np.hstack([np.diag(x) for x in (qdd[s], qd[s], np.sign(qd[s]), np.ones(n))])
        rows.append(np.hstack([Yp, extra]))
    return int(np.linalg.matrix_rank(np.vstack(rows)))


def base_of(mech: object) -> tuple[object, object]:
    graph = form_graph(mech, identification=True)  # type: ignore[arg-type]
    n = mech.n  # type: ignore[attr-defined]
    W = stacked(lambda q, qd, qdd: evaluate_graph(graph, n, 0, q, qd, qdd)["Y"], n, 40, 0)
    return graph, base_parameters(W, parameter_names(n), 40, 0)


@pytest.mark.parametrize("case", sorted(BASE_CASES))
def test_base_parameters_rank_and_yb_beta(case: str) -> None:
    if case == "ur5" and not ROBOTS.is_dir():
        pytest.skip("example-robot-data not installed")
    mech = BASE_CASES[case]()
    n = mech.n
    graph, bp = base_of(mech)
    assert bp.b == pinocchio_rank(model_from_mechanism(mech), n, 30, 99)
    # Yb β = Y π at fresh random states, for a random π (not the one of the fit)
    rng = np.random.default_rng(5)
    pi = rng.normal(size=14 * n)
    q, qd, qdd = states(n, 5, 6)
    Y = evaluate_graph(graph, n, 0, q, qd, qdd)["Y"]
    Yb = Y[:, :, bp.base]
    assert rel_err(np.einsum("sia,a->si", Yb, bp.beta(pi)), Y @ pi) <= TOL


def test_regrouped_names_follow_khalil_bennis_on_the_puma() -> None:
    """Khalil–Bennis for a revolute chain: XXjR = XXj − YYj (+ the next link's terms),
    MX2R = MX2 + a2·(M3 + … + M6), ZZ1R = ZZ1 + Ia1 + YY2 + …; every relation numeric at
    the nominal geometry (a2 = 0.4318)."""
    _, bp = base_of(load_mechanism(str(EXAMPLES / "puma560.yaml")))
    rel = {name: dict(terms) for name, terms in zip(bp.base_names, bp.relations(),
                                                     strict=True)}
    for j in (2, 3, 4, 5, 6):
        assert rel[f"XX{j}R"][f"YY{j}"] == pytest.approx(-1.0)
    assert all(rel["MX2R"][f"M{j}"] == pytest.approx(0.4318) for j in (3, 4, 5, 6))
    assert rel["ZZ1R"]["Ia1"] == pytest.approx(1.0) and rel["ZZ1R"]["YY2"] == pytest.approx(1.0)
    assert all(f"YY{j}" not in bp.base_names and f"M{j}" not in bp.base_names
               for j in range(1, 7))


# ---- the database and the CLI ---------------------------------------------------------------
def cli_ok(*args: str) -> str:
    res = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return res.output


def test_cli_form_base_reduce_print_eval_status(tmp_path: Path) -> None:
    """form --identification, base, reduce; the printed Yb (Python, C) and eval's Y, Yb
    against Pinocchio's regressor; status shows π's order, b and the relations; the rows go
    with the model."""
    db = str(tmp_path / "ident.db")
    path = str(EXAMPLES / "planar_2r.yaml")
    cli_ok("form", path, "--identification", "--db", db)
    out = cli_ok("base", "--db", db)
    assert "b = 13 of 28 standard parameters" in out and "ZZ1R = ZZ1 + Ia1 + M2" in out
    cli_ok("reduce", "--db", db, "-q")
    st = json.loads(cli_ok("status", "--db", db, "--json"))
    ident = st["identification"]
    assert ident["standard_parameters"] == parameter_names(2) and ident["b"] == 13
    assert st["elements"]["Yb"]["distinct"] == 2 * 13
    con = sqlite3.connect(db)
    rows = con.execute("SELECT name, standard FROM base_parameter ORDER BY position").fetchall()
    rel = con.execute("SELECT standard, coefficient FROM base_relation WHERE position = 0 "
                      "ORDER BY standard").fetchall()
    con.close()
    assert len(rows) == 13 and rows[0] == ("ZZ1R", "ZZ1")
    assert dict(rel) == pytest.approx({"ZZ1": 1.0, "Ia1": 1.0, "M2": 1.0})  # l1 = 1
    base = [parameter_names(2).index(std) for _, std in rows]
    mech = load_mechanism(path)
    model = model_from_mechanism(mech)
    data = model.createData()
    q, qd, qdd = states(2, 3, 21)
    ref = []
    for s in range(3):
        Yp = pin.computeJointTorqueRegressor(model, data, q[s], qd[s], qdd[s])
        Y = np.zeros((2, 28))
        for j in range(2):
            for name, k in PIN_ORDER.items():
                Y[:, parameter_names(2).index(f"{name}{j + 1}")] = Yp[:, 10 * j + k]
            for x, v in zip(("Ia", "Fv", "Fc", "Fo"),
                            (qdd[s, j], qd[s, j], np.sign(qd[s, j]), 1.0), strict=True):
                Y[j, parameter_names(2).index(f"{x}{j + 1}")] = v
        ref.append(Y)
    ref_Y = np.array(ref)
    with Model(db) as m:
        got = m.evaluate(q, qd, qdd)
        one = m.evaluate(q[0], qd[0], qdd[0])  # num_values, level by level
        code = m.print("python", ["Yb"])
        c = m.print("c", ["Yb"])
    assert rel_err(got["Y"], ref_Y) <= TOL and rel_err(got["Yb"], ref_Y[:, :, base]) <= TOL
    assert rel_err(one["Yb"], ref_Y[0][:, base]) <= TOL
    assert rel_err(run_python(code, State(q, qd, qdd))["Yb"], ref_Y[:, :, base]) <= TOL
    require_gcc()
    out_c = run_printed_c(c, tmp_path, {"Yb": (2, 13)}, State(q, qd, qdd))
    assert rel_err(out_c["Yb"], ref_Y[:, :, base]) <= TOL
    cli_ok("destroy", "--db", db)
    con = sqlite3.connect(db)
    assert con.execute("SELECT count(*) FROM base_parameter").fetchone() == (0,)
    assert con.execute("SELECT count(*) FROM base_relation").fetchone() == (0,)
    con.close()


def test_cli_refusals_are_one_line(tmp_path: Path) -> None:
    db = str(tmp_path / "r.db")
    res = CliRunner().invoke(cli, ["form", str(EXAMPLES / "fourbar.yaml"), "--identification",
                                   "--db", db])
    assert res.exit_code == 2 and "not formed for a closed chain" in res.output
    cli_ok("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db)
    res = CliRunner().invoke(cli, ["base", "--db", db])
    assert res.exit_code == 2 and "form it with --identification" in res.output
    assert len(res.output.strip().splitlines()) == 1


# ---- examples/identify.py -------------------------------------------------------------------
def _identify_module():  # type: ignore[no-untyped-def]
    import importlib.util

    spec = importlib.util.spec_from_file_location("identify_example", EXAMPLES / "identify.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclass looks its module up
    spec.loader.exec_module(mod)
    return mod


def test_identify_example_exact_without_noise_and_within_error_bars(tmp_path: Path) -> None:
    mod = _identify_module()
    exact = mod.identify(noise=0.0, samples=300, seed=3, db=str(tmp_path / "a.db"))
    assert np.max(np.abs(exact.estimate - exact.true)) <= 1e-6
    assert exact.names[0] == "ZZ1R" and len(exact.names) == 13
    noisy = mod.identify(noise=0.05, samples=300, seed=3, db=str(tmp_path / "b.db"))
    err = np.abs(noisy.estimate - noisy.true)
    assert np.all(err <= 5 * noisy.std) and np.all(noisy.std > 0)
    png = tmp_path / "torques.png"
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert not mod.plot(noisy, str(png))
    else:
        assert mod.plot(noisy, str(png)) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
@settings(max_examples=4, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 4), tree=st.booleans())
def test_random_robots_base_rank_and_regressor(seed: int, n: int, tree: bool) -> None:
    """Random serial chains and trees (revolute and prismatic, general axes): b equals the
    rank of Pinocchio's stacked regressor and Yb β = Y π."""
    mech = samples.random_mechanism(seed, n, tree=tree)
    graph, bp = base_of(mech)
    assert bp.b == pinocchio_rank(model_from_mechanism(mech), n, 30, seed + 1)
    rng = np.random.default_rng(seed)
    pi = rng.normal(size=14 * n)
    q, qd, qdd = states(n, 3, seed + 2)
    Y = evaluate_graph(graph, n, 0, q, qd, qdd)["Y"]
    assert rel_err(np.einsum("sia,a->si", Y[:, :, bp.base], bp.beta(pi)), Y @ pi) <= TOL


def test_single_elements_of_F_and_Y_print_and_Yb_is_refused_in_one_line() -> None:
    mech = load_mechanism(str(EXAMPLES / "planar_2r.yaml"))
    graph, header = form_graph(mech, identification=True), PrintHeader.from_mechanism(mech)
    text = print_graph(graph, header, "text", ["Y[1,6]", "F[2]"])
    assert "Y[1,6] = qdd1" in text and "F[2] = " in text  # ∂P1/∂ZZ1 = q̈1
    with pytest.raises(InputError, match=r"has no Yb \(robosym base forms it"):
        print_graph(graph, header, "text", ["Yb[1,2]"])


def test_forward_dynamics_with_friction_and_armature_matches_aba() -> None:
    """FD = H⁻¹(τ − q̇ᵀCq̇ − hG − F) with the armature in H: pin.aba with model.armature set
    and the friction torques taken off τ (a joint at rest has no Coulomb torque)."""
    from robosym.evaluation.evaluate import evaluate_graph

    doc = scara_with_friction()
    mech = load_mechanism_text(yaml.safe_dump(doc), "yaml", "scara_friction.yaml")
    g = form_graph(mech, forward_dynamics=True)
    n = mech.n
    q, qd, _ = states(n, 6, 11)
    tau = np.random.default_rng(12).normal(scale=5.0, size=(6, n))
    out = evaluate_graph(g, n, 0, q, qd, tau=tau, params={"fv2": 0.6})
    ia, fv, fc, fo = joint_arrays(doc)
    model = model_from_mechanism(mech)
    model.armature = ia
    data = model.createData()
    for s in range(len(q)):
        friction = fv * qd[s] + fc * np.sign(qd[s]) + fo
        ref = pin.aba(model, data, pin_configuration(model, q[s]), qd[s],
                      tau[s] - friction)
        assert rel_err(out["FD"][s], ref) <= TOL, s
