"""cost_gate: per quantity the cheaper form, the final graph evaluates to the same model;
and the whole reduction (expand → trig → divide → extract → gate) on the PUMA 560."""

from __future__ import annotations

import math
import random

import pytest

from robosym.core.graph import (
    COMPUTED,
    COORDINATE,
    PARAMETER,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
)
from robosym.core.opcount import graph_cost
from robosym.passes.cost_gate import EXPANDED, RECURSIVE, choose_forms, final_graph, gate
from tests.analytic_eval_helper import eval_graph
from tests.test_corpus import ROBOTS


def _inputs() -> list[Variable]:
    return [
        Variable(1, "x", COORDINATE, 0, input_kind="q", input_index=0),
        Variable(2, "y", COORDINATE, 0, input_kind="q", input_index=1),
        Variable(3, "m", PARAMETER, 0, value=2.0),
    ]


def _old() -> CalculatingGraph:
    # u = x + y (shared);  H: h = u·u·m (cheap, recursive);  G: w = 3·u, then
    # G = w·x + w·y  (a dear recursive form of 3·u·u).
    v = [
        *_inputs(),
        Variable(10, "u", COMPUTED, 1),
        Variable(11, "h", COMPUTED, 2),
        Variable(12, "w", COMPUTED, 2),
        Variable(13, "g", COMPUTED, 3),
    ]
    ad = [
        Addend(10, 1.0, (1,)),
        Addend(10, 1.0, (2,)),
        Addend(11, 1.0, (10, 10, 3)),
        Addend(12, 3.0, (10,)),
        Addend(13, 1.0, (12, 1)),
        Addend(13, 1.0, (12, 2)),
        Addend(13, 2.0, (12, 1, 1, 2)),
        Addend(13, -2.0, (12, 2, 1, 1)),
    ]
    el = [Element("H", 0, 0, 0, 11), Element("G", 0, 0, 0, 13)]
    return CalculatingGraph(v, ad, el)


def _new() -> CalculatingGraph:
    # The expanded forms: h = m·x² + 2·m·x·y + m·y² (dearer), g = 3·T·T with T = u (cheaper).
    v = [
        *_inputs(),
        Variable(10, "u", COMPUTED, 1),
        Variable(11, "h", COMPUTED, 1),
        Variable(13, "g", COMPUTED, 2),
    ]
    ad = [
        Addend(10, 1.0, (1,)),
        Addend(10, 1.0, (2,)),
        Addend(11, 1.0, (3, 1, 1)),
        Addend(11, 2.0, (3, 1, 2)),
        Addend(11, 1.0, (3, 2, 2)),
        Addend(13, 3.0, (10, 10)),
    ]
    el = [Element("H", 0, 0, 0, 11), Element("G", 0, 0, 0, 13)]
    return CalculatingGraph(v, ad, el)


def _values(g: CalculatingGraph, x: float, y: float) -> dict[int, float]:
    return eval_graph(g, {1: x, 2: y})


def _check_levels(g: CalculatingGraph) -> None:
    by_code = g.by_code()
    facs: dict[int, list[int]] = {}
    for ad in g.addends:
        facs.setdefault(ad.code, []).extend(ad.factors)
    for v in g.variables:
        if v.type != COMPUTED:
            assert v.level == 0
        else:
            assert v.level == 1 + max((by_code[f].level for f in facs.get(v.code, [])), default=0)


def test_choice_per_quantity():
    old, new = _old(), _new()
    choice = choose_forms(old, new, ["H", "G", "C"])
    assert choice == {"H": RECURSIVE, "G": EXPANDED}
    fin = final_graph(old, new, choice)
    for q in ("H", "G"):
        roots = [e.code for e in fin.elements if e.quantity == q]
        best = min(graph_cost(old, roots).total, graph_cost(new, roots).total)
        assert graph_cost(fin, roots).total == best
    for x, y in [(0.3, -1.2), (2.0, 0.5)]:
        vo, vf = _values(old, x, y), _values(fin, x, y)
        for e in old.elements:
            assert math.isclose(vo[e.code], vf[e.code], rel_tol=1e-12)
    assert 12 not in fin.by_code()  # w is not used by the chosen forms any more
    _check_levels(fin)


