"""Forward dynamics FD: q̈ = H⁻¹(τ − q̇ᵀCq̇ − hG) against Pinocchio's aba, formed,
reduced, evaluated and printed (Python, C); the sparse LTDL solve against a dense solve."""

from __future__ import annotations

import ctypes
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym import Model
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation import fd_program as fdp
from robosym.formation import forward_dynamics as fdyn
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, print_graph
from tests import pinref
from tests.conftest import EXAMPLES

GCC = shutil.which("gcc")
ROBOTS = ["puma560.yaml", "stanford_arm.yaml", "arm7.urdf", "torso_two_arms.yaml"]


def _states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
            rng.normal(scale=5.0, size=(count, n)))


def _aba(mech, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    model = pinref.model_from_mechanism(mech)
    data = model.createData()
    return np.array([pin.aba(model, data, pinref.pin_configuration(model, q[s]), qd[s], tau[s])
                     for s in range(len(q))])


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.mark.parametrize("robot", ROBOTS)
def test_fd_matches_aba(robot: str) -> None:
    """Serial (PUMA 560, Stanford arm with its prismatic joint, arm7.urdf) and a tree."""
    mech = load_mechanism(EXAMPLES / robot)
    g = form_graph(mech, forward_dynamics=True)
    q, qd, tau = _states(mech.n, 5, 3)
    out = evaluate_graph(g, mech.n, 0, q, qd, tau=tau)
    assert _rel(out["FD"], _aba(mech, q, qd, tau)) <= 1e-9
    # the right-hand side really is tau - (q̇ᵀCq̇ + hG): P at q̈ = 0 is the bias
    p0 = evaluate_graph(g, mech.n, 0, q, qd)["P"]
    rhs = evaluate_graph(g, mech.n, 0, q, qd, tau=tau)
    assert "FD" in rhs and _rel(out["H"] @ out["FD"][..., None], (tau - p0)[..., None]) <= 1e-9


def test_fd_needs_no_fd_without_tau() -> None:
    mech = load_mechanism(EXAMPLES / "puma560.yaml")
    g = form_graph(mech, forward_dynamics=True)
    assert "FD" not in evaluate_graph(g, mech.n, 0, np.zeros(6))
    assert not [e for e in form_graph(mech).elements if e.quantity == "FD"]


def _tree_matrix(parents: list[int], seed: int) -> tuple[np.ndarray, set[tuple[int, int]]]:
    """A symmetric positive-definite matrix with the branch-induced sparsity of ``parents``
    (H = Σ over bodies of JᵢᵀMᵢJᵢ, Jᵢ nonzero in the columns of i's chain)."""
    rng = np.random.default_rng(seed)
    n = len(parents)
    H = np.zeros((n, n))
    for i in range(n):
        cols = [i, *fdyn.chain(parents, i)]
        J = np.zeros((6, n))
        J[:, cols] = rng.normal(size=(6, len(cols)))
        H += J.T @ J
    nz = {(i, j) for i in range(n) for j in [i, *fdyn.chain(parents, i)]}
    return H, nz


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 10_000), min_size=1, max_size=9), st.integers(0, 2**31))
def test_ltdl_solve_and_program_equal_a_dense_solve(draws: list[int], seed: int) -> None:
    parents = [-1 if i == 0 else d % (i + 1) - 1 for i, d in enumerate(draws)]
    n = len(parents)
    H, nz = _tree_matrix(parents, seed)
    b = np.random.default_rng(seed + 1).normal(size=n)
    x = np.linalg.solve(H, b)
    assert np.allclose(fdyn.solve(H[None], b[None], parents)[0], x, rtol=1e-9, atol=1e-9)
    # the unrolled program, run as Python over the entries it reads
    # structurally zero entries are absent: the program must set its fill-in, not update it
    env: dict[str, float] = {f"H_{i}_{j}": H[i, j] for i, j in nz}
    env.update({f"FD_{i}": b[i] for i in range(n)})

    def ref(x: tuple[str, int, int]) -> str:
        kind, i, j = x
        return {"temp": f"E_{i}_{j}", "FD": f"FD_{i}", "H": f"H_{i}_{j}"}[kind]

    ops = fdp.ltdl_program(n, parents, nz)
    for _, target, expr in fdp.render(ops, ref):
        env[target] = eval(expr, {}, env)  # test helper: our own generated arithmetic
    assert np.allclose([env[f"FD_{i}"] for i in range(n)], x, rtol=1e-9, atol=1e-9)
    assert fdp.program_cost(ops).mul >= n  # one division per diagonal at least


