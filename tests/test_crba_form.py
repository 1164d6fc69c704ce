"""H by the composite-rigid-body recursion (robosym.formation.crba_form) against Pinocchio's crba."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robosym import samples
from robosym.core.mechanism import Mechanism
from robosym.core.opcount import graph_cost
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from tests.pinref import model_from_mechanism

TOL = 1e-9


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b)))


def _check_against_crba(mech: Mechanism, seed: int, count: int = 3) -> None:
    graph = form_graph(mech, h_form="crba")
    model = model_from_mechanism(mech)  # closures are not part of the tree's H
    data = model.createData()
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (count, mech.n))
    out = evaluate_graph(graph, mech.n, mech.n_constraints, q)
    for s in range(count):
        M = pin.crba(model, data, q[s]).copy()
        M = np.triu(M) + np.triu(M, 1).T
        assert _rel(out["H"][s], M) <= TOL


CASES = {
    "puma560": samples.puma560,
    "serial7": lambda: samples.random_mechanism(3, 7, tree=False),
    "tree12": lambda: samples.random_mechanism(7, 12, tree=True),
    "prismatic_only": lambda: samples.random_mechanism(8, 5, tree=False, prismatic_fraction=1.0),
    "closed_spherical": lambda: samples.random_closed_chain(3, 8, "spherical")[0],
    "five_bar": samples.five_bar,
    "arm7": lambda: load_mechanism("examples/arm7.urdf"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_crba_H_matches_pinocchio(name: str) -> None:
    _check_against_crba(CASES[name](), seed=1)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), n=st.integers(1, 7), tree=st.booleans(),
       prismatic=st.sampled_from([0.0, 0.3, 1.0]))
def test_crba_H_random_robots(seed: int, n: int, tree: bool, prismatic: float) -> None:
    mech = samples.random_mechanism(seed, n, tree=tree, prismatic_fraction=prismatic)
    _check_against_crba(mech, seed=seed % 1000, count=2)


def test_both_forms_agree_and_crba_is_cheaper_on_general_axes() -> None:
    mech = load_mechanism("examples/arm7.urdf")
    a, b = form_graph(mech, h_form="newton_euler"), form_graph(mech, h_form="crba")
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, (3, mech.n))
    ha = evaluate_graph(a, mech.n, 0, q)["H"]
    hb = evaluate_graph(b, mech.n, 0, q)["H"]
    assert _rel(hb, ha) <= TOL

    def cost(g):  # type: ignore[no-untyped-def]
        return graph_cost(g, [e.code for e in g.elements if e.quantity == "H"]).total

    # The congruences of the composite inertias against n² columns of wrenches over the basis.
    assert cost(b) < 0.5 * cost(a)


def test_symbolic_inertia_crba_is_linear_in_the_parameters() -> None:
    mech = samples.random_mechanism(12, 5, tree=True)
    g = form_graph(mech, symbolic_inertia=True)
    params = {v.name: v.value for v in g.variables if v.type == 1}
    q = np.random.default_rng(4).uniform(-np.pi, np.pi, (2, mech.n))
    h1 = evaluate_graph(g, mech.n, 0, q)["H"]
    h2 = evaluate_graph(g, mech.n, 0, q, params={k: 2 * v for k, v in params.items()})["H"]
    assert _rel(h2, 2 * h1) <= TOL
    _check_against_crba(mech, seed=3)


def test_unknown_h_form_is_refused() -> None:
    with pytest.raises(InputError, match="h_form"):
        form_graph(samples.puma560(), h_form="lagrange")
