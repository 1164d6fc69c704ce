"""Derivatives of the dynamics (form --derivatives): dP_dq, dP_dqd against Pinocchio's
computeRNEADerivatives and dFD_dq, dFD_dqd, dFD_dtau against computeABADerivatives, formed,
reduced, evaluated (both paths, eval --states) and printed (Python, C compiled with gcc);
friction and armature against central differences; the refusals."""

from __future__ import annotations

import ctypes
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym import Model, samples
from robosym.core.graph import CalculatingGraph
from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, print_graph
from tests import pinref
from tests.conftest import EXAMPLES, ROBOTS
from tests.pin_document import build_model, file_model

GCC = shutil.which("gcc")
TOL = 1e-9
RNEA = ("dP_dq", "dP_dqd")
ABA = ("dFD_dq", "dFD_dqd", "dFD_dtau")


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - b).max() / max(1.0, np.abs(b).max()))


def pin_model(robot: str | Mechanism) -> pin.Model:
    """Pinocchio's model: the project's document helper for a YAML, buildModelFromUrdf for a
    URDF, model_from_mechanism for a mechanism in memory."""
    if isinstance(robot, Mechanism):
        return pinref.model_from_mechanism(robot)
    return file_model(EXAMPLES / robot)


def states(n: int, count: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
            rng.normal(size=(count, n)), rng.normal(scale=5.0, size=(count, n)))


def reference(model: pin.Model, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
              tau: np.ndarray) -> dict[str, np.ndarray]:
    """Pinocchio's derivatives for every state, under robosym's names."""
    data = model.createData()
    out: dict[str, list[np.ndarray]] = {k: [] for k in (*RNEA, *ABA)}
    for s in range(len(q)):
        qs = pinref.pin_configuration(model, q[s])
        pin.computeRNEADerivatives(model, data, qs, qd[s], qdd[s])
        out["dP_dq"].append(data.dtau_dq.copy())
        out["dP_dqd"].append(data.dtau_dv.copy())
        pin.computeABADerivatives(model, data, qs, qd[s], tau[s])
        out["dFD_dq"].append(data.ddq_dq.copy())
        out["dFD_dqd"].append(data.ddq_dv.copy())
        Minv = np.triu(data.Minv)
        out["dFD_dtau"].append(Minv + np.triu(Minv, 1).T)
    return {k: np.array(v) for k, v in out.items()}


def check(out: dict[str, np.ndarray], ref: dict[str, np.ndarray],
          keys: tuple[str, ...] = (*RNEA, *ABA)) -> None:
    for k in keys:
        assert _rel(out[k], ref[k]) <= TOL, (k, _rel(out[k], ref[k]))


@pytest.mark.parametrize("robot", ["puma560.yaml", "arm7.urdf", "stanford_arm.yaml",
                                   "torso_two_arms.yaml"])
def test_formed_derivatives_equal_pinocchio(robot: str) -> None:
    """The bundled arms (the PUMA by the document helper, arm7 by buildModelFromUrdf), a
    prismatic joint (Stanford arm) and a tree."""
    mech = load_mechanism(EXAMPLES / robot)
    g = form_graph(mech, forward_dynamics=True, derivatives=True)
    q, qd, qdd, tau = states(mech.n, 4, 3)
    out = evaluate_graph(g, mech.n, 0, q, qd, qdd, tau=tau)
    check(out, reference(pin_model(robot), q, qd, qdd, tau))


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 7), st.booleans(), st.sampled_from([0.0, 0.5]))
def test_random_robots_equal_pinocchio(seed: int, n: int, tree: bool, prismatic: float) -> None:
    mech = samples.random_mechanism(seed, n, tree=tree, prismatic_fraction=prismatic)
    g = form_graph(mech, forward_dynamics=True, derivatives=True)
    q, qd, qdd, tau = states(n, 2, seed)
    out = evaluate_graph(g, n, 0, q, qd, qdd, tau=tau)
    check(out, reference(pin_model(mech), q, qd, qdd, tau))