def _compile(code: str, tmp: Path, stem: str) -> ctypes.CDLL:
    from tests.test_printing import compile_c

    return compile_c(code, tmp, stem)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["puma560.yaml", "torso_two_arms.yaml"])
def test_fd_reduced_evaluated_and_printed(robot: str, tmp_path: Path) -> None:
    """After reduce: Model.evaluate(tau=...) on both paths, the printed Python and the
    printed C (compiled) all equal Pinocchio's aba."""
    mech = load_mechanism(EXAMPLES / robot)
    m = Model(f"sqlite:///{tmp_path / 'm.db'}")
    m.form(str(EXAMPLES / robot), forward_dynamics=True)
    m.reduce()
    n = mech.n
    q, qd, tau = _states(n, 4, 7)
    ref = _aba(mech, q, qd, tau)
    assert _rel(m.evaluate(q, qd, tau=tau)["FD"], ref) <= 1e-9
    assert _rel(m.evaluate(q[0], qd[0], tau=tau[0])["FD"], ref[0]) <= 1e-9
    py = m.print("python", ["FD"])
    ns: dict[str, object] = {}
    exec(compile(py, "fd.py", "exec"), ns)
    name = re.search(r"^def (\w+)\(q, qd=None, tau=None, params=None\):", py, re.M)
    assert name is not None
    assert _rel(ns[name.group(1)](q, qd=qd, tau=tau)["FD"], ref) <= 1e-9  # type: ignore[operator]
    text = m.print("text", ["FD"])
    assert "FD[1] = tau1" in text and "/ H[1,1]" in text
    if GCC is None:
        pytest.skip("no C compiler")
    c = m.print("c", ["FD"])
    lib = _compile(c, tmp_path, "fd")
    cfn = getattr(lib, c.split("void ", 1)[1].split("(", 1)[0])
    cfn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    for s in range(len(q)):
        out = np.full(n, np.nan)
        ins = [np.ascontiguousarray(x[s]) for x in (q, qd, tau)]
        cfn(*[a.ctypes.data_as(ptr) for a in ins], None, out.ctypes.data_as(ptr))
        assert _rel(out, ref[s]) <= 1e-9


def test_eval_tau_cli(tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'e.db'}"
    run = CliRunner().invoke
    assert run(cli, ["form", str(EXAMPLES / "stanford_arm.yaml"), "--db", db, "-q",
                     "--forward-dynamics"]).exit_code == 0
    mech = load_mechanism(EXAMPLES / "stanford_arm.yaml")
    q, qd, tau = _states(mech.n, 1, 11)
    res = run(cli, ["eval", "--db", db, "--q", json.dumps(q[0].tolist()), "--qd",
                    json.dumps(qd[0].tolist()), "--tau", json.dumps(tau[0].tolist()), "--json"])
    assert res.exit_code == 0, res.output
    assert _rel(np.array(json.loads(res.output)["FD"]), _aba(mech, q, qd, tau)[0]) <= 1e-9
    res = run(cli, ["eval", "--db", db, "--q", json.dumps(q[0].tolist())])
    assert res.exit_code == 0 and "FD" not in res.output  # no tau, no FD
    # a model formed without the forward dynamics refuses --tau (one line, status 2)
    db2 = f"sqlite:///{tmp_path / 'f.db'}"
    assert run(cli, ["form", str(EXAMPLES / "planar_2r.yaml"), "--db", db2, "-q"]).exit_code == 0
    res = run(cli, ["eval", "--db", db2, "--q", "[0, 0]", "--tau", "[1, 1]"])
    assert res.exit_code == 2 and "--forward-dynamics" in res.output


def test_fd_printing_refusals() -> None:
    from robosym.errors import InputError

    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    g = form_graph(mech, forward_dynamics=True)
    header = PrintHeader.from_mechanism(mech)
    with pytest.raises(InputError, match="printed alone"):
        print_graph(g, header, "c", ["FD", "H"])
    assert "tau(0)" in print_graph(g, header, "cpp", ["FD"])
    assert "tau1 = sympy.Symbol('tau1', real=True)" in print_graph(g, header, "sympy", ["FD"])
    assert "tau(1)" in print_graph(g, header, "matlab", ["FD"])
    assert "FD" not in print_graph(g, header, "python").split("return", 1)[1]  # not default