def test_gate_and_ties_keep_recursive():
    old = _old()
    fin, choice = gate(old, old, ["H", "G"])
    assert choice == {"H": RECURSIVE, "G": RECURSIVE}
    assert graph_cost(fin).total == graph_cost(old).total
    _check_levels(fin)


def test_quantity_in_one_graph_only():
    old, new = _old(), _new()
    new.elements = [e for e in new.elements if e.quantity == "G"]
    choice = choose_forms(old, new, ["H", "G"])
    assert choice["H"] == RECURSIVE
    fin = final_graph(old, new, choice)
    assert {e.quantity for e in fin.elements} == {"H", "G"}


# -- the whole reduction on a real model ---------------------------------------------------


def _reduce_puma(quantities: tuple[str, ...]):
    loaders = pytest.importorskip("robosym.loaders")
    ne = pytest.importorskip("robosym.formation.newton_euler")
    ro = pytest.importorskip("robosym.passes.redundant_operations")
    ef = pytest.importorskip("robosym.passes.exp_form")
    ti = pytest.importorskip("robosym.passes.trigonometric_ident")
    from robosym.passes.divide_prod import divide_products, expressions_cost
    from robosym.passes.extraction_of_monomes import extract_monomials

    g = ro.reduce_graph(ne.form_graph(loaders.load_mechanism("examples/puma560.yaml")))
    roots = {e.code for e in g.elements if e.quantity in quantities}
    a = ef.expand(g, roots)
    a2, trig_vars, trig_addends = ti.apply_trig(a, g)[:3]
    g2 = CalculatingGraph(g.variables + list(trig_vars), g.addends + list(trig_addends), g.elements)
    b = divide_products(a2)
    assert expressions_cost(b).total <= expressions_cost(a2).total
    new_vars, addends, _ = extract_monomials(b, g2)
    replaced = {ad.code for ad in addends}
    h = CalculatingGraph(
        g2.variables + new_vars,
        [ad for ad in g2.addends if ad.code not in replaced] + addends,
        g2.elements,
    )
    return g2, h


def _puma_point(g: CalculatingGraph, seed: int) -> dict[int, float]:
    rng = random.Random(seed)
    q = [rng.uniform(-3, 3) for _ in range(6)]
    qd = [rng.uniform(-2, 2) for _ in range(6)]
    point = {}
    for v in g.variables:
        if v.input_kind == "sin":
            point[v.code] = math.sin(q[v.input_index])
        elif v.input_kind == "cos":
            point[v.code] = math.cos(q[v.input_index])
        elif v.input_kind == "qd":
            point[v.code] = qd[v.input_index]
        elif v.input_kind is not None:
            point[v.code] = rng.uniform(-1, 1)
    return point


def test_puma_reduced_model_targets():
    old, new = _reduce_puma(("H", "C", "G"))
    fin, choice = gate(old, new, ["H", "C", "G"])
    # With the grouped inertial parameters (robosym.formation.inertia_grouping) the formed H (193) is
    # cheaper than the expanded one (200), so the gate may keep either form of H.
    assert choice["C"] == choice["G"] == EXPANDED and choice["H"] in (EXPANDED, RECURSIVE)

    def cost(q: str):
        return graph_cost(fin, [e.code for e in fin.elements if e.quantity == q])

    # docs/DESIGN.md section 8.
    assert cost("G").mul <= 35 and cost("G").add <= 13
    assert cost("H").mul <= 246 and cost("H").add <= 147
    roots = [e.code for e in fin.elements if e.quantity in ("H", "C", "G")]
    total = graph_cost(fin, roots)
    assert total.mul + total.add <= 1165
    for seed in range(2):
        p = _puma_point(old, seed)
        vo, vf = eval_graph(old, p), eval_graph(fin, p)
        for c in roots:
            assert abs(vo[c] - vf[c]) <= 1e-9 * max(1.0, abs(vo[c]))
    _check_levels(fin)


