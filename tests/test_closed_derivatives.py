"""Closed chains: dFD_dq, dFD_dqd, dFD_dtau of the constrained forward dynamics.

Two Pinocchio references:

* along the loop (the states the motion can take: q closed, q̇ consistent), central
  differences of ``pin.constraintDynamics``: every τ direction, the q̇ directions with
  Bᵀδq̇ = 0, and q along curves of closed configurations with their consistent velocities;
* at any state (loop closed or not), central differences of the same KKT solve built from
  Pinocchio's crba, rnea and frame kinematics (:func:`tests.pinref.loop_forward_dynamics`:
  robosym's constraint Bᵀq̇ = relative velocity at the cut, γ its bias acceleration), which
  checks the columns across the loop too.

Library level (evaluate_graph, Model.evaluate's two paths), CLI level (eval --q --qd --tau
--json, eval --states), and printed (Python and C after reduce; C++, MATLAB, SymPy).
"""

from __future__ import annotations

import ctypes
import json
import re
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym import Model, samples
from robosym.core.mechanism import Mechanism
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation import loop_closure as lc
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests import pinref
from tests.conftest import EXAMPLES

GCC = shutil.which("gcc")
DFD = ("dFD_dq", "dFD_dqd", "dFD_dtau")
# independent coordinates and a starting q of each loop
CASES: dict[str, tuple[Callable[[], tuple[Mechanism, np.ndarray]], list[int]]] = {
    "fourbar": (lambda: (load_mechanism(EXAMPLES / "fourbar.yaml"),
                         np.array([0.5, 0.3, 1.5])), [0]),
    "fivebar": (lambda: (load_mechanism(EXAMPLES / "fivebar.yaml"),
                         np.array([1.8, -1.2, 1.2, 1.2])), [0, 2]),
    "spatial_spherical": (lambda: samples.random_closed_chain(3, 8, "spherical"),
                          [0, 1, 2, 3, 4]),
}
# Central differences, error ≈ h²·|f'''|/6 + (the reference's rounding)/h.  Along the loop
# h = 1e-4 (constraintDynamics's proximal solve carries ~1e-12; the curves of closed
# configurations are solved to 1e-14): measured up to 5e-7 of the largest entry.  At any
# state h = 1e-5 over the direct KKT solve: measured up to 6e-10.
H_LOOP, TOL_LOOP = 1e-4, 2e-6
H_ANY, TOL_ANY = 1e-5, 1e-8


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - b).max() / max(1.0, np.abs(b).max()))


def _closed(name: str) -> tuple[Mechanism, list[int], np.ndarray, np.ndarray, np.ndarray]:
    make, ind = CASES[name]
    mech, q0 = make()
    q = lc.complete_configuration(mech, q0 + 0.05, ind, tol=1e-14)
    vind = np.linspace(0.5, 1.5, len(ind))
    return mech, ind, q, lc.consistent_velocity(mech, q, vind, ind), vind


def _columns(mech: Mechanism) -> list[int]:
    """The rows of Bᵀ that are not structurally zero (those robosym's solve keeps)."""
    g = form_graph(mech)
    return sorted({e.j for e in g.elements if e.quantity == "B"})


def any_state_reference(mech: Mechanism, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
                        ) -> dict[str, np.ndarray]:
    """dFD_dq, dFD_dqd, dFD_dtau by central differences of the KKT solve of Pinocchio's
    crba, rnea and frame kinematics (:func:`tests.pinref.loop_forward_dynamics`)."""
    model, cuts = pinref.loop_model(mech, pinref.model_from_mechanism(mech))
    data = model.createData()
    cols = _columns(mech)

    def fd(x: np.ndarray, v: np.ndarray, t: np.ndarray) -> np.ndarray:
        return pinref.loop_forward_dynamics(model, data, cuts, x, v, t, cols)

    E = np.eye(mech.n) * H_ANY
    out = {}
    for key, arg in (("dFD_dq", 0), ("dFD_dqd", 1), ("dFD_dtau", 2)):
        cols_ = []
        for e in E:
            plus, minus = [q, qd, tau], [q, qd, tau]
            plus[arg], minus[arg] = plus[arg] + e, minus[arg] - e
            cols_.append((fd(*plus) - fd(*minus)) / (2 * H_ANY))
        out[key] = np.array(cols_).T
    out["FD"] = fd(q, qd, tau)
    return out


