"""The budget before expansion (docs/DESIGN.md §6, exp_form): a quantity whose development
would cost more than cost_gate.expand_factor times its recursive form is not expanded, keeps
its recursive form, and the pass log and run's table say so."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robosym.core.opcount import expression_cost, graph_cost, quantity_costs
from robosym.loaders import load_mechanism
from robosym.passes import cost_gate
from robosym.passes.exp_form import Expander, expand
from tests.conftest import ROBOTS

ARM7 = "examples/arm7.urdf"


def _costs(g, quantities: list[str]) -> dict[str, int]:
    """Each of ``quantities``' operation count alone (opcount.quantity_costs)."""
    costs = quantity_costs(g, str)
    return {q: costs[q].total for q in quantities}


def _own_round(tmp_path, path: str, quantities: list[str], seed: int, **form):
    """Form ``path`` with ``form``, then `reduce --quantity` the ``quantities`` in their own
    round: (exp_form's result, their counts before and after, a random state (q, q̇, q̈, τ)
    in [−1, 1], the model's values there; τ read only with the forward dynamics)."""
    from robosym import Model

    with Model(str(tmp_path / "m.db")) as m:
        m.form(path, **form)
        m.redundant()
        before = _costs(m.graph(), quantities)
        exp = next(r for r in m.reduce(quantities) if r.method == "exp_form")
        after = _costs(m.graph(), quantities)
        state = tuple(np.random.default_rng(seed).uniform(-1, 1, (4, m.info().n)))
        tau = state[3] if form.get("forward_dynamics") else None
        return exp, before, after, state, m.evaluate(*state[:3], tau=tau)


def test_sum_angle_pairs_are_parallel_revolute_joints_with_only_prismatic_between() -> None:
    assert cost_gate.sum_angle_pairs(load_mechanism("examples/puma560.yaml")) == [(2, 3)]
    assert cost_gate.sum_angle_pairs(load_mechanism("examples/scara.yaml")) == [(1, 2), (2, 4)]
    assert cost_gate.sum_angle_pairs(load_mechanism(ARM7)) == []
    assert cost_gate.sum_angle_pairs(load_mechanism("examples/stanford_arm.yaml")) == []


def test_expand_factor_is_stop_factor_times_shrink_times_margin() -> None:
    for sum_angles in (True, False):
        for q, shrink in cost_gate.MAX_SHRINK[sum_angles].items():
            f = cost_gate.expand_factor(q, sum_angles)
            stop = cost_gate.BUDGET_STOP[sum_angles].get(q, cost_gate.stop_factor(q))
            assert f == round(stop * shrink * cost_gate.EXPAND_MARGIN)
            assert f is not None and f >= stop  # com, Jcom without a pair: shrink 1
    assert cost_gate.expand_factor("F", True) is None
    assert cost_gate.expand_factor("C", False) < cost_gate.expand_factor("C", True)


def test_development_cost_is_the_cost_of_what_expand_writes_and_stops_past_the_limit() -> None:
    from robosym.formation.newton_euler import form_graph
    from robosym.passes.redundant_operations import reduce_graph

    g = reduce_graph(form_graph(load_mechanism("examples/puma560.yaml")))
    roots = sorted({e.code for e in g.elements if e.quantity == "H"})
    a = expand(g, set(roots))
    want = sum(expression_cost(e).total for e in a.expressions.values())
    ex = Expander(g)
    assert ex.development_cost(roots) == want
    stopped = ex.development_cost(roots, limit=want / 2)
    assert want / 2 < stopped <= want
    # the memo the budget filled gives the same expansion
    assert ex.expand(set(roots)).expressions == a.expressions


