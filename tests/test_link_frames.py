"""Khalil's customised frames (robosym.formation.link_frames) and joint rotations as products of turns
(robosym.formation.joint_rotation): the customised mechanism is the same mechanism for Pinocchio, the
turns are the rotation matrices, and the recursive P costs less than the generic recursive
Newton–Euler count on random general-axis arms."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from robosym import samples
from robosym.core import poly as P
from robosym.core.opcount import graph_cost
from robosym.formation.graph_builder import GraphBuilder
from robosym.formation.joint_rotation import (
    Rotation,
    constant_rotation,
    elementary,
    revolute_z_rotation,
    zxz,
)
from robosym.formation.link_frames import customisable, customised_frames
from robosym.formation.newton_euler import form_graph
from tests.pinref import model_from_mechanism

CASES = {
    "serial3_6": lambda: samples.random_mechanism(3, 6, tree=False, prismatic_fraction=0.5),
    "serial5_8": lambda: samples.random_mechanism(5, 8, tree=False),
    "tree6_7": lambda: samples.random_mechanism(6, 7, tree=True, prismatic_fraction=0.4),
    "prismatic": lambda: samples.random_mechanism(9, 4, tree=False, prismatic_fraction=1.0),
    "puma560": samples.puma560,
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_customised_mechanism_has_the_same_dynamics_in_pinocchio(name: str) -> None:
    mech = CASES[name]()
    custom = customised_frames(mech)
    assert all(np.array_equal(b.axis, [0.0, 0.0, 1.0]) for b in custom.bodies)
    m0, m1 = model_from_mechanism(mech), model_from_mechanism(custom)
    d0, d1 = m0.createData(), m1.createData()
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, v, a = (rng.uniform(-2, 2, mech.n) for _ in range(3))
        tau0 = pin.rnea(m0, d0, q, v, a)
        scale = max(1.0, float(np.abs(tau0).max()))
        assert np.abs(pin.rnea(m1, d1, q, v, a) - tau0).max() <= 1e-10 * scale
        M0 = pin.crba(m0, d0, q)
        assert np.abs(pin.crba(m1, d1, q) - M0).max() <= 1e-10 * max(1.0, np.abs(M0).max())


def test_first_child_frames_are_modified_dh() -> None:
    """x of every non-leaf body along the common normal to its child's axis: ᵖRᵢ's first
    row is e_x after the joint's own angle offset, i.e. ᵖRᵢ[0, 2] = 0."""
    custom = customised_frames(samples.random_mechanism(5, 8, tree=False))
    for body in custom.bodies[1:]:
        assert body.origin_rotation[0, 2] == 0.0


def test_symbolic_lengths_are_left_alone() -> None:
    mech = samples.planar_2r_symbolic()
    assert not customisable(mech)
    assert customised_frames(mech) is mech


def _values(b: GraphBuilder, inputs: dict[int, float]) -> dict[int, float]:
    vals = dict(inputs)
    for code in sorted(b.expr):
        vals[code] = P.evaluate(b.expr[code], vals)
    return vals


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.linalg.det(Q))


def test_zxz_reconstructs_and_constant_rotation_matches() -> None:
    rng = np.random.default_rng(3)
    for R in [_random_rotation(rng) for _ in range(20)] + [np.eye(3), np.diag([1.0, -1, -1]),
                                                           elementary(0, math.pi / 2)]:
        al, be, ga = zxz(R)
        back = elementary(2, al) @ elementary(0, be) @ elementary(2, ga)
        assert np.abs(back - R).max() < 1e-12
        b = GraphBuilder()
        rot = Rotation(constant_rotation(R))
        v = [P.const(x) for x in rng.normal(size=3)]
        got = [P.evaluate(p, {}) for p in rot.apply(b, v, "v", False)]
        want = R @ [P.evaluate(x, {}) for x in v]
        assert np.abs(np.array(got) - want).max() < 1e-12


@pytest.mark.parametrize("seed", range(6))
def test_joint_rotation_apply_and_congruence_are_the_matrix_products(seed: int) -> None:
    rng = np.random.default_rng(seed)
    b = GraphBuilder()
    S, C = b.input("sin", 0, "S1"), b.input("cos", 0, "C1")
    xs = [b.input("qd", k, f"x{k}") for k in range(3)]
    js = {(r, c): b.input("qdd", 3 * r + c, f"J{r}{c}") for r in range(3) for c in range(r, 3)}
    Ro = _random_rotation(rng) if seed else elementary(0, 0.7)
    rot = revolute_z_rotation(b, Ro, S, C, "1")
    v = tuple(P.var(x) for x in xs)
    J = tuple(tuple(P.var(js[min(r, c), max(r, c)]) for c in range(3)) for r in range(3))
    Qv, QTv = rot.apply(b, v, "a", False), rot.apply(b, v, "b", True)
    QJQ = rot.congruence(b, J, "c")  # type: ignore[arg-type]
    q = rng.uniform(-3, 3)
    xv = rng.normal(size=3)
    Jv = rng.normal(size=(3, 3))
    Jv = Jv + Jv.T
    inputs = {S: math.sin(q), C: math.cos(q), **{x: float(xv[k]) for k, x in enumerate(xs)},
              **{code: float(Jv[r, c]) for (r, c), code in js.items()}}
    vals = _values(b, inputs)
    Q = Ro @ elementary(2, q)
    assert np.abs([P.evaluate(p, vals) for p in Qv] - Q @ xv).max() < 1e-12
    assert np.abs([P.evaluate(p, vals) for p in QTv] - Q.T @ xv).max() < 1e-12
    got = np.array([[P.evaluate(QJQ[r][c], vals) for c in range(3)] for r in range(3)])
    assert np.abs(got - Q @ Jv @ Q.T).max() < 1e-11


@pytest.mark.parametrize("n", [4, 6, 8, 10])
def test_recursive_p_is_below_the_generic_newton_euler_count(n: int) -> None:
    """Issue 14 target 2: P of a random general-axis serial arm at most 0.7× the generic
    recursive Newton–Euler count 130n − 68 multiplications + 101n − 56 additions."""
    graph = form_graph(samples.random_mechanism(1, n, tree=False))
    cost = graph_cost(graph, [e.code for e in graph.elements if e.quantity == "P"])
    assert cost.total <= 0.7 * ((130 * n - 68) + (101 * n - 56))
