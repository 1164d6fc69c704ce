"""extraction_of_monomes: pairs out, the new graph evaluates to the same values, levels."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.analytic import ELEMENTARY, AnalyticExpressions
from robosym.core.graph import COMPUTED, PARAMETER, Addend, CalculatingGraph, Element, Variable
from robosym.core.opcount import graph_cost
from robosym.passes.divide_prod import divide_products, expressions_cost
from robosym.passes.extraction_of_monomes import extract_monomials, extract_pairs, graph_levels
from tests.analytic_eval_helper import (
    eval_analytic,
    eval_graph,
    product_expressions,
    random_expressions,
    random_point,
)
from tests.analytic_eval_helper import model_from_names as _model


def _base_graph(a: AnalyticExpressions) -> CalculatingGraph:
    """A graph with the elementary variables as inputs and the top main variables as
    computed nodes (old definitions: anything; the pass replaces them)."""
    g = CalculatingGraph()
    for v in a.variables.values():
        if v.kind == ELEMENTARY:
            g.variables.append(Variable(v.graph_code, v.name, PARAMETER, 0, 1.0))
        elif v.graph_code is not None:
            g.variables.append(Variable(v.graph_code, v.name, COMPUTED, 1))
            g.addends.append(Addend(v.graph_code, 0.0, ()))
            g.elements.append(Element("H", len(g.elements), 0, 0, v.graph_code))
    return g


def _assemble(g: CalculatingGraph, new_vars, addends) -> CalculatingGraph:
    """What the caller does: replace the top nodes' addends, insert the new rows."""
    replaced = {ad.code for ad in addends}
    return CalculatingGraph(
        variables=list(g.variables) + list(new_vars),
        addends=[ad for ad in g.addends if ad.code not in replaced] + list(addends),
        elements=list(g.elements),
    )


def _check(a: AnalyticExpressions, b: AnalyticExpressions, seed: int) -> CalculatingGraph:
    g = _base_graph(a)
    new_vars, addends, to_graph = extract_monomials(b, g)
    h = _assemble(g, new_vars, addends)
    rng = random.Random(seed)
    for _ in range(2):
        p = random_point(rng, a)
        va = eval_analytic(a, p)
        vg = eval_graph(h, {a.variables[c].graph_code: x for c, x in p.items()})
        for c in a.expressions:
            gc = a.variables[c].graph_code
            assert to_graph[c] == gc
            assert abs(va[c] - vg[gc]) <= 1e-9 * max(1.0, abs(va[c]))
    # Levels: inputs 0, computed 1 + max over factors.
    by_code = h.by_code()
    levels = graph_levels(addends, {v.code: v.level for v in g.variables})
    for v in new_vars:
        assert v.level == levels[v.code]
    for ad in h.addends:
        if ad.code in levels:
            lv = levels[ad.code]
            for f in ad.factors:
                lf = levels.get(f, by_code[f].level)
                assert lf < lv
    for c, lv in levels.items():
        facs = [f for ad in h.addends if ad.code == c for f in ad.factors]
        assert lv == 1 + max((levels.get(f, by_code[f].level) for f in facs), default=0)
    codes = [v.code for v in h.variables]
    assert len(codes) == len(set(codes))
    assert min(v.code for v in new_vars) > max(v.code for v in g.variables) if new_vars else True
    # Extraction only removes multiplications.
    cost = graph_cost(h)
    an = expressions_cost(b)
    assert cost.mul <= an.mul and cost.add == an.add
    return h


def test_shared_pair():
    # x·y·z + x·y·w and 3·x·y·u: x·y is one node T1.
    a = _model(
        "xyzwu", {"Y1": {("x", "y", "z"): 1, ("x", "y", "w"): 1}, "Y2": {("x", "y", "u"): 3}}
    )
    g = _base_graph(a)
    new_vars, addends, _ = extract_monomials(a, g)
    (t,) = [v for v in new_vars if v.name.startswith("T")]
    (t_add,) = [ad for ad in addends if ad.code == t.code]
    assert sorted(t_add.factors) == [101, 102] and t_add.value == 1.0
    assert t.level == 1 and t.type == COMPUTED
    h = _check(a, a, 0)
    # 3 + 2 multiplications before (one per monomial: 2 each, +1 for the 3) -> 1 + 3 + 1.
    assert graph_cost(h).mul == 5


def test_square_and_powers():
    mons = [{1: 4}, {1: 2, 2: 1}, {1: 3}]
    out, nodes = extract_pairs(mons, 10)
    assert nodes[10] == (1, 1)
    assert out[0] == {10: 2} or out[0] == {11: 1}
    a = _model("xy", {"Y1": {("x",) * 4: 1, ("x", "x", "y"): 2}, "Y2": {("x",) * 3: 1}})
    _check(a, a, 1)


def test_products_of_division_become_nodes():
    a = _model("abcd", {"Y": {("a", "c"): 1, ("a", "d"): 1, ("b", "c"): 1, ("b", "d"): 1}})
    b = divide_products(a)
    g = _base_graph(a)
    new_vars, addends, _ = extract_monomials(b, g)
    names = sorted(v.name for v in new_vars)
    assert names == ["A1", "A2"]
    assert all(v.level == 1 for v in new_vars)
    h = _check(a, b, 2)
    top = a.variables[5].graph_code
    assert h.by_code()[top].level == 1  # still the old row; caller relevels
    assert graph_levels(addends, {})[top] == 2
    assert graph_cost(h).total == 3


def test_empty_expression_is_zero():
    a = _model("x", {"Y": {}})
    g = _base_graph(a)
    _, addends, _ = extract_monomials(a, g)
    assert addends == [Addend(1000, 0.0, ())]


def test_graph_levels_deep_chain():
    n = 3000
    addends = [Addend(i + 1, 1.0, (i,)) for i in range(1, n)]
    lv = graph_levels(addends, {1: 0})
    assert lv[n] == n - 1


@settings(max_examples=50, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    n_vars=st.integers(1, 6),
    n_main=st.integers(1, 6),
    n_terms=st.integers(1, 20),
    products=st.booleans(),
    divide=st.booleans(),
)
def test_property_graph_matches_expressions(seed, n_vars, n_main, n_terms, products, divide):
    rng = random.Random(seed)
    if products:
        a = product_expressions(rng, n_vars, n_main, 3)
    else:
        a = random_expressions(rng, n_vars, n_main, n_terms, max_deg=5)
    b = divide_products(a) if divide else a
    _check(a, b, seed)
