"""redundant_operations.reduce_graph: values kept, redundancies gone, count not raised."""

from __future__ import annotations

import random

import numpy as np
import pytest
from graph_eval_helper import close, element_scales, element_values, random_graph, random_point
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.graph import COMPUTED, CONSTANT, Addend, CalculatingGraph, Element, Variable
from robosym.core.opcount import graph_cost
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from robosym.passes.redundant_operations import reduce_graph
from robosym.samples import random_mechanism


def check_no_redundancy(r: CalculatingGraph) -> None:
    by_code = r.by_code()
    defs: dict[int, list[Addend]] = {}
    for a in r.addends:
        defs.setdefault(a.code, []).append(a)
    element_codes = {e.code for e in r.elements}
    for code, adds in defs.items():
        assert by_code[code].type == COMPUTED
        keys = [tuple(sorted(a.factors)) for a in adds]
        assert len(keys) == len(set(keys)), "addends with equal factors are merged"
        for a in adds:
            assert a.value != 0.0
            for f in a.factors:
                assert by_code[f].type != CONSTANT, "constants are folded"
                if by_code[f].type == COMPUTED:
                    fa = defs[f]
                    # k·y (|k| != 1) may stay: folding it into several users would cost
                    # more multiplications than it saves.
                    shared_scaled = len(fa[0].factors) == 1 and abs(fa[0].value) != 1.0
                    assert shared_scaled or not (len(fa) == 1 and len(fa[0].factors) <= 1), \
                        "aliases and constants are substituted (k·y only when used once)"
        if code not in element_codes:
            a0 = adds[0]
            assert not (len(adds) == 1 and len(a0.factors) <= 1) or (
                len(a0.factors) == 1 and abs(a0.value) != 1.0)
    # every variable is needed, levels are right
    from robosym.core.graph import reachable
    assert reachable(r, element_codes) == set(by_code)
    for v in r.variables:
        if v.type != COMPUTED:
            assert v.level == 0
        else:
            expect = 1 + max((by_code[f].level for a in defs.get(v.code, []) for f in a.factors),
                             default=0)
            assert v.level == expect


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_values_kept_on_random_graphs(seed: int) -> None:
    rng = random.Random(seed)
    g = random_graph(rng, n_computed=rng.randint(1, 16))
    r = reduce_graph(g)
    check_no_redundancy(r)
    assert graph_cost(r).total <= graph_cost(g).total
    for _ in range(3):
        point = random_point(g, rng)
        before, scale = element_values(g, point), element_scales(g, point)
        after = element_values(r, point)
        for key, x in before.items():
            y = after.get(key, 0.0)  # a dropped element is identically zero
            assert close(x, y, scale[key]), (key, x, y)
        assert set(after) <= set(before)


def test_hand_built_aliases_constants_zeros() -> None:
    v = [Variable(1, "zero", CONSTANT, value=0.0), Variable(2, "one", CONSTANT, value=1.0),
         Variable(3, "m", 1, value=2.0), Variable(4, "S1", 2, input_kind="sin", input_index=0),
         Variable(5, "a", COMPUTED, 1), Variable(6, "b", COMPUTED, 2),
         Variable(7, "c", COMPUTED, 3), Variable(8, "z", COMPUTED, 1),
         Variable(9, "unused", COMPUTED, 1)]
    ad = [Addend(5, 1.0, (3, 2)), Addend(5, 3.0, (4, 1)),      # a = m + 0
          Addend(6, 1.0, (5,)), Addend(6, 0.0, (4,)),          # b = a (alias)
          Addend(7, 2.0, (6, 4)), Addend(7, 1.0, (4, 3)),      # c = 2·b·S1 + S1·m = 3·m·S1
          Addend(8, 1.0, (4, 4)), Addend(8, -1.0, (4, 4)),     # z = 0
          Addend(9, 1.0, (3, 4))]
    el = [Element("G", 0, 0, 0, 6), Element("G", 1, 0, 0, 7), Element("G", 2, 0, 0, 8)]
    r = reduce_graph(CalculatingGraph(v, ad, el))
    assert [(e.i, e.code) for e in r.elements] == [(0, 3), (1, 7)]  # G[1] -> m, G[3] gone
    assert [(a.code, a.value, a.factors) for a in r.addends] == [(7, 3.0, (3, 4))]
    assert {x.code for x in r.variables} == {3, 4, 7}
    assert r.by_code()[7].level == 1


def test_scaled_alias_of_top_keeps_one_addend() -> None:
    v = [Variable(1, "m", 1, value=2.0), Variable(2, "S1", 2, input_kind="sin", input_index=0),
         Variable(3, "x", COMPUTED, 1), Variable(4, "y", COMPUTED, 2),
         Variable(5, "k", COMPUTED, 1)]
    ad = [Addend(3, 1.0, (1, 2)), Addend(3, 1.0, (2,)), Addend(4, -2.0, (3,)),
          Addend(5, 4.0, ())]
    el = [Element("H", 0, 0, 0, 4), Element("H", 0, 1, 0, 3), Element("H", 1, 1, 0, 5)]
    r = reduce_graph(CalculatingGraph(v, ad, el))
    defs = {(a.code, a.factors): a.value for a in r.addends}
    assert defs[(4, (3,))] == -2.0 and defs[(5, ())] == 4.0
    assert [e.code for e in r.elements] == [4, 3, 5]


@pytest.mark.parametrize("seed, n, tree", [(1, 4, False), (2, 5, True), (3, 6, False)])
def test_form_graph_models_kept(seed: int, n: int, tree: bool) -> None:
    mech = random_mechanism(seed, n, tree=tree)
    g = form_graph(mech)
    r = reduce_graph(g)
    check_no_redundancy(r)
    assert graph_cost(r).total <= graph_cost(g).total
    rng = np.random.default_rng(seed)
    q, qd, qdd = (rng.uniform(-2, 2, size=(4, n)) for _ in range(3))
    a = evaluate_graph(g, n, 0, q, qd, qdd)
    b = evaluate_graph(r, n, 0, q, qd, qdd)
    for key in ("H", "C", "G", "P"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-9)


def test_common_constant_factor_travels_to_the_users() -> None:
    """x = 0.5·S1·C1 + 0.5·S1·S1 (2 mul for its coefficients), y = −x·C1 + 2·x·S1: x gives
    0.5 to its users, y's −1 becomes −0.5 (one mul more) and 2 becomes 1 (one less): two
    multiplications saved, the values kept."""
    v = [Variable(1, "S1", 2, input_kind="sin", input_index=0),
         Variable(2, "C1", 2, input_kind="cos", input_index=0),
         Variable(3, "x", COMPUTED, 1), Variable(4, "y", COMPUTED, 2)]
    ad = [Addend(3, 0.5, (1, 2)), Addend(3, 0.5, (1, 1)),
          Addend(4, -1.0, (3, 2)), Addend(4, 2.0, (3, 1))]
    g = CalculatingGraph(v, ad, [Element("G", 0, 0, 0, 4)])
    r = reduce_graph(g)
    defs = {(a.code, a.factors): a.value for a in r.addends}
    assert defs[(3, (1, 2))] == defs[(3, (1, 1))] == 1.0
    assert defs[(4, (2, 3))] == -0.5 and defs[(4, (1, 3))] == 1.0
    assert graph_cost(r).mul == graph_cost(g).mul - 2
    point = {1: 0.3, 2: 0.9}
    assert close(element_values(g, point)[("G", 0, 0, 0)],
                 element_values(r, point)[("G", 0, 0, 0)], 1.0)
