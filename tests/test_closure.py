"""Closed chains: B in the graph, loop-consistent states, and Pinocchio's constrained dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robosym import samples
from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation import loop_closure
from robosym.formation.newton_euler import form_graph
from tests.pinref import constraint_dynamics, model_from_mechanism


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(1.0, np.linalg.norm(b)))


def _random(kind: str, independent: list[int], tree: bool = False, body_a: int = -1):
    def make() -> tuple[Mechanism, list[int], np.ndarray]:
        mech, q0 = samples.random_closed_chain(3, 8, kind, tree=tree, body_a=body_a)  # type: ignore[arg-type]
        return mech, independent, q0 + 0.05

    return make


CASES = {
    "four_bar": lambda: (samples.four_bar(), [0], np.array([0.5, 0.3, 1.5])),
    "five_bar": lambda: (samples.five_bar(), [0, 2], np.array([1.8, -1.2, 1.2, 1.2])),
    "spatial_spherical": _random("spherical", [0, 1, 2, 3, 4]),
    "spatial_rigid": _random("rigid", [0, 1]),
    "spatial_revolute": _random("revolute", [0, 1, 2]),
    "spatial_spherical_on_body": _random("spherical", [0, 1, 2, 3, 4], body_a=2),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request: pytest.FixtureRequest) -> tuple:
    mech, independent, q0 = CASES[request.param]()
    q = loop_closure.complete_configuration(mech, q0, independent)
    qd = loop_closure.consistent_velocity(mech, q, np.linspace(0.5, 1.5, len(independent)), independent)
    return mech, independent, q, qd, form_graph(mech)


def test_consistent_states(case: tuple) -> None:
    mech, independent, q, qd, graph = case
    assert np.abs(loop_closure.loop_residual(mech, q)).max() <= 1e-10
    B = evaluate_graph(graph, mech.n, mech.n_constraints, q[None])["B"][0]
    assert B.shape == (mech.n, mech.n_constraints)
    assert np.linalg.norm(B.T @ qd) <= 1e-10 * max(1.0, np.linalg.norm(B) * np.linalg.norm(qd))
    # The graph's B equals the numeric Jacobian's transpose.
    assert rel_err(B, loop_closure.constraint_jacobian(mech, q).T) <= 1e-12
    qdd = loop_closure.consistent_acceleration(mech, q, qd, np.ones(len(independent)), independent)
    acc = loop_closure.constraint_jacobian(mech, q) @ qdd + loop_closure.bias_acceleration(mech, q, qd)
    assert np.linalg.norm(acc) <= 1e-8 * max(1.0, np.linalg.norm(qdd))


def test_graph_jacobian_is_velocity_of_residual(case: tuple) -> None:
    """Where the rotation error is linear in ω (R_aᵀR_b = 1 up to the free motion), the
    loop residual moves with Bᵀq̇ along any motion, consistent or not."""
    mech, _, q, _, graph = case
    if any(c.kind == "revolute" for c in mech.closures):
        return  # e = vee(R − Rᵀ)/2 is not ω-linear away from R = 1 about the free axis
    rng = np.random.default_rng(0)
    u = rng.normal(size=mech.n)
    h = 1e-6
    d = (loop_closure.loop_residual(mech, q + h * u) - loop_closure.loop_residual(mech, q - h * u)) / (2 * h)
    B = evaluate_graph(graph, mech.n, mech.n_constraints, q[None])["B"][0]
    assert rel_err(B.T @ u, d) <= 1e-7


def test_constrained_dynamics_residual_in_range_of_B(case: tuple) -> None:
    mech, _, q, qd, graph = case
    model = model_from_mechanism(mech)
    data, models, datas = constraint_dynamics(mech, model)
    prox = pin.ProximalSettings(1e-14, 1e-10, 100)
    rng = np.random.default_rng(1)
    for _ in range(3):
        tau = rng.normal(size=mech.n)
        qdd = pin.constraintDynamics(model, data, q, qd, tau, models, datas, prox).copy()
        out = evaluate_graph(graph, mech.n, mech.n_constraints, q[None], qd[None], qdd[None])
        res = tau - out["P"][0]  # = Bσ for the constraint reactions σ
        B = out["B"][0]
        x = np.linalg.lstsq(B, res, rcond=None)[0]
        assert np.linalg.norm(B @ x - res) <= 1e-8 * max(1.0, np.linalg.norm(res))
        # And with those reactions P(q, q̇, q̈, σ) from the graph reproduces τ.
        withsig = evaluate_graph(graph, mech.n, mech.n_constraints, q[None], qd[None], qdd[None],
                                 sigma=x[None])["P"][0]
        assert rel_err(withsig, tau) <= 1e-8


def test_open_chain_dynamics_unchanged_by_closure() -> None:
    mech = samples.four_bar()
    open_ = Mechanism("open", mech.bodies, mech.gravity)
    q = np.array([[0.3, -0.2, 1.0]])
    a = evaluate_graph(form_graph(mech), 3, 5, q, q, q)
    b = evaluate_graph(form_graph(open_), 3, 0, q, q, q)
    for k in ("H", "C", "G", "P"):
        assert rel_err(a[k], b[k]) <= 1e-12


def test_complete_configuration_reports_failure() -> None:
    mech = samples.four_bar()
    with pytest.raises(InputError):
        # one dependent coordinate cannot close a planar loop (two conditions)
        loop_closure.complete_configuration(samples.five_bar(), np.array([0.0, 3.1, 3.1, 0.0]),
                                       [0, 1, 2])
    with pytest.raises(InputError):
        loop_closure.consistent_velocity(mech, np.zeros(3), np.ones(1), [5])
