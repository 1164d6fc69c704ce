"""graph_choice: element names, root selection, dependencies."""

from __future__ import annotations

import random

import pytest
from graph_eval_helper import random_graph
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.graph import CalculatingGraph, Element
from robosym.errors import InputError
from robosym.formation.newton_euler import form_graph
from robosym.passes.graph_choice import dependencies, parse_element, select_roots
from robosym.samples import random_mechanism


def small_model() -> CalculatingGraph:
    g = CalculatingGraph()
    g.elements = [Element("H", 0, 1, 0, 10), Element("H", 1, 1, 0, 11),
                  Element("C", 0, 1, 2, 12), Element("G", 1, 0, 0, 13),
                  Element("B", 0, 1, 0, 14), Element("P", 2, 0, 0, 15)]
    return g


@pytest.mark.parametrize("name, key", [
    ("H[1,2]", ("H", 0, 1, 0)), ("H[2,1]", ("H", 0, 1, 0)), ("H[2][1]", ("H", 0, 1, 0)),
    (" H [ 3 , 3 ] ", ("H", 2, 2, 0)),
    ("C[1][2][3]", ("C", 0, 1, 2)), ("C[1][3][2]", ("C", 0, 1, 2)), ("C[1,3,2]", ("C", 0, 1, 2)),
    ("G[2]", ("G", 1, 0, 0)), ("hG[2]", ("G", 1, 0, 0)),
    ("B[1,2]", ("B", 0, 1, 0)), ("B[3,7]", ("B", 2, 6, 0)), ("P[3]", ("P", 2, 0, 0)),
])
def test_parse_element(name: str, key: tuple) -> None:
    assert parse_element(name, 3) == key


@pytest.mark.parametrize("name", [
    "H[1]", "H[1,2,3]", "H[0,1]", "H[1,4]", "C[1][2]", "G[x]", "G[-1]", "X[1]", "H1,2",
    "G[]", "P[1", "", "G[1.5]", "B[4,1]", "B[1,0]",
])
def test_bad_names(name: str) -> None:
    with pytest.raises(InputError):
        parse_element(name, 3)


def test_select_roots() -> None:
    g = small_model()
    assert select_roots(g, None, None, 3) == {10, 11, 12, 13, 14, 15}
    assert select_roots(g, {"H"}, None, 3) == {10, 11}
    assert select_roots(g, {"G"}, ["H[2,1]", "C[1][3][2]"], 3) == {13, 10, 12}
    assert select_roots(g, None, ["H[1,1]"], 3) == set()  # identically zero: absent
    assert select_roots(g, set(), [], 3) == set()
    with pytest.raises(InputError):
        select_roots(g, {"Q"}, None, 3)
    with pytest.raises(InputError):
        select_roots(g, None, ["H[9,9]"], 3)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_dependencies_is_closed(seed: int) -> None:
    rng = random.Random(seed)
    g = random_graph(rng)
    roots = {rng.choice(g.elements).code}
    deps = dependencies(g, roots)
    assert roots <= deps
    uses: dict[int, set[int]] = {}
    for a in g.addends:
        uses.setdefault(a.code, set()).update(a.factors)
    for c in deps:
        assert uses.get(c, set()) <= deps
    # minimal: every member is reached from a root by a path of factors
    reached, frontier = set(roots), list(roots)
    while frontier:
        for f in uses.get(frontier.pop(), ()):
            if f not in reached:
                reached.add(f)
                frontier.append(f)
    assert reached == deps


def test_form_graph_selection() -> None:
    n = 3
    g = form_graph(random_mechanism(4, n, tree=False))
    h = select_roots(g, {"H"}, None, n)
    assert h == {e.code for e in g.elements if e.quantity == "H"}
    assert dependencies(g, h) <= {v.code for v in g.variables}


def test_choosing_a_quantity_the_model_lacks_is_refused_in_one_line(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """choose --quantity V (never stored) or Cm (not formed) says so instead of marking
    nothing; the stored model is left as it was."""
    from click.testing import CliRunner

    from robosym.interface.cli import cli
    from tests.conftest import EXAMPLES

    db = str(tmp_path / "m.db")
    r = CliRunner()
    assert r.invoke(cli, ["form", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-q"]).exit_code == 0
    assert r.invoke(cli, ["redundant", "--db", db, "-q"]).exit_code == 0
    for q, words in (("V", "not stored"), ("H,Cm", "--coriolis-matrix")):
        res = r.invoke(cli, ["choose", "--db", db, "--quantity", q])
        assert res.exit_code == 2, res.output
        line = res.output.strip()
        assert "\n" not in line and "has no" in line and words in line, line
    res = r.invoke(cli, ["status", "--db", db, "--json"])
    assert '"Reduced graph"' in res.output