def test_simulate_example_short(tmp_path: Path) -> None:
    """examples/simulate.py, 50 ms: the printed FD's RK4 trajectory equals pin.aba's."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("simulate", EXAMPLES / "simulate.py")
    assert spec is not None and spec.loader is not None
    sim = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(sim)
    png = tmp_path / "q.png"
    res = sim.main(["--duration", "0.05", "--step", "0.001", "--png", str(png)])
    assert res["range"] > 1e-3  # the arm moved (it falls under gravity)
    assert res["max_diff"] <= 1e-10
    if importlib.util.find_spec("matplotlib") is not None:
        assert png.stat().st_size > 1000


CLOSED = {"fourbar.yaml": ([0], [0.5, 0.3, 1.5]), "fivebar.yaml": ([0, 2], [1.8, -1.2, 1.2, 1.2])}


def _closed_state(name: str):  # type: ignore[no-untyped-def]
    from robosym.formation import loop_closure

    mech = load_mechanism(EXAMPLES / name)
    independent, q0 = CLOSED[name]
    q = loop_closure.complete_configuration(mech, np.array(q0), independent)
    qd = loop_closure.consistent_velocity(mech, q, np.linspace(0.5, 1.5, len(independent)),
                                          independent)
    return mech, q, qd


@pytest.mark.parametrize("name", sorted(CLOSED))
def test_constrained_fd_matches_constraint_dynamics(name: str) -> None:
    """q̈ and σ against pin.constraintDynamics (a CONTACT_3D at the cut, LOCAL: its λ is
    robosym's σ in the directions vx, vy, vz of frame_a, same sign and scale); γ against the
    numeric bias acceleration of the loop."""
    from robosym.formation import loop_closure

    mech, q, qd = _closed_state(name)
    g = form_graph(mech, forward_dynamics=True)
    model = pinref.model_from_mechanism(mech)
    data, models, datas = pinref.constraint_dynamics(mech, model)
    prox = pin.ProximalSettings(1e-14, 1e-12, 200)
    k = mech.n_constraints
    for tau in np.random.default_rng(5).normal(scale=2.0, size=(3, mech.n)):
        a = pin.constraintDynamics(model, data, q, qd, tau, models, datas, prox).copy()
        lam = data.lambda_c.copy()
        out = evaluate_graph(g, mech.n, k, q, qd, tau=tau)
        assert _rel(out["FD"][0], a) <= 1e-8
        assert _rel(out["FDsigma"][0][:3], lam) <= 1e-8
        assert np.all(out["FDsigma"][0][3:] == 0.0)  # wx, wy: structurally zero columns
        B = out["B"][0]
        assert _rel(B.T @ out["FD"][0], -out["gamma"][0]) <= 1e-9  # Bᵀq̈ = −γ
    gam = evaluate_graph(g, mech.n, k, q, qd)["gamma"][0]
    assert _rel(gam, loop_closure.bias_acceleration(mech, q, qd)) <= 1e-10


def _rk4(acc, q: np.ndarray, qd: np.ndarray, h: float, steps: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    for _ in range(steps):
        k1q, k1v = qd, acc(q, qd)
        k2q, k2v = qd + h / 2 * k1v, acc(q + h / 2 * k1q, qd + h / 2 * k1v)
        k3q, k3v = qd + h / 2 * k2v, acc(q + h / 2 * k2q, qd + h / 2 * k2v)
        k4q, k4v = qd + h * k3v, acc(q + h * k3q, qd + h * k3v)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return q


def test_constrained_fd_loop_drift() -> None:
    """RK4 of the four-bar's constrained FD for 0.2 s: the loop residual drifts only by the
    integration error (it falls ~h⁴ with the step: a wrong γ would drift ~t² whatever h),
    and the trajectory equals the same RK4 of pin.constraintDynamics."""
    from robosym.evaluation.evaluate import Plan
    from robosym.evaluation.states import make_state
    from robosym.formation import loop_closure

    mech, q0, qd0 = _closed_state("fourbar.yaml")
    g = form_graph(mech, forward_dynamics=True)
    plan, n, k = Plan(g), mech.n, mech.n_constraints
    tau = np.zeros(n)

    def acc(x: np.ndarray, v: np.ndarray) -> np.ndarray:
        out: np.ndarray = plan.evaluate(n, k, make_state(n, k, x, v, tau=tau))["FD"][0]
        return out

    model = pinref.model_from_mechanism(mech)
    data, models, datas = pinref.constraint_dynamics(mech, model)
    prox = pin.ProximalSettings(1e-14, 1e-12, 200)

    def pin_acc(x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array(pin.constraintDynamics(model, data, x, v, tau, models, datas, prox))

    q1 = _rk4(acc, q0, qd0, 1e-3, 200)
    q2 = _rk4(acc, q0, qd0, 2e-3, 100)
    d1 = np.abs(loop_closure.loop_residual(mech, q1)).max()
    d2 = np.abs(loop_closure.loop_residual(mech, q2)).max()
    assert d1 <= 1e-8 and d2 / d1 >= 8.0, (d1, d2)
    assert np.abs(q1 - q0).max() > 1e-2  # it moved
    # (Pinocchio's proximal solve is iterative: its accelerations carry ~1e-12 of it)
    assert np.abs(q1 - _rk4(pin_acc, q0, qd0, 1e-3, 200)).max() <= 1e-7


def test_eval_json_closed_chain_keys_and_print_refusal(tmp_path: Path) -> None:
    from robosym.errors import InputError

    mech, q, qd = _closed_state("fourbar.yaml")
    db = f"sqlite:///{tmp_path / 'c.db'}"
    run = CliRunner().invoke
    assert run(cli, ["form", str(EXAMPLES / "fourbar.yaml"), "--db", db, "-q",
                     "--forward-dynamics"]).exit_code == 0
    tau = [0.1, -0.2, 0.3]
    res = run(cli, ["eval", "--db", db, "--q", json.dumps(q.tolist()), "--qd",
                    json.dumps(qd.tolist()), "--tau", json.dumps(tau), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    ref = evaluate_graph(form_graph(mech, forward_dynamics=True), 3, 5, q, qd, tau=tau)
    for key in ("FD", "FDsigma", "gamma"):
        assert np.allclose(d[key], ref[key][0], rtol=1e-12, atol=1e-12), key
    text = run(cli, ["eval", "--db", db, "--q", json.dumps(q.tolist()), "--qd",
                     json.dumps(qd.tolist()), "--tau", json.dumps(tau)]).output
    assert "FDsigma (closure reactions" in text and "gamma (closure bias" in text
    with pytest.raises(InputError, match="printed alone"):
        Model(db).print("c", ["FD", "B"])


@pytest.mark.parametrize("name", sorted(CLOSED))
def test_constrained_fd_printed_python_and_c(name: str, tmp_path: Path) -> None:
    """The printed constrained solve (Schur complement, unrolled) in Python and C gives the
    q̈ and σ of pin.constraintDynamics, also after reduce."""

    mech, q, qd = _closed_state(name)
    n, k = mech.n, mech.n_constraints
    model = pinref.model_from_mechanism(mech)
    data, models, datas = pinref.constraint_dynamics(mech, model)
    prox = pin.ProximalSettings(1e-14, 1e-12, 200)
    tau = np.random.default_rng(2).normal(size=n)
    a = pin.constraintDynamics(model, data, q, qd, tau, models, datas, prox).copy()
    lam = np.r_[data.lambda_c, np.zeros(k - 3)]
    m = Model(f"sqlite:///{tmp_path / 'c.db'}")
    m.form(str(EXAMPLES / name), forward_dynamics=True)
    m.reduce()
    py = m.print("python", ["FD"])
    ns: dict[str, object] = {}
    exec(compile(py, "fd.py", "exec"), ns)
    fname = re.search(r"^def (\w+)\(q, qd=None, tau=None, params=None\):", py, re.M)
    assert fname is not None
    got = ns[fname.group(1)](q, qd=qd, tau=tau)  # type: ignore[operator]
    assert _rel(got["FD"], a) <= 1e-8 and _rel(got["FDsigma"], lam) <= 1e-8
    assert "E_S" in m.print("text", ["FD"])
    if GCC is None:
        pytest.skip("no C compiler")
    c = m.print("c", ["FD"])
    lib = _compile(c, tmp_path, "cfd")
    cfn = getattr(lib, c.split("void ", 1)[1].split("(", 1)[0])
    cfn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    out, sig = np.full(n, np.nan), np.full(k, np.nan)
    ins = [np.ascontiguousarray(x) for x in (q, qd, tau)]
    cfn(*[x.ctypes.data_as(ptr) for x in ins], None, out.ctypes.data_as(ptr),
        sig.ctypes.data_as(ptr))
    assert _rel(out, a) <= 1e-8 and _rel(sig, lam) <= 1e-8
