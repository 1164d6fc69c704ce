"""The printed C of the forward dynamics' derivatives, whose column solves are loops over the
columns of the row-major arrays (fd_program.row_solve; C's one-state function) and one line
per column in the batch function and the other languages: FD, dFD_dq, dFD_dqd, dFD_dtau
against Pinocchio's computeABADerivatives on random serial and tree robots with prismatic
joints (hypothesis) and on solo12 with a floating base, both C functions; the count of the
row operations."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym import samples
from robosym.formation import fd_program as fdp
from robosym.formation.floating import floating
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, print_graph
from tests.conftest import ROBOTS
from tests.pinref import model_from_mechanism, pin_configuration
from tests.test_batch_print import call, compile_lib
from tests.test_printing import GCC, c_parameters

QUANTITIES = ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"]
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc not on PATH")


def aba_reference(model: pin.Model, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
                  ) -> dict[str, np.ndarray]:
    """Pinocchio's FD and its derivatives per state (``q``: Pinocchio's configurations),
    flattened row-major as the printed C writes them."""
    data = model.createData()
    out: dict[str, list[np.ndarray]] = {k: [] for k in QUANTITIES}
    for s in range(len(q)):
        pin.computeABADerivatives(model, data, q[s], qd[s], tau[s])
        minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        for k, v in zip(QUANTITIES, (data.ddq, data.ddq_dq, data.ddq_dv, minv), strict=True):
            out[k].append(np.array(v).ravel())  # a copy: data is overwritten
    return {k: np.array(v) for k, v in out.items()}


def assert_printed_c_equals(code: str, inputs: dict[str, np.ndarray],
                            ref: dict[str, np.ndarray], tmp: Path) -> None:
    """The one-state function (with its loops) and the batch function against ``ref``."""
    assert "for (int _c = 0; _c < " in code
    inputs = {**inputs, "param": np.array([v for _, v in c_parameters(code)], dtype=float)}
    lib = compile_lib(code, tmp, "dfd", [])
    for batch in (False, True):
        got = call(code, lib, inputs, batch=batch)
        for k in got.keys() & set(QUANTITIES):
            err = np.abs(got[k] - ref[k]).max() / max(1.0, np.abs(ref[k]).max())
            assert err <= 1e-9, (batch, k, err)


@needs_gcc
@settings(max_examples=6, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 6), st.booleans(), st.sampled_from([0.0, 0.5]))
def test_random_robots_printed_c(seed: int, n: int, tree: bool, prismatic: float) -> None:
    mech = samples.random_mechanism(seed, n, tree=tree, prismatic_fraction=prismatic)
    g = form_graph(mech, forward_dynamics=True, derivatives=True)
    stored = {e.quantity for e in g.elements}  # a quantity all zero is not stored
    code = print_graph(g, PrintHeader.from_mechanism(mech), "c",
                       [x for x in QUANTITIES if x in stored], batch=True)
    model = model_from_mechanism(mech)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (3, n))
    qd, tau = rng.normal(size=(3, n)), rng.normal(scale=5.0, size=(3, n))
    ref = aba_reference(model, np.array([pin_configuration(model, x) for x in q]), qd, tau)
    with tempfile.TemporaryDirectory() as d:
        assert_printed_c_equals(code, {"q": q, "qd": qd, "tau": tau}, ref,
                                Path(d))


@needs_gcc
@pytest.mark.slow
def test_solo12_floating_printed_c() -> None:
    """solo12 with Pinocchio's free-flyer (18 coordinates, a tree: H sparse) at random
    unit quaternions."""
    urdf = str(ROBOTS / "solo_description" / "robots" / "solo12.urdf")
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    mech = floating(load_mechanism(urdf))
    g = form_graph(mech, forward_dynamics=True, derivatives=True)
    code = print_graph(g, PrintHeader.from_mechanism(mech), "c", QUANTITIES, batch=True)
    rng = np.random.default_rng(3)
    q = np.array([pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
                  for _ in range(2)])
    qd, tau = rng.normal(size=(2, model.nv)), rng.normal(size=(2, model.nv))
    with tempfile.TemporaryDirectory() as d:
        assert_printed_c_equals(code, {"q": q, "qd": qd, "tau": tau},
                                aba_reference(model, q, qd, tau), Path(d))


def test_row_solve_counts_every_column() -> None:
    """A row operation counts once per column: the row solve of a serial chain of n does
    n(n−1) updates and n scales per column, n² multiplications and n(n−1) additions."""
    n = 4
    lam = [-1, 0, 1, 2]
    nz = {(i, j) for i in range(n) for j in range(i + 1)}
    ops = fdp.row_solve(n, lam, nz, "dFD_dq")
    assert len(ops) == n * n and all(op.width == n for op in ops)
    cost = fdp.program_cost(ops)
    assert (cost.mul, cost.add) == (n * n * n, n * n * (n - 1))
    lines = fdp.render(ops, lambda x: f"{x[0]}[{x[1]},{x[2]}]")
    assert len(lines) == n * n * n