@pytest.mark.parametrize("seed", [3, 8])
def test_symbolic_inertia_derivatives_equal_pinocchio(seed: int) -> None:
    """The analytical recursion over symbolic inertial parameters (a random tree with a
    prismatic joint; evaluated at their nominal values) and its ∂P/∂q̇ = 2 C(q, q̇), with C
    Pinocchio's computeCoriolisMatrix (no friction: a physical identity)."""
    mech = samples.random_mechanism(seed, 5, tree=True, prismatic_fraction=0.3)
    g = form_graph(mech, symbolic_inertia=True, derivatives=True)
    q, qd, qdd, tau = states(mech.n, 2, seed)
    out = evaluate_graph(g, mech.n, 0, q, qd, qdd, tau=tau)
    model = pin_model(mech)
    check(out, reference(model, q, qd, qdd, tau), RNEA)
    data = model.createData()
    for s in range(len(q)):
        Cm = pin.computeCoriolisMatrix(model, data, pinref.pin_configuration(model, q[s]), qd[s])
        assert _rel(out["dP_dqd"][s], 2.0 * Cm) <= TOL


def test_structure_and_no_derivatives_by_default() -> None:
    mech = load_mechanism(EXAMPLES / "puma560.yaml")
    plain = {e.quantity for e in form_graph(mech, forward_dynamics=True).elements}
    assert not plain & {*RNEA, *ABA}
    g = form_graph(mech, derivatives=True)
    kinds = {e.quantity for e in g.elements}
    assert set(RNEA) <= kinds and not kinds & set(ABA)  # dFD only with the forward dynamics
    # zero derivatives are never stored: P1 does not depend on q1 (vertical first axis)
    assert not [e for e in g.elements if e.quantity == "dP_dq" and e.j == 0]


def _with_friction(tmp: Path) -> Path:
    doc = yaml.safe_load((EXAMPLES / "puma560.yaml").read_text())
    for k, link in enumerate(doc["links"]):
        link["armature"] = 0.1 * (k + 1)
        link["friction"] = {"viscous": 0.5 + k, "coulomb": 0.3, "offset": 0.05}
    path = tmp / "puma_friction.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_friction_and_armature_by_central_differences(tmp_path: Path) -> None:
    """∂/∂q̇ of Fv q̇ + Fc sign(q̇) is Fv away from q̇ = 0; the armature is in H."""
    mech = load_mechanism(_with_friction(tmp_path))
    n = mech.n
    g = form_graph(mech, forward_dynamics=True, derivatives=True)
    q, qd, qdd, tau = (x[0] for x in states(n, 1, 5))
    qd = np.where(np.abs(qd) < 0.1, 0.5, qd)  # away from the sign's jump
    out = evaluate_graph(g, n, 0, q, qd, qdd, tau=tau)
    h = 1e-6

    def P(q_: np.ndarray, qd_: np.ndarray) -> np.ndarray:
        return evaluate_graph(g, n, 0, q_, qd_, qdd)["P"][0]

    def FD(q_: np.ndarray, qd_: np.ndarray, tau_: np.ndarray) -> np.ndarray:
        return evaluate_graph(g, n, 0, q_, qd_, tau=tau_)["FD"][0]

    E = np.eye(n) * h
    num = {
        "dP_dq": np.array([(P(q + E[j], qd) - P(q - E[j], qd)) / (2 * h) for j in range(n)]).T,
        "dP_dqd": np.array([(P(q, qd + E[j]) - P(q, qd - E[j])) / (2 * h) for j in range(n)]).T,
        "dFD_dq": np.array([(FD(q + E[j], qd, tau) - FD(q - E[j], qd, tau)) / (2 * h)
                            for j in range(n)]).T,
        "dFD_dqd": np.array([(FD(q, qd + E[j], tau) - FD(q, qd - E[j], tau)) / (2 * h)
                             for j in range(n)]).T,
        "dFD_dtau": np.array([(FD(q, qd, tau + E[j]) - FD(q, qd, tau - E[j])) / (2 * h)
                              for j in range(n)]).T,
    }
    for k, ref in num.items():
        assert _rel(out[k][0], ref) <= 1e-6, k
    # the viscous coefficients are on dP_dqd's diagonal (Pinocchio's dtau_dv has no friction)
    model = pinref.model_from_mechanism(dataclasses_without_friction(mech))
    model.armature = np.array([0.1 * (k + 1) for k in range(n)])
    data = model.createData()
    pin.computeRNEADerivatives(model, data, q, qd, qdd)
    assert _rel(out["dP_dqd"][0] - np.diag([0.5 + k for k in range(n)]), data.dtau_dv) <= TOL