@pytest.mark.parametrize("make", [
    lambda: "examples/scara.yaml",
    lambda: __import__("robosym.samples", fromlist=["x"]).random_mechanism(1, 3, tree=False),
], ids=["scara", "serial3"])
def test_whole_reduce_leaves_no_quantity_costlier_than_reducing_it_alone(make, tmp_path):
    """Issue 14 target 6: after `reduce` of the whole model, each quantity costs at most what
    `reduce --quantity Q` on a freshly formed model leaves it (scara P: 34, not 70)."""
    from robosym import Model

    def per_quantity(m: Model) -> dict[str, int]:
        g = m.graph()
        return {q: graph_cost(g, [e.code for e in g.elements if e.quantity == q]).total
                for q in {e.quantity for e in g.elements}}

    with Model(str(tmp_path / "all.db")) as m:
        m.form(make())
        formed = graph_cost(m.graph()).total
        m.reduce()
        whole = per_quantity(m)
        assert graph_cost(m.graph()).total <= formed
    for q in sorted(whole):
        with Model(str(tmp_path / f"{q}.db")) as m:
            m.form(make())
            m.reduce(quantities=[q])
            alone = per_quantity(m)[q]
        assert whole[q] <= alone, (q, whole[q], alone)


def test_a_quantity_that_cannot_pay_is_dropped_after_trig_and_stays_recursive() -> None:
    """over_factor of trig_costs, then without: a quantity whose expressions cost more than
    EARLY_STOP_FACTOR times its recursive form loses its main expressions (and main
    variables, so no step reads them as zero) and keeps its graph definition; the others
    are untouched."""
    from robosym.core.analytic import ELEMENTARY, MAIN, AnalyticExpressions, AnalyticVariable
    from robosym.passes.cost_gate import EARLY_STOP_FACTOR, over_factor, trig_costs, without

    g = CalculatingGraph(
        [Variable(1, "x", PARAMETER), Variable(2, "y", PARAMETER),
         Variable(3, "H11", COMPUTED, 1),
         Variable(4, "G1", COMPUTED, 1)],
        [Addend(3, 2.0, (1, 2)), Addend(4, 1.0, (1,)), Addend(4, 1.0, (2,))],
        [Element("H", 0, 0, None, 3), Element("G", 0, None, None, 4)])
    big = {((1, d), (2, 1)): 1.5 + d for d in range(1, 40)}  # costs far more than 40 × 2 (2·x·y)
    a = AnalyticExpressions(
        {10: AnalyticVariable(10, MAIN, "H[1,1]", 3), 11: AnalyticVariable(11, MAIN, "G[1]", 4),
         12: AnalyticVariable(12, ELEMENTARY, "x", 1),
         13: AnalyticVariable(13, ELEMENTARY, "y", 2)},
        {10: big, 11: {((12, 1),): 1.0, ((13, 1),): 1.0}})
    found = over_factor(trig_costs(g, a, {}))
    assert set(found) == {"H"}
    assert found["H"][1] == graph_cost(g, [3]).total == 2
    assert found["H"][0] > EARLY_STOP_FACTOR * found["H"][1]
    rest = without(a, g, set(found))
    assert 10 not in rest.variables and 10 not in rest.expressions
    assert rest.expressions[11] == a.expressions[11] and 10 in a.expressions