@pytest.mark.parametrize("name", sorted(CASES))
def test_along_the_loop_equal_constraint_dynamics(name: str) -> None:
    """The derivatives of the motion the loop allows equal those of pin.constraintDynamics:
    dFD_dtau in every direction, dFD_dqd on the consistent velocities, and along each curve
    q(s) of closed configurations (one independent coordinate moved by s) with its
    consistent velocities q̇(s): d/ds FD = dFD_dq q' + dFD_dqd q̇'."""
    mech, ind, q, qd, vind = _closed(name)
    n, k = mech.n, mech.n_constraints
    tau = np.random.default_rng(3).normal(size=n)
    out = evaluate_graph(form_graph(mech, forward_dynamics=True, derivatives=True), n, k, q, qd,
                         tau=tau)
    model = pinref.model_from_mechanism(mech)
    data, models, datas = pinref.constraint_dynamics(mech, model)
    prox = pin.ProximalSettings(1e-14, 1e-12, 200)

    def fd(x: np.ndarray, v: np.ndarray, t: np.ndarray) -> np.ndarray:
        return np.array(pin.constraintDynamics(model, data, x, v, t, models, datas, prox))

    h = H_LOOP
    assert _rel(out["FD"][0], fd(q, qd, tau)) <= 1e-8
    num = np.array([(fd(q, qd, tau + h * e) - fd(q, qd, tau - h * e)) / (2 * h)
                    for e in np.eye(n)]).T
    assert _rel(out["dFD_dtau"][0], num) <= TOL_LOOP
    _, sv, Vt = np.linalg.svd(out["B"][0].T)
    T = Vt[int((sv > 1e-9).sum()):]  # the consistent velocity directions
    assert len(T) == len(ind)
    num = np.array([(fd(q, qd + h * t, tau) - fd(q, qd - h * t, tau)) / (2 * h) for t in T]).T
    assert _rel(out["dFD_dqd"][0] @ T.T, num) <= TOL_LOOP
    for c in ind:
        def state(s: float, c: int = c) -> tuple[np.ndarray, np.ndarray]:
            x = q.copy()
            x[c] += s
            x = lc.complete_configuration(mech, x, ind, tol=1e-14)
            return x, lc.consistent_velocity(mech, x, vind, ind)

        (qp, vp), (qm, vm) = state(h), state(-h)
        num = (fd(qp, vp, tau) - fd(qm, vm, tau)) / (2 * h)
        got = out["dFD_dq"][0] @ (qp - qm) / (2 * h) + out["dFD_dqd"][0] @ (vp - vm) / (2 * h)
        assert np.abs(num).max() > 1.0  # the motion moves the acceleration
        assert _rel(got, num) <= TOL_LOOP, (c, _rel(got, num))


@pytest.mark.parametrize("kind", ["fourbar", "spherical", "rigid", "revolute"])
def test_at_any_state_equal_the_pinocchio_kkt(kind: str) -> None:
    """Off the loop too (random q, q̇): every column of dFD_dq, dFD_dqd, dFD_dtau of the
    planar four-bar and of spatial loops cut by a spherical, rigid and revolute joint equals
    central differences of the KKT solve from Pinocchio (B and γ first: they define the
    constrained FD off the loop)."""
    mech = load_mechanism(EXAMPLES / "fourbar.yaml") if kind == "fourbar" else \
        samples.random_closed_chain(3, 8, kind)[0]  # type: ignore[arg-type]
    n, k = mech.n, mech.n_constraints
    rng = np.random.default_rng(1)
    q, qd, tau = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    out = evaluate_graph(form_graph(mech, forward_dynamics=True, derivatives=True), n, k, q, qd,
                         tau=tau)
    model, cuts = pinref.loop_model(mech, pinref.model_from_mechanism(mech))
    Bt, gamma = pinref.loop_jacobian_and_bias(model, model.createData(), cuts, q, qd)
    assert _rel(out["B"][0].T, Bt) <= 1e-12 and _rel(out["gamma"][0], gamma) <= 1e-12
    ref = any_state_reference(mech, q, qd, tau)
    assert _rel(out["FD"][0], ref["FD"]) <= 1e-12
    for key in DFD:
        assert _rel(out[key][0], ref[key]) <= TOL_ANY, (key, _rel(out[key][0], ref[key]))


