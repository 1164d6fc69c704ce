"""Cm by the composite recursion (robosym.formation.coriolis_form) against Pinocchio's
computeCoriolisMatrix, and the identities Cm q̇ = q̇ᵀCq̇ and Ḣ = Cm + Cmᵀ."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robosym import samples
from robosym.app.model import Model
from robosym.core.graph import CalculatingGraph
from robosym.core.mechanism import Mechanism
from robosym.core.opcount import graph_cost
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from tests.pinref import model_from_mechanism

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
TOL = 1e-9


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - b).max() / max(1.0, np.abs(b).max()))


def _states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n))


def _inertia(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    A = pin.crba(model, data, q).copy()
    return np.triu(A) + np.triu(A, 1).T


def check_cm(mech: Mechanism, out: dict[str, np.ndarray], q: np.ndarray, qd: np.ndarray
             ) -> None:
    """out["Cm"] against pin.computeCoriolisMatrix of the tree; Cm q̇ = q̇ᵀCq̇ (out["C"]);
    Ḣ − 2Cm skew, Ḣ by central differences of pin.crba along q̇."""
    model = model_from_mechanism(mech)  # closures are not part of the tree's Cm
    data = model.createData()
    h = 1e-6
    for s in range(len(q)):
        # a chain of prismatic joints has Cm = 0: no element, no output
        Cm = out["Cm"][s] if "Cm" in out else np.zeros((mech.n, mech.n))
        assert _rel(Cm, pin.computeCoriolisMatrix(model, data, q[s], qd[s])) <= TOL
        if "C" in out and "Cm" in out:
            V = np.einsum("ijk,j,k->i", out["C"][s], qd[s], qd[s])
            assert _rel(Cm @ qd[s], V) <= TOL
        Hdot = (_inertia(model, data, q[s] + h * qd[s])
                - _inertia(model, data, q[s] - h * qd[s])) / (2 * h)
        K = Hdot - 2 * Cm
        assert np.abs(K + K.T).max() <= 1e-6 * max(1.0, np.abs(Hdot).max())


def _formed(mech: Mechanism, seed: int, count: int = 3, **kw: object
            ) -> tuple[CalculatingGraph, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    graph = form_graph(mech, coriolis_matrix=True, **kw)  # type: ignore[arg-type]
    q, qd = _states(mech.n, count, seed)
    out = evaluate_graph(graph, mech.n, mech.n_constraints, q, qd, params=mech.parameters)
    return graph, q, qd, out


CASES: dict[str, Callable[[], Mechanism]] = {
    "puma560": samples.puma560,
    "stanford_arm": lambda: load_mechanism(str(EXAMPLES / "stanford_arm.yaml")),  # prismatic
    "arm7": lambda: load_mechanism(str(EXAMPLES / "arm7.urdf")),
    "torso_two_arms": lambda: load_mechanism(str(EXAMPLES / "torso_two_arms.yaml")),  # tree
    "tree8": lambda: samples.random_mechanism(6, 8, tree=True),
    "prismatic_only": lambda: samples.random_mechanism(8, 5, tree=False, prismatic_fraction=1.0),
    "closed_spherical": lambda: samples.random_closed_chain(3, 6, "spherical")[0],
    "five_bar": samples.five_bar,
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_cm_after_form_matches_pinocchio(name: str) -> None:
    mech = CASES[name]()
    _, q, qd, out = _formed(mech, seed=1)
    check_cm(mech, out, q, qd)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), n=st.integers(1, 7), tree=st.booleans(),
       prismatic=st.sampled_from([0.0, 0.3, 1.0]))
def test_cm_random_robots(seed: int, n: int, tree: bool, prismatic: float) -> None:
    mech = samples.random_mechanism(seed, n, tree=tree, prismatic_fraction=prismatic)
    _, q, qd, out = _formed(mech, seed=seed % 1000, count=2)
    check_cm(mech, out, q, qd)


def test_symbolic_inertia_cm_is_linear_in_the_parameters() -> None:
    mech = samples.random_mechanism(12, 5, tree=True, prismatic_fraction=0.3)
    graph, q, qd, out = _formed(mech, seed=4, symbolic_inertia=True)
    check_cm(mech, out, q, qd)
    params = {v.name: v.value for v in graph.variables if v.type == 1}
    assert len(params) == 10 * mech.n  # no geometry parameters: all are inertial
    doubled = evaluate_graph(graph, mech.n, 0, q, qd, params={k: 2 * v for k, v in params.items()})
    assert _rel(doubled["Cm"], 2 * out["Cm"]) <= TOL


def test_cm_is_of_order_n_squared_not_n_cubed() -> None:
    """On the general 7-DOF arm the recursion costs less than a third of the n³ tensor C
    that the sums Σₖ Cᵢⱼₖ q̇ₖ would read."""
    graph = form_graph(load_mechanism(str(EXAMPLES / "arm7.urdf")), coriolis_matrix=True)

    def cost(quantity: str) -> int:
        return graph_cost(graph, [e.code for e in graph.elements
                                  if e.quantity == quantity]).total

    assert cost("Cm") < cost("C") / 3


@pytest.mark.parametrize("name", ["puma560", "stanford_arm", "torso_two_arms",
                                  pytest.param("arm7", marks=pytest.mark.slow)])
def test_cm_after_reduce_matches_pinocchio(name: str, tmp_path: Path) -> None:
    mech = CASES[name]()
    with Model(str(tmp_path / "m.db")) as m:
        m.form(mech, coriolis_matrix=True)
        m.reduce(quantities=["Cm"])
        q, qd = _states(mech.n, 3, 7)
        out = m.evaluate(q, qd, batch=True, quantities=["Cm"])
    check_cm(mech, out, q, qd)


# -- a floating base (Pinocchio's free-flyer) --------------------------------------------------


def _free_flyer_states(model: pin.Model, count: int, seed: int
                       ) -> tuple[np.ndarray, np.ndarray]:
    from tests.test_floating import random_states

    states = random_states(model, count, seed)
    return np.array([s[0] for s in states]), np.array([s[1] for s in states])


def check_free_flyer_cm(model: pin.Model, Cm: np.ndarray, C: np.ndarray | None,
                        q: np.ndarray, v: np.ndarray) -> None:
    """Cm against computeCoriolisMatrix; Cm v = vᵀCv; Ḣ − 2Cm skew, Ḣ by central
    differences of crba along pin.integrate(q, ±h v)."""
    data = model.createData()
    h = 1e-6
    for s in range(len(q)):
        assert _rel(Cm[s], pin.computeCoriolisMatrix(model, data, q[s], v[s])) <= TOL
        if C is not None:
            assert _rel(Cm[s] @ v[s], np.einsum("ijk,j,k->i", C[s], v[s], v[s])) <= TOL
        Hdot = (_inertia(model, data, pin.integrate(model, q[s], h * v[s]))
                - _inertia(model, data, pin.integrate(model, q[s], -h * v[s]))) / (2 * h)
        K = Hdot - 2 * Cm[s]
        assert np.abs(K + K.T).max() <= 1e-6 * max(1.0, np.abs(Hdot).max())


@pytest.mark.parametrize("robot", ["solo12", "anymal_c"])
def test_free_flyer_cm_matches_pinocchio(robot: str) -> None:
    from tests.test_floating import FLOATING_ROBOTS, ROBOTS

    if not ROBOTS.is_dir():
        pytest.skip("example-robot-data not installed")
    from robosym.formation.floating import floating

    path = str(ROBOTS / FLOATING_ROBOTS[robot])
    mech = floating(load_mechanism(path))
    graph = form_graph(mech, coriolis_matrix=True)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    q, v = _free_flyer_states(model, 2, seed=len(robot))
    out = evaluate_graph(graph, model.nv, 0, q, v, nq=model.nq)
    check_free_flyer_cm(model, out["Cm"], out["C"], q, v)


def test_free_flyer_cm_reduced_and_printed(tmp_path: Path) -> None:
    """examples/floating_biped.yaml with Cm through the database: reduced, evaluated, and
    printed as Python and C."""
    import ctypes
    import shutil

    import yaml

    from robosym.evaluation.states import State
    from tests.pin_document import build_model
    from tests.test_printing import c_parameters, compile_c, run_python

    path = str(EXAMPLES / "floating_biped.yaml")
    model, _ = build_model(yaml.safe_load(Path(path).read_text()))
    q, v = _free_flyer_states(model, 3, seed=12)
    with Model(str(tmp_path / "m.db")) as m:
        m.form(path, coriolis_matrix=True)
        m.reduce(quantities=["Cm"])
        out = m.evaluate(q, v, batch=True, quantities=["Cm"])
        py = m.print("python", quantities=["Cm"])
        c = m.print("c", quantities=["Cm"])
    check_free_flyer_cm(model, out["Cm"], None, q, v)
    got = run_python(py, State(q, v, np.zeros_like(v)))
    assert _rel(got["Cm"], out["Cm"]) <= 1e-12
    if shutil.which("gcc") is None:
        pytest.skip("gcc not on PATH (.ci/run installs it): the printed C is not compiled")
    fn = compile_c(c, tmp_path, "cm_floating").floating_biped
    fn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    param = np.array([value for _, value in c_parameters(c)])  # the nominal values
    for s in range(len(q)):
        res = np.full((model.nv, model.nv), np.nan)
        qs, vs = np.ascontiguousarray(q[s]), np.ascontiguousarray(v[s])
        fn(qs.ctypes.data_as(ptr), vs.ctypes.data_as(ptr), None, None, param.ctypes.data_as(ptr),
           res.ctypes.data_as(ptr))
        assert _rel(res, out["Cm"][s]) <= 1e-12