def test_second_round_over_p_is_skipped_when_the_first_cannot_pay_and_the_log_says_so(
        tmp_path, monkeypatch):
    """Model.reduce leaves P out of its second round when extraction found the first
    round's expanded quantities over SECOND_ROUND_SKIP_RATIO x their recursive form after
    trig (forced here by a ratio of 0 on the PUMA, whose ratio is about 1.4): one round
    only, the pass log says why, P keeps its formed (recursive) count and equals
    Pinocchio's rnea; with the real ratio the PUMA runs its second round."""
    import numpy as np
    import pinocchio as pin

    from robosym import Model
    from robosym.loaders import load_mechanism
    from robosym.passes import cost_gate
    from tests.pinref import model_from_mechanism

    def run(db: str) -> tuple[list, dict[str, int], dict[str, int], Model]:
        m = Model(str(tmp_path / db))
        m.form("examples/puma560.yaml")
        g0 = m.graph()
        formed = {q: graph_cost(g0, [e.code for e in g0.elements if e.quantity == q]).total
                  for q in ("P",)}
        res = m.reduce()
        g = m.graph()
        return res, formed, {"P": graph_cost(g, [e.code for e in g.elements
                                                  if e.quantity == "P"]).total}, m

    res, _, _, m = run("real.db")
    m.close()
    assert [r.method for r in res].count("graph_choice") == 2
    assert not any(cost_gate.SECOND_ROUND_SKIPPED in r.note for r in res)

    monkeypatch.setattr(cost_gate, "SECOND_ROUND_SKIP_RATIO", 0.0)
    res, formed, after, m = run("skip.db")
    assert [r.method for r in res].count("graph_choice") == 1
    note = res[-1].note
    assert cost_gate.SECOND_ROUND_SKIPPED in note and "x their recursive form (> 0)" in note
    assert after["P"] <= formed["P"]
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-1, 1, 6) for _ in range(3))
    ref = model_from_mechanism(load_mechanism("examples/puma560.yaml"))
    tau = pin.rnea(ref, ref.createData(), q, qd, qdd)
    assert np.allclose(m.evaluate(q, qd, qdd, quantities=["P"])["P"], tau, atol=1e-9)
    m.close()


def test_the_whole_second_round_is_skipped_after_a_first_round_that_cannot_pay(
        tmp_path, monkeypatch):
    """With the Coriolis matrix and the forward dynamics formed, a first round over
    SECOND_ROUND_SKIP_RATIO (forced: 0) leaves every second-round quantity (P, Cm, FD) out:
    one round, each named in the run's skipped list, and Cm, FD equal Pinocchio's
    computeCoriolisMatrix and aba."""
    import numpy as np
    import pinocchio as pin

    from robosym import Model
    from robosym.loaders import load_mechanism
    from robosym.passes import cost_gate
    from tests.pinref import model_from_mechanism

    monkeypatch.setattr(cost_gate, "SECOND_ROUND_SKIP_RATIO", 0.0)
    m = Model(str(tmp_path / "m.db"))
    m.form("examples/puma560.yaml", coriolis_matrix=True, forward_dynamics=True)
    res = m.reduce()
    assert [r.method for r in res].count("graph_choice") == 1
    skipped = {q for r in res for q, why in r.skipped if why.startswith("second round")}
    assert skipped == {"P", "Cm", "FD"}
    rng = np.random.default_rng(5)
    q, qd, tau = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), rng.normal(0, 5, 6)
    ref = model_from_mechanism(load_mechanism("examples/puma560.yaml"))
    data = ref.createData()
    out = m.evaluate(q, qd, tau=tau, quantities=["Cm", "FD"])
    cm = pin.computeCoriolisMatrix(ref, data, q, qd)
    assert np.allclose(out["Cm"], cm, rtol=1e-9, atol=1e-9 * np.abs(cm).max())
    fd = pin.aba(ref, data, q, qd, tau)
    assert np.allclose(out["FD"], fd, rtol=1e-9, atol=1e-9 * np.abs(fd).max())
    m.close()


