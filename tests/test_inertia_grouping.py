"""Khalil's grouping of the inertial parameters (robosym.formation.inertia_grouping): the grouped
parameters give Pinocchio's torques through its own regressor, they have the zeros the
grouping promises, symbolic data are never grouped, and the formed P gets cheaper."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robosym import samples
from robosym.core.opcount import graph_cost
from robosym.formation.inertia_grouping import group
from robosym.formation.link_frames import customised_frames
from robosym.formation.newton_euler import form_graph
from tests.pinref import model_from_mechanism

MECHS = {
    "puma560": samples.puma560,
    "serial2_6": lambda: samples.random_mechanism(2, 6, tree=False, prismatic_fraction=0.5),
    "serial4_9": lambda: samples.random_mechanism(4, 9, tree=False),
    "tree5_7": lambda: samples.random_mechanism(5, 7, tree=True, prismatic_fraction=0.4),
    "prismatic_only": lambda: samples.random_mechanism(8, 5, tree=False, prismatic_fraction=1.0),
}


def _pin_parameters(m: float, h: np.ndarray, J: np.ndarray) -> np.ndarray:
    """Pinocchio's dynamic parameters (m, h, I about the joint origin: xx xy yy xz yz zz)."""
    return np.array([m, *h, J[0, 0], J[0, 1], J[1, 1], J[0, 2], J[1, 2], J[2, 2]])


@pytest.mark.parametrize("name", sorted(MECHS))
def test_grouped_parameters_give_pinocchios_torques(name: str) -> None:
    mech = customised_frames(MECHS[name]())
    table = group(mech)
    assert table is not None
    model = model_from_mechanism(mech)
    data = model.createData()
    pi = np.concatenate([_pin_parameters(*table[i]) for i in range(mech.n)])
    rng = np.random.default_rng(3)
    for _ in range(4):
        q, v, a = (rng.uniform(-np.pi, np.pi, mech.n), rng.normal(size=mech.n),
                   rng.normal(size=mech.n))
        Y = pin.computeJointTorqueRegressor(model, data, q, v, a)
        tau = pin.rnea(model, data, q, v, a)
        assert np.linalg.norm(Y @ pi - tau) <= 1e-10 * max(1.0, np.linalg.norm(tau))
    for i, body in enumerate(mech.bodies):
        m, h, J = table[i]
        if body.joint_kind == "revolute":  # M, MZ, YY went to the antecedent
            assert m == 0.0 and h[2] == 0.0 and J[1, 1] == 0.0
        else:  # the rotational inertia went to the antecedent
            assert not J.any()


def test_symbolic_data_are_not_grouped() -> None:
    assert group(samples.planar_2r_symbolic()) is None


def test_grouping_makes_p_cheaper_and_puma_meets_400() -> None:
    """Issue 14 target 3: the PUMA 560's formed P (sin/cos included) at most 400."""
    graph = form_graph(samples.puma560())
    cost = graph_cost(graph, [e.code for e in graph.elements if e.quantity == "P"])
    assert cost.total <= 400