def _states(mech: Mechanism, count: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return tuple(rng.normal(size=(count, mech.n)) for _ in range(3))


def _check(got: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> None:
    for key in DFD:
        assert _rel(got[key], ref[key]) <= TOL_ANY, (key, _rel(got[key], ref[key]))


def test_model_evaluate_and_eval_cli(tmp_path: Path) -> None:
    """form --derivatives --forward-dynamics of the four-bar (no longer refused), then
    Model.evaluate (batch and the database's one-state path), eval --q --qd --tau --json and
    eval --states (.npz) against the Pinocchio KKT."""
    mech = load_mechanism(EXAMPLES / "fourbar.yaml")
    db = f"sqlite:///{tmp_path / 'f.db'}"
    res = CliRunner().invoke(cli, ["form", str(EXAMPLES / "fourbar.yaml"), "--db", db, "-q",
                                   "--derivatives", "--forward-dynamics"])
    assert res.exit_code == 0, res.output
    q, qd, tau = _states(mech, 2, 7)
    refs = [any_state_reference(mech, q[s], qd[s], tau[s]) for s in range(2)]
    ref = {key: np.array([r[key] for r in refs]) for key in DFD}
    with Model(db) as m:
        _check(m.evaluate(q, qd, tau=tau), ref)
        one = m.evaluate(q[0], qd[0], tau=tau[0])  # num_values: the database's levels
        _check({key: v[None] for key, v in one.items()}, {key: v[:1] for key, v in ref.items()})
        only = m.evaluate(q, qd, tau=tau, quantities=["dFD_dq"])  # a plan of dFD_dq alone
        assert list(only) == ["dFD_dq"] and _rel(only["dFD_dq"], ref["dFD_dq"]) <= TOL_ANY
    res = CliRunner().invoke(cli, ["eval", "--db", db, "--q", json.dumps(q[0].tolist()),
                                   "--qd", json.dumps(qd[0].tolist()),
                                   "--tau", json.dumps(tau[0].tolist()), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    _check({key: np.array(d[key]) for key in DFD}, {key: v[0] for key, v in ref.items()})
    f = tmp_path / "s.json"
    f.write_text(json.dumps([{"q": q[s].tolist(), "qd": qd[s].tolist(), "tau": tau[s].tolist()}
                             for s in range(2)]))
    npz = tmp_path / "o.npz"
    res = CliRunner().invoke(cli, ["eval", "--db", db, "--states", str(f), "-o", str(npz)])
    assert res.exit_code == 0, res.output
    arr = np.load(npz)
    _check({key: arr[key] for key in DFD}, ref)
    # the closure rows are read by the solve, not given: one line, exit 2
    res = CliRunner().invoke(cli, ["eval", "--db", db, "--q", json.dumps(q[0].tolist()),
                                   "--qd", json.dumps(qd[0].tolist()), "--tau",
                                   json.dumps(tau[0].tolist()), "--quantity", "dFDgamma_dq"])
    assert res.exit_code == 2 and "not an output" in res.output
    assert len(res.output.strip().splitlines()) == 1


def _c_call(code: str, tmp: Path, n: int, k: int, q: np.ndarray, qd: np.ndarray,
            tau: np.ndarray) -> dict[str, np.ndarray]:
    from tests.test_printing import compile_c

    lib = compile_c(code, tmp, "cdfd")
    fn = getattr(lib, code.split("\nvoid ", 1)[1].split("(", 1)[0])
    fn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    outs = [np.full(n, np.nan), np.full(k, np.nan)] + [np.full((n, n), np.nan) for _ in DFD]
    ins = [np.ascontiguousarray(x) for x in (q, qd, tau)]
    fn(*[x.ctypes.data_as(ptr) for x in ins], None, *[o.ctypes.data_as(ptr) for o in outs])
    return dict(zip(("FD", "FDsigma", *DFD), outs, strict=True))


@pytest.mark.parametrize("name", ["fourbar.yaml", "fivebar.yaml"])
def test_reduced_printed_python_and_c(name: str, tmp_path: Path) -> None:
    """run's path (form + reduce): the printed Python and C of FD, dFD_dq, dFD_dqd,
    dFD_dtau against the Pinocchio KKT, and the C's q̈ and σ against constraintDynamics
    on the loop."""
    mech = load_mechanism(EXAMPLES / name)
    n, k = mech.n, mech.n_constraints
    m = Model(f"sqlite:///{tmp_path / 'r.db'}")
    m.form(str(EXAMPLES / name), forward_dynamics=True, derivatives=True)
    m.reduce()
    q, qd, tau = _states(mech, 2, 11)
    ref = {key: np.array([any_state_reference(mech, q[s], qd[s], tau[s])[key]
                          for s in range(2)]) for key in DFD}
    _check(m.evaluate(q, qd, tau=tau), ref)
    py = m.print("python", ["FD", *DFD])
    ns: dict[str, object] = {}
    exec(compile(py, "d.py", "exec"), ns)
    fname = re.search(r"^def (\w+)\(", py, re.M)
    assert fname is not None
    _check(ns[fname.group(1)](q, qd=qd, tau=tau), ref)  # type: ignore[operator]
    if GCC is None:
        pytest.skip("no C compiler")
    code = m.print("c", ["FD", *DFD])
    assert "E_R[" in code
    for s in range(2):
        got = _c_call(code, tmp_path, n, k, q[s], qd[s], tau[s])
        _check({key: got[key][None] for key in DFD}, {key: v[s:s + 1] for key, v in ref.items()})
    # on the loop, the same function's q̈ and σ are constraintDynamics's
    _, _, qc, qdc, _ = _closed(name.split(".")[0])
    model = pinref.model_from_mechanism(mech)
    data, models, datas = pinref.constraint_dynamics(mech, model)
    a = pin.constraintDynamics(model, data, qc, qdc, tau[0], models, datas,
                               pin.ProximalSettings(1e-14, 1e-12, 200)).copy()
    got = _c_call(code, tmp_path, n, k, qc, qdc, tau[0])
    assert _rel(got["FD"], a) <= 1e-8
    assert _rel(got["FDsigma"], np.r_[data.lambda_c, np.zeros(k - 3)]) <= 1e-8


def _sympy_numeric(code: str, values: dict[str, float]) -> dict[str, np.ndarray]:
    """Run the printed SymPy function with every symbol a number (sympy.Float): its
    statements evaluate as they go (lambdify of the unexpanded nested quotients of the
    constrained solve and its columns takes minutes)."""
    import types

    import sympy

    ns: dict[str, object] = {}
    exec(compile(code, "sym.py", "exec"), ns)
    ns["sympy"] = types.SimpleNamespace(
        Symbol=lambda name, real=True: sympy.Float(values[name], 20),
        sin=sympy.sin, cos=sympy.cos, sign=sympy.sign, zeros=sympy.zeros)
    name = code.split("\ndef ", 1)[1].split("(", 1)[0]
    mats = ns[name]()  # type: ignore[operator]
    return {key: np.array(mat.evalf(), dtype=float) for key, mat in mats.items()}


def test_printed_cpp_matlab_sympy(tmp_path: Path) -> None:
    """The four-bar's FD and its derivatives printed in SymPy (run with numbers), C++ (g++,
    Eigen) and MATLAB (Octave) against the Pinocchio KKT; the text names the closure rows."""
    from tests import test_printers as tp

    mech = load_mechanism(EXAMPLES / "fourbar.yaml")
    n, k = mech.n, mech.n_constraints
    m = Model(f"sqlite:///{tmp_path / 'p.db'}")
    m.form(str(EXAMPLES / "fourbar.yaml"), forward_dynamics=True, derivatives=True)
    q, qd, tau = _states(mech, 2, 13)
    refs = [any_state_reference(mech, q[s], qd[s], tau[s]) for s in range(2)]
    outs = [("FD", n, 1), ("FDsigma", k, 1), *((key, n, n) for key in DFD)]
    ins = list(zip(q, qd, tau, strict=True))
    quantities = ["FD", *DFD]
    text = m.print("text", quantities)
    assert "dFDgamma_dq" in text and "E_R" in text
    code = m.print("sympy", quantities)
    for s in range(2):
        values = {f"{a}{i + 1}": float(x[s][i]) for a, x in (("q", q), ("qd", qd), ("tau", tau))
                  for i in range(n)}
        _check(_sympy_numeric(code, values), refs[s])
    ran = []
    if tp.GXX is not None and tp.EIGEN is not None:
        (tmp_path / "cpp").mkdir()
        ran.append(tp._run_cpp_fd(m.print("cpp", quantities), tmp_path / "cpp", ins, outs))
    if tp.OCTAVE is not None:
        (tmp_path / "m").mkdir()
        ran.append(tp._run_octave_fd(m.print("matlab", quantities), tmp_path / "m", ins, outs))
    for got_all in ran:
        for s, got in enumerate(got_all):
            _check(got, refs[s])


def test_batch_c_is_the_one_state_function(tmp_path: Path) -> None:
    """The four-bar's FD and derivatives printed with --batch: every state the one-state
    function's values (the one-state C is checked against Pinocchio above)."""
    from tests.test_batch_print import assert_batch_is_one_state, require_gcc

    require_gcc()
    m = Model(f"sqlite:///{tmp_path / 'b.db'}")
    m.form(str(EXAMPLES / "fourbar.yaml"), forward_dynamics=True, derivatives=True)
    out = assert_batch_is_one_state(m.print("c", ["FD", *DFD], batch=True), tmp_path, "fbb")
    assert {"FD", "FDsigma", *DFD} <= set(out)