def test_a_quantity_not_expanded_still_equals_pinocchio_and_the_log_says_why(tmp_path) -> None:
    """arm7.urdf has no parallel revolute axes: its C and H developments pass their budget
    (23 and 9 x their recursive forms) and are not expanded; exp_form's pass-log note and
    the run's skipped list name them with the ratio; the model costs what it was formed
    with and equals Pinocchio's crba and rnea (H, G, P, and q̇ᵀCq̇)."""
    pin = pytest.importorskip("pinocchio")
    from robosym import Model

    with Model(str(tmp_path / "a.db")) as m:
        m.form(ARM7)
        formed = graph_cost(m.graph()).total
        res = m.reduce()
        exp = next(r for r in res if r.method == "exp_form")
        assert cost_gate.NOT_EXPANDED in exp.note
        skipped = dict(exp.skipped)
        assert set(skipped) == {"C", "H"}, exp.note
        assert "> 23 x" in skipped["C"] and "no sum angle can form" in skipped["C"]
        assert "> 9 x" in skipped["H"]
        log = m.status().pass_log
        assert any(cost_gate.NOT_EXPANDED + ": C (" in r["note"] for r in log)
        assert graph_cost(m.graph()).total <= formed
        rng = np.random.default_rng(5)
        q, qd, qdd = (rng.uniform(-1, 1, 7) for _ in range(3))
        out = m.evaluate(q, qd, qdd)
    model = pin.buildModelFromUrdf(str(Path(ARM7).resolve()))
    data = model.createData()
    z = np.zeros(7)
    H = pin.crba(model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    G = pin.rnea(model, model.createData(), q, z, z)
    V = pin.rnea(model, model.createData(), q, qd, z) - G
    P = pin.rnea(model, model.createData(), q, qd, qdd)
    assert np.allclose(out["H"], H, atol=1e-9)
    assert np.allclose(out["G"], G, atol=1e-9)
    assert np.allclose(out["V"], V, atol=1e-9)
    assert np.allclose(out["P"], P, atol=1e-9)


@pytest.mark.parametrize("path, pays", [(ARM7, False), ("examples/puma560.yaml", False),
                                        ("examples/scara.yaml", True)])
def test_derivatives_round_leaves_out_what_cannot_pay_before_expanding(tmp_path, path,
                                                                       pays) -> None:
    """`reduce --quantity dP_dq,dP_dqd,dFD_dq,dFD_dqd` after `form --derivatives
    --forward-dynamics`: on arm7 (no parallel pair: budget 4 x) and the PUMA 560 (a pair:
    9-10 x) every derivative's development passes its budget, so exp_form writes nothing and
    the model keeps its formed counts; the scara's develop under it, are expanded and come out
    cheaper.  Either way the values are Pinocchio's computeRNEADerivatives /
    computeABADerivatives."""
    pin = pytest.importorskip("pinocchio")
    from tests.pin_document import file_model

    quantities = ["dP_dq", "dP_dqd", "dFD_dq", "dFD_dqd"]
    exp, before, after, (q, qd, qdd, tau), out = _own_round(
        tmp_path, path, quantities, 7, derivatives=True, forward_dynamics=True)
    skipped = dict(exp.skipped)
    if pays:
        assert not skipped, exp.note
        assert all(after[x] < before[x] for x in quantities), (before, after)
    else:
        assert set(skipped) == set(quantities), exp.note
        assert "0 expressions" in exp.note
        assert after == before
    model = file_model(path)
    data = model.createData()
    pin.computeRNEADerivatives(model, data, q, qd, qdd)
    assert np.allclose(np.squeeze(out["dP_dq"]), data.dtau_dq, atol=1e-9)
    assert np.allclose(np.squeeze(out["dP_dqd"]), data.dtau_dv, atol=1e-9)
    pin.computeABADerivatives(model, data, q, qd, tau)
    assert np.allclose(np.squeeze(out["dFD_dq"]), data.ddq_dq, atol=1e-9)
    assert np.allclose(np.squeeze(out["dFD_dqd"]), data.ddq_dv, atol=1e-9)


@pytest.mark.parametrize("path, expanded", [(ARM7, set()),
                                             ("examples/scara.yaml", {"Cm", "com", "Jcom",
                                                                      "Ag"})])
def test_own_round_of_cm_and_the_centroidal_quantities_is_budgeted(tmp_path, path,
                                                                   expanded) -> None:
    """`reduce --quantity Cm,com,Jcom,Ag`: arm7's developments pass their budgets (Cm 4,
    Ag 4, com and Jcom 1 x their recursive forms without a parallel pair), nothing is
    expanded and the counts stay; the scara's are under theirs and go through the passes.
    The values are Pinocchio's computeCoriolisMatrix, centerOfMass, jacobianCenterOfMass
    and computeCentroidalMap."""
    pin = pytest.importorskip("pinocchio")
    from tests.pin_document import file_model

    quantities = ["Cm", "com", "Jcom", "Ag"]
    exp, before, after, (q, qd, _, _), out = _own_round(
        tmp_path, path, quantities, 11, coriolis_matrix=True, centroidal=True)
    assert set(quantities) - set(dict(exp.skipped)) == expanded, exp.note
    if not expanded:
        assert after == before
    else:
        assert all(after[x] <= before[x] for x in quantities), (before, after)
    model = file_model(path)
    data = model.createData()
    assert np.allclose(np.squeeze(out["Cm"]), pin.computeCoriolisMatrix(model, data, q, qd),
                       atol=1e-9)
    assert np.allclose(np.squeeze(out["com"]), pin.centerOfMass(model, data, q), atol=1e-9)
    assert np.allclose(np.squeeze(out["Jcom"]), pin.jacobianCenterOfMass(model, data, q),
                       atol=1e-9)
    assert np.allclose(np.squeeze(out["Ag"]), pin.computeCentroidalMap(model, data, q),
                       atol=1e-9)


def test_run_table_lists_what_was_skipped(tmp_path) -> None:
    from click.testing import CliRunner

    from robosym.interface.cli import cli

    r = CliRunner().invoke(cli, ["run", ARM7, "--db", str(tmp_path / "r.db"),
                                 "-o", str(tmp_path / "a.c")])
    assert r.exit_code == 0, r.output
    assert "skipped, cannot pay" in r.output
    assert "C: exp_form, trig, dedupe, divide and extract skipped (not expanded:" in r.output


def test_form_stores_the_sum_angle_pairs_of_a_mechanism_built_in_memory(tmp_path) -> None:
    """A random mechanism has no document to read back: Model.form stores its pairs, so the
    budget takes its class (no parallel revolute pair) rather than the cautious one."""
    from robosym import Model
    from robosym.app.expand_batches import _sum_angles
    from robosym.db import store
    from robosym.samples import random_mechanism

    with Model(str(tmp_path / "r.db")) as m:
        m.form(random_mechanism(1, 4, tree=False))
        with m.session() as s:
            info = store.require_model(s, m.selected)
            assert info.options["sum_angle_pairs"] == []
            assert info.options["sum_angle_inputs"] == []
            assert _sum_angles(s, info) == (False, [])


@pytest.mark.parametrize("path", ["examples/puma560.yaml", "examples/floating_biped.yaml"])
def test_entries_that_can_meet_no_sum_angle_are_found_from_the_graph_and_weighted(
        path, monkeypatch) -> None:
    """cost_gate.no_sum_angle_roots decides from the graph alone (no development) which
    entries can meet no sum angle: the developed expression of each of them holds the sine or
    cosine of at most one joint of every parallel pair (the floating biped: input indices
    after the base's 7); the others include entries that hold both.  The weighted
    development is Σ weight × the cost of what expand writes."""
    from robosym.app.expand_batches import over_expand_budget
    from robosym.formation.newton_euler import form_graph
    from robosym.passes.redundant_operations import reduce_graph

    mech = load_mechanism(path)
    g = reduce_graph(form_graph(mech))
    pairs = cost_gate.sum_angle_inputs(mech)
    assert pairs and all(i >= mech.q_offset for p in pairs for i in p)
    by = g.by_code()
    roots = sorted({e.code for e in g.elements if e.quantity == "C"})
    ex = Expander(g)
    no = cost_gate.no_sum_angle_roots(g, ex.deps, roots, pairs)
    a = expand(g, set(roots))
    main = {v.graph_code: c for c, v in a.variables.items() if v.kind == "main"}

    def joints(r: int) -> set[int]:
        out = set()
        for mono in a.expressions[main[r]]:
            for c, _ in mono:
                v = by[a.variables[c].graph_code]
                if v.input_kind in ("sin", "cos"):
                    out.add(v.input_index)
        return out

    def meets(r: int) -> bool:
        return any({i, j} <= joints(r) for i, j in pairs)

    assert no and not any(meets(r) for r in no)
    assert any(meets(r) for r in roots if r not in no)
    w = cost_gate.budget_weight("C", True)
    assert w == pytest.approx(10.7 / 4.35)
    want = sum(expression_cost(a.expressions[main[r]]).total * (w if r in no else 1)
               for r in roots)
    assert Expander(g).development_cost(roots, weights=dict.fromkeys(no, w)) \
        == pytest.approx(want)
    # a budget of (almost) 0: the entries that can meet no sum angle are developed first
    # (in decreasing code), so the count stops past it at the first of them, weighted
    monkeypatch.setattr(cost_gate, "expand_factor", lambda q, s: 1e-9 if q == "C" else None)
    skip = over_expand_budget(g, Expander(g), roots, True, [list(p) for p in pairs])
    first = expression_cost(a.expressions[main[max(no)]]).total
    assert skip["C"][3:] == [len(no), len(roots)]
    assert skip["C"][0] == pytest.approx(w * first)


@pytest.mark.slow
def test_talos_reduced_leaves_c_out_before_expanding_and_equals_pinocchio(tmp_path) -> None:
    """talos_reduced (fixed base, 32 joints): its legs have parallel pitch joints, but 1,093
    of C's 1,282 entries reach no pair's two joints; weighted by budget_weight its C passes
    141 x its recursive form before anything is written (unweighted it was expanded and
    dropped in trig).  The model keeps its formed count and equals Pinocchio's crba and rnea
    (with the URDF's joint damping and friction)."""
    pin = pytest.importorskip("pinocchio")
    from robosym import Model

    urdf = ROBOTS / "talos_data" / "robots" / "talos_reduced.urdf"
    if not urdf.exists():
        pytest.skip("example-robot-data not installed")
    with Model(str(tmp_path / "t.db")) as m:
        m.form(str(urdf))
        formed = graph_cost(m.graph()).total
        res = m.reduce()
        exp = next(r for r in res if r.method == "exp_form")
        skipped = dict(exp.skipped)
        assert {"C", "H", "G"} <= set(skipped), exp.note
        assert "entries where no sum angle can form x 2.46" in skipped["C"]
        assert graph_cost(m.graph()).total <= formed
        rng = np.random.default_rng(3)
        n = m.info().n
        q, qd, qdd = (rng.uniform(-1, 1, n) for _ in range(3))
        out = m.evaluate(q, qd, qdd)
    from tests.pinref import urdf_friction

    model = pin.buildModelFromUrdf(str(urdf))
    assert model.nq == n
    H = pin.crba(model, model.createData(), q)
    assert np.allclose(out["H"], np.triu(H) + np.triu(H, 1).T, atol=1e-8)
    P = pin.rnea(model, model.createData(), q, qd, qdd)
    friction = urdf_friction(str(urdf), load_mechanism(str(urdf)), qd)
    assert np.abs(friction).max() > 0  # the URDF's damping and friction are in P
    assert np.allclose(out["P"], P + friction, atol=1e-8)