def dataclasses_without_friction(mech: Mechanism) -> Mechanism:
    import dataclasses

    from robosym.core.mechanism import Lin

    return dataclasses.replace(mech, bodies=[
        dataclasses.replace(b, viscous=Lin(), coulomb=Lin(), friction_offset=Lin(),
                            armature=Lin()) for b in mech.bodies])


def test_closed_chain_dP_by_central_differences() -> None:
    """A closed chain: dP_dq, dP_dqd are the partial derivatives of P(q, q̇, q̈, σ) at fixed
    σ (its dFD: tests/test_closed_derivatives.py)."""
    mech = load_mechanism(EXAMPLES / "fourbar.yaml")
    n, k = mech.n, mech.n_constraints
    g = form_graph(mech, derivatives=True)
    rng = np.random.default_rng(2)
    q, qd, qdd, sigma = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n), \
        rng.normal(size=k)
    out = evaluate_graph(g, n, k, q, qd, qdd, sigma)
    h = 1e-6
    E = np.eye(n) * h

    def P(q_: np.ndarray, qd_: np.ndarray) -> np.ndarray:
        return evaluate_graph(g, n, k, q_, qd_, qdd, sigma)["P"][0]

    num = np.array([(P(q + E[j], qd) - P(q - E[j], qd)) / (2 * h) for j in range(n)]).T
    assert _rel(out["dP_dq"][0], num) <= 1e-6
    num = np.array([(P(q, qd + E[j]) - P(q, qd - E[j])) / (2 * h) for j in range(n)]).T
    assert _rel(out["dP_dqd"][0], num) <= 1e-6


def test_mimic_formed_independent(tmp_path: Path) -> None:
    """--mimic independent (each mimic joint its own coordinate) equals Pinocchio without
    mimic (coupled mimic joints: tests/test_mimic_derivatives.py)."""
    from tests.test_mimic import urdf, write

    path = write(tmp_path, urdf())
    mech = load_mechanism(path)
    g = form_graph(mech, mimic="independent", derivatives=True, forward_dynamics=True)
    model = pin.buildModelFromUrdf(path)
    q, qd, qdd, tau = states(model.nv, 2, 6)
    check(evaluate_graph(g, model.nv, 0, q, qd, qdd, tau=tau), reference(model, q, qd, qdd, tau))


# -- the stored model: both evaluation paths, eval, print ------------------------------------


