"""P by the recursive Newton–Euler algorithm (p_form="recursive") against the formula form
(p_form="formula") and Pinocchio's RNEA; the recursive form must be much cheaper."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robosym import samples
from robosym.core.graph import reachable
from robosym.core.opcount import graph_cost
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from tests.pinref import model_from_mechanism
from tests.test_newton_euler import check_graph_form

TOL = 1e-9
FORMS = ("recursive", "formula")


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(1.0, np.linalg.norm(b)))


def _puma_yaml():
    loaders = pytest.importorskip("robosym.loaders")
    path = Path(__file__).resolve().parent.parent / "examples" / "puma560.yaml"
    if not path.exists():
        pytest.skip("examples/puma560.yaml not written yet")
    return loaders.load_mechanism(str(path))


MECHANISMS = {
    "puma560": samples.puma560,
    "puma560_yaml": _puma_yaml,
    "serial1_3": lambda: samples.random_mechanism(1, 3, tree=False, prismatic_fraction=0.5),
    "serial2_6": lambda: samples.random_mechanism(2, 6, tree=False, prismatic_fraction=0.5),
    "serial4_12": lambda: samples.random_mechanism(4, 12, tree=False),
    "tree5_4": lambda: samples.random_mechanism(5, 4, tree=True, prismatic_fraction=0.5),
    "tree7_12": lambda: samples.random_mechanism(7, 12, tree=True),
    "prismatic_only": lambda: samples.random_mechanism(8, 5, tree=False, prismatic_fraction=1.0),
    "planar_2r": samples.planar_2r_symbolic,
}


def p_roots(graph) -> list[int]:
    return [e.code for e in graph.elements if e.quantity == "P"]


@pytest.mark.parametrize("name", sorted(MECHANISMS))
@pytest.mark.parametrize("symbolic", [False, True])
def test_p_matches_rnea(name: str, symbolic: bool) -> None:
    mech = MECHANISMS[name]()
    model = model_from_mechanism(mech)
    data = model.createData()
    n = mech.n
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-np.pi, np.pi, (4, n)), rng.normal(size=(4, n)),
                  rng.normal(size=(4, n)))
    ref = np.array([pin.rnea(model, data, q[s], qd[s], qdd[s]) for s in range(len(q))])
    outs = {}
    for form in FORMS:
        graph = form_graph(mech, symbolic_inertia=symbolic, p_form=form)
        check_graph_form(graph)
        outs[form] = evaluate_graph(graph, n, 0, q, qd, qdd)
        for s in range(len(q)):
            assert rel_err(outs[form]["P"][s], ref[s]) <= TOL, (form, s)
    # H, C, G do not depend on the form of P.
    for k in ("H", "C", "G"):
        assert rel_err(outs["recursive"][k], outs["formula"][k]) <= 1e-12


def test_default_is_recursive_and_bad_form_rejected() -> None:
    mech = samples.puma560()
    a, b = form_graph(mech), form_graph(mech, p_form="recursive")
    assert graph_cost(a, p_roots(a)) == graph_cost(b, p_roots(b))
    with pytest.raises(InputError):
        form_graph(mech, p_form="closed")


def test_recursive_p_is_much_cheaper_for_puma560() -> None:
    mech = samples.puma560()
    rec = form_graph(mech, p_form="recursive")
    frm = form_graph(mech, p_form="formula")
    c_rec, c_frm = graph_cost(rec, p_roots(rec)), graph_cost(frm, p_roots(frm))
    print(f"PUMA 560 P: recursive {c_rec}, formula {c_frm}")
    assert c_rec.mul <= 607 and c_rec.add <= 411
    assert 2 * c_rec.mul < c_frm.mul and c_rec.add < c_frm.add
    # The rest of the model is the same in both forms.
    others = lambda g: graph_cost(g, [e.code for e in g.elements if e.quantity != "P"])  # noqa: E731
    assert others(rec) == others(frm)
    assert len(rec.elements) == len(frm.elements)


@pytest.mark.parametrize("factory", [samples.four_bar, samples.five_bar])
def test_closed_chain_p_with_sigma(factory) -> None:
    mech = factory()
    model = model_from_mechanism(mech)
    data = model.createData()
    n, k = mech.n, mech.n_constraints
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-np.pi, np.pi, (3, n)), rng.normal(size=(3, n)),
                  rng.normal(size=(3, n)))
    sigma = rng.normal(size=(3, k))
    outs = {}
    for form in FORMS:
        graph = form_graph(mech, p_form=form)
        check_graph_form(graph)
        outs[form] = out = evaluate_graph(graph, n, k, q, qd, qdd, sigma=sigma)
        for s in range(len(q)):
            ref = pin.rnea(model, data, q[s], qd[s], qdd[s]) + out["B"][s] @ sigma[s]
            assert rel_err(out["P"][s], ref) <= TOL, (form, s)
    for key in ("H", "C", "G", "B"):
        assert rel_err(outs["recursive"][key], outs["formula"][key]) <= 1e-12


def _spinning_leaves(mech):
    """``mech`` with every leaf made symmetric about its joint axis (centre of mass on the
    axis, inertia a·1 + (b − a)·a aᵀ): the leaves whose grouped inertia is ZZ alone."""
    from dataclasses import replace

    from robosym.core.mechanism import Lin, lin_vector

    parents = {b.parent for b in mech.bodies}
    bodies = list(mech.bodies)
    for i, body in enumerate(bodies):
        if i in parents:
            continue
        a = np.asarray(body.axis, dtype=float)
        inertia = 0.03 * np.eye(3) + 0.05 * np.outer(a, a)
        bodies[i] = replace(body, com=lin_vector([float(x) for x in 0.12 * a]),
                            inertia=tuple(tuple(Lin(float(x)) for x in row)
                                          for row in inertia))
    return replace(mech, bodies=bodies)


@pytest.mark.parametrize("seed,n,tree", [(12, 6, False), (14, 7, True), (17, 7, True)])
def test_spinning_leaf_matches_rnea_without_its_angle(seed: int, n: int, tree: bool) -> None:
    """A leaf spinning about its own axis (its grouped inertia ZZ alone) is formed in its
    parent's axes: P equals pin.rnea, and the leaf's sin and cos are not computed."""
    mech = _spinning_leaves(samples.random_mechanism(seed, n, tree=tree,
                                                     prismatic_fraction=0.3))
    model = model_from_mechanism(mech)
    data = model.createData()
    rng = np.random.default_rng(seed)
    q, qd, qdd = (rng.uniform(-np.pi, np.pi, (4, n)), rng.normal(size=(4, n)),
                  rng.normal(size=(4, n)))
    graph = form_graph(mech)
    check_graph_form(graph)
    out = evaluate_graph(graph, n, 0, q, qd, qdd)
    for s in range(len(q)):
        assert rel_err(out["P"][s], pin.rnea(model, data, q[s], qd[s], qdd[s])) <= TOL, s
    by_code = graph.by_code()
    p_names = {by_code[c].name for c in reachable(graph, p_roots(graph))}
    parents = {b.parent for b in mech.bodies}
    leaves = [i for i, b in enumerate(mech.bodies)
              if i not in parents and b.joint_kind == "revolute"]
    assert leaves
    for i in leaves:
        assert f"S{i + 1}" not in p_names and f"C{i + 1}" not in p_names, i