def test_stall_watch_drops_a_quantity_over_its_factor_that_no_next_step_can_help() -> None:
    """StallWatch: a quantity over its stop factor whose best next sum-angle step offers less
    than STALL_GAIN of its cost is named (its sole main codes) and recorded; offered more,
    or under its factor, it goes on."""
    from robosym.core.analytic import ELEMENTARY, MAIN, AnalyticExpressions, AnalyticVariable
    from robosym.passes.cost_gate import STALL_GAIN, StallWatch, stop_factor

    g = CalculatingGraph(
        [Variable(1, "x", PARAMETER), Variable(2, "y", PARAMETER),
         Variable(3, "H11", COMPUTED, 1), Variable(4, "G1", COMPUTED, 1)],
        [Addend(3, 2.0, (1, 2)), Addend(4, 1.0, (1,)), Addend(4, 1.0, (2,))],
        [Element("H", 0, 0, None, 3), Element("G", 0, None, None, 4)])
    a = AnalyticExpressions(
        {10: AnalyticVariable(10, MAIN, "H[1,1]", 3), 11: AnalyticVariable(11, MAIN, "G[1]", 4),
         12: AnalyticVariable(12, ELEMENTARY, "x", 1),
         13: AnalyticVariable(13, ELEMENTARY, "y", 2)},
        {10: {((12, 1),): 1.0}, 11: {((12, 1),): 1.0}})
    rec_h = graph_cost(g, [3]).total
    big = int(stop_factor("H") * rec_h) + 40
    watch = StallWatch(g, a, {})
    offered = int(STALL_GAIN * big) + 1
    assert watch({10: big, 11: 1}, {10: offered}) == []
    assert watch({10: big, 11: 1}, {10: offered - 2}) == [10]
    assert watch.stalled == {"H": (big, rec_h, offered - 2)}
    assert watch({10: big, 11: 1}, {}) == []  # recorded once
    small = StallWatch(g, a, {})
    assert small({10: int(stop_factor("H") * rec_h), 11: 1}, {}) == []


@pytest.mark.skipif(not (ROBOTS / "kinova_description/robots/kinova.urdf").exists(),
                    reason="example-robot-data not installed")
def test_kinova_stalls_in_the_sum_angle_rounds_and_still_equals_pinocchio(tmp_path) -> None:
    """On the Kinova arm H's development is over its budget before expansion (30 x its
    recursive form, factor 25: exp_form does not expand it and says so); C and G are over
    their stop factors after Pythagoras and no sum angle offers them 14 %: trig drops them
    in its first round and says so; the reduced model still equals Pinocchio (crba, rnea)
    and costs what it was formed with."""
    import numpy as np
    import pinocchio as pin

    from robosym import Model
    from robosym.loaders import load_mechanism
    from tests.pinref import urdf_friction
    from tests.test_corpus import reference

    path = str(ROBOTS / "kinova_description/robots/kinova.urdf")
    with Model(str(tmp_path / "k.db")) as m:
        m.form(path)
        formed = graph_cost(m.graph()).total
        res = m.reduce()
        note = next(r.note for r in res if r.method == "trigonometric_ident")
        for q in ("C", "G"):
            assert f"{q} (" in note.split("cannot pay: ")[1], note
        assert note.count("the next sum angle saves at most") == 2, note
        exp = next(r for r in res if r.method == "exp_form")
        assert [q for q, _ in exp.skipped] == ["H"], exp.note
        assert "not expanded, cannot pay: H (" in exp.note and "> 25 x" in exp.note
        assert graph_cost(m.graph()).total <= formed
        model = pin.buildModelFromUrdf(path)
        mech = load_mechanism(path)
        rng = np.random.default_rng(4)
        q, qd, qdd = (rng.uniform(-1, 1, mech.n_coordinates) for _ in range(3))
        out = m.evaluate(q, qd, qdd, quantities=["H", "G", "P"])
    ref = reference(model, q, qd, qdd)
    want = {"H": ref["H"], "G": ref["G"], "P": ref["P"] + urdf_friction(path, mech, qd)}
    for key, value in want.items():
        assert np.allclose(np.asarray(out[key]).reshape(value.shape), value, atol=1e-9), key