def _cli(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(cli, list(args))
    return res.exit_code, res.output


@pytest.fixture(scope="module")
def puma_db(tmp_path_factory: pytest.TempPathFactory) -> str:
    db = f"sqlite:///{tmp_path_factory.mktemp('deriv') / 'puma.db'}"
    code, out = _cli("form", str(EXAMPLES / "puma560.yaml"), "--db", db, "-q",
                     "--derivatives", "--forward-dynamics")
    assert code == 0, out
    return db


def test_model_evaluate_both_paths(puma_db: str) -> None:
    q, qd, qdd, tau = states(6, 3, 9)
    ref = reference(pin_model("puma560.yaml"), q, qd, qdd, tau)
    with Model(puma_db) as m:
        check(m.evaluate(q, qd, qdd, tau=tau), ref)
        one = m.evaluate(q[0], qd[0], qdd[0], tau=tau[0])  # num_values: the database's levels
        check({k: v[None] for k, v in one.items()}, {k: v[:1] for k, v in ref.items()})
        only = m.evaluate(q, qd, qdd, tau=tau, quantities=["dFD_dq"])
        assert list(only) == ["dFD_dq"] and _rel(only["dFD_dq"], ref["dFD_dq"]) <= TOL


def test_status_counts_the_fd_family_as_right_hand_sides(puma_db: str) -> None:
    """status stores dFD_dtau's right-hand side (the identity: 6 of 36 elements), but its
    value H⁻¹ is dense: the zeros are reported as zeros of the right-hand side, not as
    structurally zero elements, and eval gives Pinocchio's whole Minv."""
    code, out = _cli("status", "--db", puma_db, "--json")
    assert code == 0, out
    el = json.loads(out)["elements"]
    assert el["dFD_dtau"] == {"distinct": 36, "stored": 6, "zero_right_hand_sides": 30}
    assert "structurally_zero" in el["dP_dq"] and "structurally_zero" not in el["FD"]
    code, out = _cli("status", "--db", puma_db)
    line = next(x for x in out.splitlines() if x.strip().startswith("dFD_dtau:"))
    assert "6 of 36 right-hand-side elements stored, 30 zero" in line
    assert "structurally" not in line
    assert "dFD_dqd, dFD_dtau: the right-hand sides; the solve is counted when printed" in out
    q, qd, qdd, tau = states(6, 1, 5)
    with Model(puma_db) as m:
        minv = m.evaluate(q, qd, qdd, tau=tau, quantities=["dFD_dtau"])["dFD_dtau"][0]
    model = pin_model("puma560.yaml")
    data = model.createData()
    ref = pin.computeMinverse(model, data, pinref.pin_configuration(model, q[0]))
    ref = np.triu(ref) + np.triu(ref, 1).T
    assert np.count_nonzero(np.abs(ref) > 1e-12) > 6  # dense where the right-hand side is not
    assert _rel(minv, ref) <= TOL


def test_eval_cli_json_states_and_refusals(puma_db: str, tmp_path: Path) -> None:
    q, qd, qdd, tau = states(6, 2, 4)
    ref = reference(pin_model("puma560.yaml"), q, qd, qdd, tau)
    code, out = _cli("eval", "--db", puma_db, "--q", json.dumps(q[0].tolist()), "--qd",
                     json.dumps(qd[0].tolist()), "--qdd", json.dumps(qdd[0].tolist()),
                     "--tau", json.dumps(tau[0].tolist()), "--json")
    assert code == 0, out
    d = json.loads(out)
    check({k: np.array(d[k])[None] for k in (*RNEA, *ABA)}, {k: v[:1] for k, v in ref.items()})
    code, out = _cli("eval", "--db", puma_db, "--q", json.dumps(q[0].tolist()), "--qd",
                     json.dumps(qd[0].tolist()), "--qdd", json.dumps(qdd[0].tolist()),
                     "--quantity", "dP_dq")
    assert code == 0 and "dP_dq" in out and "dP_dqd" not in out, out
    # many states: .npz keys of those names
    f = tmp_path / "s.json"
    f.write_text(json.dumps([{"q": q[s].tolist(), "qd": qd[s].tolist(), "qdd": qdd[s].tolist(),
                              "tau": tau[s].tolist()} for s in range(len(q))]))
    npz = tmp_path / "o.npz"
    code, out = _cli("eval", "--db", puma_db, "--states", str(f), "-o", str(npz))
    assert code == 0, out
    arr = np.load(npz)
    check({k: arr[k] for k in (*RNEA, *ABA)}, ref)
    code, out = _cli("eval", "--db", puma_db, "--states", str(f), "--quantity",
                     "dFD_dqd,dP_dqd", "-o", str(npz))
    assert code == 0, out
    assert set(np.load(npz).files) >= {"dFD_dqd", "dP_dqd"}
    # without tau: no dFD; dFD asked without tau: one line
    code, out = _cli("eval", "--db", puma_db, "--q", json.dumps(q[0].tolist()), "--quantity",
                     "dFD_dq")
    assert code == 2 and "needs tau (--tau:" in out
    # a model formed without them: one line saying how to form them
    db2 = f"sqlite:///{tmp_path / 'plain.db'}"
    assert _cli("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db2, "-q")[0] == 0
    code, out = _cli("eval", "--db", db2, "--q", "[0, 0]", "--qd", "[0, 0]", "--qdd", "[0, 0]",
                     "--quantity", "dP_dq")
    assert code == 2 and "form it with --derivatives" in out and len(out.splitlines()) == 1


def _c_function(code: str, tmp: Path, stem: str):  # type: ignore[no-untyped-def]
    from tests.test_printing import compile_c

    lib = compile_c(code, tmp, stem)
    fn = getattr(lib, code.split("\nvoid ", 1)[1].split("(", 1)[0])
    fn.restype = None
    return fn


@pytest.mark.slow
def test_reduced_printed_python_and_c(tmp_path: Path) -> None:
    """run's path (form + reduce), then printed Python and C (gcc) against Pinocchio."""
    db = f"sqlite:///{tmp_path / 'r.db'}"
    m = Model(db)
    m.form(str(EXAMPLES / "puma560.yaml"), derivatives=True, forward_dynamics=True)
    m.reduce()
    q, qd, qdd, tau = states(6, 3, 21)
    ref = reference(pin_model("puma560.yaml"), q, qd, qdd, tau)
    check(m.evaluate(q, qd, qdd, tau=tau), ref)
    ns: dict[str, object] = {}
    py = m.print("python", list(RNEA))
    exec(compile(py, "d.py", "exec"), ns)
    fname = re.search(r"^def (\w+)\(", py, re.M).group(1)  # type: ignore[union-attr]
    check(ns[fname](q, qd=qd, qdd=qdd), ref, RNEA)  # type: ignore[operator]
    py = m.print("python", ["FD", *ABA])
    ns = {}
    exec(compile(py, "f.py", "exec"), ns)
    got = ns[fname](q, qd=qd, tau=tau)  # type: ignore[operator]
    check(got, ref, ABA)
    if GCC is None:
        pytest.skip("no C compiler")
    ptr = ctypes.POINTER(ctypes.c_double)
    fn = _c_function(m.print("c", list(RNEA)), tmp_path, "rnea_d")
    fd = _c_function(m.print("c", ["FD", *ABA]), tmp_path, "aba_d")
    for s in range(len(q)):
        a, b = np.full((6, 6), np.nan), np.full((6, 6), np.nan)
        ins = [np.ascontiguousarray(x[s]) for x in (q, qd, qdd)]
        fn(*[x.ctypes.data_as(ptr) for x in ins], None, None, a.ctypes.data_as(ptr),
           b.ctypes.data_as(ptr))
        check({"dP_dq": a[None], "dP_dqd": b[None]}, {k: ref[k][s:s + 1] for k in RNEA}, RNEA)
        outs = [np.full(6, np.nan)] + [np.full((6, 6), np.nan) for _ in ABA]
        ins = [np.ascontiguousarray(x[s]) for x in (q, qd, tau)]
        fd(*[x.ctypes.data_as(ptr) for x in ins], None, *[o.ctypes.data_as(ptr) for o in outs])
        check({k: o[None] for k, o in zip(ABA, outs[1:], strict=True)},
              {k: ref[k][s:s + 1] for k in ABA}, ABA)


def test_print_languages_and_refusals() -> None:
    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    g = form_graph(mech, derivatives=True, forward_dynamics=True)
    header = PrintHeader.from_mechanism(mech)
    for lang in ("text", "python", "c", "cpp", "matlab", "sympy"):
        code = print_graph(g, header, lang, ["dP_dq", "dP_dqd"])
        assert "dP_dq" in code and "dP_dqd" in code
    for lang in ("text", "python", "c", "cpp", "matlab", "sympy"):  # every language
        assert "dFD_dq" in print_graph(g, header, lang, ["dFD_dq"])
    with pytest.raises(InputError, match="printed alone"):
        print_graph(g, header, "c", ["dFD_dq", "H"])
    # FD's derivatives alone: FD is then an internal array of the function
    c = print_graph(g, header, "c", ["dFD_dtau"])
    assert "double FD[2];" in c and "double *dFD_dtau)" in c
    # the default print has dP_dq, dP_dqd, not the forward dynamics' derivatives
    py = print_graph(g, header, "python").split("return", 1)[1]
    assert "dP_dq" in py and "dFD" not in py


@pytest.mark.slow
def test_reduce_quantity_dP_dq_and_status(tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'q.db'}"
    assert _cli("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-q",
                "--derivatives")[0] == 0
    code, out = _cli("reduce", "--db", db, "--quantity", "dP_dq")
    assert code == 0, out
    code, out = _cli("status", "--db", db)
    assert code == 0 and "dP_dq" in out, out
    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    q, qd, qdd, tau = states(2, 3, 8)
    with Model(db) as m:
        out_ = m.evaluate(q, qd, qdd)
    check(out_, reference(pin_model(mech), q, qd, qdd, tau), RNEA)


@pytest.mark.slow
def test_mpc_step_example_short() -> None:
    """examples/mpc_step.py, 3 steps: the printed derivatives' Gauss–Newton step equals
    Pinocchio's and lowers the cost."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("mpc_step", EXAMPLES / "mpc_step.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.main(["--horizon", "3", "--no-reduce"])
    assert res["diff"] <= 1e-9
    assert res["cost_robosym"] < res["cost0"]


def check_floating(g: CalculatingGraph, model: pin.Model, seed: int) -> None:
    """dP_dq, dP_dqd of the floating-base graph ``g`` against computeRNEADerivatives at three
    random unit quaternions and states."""
    data = model.createData()
    rng = np.random.default_rng(seed)
    for _ in range(3):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat, rng.uniform(-1, 1, model.nq - 7)])
        v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
        out = evaluate_graph(g, model.nv, 0, q, v, a, nq=model.nq)
        pin.computeRNEADerivatives(model, data, q, v, a)
        assert _rel(out["dP_dq"][0], data.dtau_dq) <= TOL
        assert _rel(out["dP_dqd"][0], data.dtau_dv) <= TOL


@pytest.mark.parametrize("robot", ["arm7.urdf", "floating_biped.yaml"])
def test_floating_base_tangent_space_equals_pinocchio(robot: str) -> None:
    """A floating base: the columns of the base are Pinocchio's tangent directions,
    ∂/∂v f(integrate(q, v)) at v = 0 (dP_dq, nv × nv), and ∂/∂v of the base twist."""
    path = EXAMPLES / robot
    if path.suffix == ".urdf":
        from robosym.formation.floating import floating

        mech = floating(load_mechanism(path))
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    else:
        mech = load_mechanism(path)
        model = file_model(path)
    assert mech.floating and model.nq == model.nv + 1
    check_floating(form_graph(mech, derivatives=True), model, 4)


def test_floating_base_symbolic_inertia_equals_pinocchio() -> None:
    """The analytical recursion with a floating base over symbolic inertial parameters (the
    base's own among them), evaluated at their nominal values."""
    path = EXAMPLES / "floating_biped.yaml"
    model = file_model(path)
    check_floating(form_graph(load_mechanism(path), symbolic_inertia=True, derivatives=True),
                   model, 5)


def test_floating_base_with_a_prismatic_joint_equals_pinocchio(tmp_path: Path) -> None:
    """The analytical recursion with a floating base and a prismatic knee (the biped's right
    knee made prismatic along its z axis), against computeRNEADerivatives at random unit
    quaternions and states."""
    doc = yaml.safe_load((EXAMPLES / "floating_biped.yaml").read_text())
    knee = next(x for x in doc["links"] if x["joint"] == "r_knee")
    knee.update(type="prismatic", axis=[0, 0, 1])
    path = tmp_path / "biped_prismatic.yaml"
    path.write_text(yaml.safe_dump(doc))
    mech = load_mechanism(path)
    model = build_model(doc)[0]
    assert mech.floating and [b.joint_kind for b in mech.bodies].count("prismatic") == 1
    check_floating(form_graph(mech, derivatives=True), model, 11)


def test_solo12_floating_derivatives_equal_pinocchio(tmp_path: Path) -> None:
    """solo12 with Pinocchio's free-flyer: dP_dq, dP_dqd against computeRNEADerivatives and
    FD, dFD_dq, dFD_dqd, dFD_dtau against computeABADerivatives (tangent-space columns for
    the base), at random unit quaternions."""
    urdf = str(ROBOTS / "solo_description" / "robots" / "solo12.urdf")
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    rng = np.random.default_rng(7)
    with Model(str(tmp_path / "solo.db")) as m:
        m.form(urdf, floating=True, forward_dynamics=True, derivatives=True)
        for _ in range(3):
            q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
            v, a, tau = (rng.normal(size=model.nv) for _ in range(3))
            got = m.evaluate(q, v, a, quantities=["dP_dq", "dP_dqd"])
            pin.computeRNEADerivatives(model, data, q, v, a)
            for key, ref in (("dP_dq", data.dtau_dq), ("dP_dqd", data.dtau_dv)):
                r = np.asarray(ref)
                assert np.max(np.abs(got[key] - r)) <= 1e-9 * max(1.0, np.max(np.abs(r))), key
            got = m.evaluate(q, v, tau=tau, quantities=["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"])
            pin.computeABADerivatives(model, data, q, v, tau)
            minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
            for key, ref in (("FD", data.ddq), ("dFD_dq", data.ddq_dq),
                             ("dFD_dqd", data.ddq_dv), ("dFD_dtau", minv)):
                r = np.asarray(ref)
                assert np.max(np.abs(got[key] - r)) <= 1e-9 * max(1.0, np.max(np.abs(r))), key
