"""exp_form.expand: developed expressions equal the graph, budget keeps opaque variables."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from graph_eval_helper import (
    analytic_values,
    close,
    element_scales,
    graph_values,
    random_graph,
    random_point,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.analytic import ELEMENTARY, MAIN, AnalyticExpressions
from robosym.core.graph import COMPUTED, CONSTANT, Addend, CalculatingGraph, Element, Variable
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from robosym.passes.exp_form import expand
from robosym.passes.graph_choice import select_roots
from robosym.passes.redundant_operations import reduce_graph
from robosym.samples import random_mechanism


def check_shape(a: AnalyticExpressions, g: CalculatingGraph, roots: set[int]) -> None:
    by_code = g.by_code()
    mains = {c: v for c, v in a.variables.items() if v.kind == MAIN}
    assert sorted(v.graph_code for v in mains.values()) == sorted(roots)
    assert set(a.expressions) == set(mains)
    used = set()
    for expr in a.expressions.values():
        for mono, k in expr.items():
            assert k != 0.0
            assert list(mono) == sorted(mono) and len({c for c, _ in mono}) == len(mono)
            for c, d in mono:
                assert d >= 1
                v = a.variables[c]
                assert v.kind == ELEMENTARY
                assert by_code[v.graph_code].type != CONSTANT  # constants are folded
                used.add(c)
    assert used == {c for c, v in a.variables.items() if v.kind == ELEMENTARY}


def check_values(a: AnalyticExpressions, g: CalculatingGraph, rng: random.Random) -> None:
    for _ in range(3):
        point = random_point(g, rng)
        gv = graph_values(g, point)
        scale = element_scales(g, point)
        scale_of = {e.code: scale[(e.quantity, e.i, e.j, e.k)] for e in g.elements}
        av = analytic_values(a, gv)
        for c, x in av.items():
            root = a.variables[c].graph_code
            assert close(x, gv[root], scale_of.get(root, 0.0)), (c, x, gv[root])


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([3, 40, 100000]))
def test_random_graphs_expand_to_their_values(seed: int, budget: int) -> None:
    rng = random.Random(seed)
    g = random_graph(rng, n_computed=rng.randint(1, 10))
    if rng.random() < 0.5:
        g = reduce_graph(g)
    roots = {e.code for e in g.elements}
    a = expand(g, roots, budget=budget)
    check_shape(a, g, roots)
    for e in a.expressions.values():
        # a main expression is bounded by the budget, or is a degree-one definition
        assert len(e) <= max(budget, 20)
    check_values(a, g, rng)


def chain(depth: int) -> tuple[CalculatingGraph, int]:
    """x_{i+1} = (S1 + C1)·x_i + p, x_0 = S1·p: a development that grows with depth."""
    g = CalculatingGraph([Variable(1, "S1", 2, input_kind="sin", input_index=0),
                          Variable(2, "C1", 2, input_kind="cos", input_index=0),
                          Variable(3, "p", 1, value=1.0), Variable(4, "x0", COMPUTED, 1)])
    g.addends.append(Addend(4, 1.0, (1, 3)))
    code = 4
    for i in range(depth):
        code += 1
        g.variables.append(Variable(code, f"x{i + 1}", COMPUTED, i + 2))
        g.addends += [Addend(code, 1.0, (1, code - 1)), Addend(code, 1.0, (2, code - 1)),
                      Addend(code, 1.0, (3,))]
    g.elements.append(Element("G", 0, 0, 0, code))
    return g, code


def test_budget_keeps_opaque_variables() -> None:
    g, top = chain(12)
    full = expand(g, {top}, budget=100000)
    # S1^a C1^b p for a + b < 12, and S1·(S1 + C1)^12·p: 78 + 13 monomials
    assert len(full.expressions[1]) == 91
    small = expand(g, {top}, budget=50)
    opaque = [v for v in small.variables.values()
              if v.kind == ELEMENTARY and g.by_code()[v.graph_code].type == COMPUTED]
    assert opaque, "an over-budget variable stays an elementary variable"
    assert all(len(e) <= 50 for e in small.expressions.values())
    check_values(small, g, random.Random(1))
    check_values(full, g, random.Random(2))


def test_root_over_budget_gets_its_definition() -> None:
    g, top = chain(6)
    a = expand(g, {top}, budget=2)
    (expr,) = a.expressions.values()
    assert len(expr) == 3
    check_values(a, g, random.Random(3))


def test_exact_cancellation() -> None:
    # u = 0.1·a + a·b, x = u + 0.2·a, y = x − 0.3·a − a·b + 2·b·a  ->  y = 2·a·b exactly
    # (0.1 + 0.2 − 0.3 = 5.6e-17 in floats: that residue must not survive as a term).
    g = CalculatingGraph(
        [Variable(1, "a", 1, value=1.0), Variable(2, "b", 1, value=1.0),
         Variable(3, "u", COMPUTED, 1), Variable(4, "x", COMPUTED, 2),
         Variable(5, "y", COMPUTED, 3)],
        [Addend(3, 0.1, (1,)), Addend(3, 1.0, (1, 2)), Addend(4, 1.0, (3,)),
         Addend(4, 0.2, (1,)), Addend(5, 1.0, (4,)), Addend(5, -0.3, (1,)),
         Addend(5, -1.0, (1, 2)), Addend(5, 1.0, (2, 1)), Addend(5, 1.0, (2, 1))],
        [Element("G", 0, 0, 0, 5)])
    a = expand(g, {5})
    (expr,) = a.expressions.values()
    assert list(expr.values()) == [2.0] and len(expr) == 1


def test_planar_2r_inertia_is_the_textbook_one() -> None:
    """Spong, Hutchinson & Vidyasagar 7.4.1 (rods: I about the centre of mass):
    H11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 C2) + I1 + I2,
    H12 = m2 (lc2² + l1 lc2 C2) + I2,   H22 = m2 lc2² + I2."""
    g = reduce_graph(form_graph(load_mechanism("examples/planar_2r.yaml")))
    roots = select_roots(g, {"H"}, None, 2)
    a = expand(g, roots)
    by_name = {v.name: v for v in a.variables.values()}
    rng = random.Random(7)
    for _ in range(5):
        p = {k: rng.uniform(0.3, 2.0) for k in ("l1", "m1", "m2", "lc1", "lc2", "I1", "I2")}
        q1, q2 = rng.uniform(-3, 3), rng.uniform(-3, 3)
        vals = dict(p, S1=math.sin(q1), C1=math.cos(q1), S2=math.sin(q2), C2=math.cos(q2))
        gv = {v.graph_code: vals[v.name] for v in a.variables.values() if v.kind == ELEMENTARY}
        got = {a.variables[c].name: x for c, x in analytic_values(a, gv).items()}
        c2 = vals["C2"]
        h11 = (p["m1"] * p["lc1"] ** 2 + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2
               + 2 * p["l1"] * p["lc2"] * c2) + p["I1"] + p["I2"])
        h12 = p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2) + p["I2"]
        h22 = p["m2"] * p["lc2"] ** 2 + p["I2"]
        assert got["H[1,1]"] == pytest.approx(h11, rel=1e-12)
        assert got["H[1,2]"] == pytest.approx(h12, rel=1e-12)
        assert got["H[2,2]"] == pytest.approx(h22, rel=1e-12)
    # H22 and H12 are already in their textbook form, term by term
    h22 = a.expressions[next(c for c, v in a.variables.items() if v.name == "H[2,2]")]
    assert len(h22) == 2 and set(h22.values()) == {1.0}
    h12 = a.expressions[next(c for c, v in a.variables.items() if v.name == "H[1,2]")]
    assert len(h12) == 3
    assert "C2" in by_name and "S1" not in {a.variables[c].name for e in a.expressions.values()
                                             for m in e for c, _ in m}


@pytest.mark.parametrize("seed, n, tree", [(5, 4, False), (6, 5, True)])
def test_form_graph_models_expand_right(seed: int, n: int, tree: bool) -> None:
    g = reduce_graph(form_graph(random_mechanism(seed, n, tree=tree)))
    roots = select_roots(g, {"H", "G"}, None, n)
    a = expand(g, roots)
    check_shape(a, g, roots)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-3, 3, size=(1, n))
    ref = evaluate_graph(g, n, 0, q)
    gv = graph_values(g, {v.code: ({"sin": math.sin, "cos": math.cos, "q": float}[v.input_kind](
        q[0, v.input_index]) if v.input_kind in ("sin", "cos", "q") else 0.0)
        for v in g.variables if v.type == 2})
    by_root = {e.code: e for e in g.elements}
    for c, x in analytic_values(a, gv).items():
        e = by_root[a.variables[c].graph_code]
        want = ref["H"][0, e.i, e.j] if e.quantity == "H" else ref["G"][0, e.i]
        assert x == pytest.approx(want, rel=1e-9, abs=1e-9)
