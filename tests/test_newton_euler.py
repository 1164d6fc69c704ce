"""Formation by Newton–Euler in closed form, checked against Pinocchio and physical identities."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pinocchio as pin
import pytest

from robosym import samples
from robosym.core.graph import COMPUTED, COORDINATE, PARAMETER, CalculatingGraph
from robosym.core.mechanism import Body, Lin, Mechanism, lin_vector
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from tests.pinref import model_from_mechanism

TOL = 1e-9


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(1.0, np.linalg.norm(b)))


def states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
            rng.normal(size=(count, n)))


MECHANISMS = {
    "puma560": samples.puma560,
    **{f"serial{s}_{n}": (lambda s=s, n=n: samples.random_mechanism(s, n, tree=False))
       for s, n in [(0, 1), (1, 3), (2, 6), (3, 7), (4, 12)]},
    **{f"tree{s}_{n}": (lambda s=s, n=n: samples.random_mechanism(s, n, tree=True))
       for s, n in [(5, 4), (6, 8), (7, 12)]},
    "prismatic_only": lambda: samples.random_mechanism(8, 5, tree=False, prismatic_fraction=1.0),
}


@pytest.fixture(scope="module", params=sorted(MECHANISMS))
def case(request: pytest.FixtureRequest) -> tuple:
    mech = MECHANISMS[request.param]()
    return mech, form_graph(mech), model_from_mechanism(mech)


def test_matches_pinocchio(case: tuple) -> None:
    mech, graph, model = case
    n = mech.n
    data = model.createData()
    q, qd, qdd = states(n, 4, 1)
    out = evaluate_graph(graph, n, 0, q, qd, qdd)
    for s in range(len(q)):
        M = pin.crba(model, data, q[s]).copy()
        H = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q[s]).copy()
        cor = pin.rnea(model, data, q[s], qd[s], np.zeros(n)) - g
        assert rel_err(out["H"][s], H) <= TOL
        assert rel_err(out["G"][s], g) <= TOL
        assert rel_err(np.einsum("ijk,j,k->i", out["C"][s], qd[s], qd[s]), cor) <= TOL
        assert rel_err(out["P"][s], pin.rnea(model, data, q[s], qd[s], qdd[s])) <= TOL


def test_coriolis_tensor_by_polarisation(case: tuple) -> None:
    mech, graph, model = case
    n = mech.n
    model0 = pin.Model(model)
    model0.gravity.linear = np.zeros(3)
    data0 = model0.createData()
    q = states(n, 2, 2)[0]
    out = evaluate_graph(graph, n, 0, q)
    E = np.eye(n)
    for s in range(len(q)):

        def c(u: np.ndarray, qs: np.ndarray = q[s]) -> np.ndarray:
            return pin.rnea(model0, data0, qs, u, np.zeros(n)).copy()

        ref = np.zeros((n, n, n))
        single = [c(E[j]) for j in range(n)]
        for j in range(n):
            for k in range(n):
                ref[:, j, k] = single[j] if j == k else (c(E[j] + E[k]) - single[j] - single[k]) / 2
        assert rel_err(out["C"][s], ref) <= TOL


def test_puma560_test_vectors() -> None:
    graph = form_graph(samples.puma560())
    qn = np.array([0, np.pi / 4, np.pi, 0, np.pi / 4, 0])
    out = evaluate_graph(graph, 6, 0, np.array([np.zeros(6), qn]))
    assert np.allclose(out["G"][0], [0, 37.4837, 0.248929, 0, 0, 0], atol=5e-5)
    assert np.allclose(out["G"][1], [0, 31.6399, 6.03514, 0, 0.0282528, 0], atol=5e-5)
    # docs/DESIGN.md's "H(qn)[1,1] = 2.87535" is 1-based: joint 1's diagonal entry.
    assert out["H"][1, 0, 0] == pytest.approx(2.87535, abs=5e-6)


def test_planar_2r_symbolic_against_textbook() -> None:
    mech = samples.planar_2r_symbolic()
    graph = form_graph(mech)
    names = {v.name for v in graph.variables if v.type == PARAMETER}
    assert names <= set(mech.parameters) and {"l1", "m2", "c2", "I2"} <= names
    rng = np.random.default_rng(3)
    g = 9.81
    for _ in range(5):
        p = {k: float(rng.uniform(0.2, 2.0)) for k in mech.parameters}
        q, qd, qdd = states(2, 1, int(rng.integers(1000)))
        out = evaluate_graph(graph, 2, 0, q, qd, qdd, params=p)
        l1, m1, m2, c1, c2, I1, I2 = (p[k] for k in ("l1", "m1", "m2", "c1", "c2", "I1", "I2"))
        q1, q2 = q[0]
        h = m2 * l1 * c2 * np.sin(q2)
        H = np.array([
            [I1 + I2 + m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * np.cos(q2)),
             I2 + m2 * (c2**2 + l1 * c2 * np.cos(q2))],
            [I2 + m2 * (c2**2 + l1 * c2 * np.cos(q2)), I2 + m2 * c2**2],
        ])
        C = np.zeros((2, 2, 2))
        C[0, 0, 1] = C[0, 1, 0] = C[0, 1, 1] = -h
        C[1, 0, 0] = h
        G = np.array([(m1 * c1 + m2 * l1) * g * np.cos(q1) + m2 * c2 * g * np.cos(q1 + q2),
                      m2 * c2 * g * np.cos(q1 + q2)])
        assert rel_err(out["H"][0], H) <= TOL
        assert rel_err(out["C"][0], C) <= TOL
        assert rel_err(out["G"][0], G) <= TOL
        P = H @ qdd[0] + np.einsum("ijk,j,k->i", C, qd[0], qd[0]) + G
        assert rel_err(out["P"][0], P) <= TOL


@pytest.mark.parametrize("tree", [False, True])
def test_identities(tree: bool) -> None:
    mech = samples.random_mechanism(11, 7, tree=tree)
    graph = form_graph(mech)
    n = mech.n
    q, qd, qdd = states(n, 5, 4)
    out = evaluate_graph(graph, n, 0, q, qd, qdd)
    at_rest = evaluate_graph(graph, n, 0, q, np.zeros_like(q), np.zeros_like(q))
    assert rel_err(at_rest["P"], out["G"]) <= TOL  # G(q) = P(q, 0, 0)
    h = 1e-6
    plus = evaluate_graph(graph, n, 0, q + h * qd)["H"]
    minus = evaluate_graph(graph, n, 0, q - h * qd)["H"]
    for s in range(len(q)):
        H = out["H"][s]
        assert np.allclose(H, H.T) and np.linalg.eigvalsh(H).min() > 0
        C = out["C"][s]
        Cq = np.einsum("ijk,k->ij", C, qd[s])
        dH = np.einsum("ijk,k->ij", C + C.transpose(1, 0, 2), qd[s])
        assert rel_err(dH, (plus[s] - minus[s]) / (2 * h)) <= 1e-7
        S = dH - 2 * Cq
        assert np.linalg.norm(S + S.T) <= TOL * max(1.0, np.linalg.norm(S))


@pytest.mark.parametrize("mech_factory", [samples.puma560,
                                          lambda: samples.random_mechanism(12, 6, tree=True)])
def test_symbolic_inertia(mech_factory: object) -> None:
    mech = mech_factory()  # type: ignore[operator]
    numeric = form_graph(mech)
    symbolic = form_graph(mech, symbolic_inertia=True)
    params = {v.name: v.value for v in symbolic.variables if v.type == PARAMETER}
    assert len(params) == 10 * mech.n and all(v is not None for v in params.values())
    assert all(name[:1] in "mMXYZ" for name in params)
    n = mech.n
    q, qd, qdd = states(n, 3, 5)
    a = evaluate_graph(numeric, n, 0, q, qd, qdd)
    b = evaluate_graph(symbolic, n, 0, q, qd, qdd)
    for k in ("H", "C", "G", "P"):
        assert rel_err(b[k], a[k]) <= TOL
    doubled = {k: 2 * v for k, v in params.items()}
    double = evaluate_graph(symbolic, n, 0, q, qd, qdd, params=doubled)
    for k in ("H", "C", "G", "P"):
        assert rel_err(double[k], 2 * a[k]) <= TOL


def check_graph_form(graph: CalculatingGraph) -> None:
    """The structural promises of formation: Eq. 2 rows, levels, no zeros, no aliases,
    hash-consing, element index conventions."""
    by = graph.by_code()
    assert len(by) == len(graph.variables)
    rows: dict[int, list] = defaultdict(list)
    for a in graph.addends:
        assert a.value != 0.0 and all(f in by for f in a.factors)
        assert list(a.factors) == sorted(a.factors)
        rows[a.code].append((a.factors, a.value))
    seen = set()
    for v in graph.variables:
        if v.type == COMPUTED:
            r = rows[v.code]
            assert r, v
            assert v.level == 1 + max((by[f].level for fs, _ in r for f in fs), default=0)
            assert not (len(r) == 1 and len(r[0][0]) == 1 and r[0][1] == 1.0), f"alias {v}"
            key = tuple(sorted(r))
            assert key not in seen, f"duplicate expression {v}"
            seen.add(key)
        else:
            assert v.level == 0 and v.code not in rows
    for e in graph.elements:
        assert e.code in by
        if e.quantity == "H":
            assert e.i <= e.j
        if e.quantity == "C":
            assert e.j <= e.k


def test_graph_form_and_inputs() -> None:
    mech = samples.random_mechanism(2, 6, tree=False, prismatic_fraction=0.5)
    graph = form_graph(mech)
    check_graph_form(graph)
    check_graph_form(form_graph(samples.puma560(), symbolic_inertia=True))
    inputs = {v.name: (v.input_kind, v.input_index)
              for v in graph.variables if v.type == COORDINATE}
    for i, b in enumerate(mech.bodies):
        if b.joint_kind == "revolute":
            assert inputs[f"S{i + 1}"] == ("sin", i) and inputs[f"C{i + 1}"] == ("cos", i)
        else:
            assert inputs[f"q{i + 1}"] == ("q", i)
        assert inputs[f"qd{i + 1}"] == ("qd", i) and inputs[f"qdd{i + 1}"] == ("qdd", i)
    counts = defaultdict(int)
    for e in graph.elements:
        counts[e.quantity] += 1
    assert counts["P"] == 6 and counts["G"] <= 6 and counts["H"] <= 21


def test_tree_has_no_cross_branch_elements() -> None:
    mech = samples.random_mechanism(6, 8, tree=True)
    graph = form_graph(mech)
    anc = [set(mech.ancestors(i)) for i in range(mech.n)]
    for e in graph.elements:
        if e.quantity == "H":
            assert e.i in anc[e.j] or e.j in anc[e.i]


def test_examples_puma560_yaml_matches_sample() -> None:
    """The example file (loaders, another module) describes the same robot as samples."""
    from pathlib import Path

    from robosym import loaders

    path = Path(__file__).resolve().parent.parent / "examples" / "puma560.yaml"
    q, qd, qdd = states(6, 3, 9)
    a = evaluate_graph(form_graph(loaders.load_mechanism(str(path))), 6, 0, q, qd, qdd)
    b = evaluate_graph(form_graph(samples.puma560()), 6, 0, q, qd, qdd)
    for k in ("H", "C", "G", "P"):
        assert rel_err(a[k], b[k]) <= TOL


def test_formula_p_form_matches_pinocchio(case: tuple) -> None:
    """P formed over H, C, G (p_form="formula") equals RNEA and the default recursive P."""
    mech, graph, model = case
    n = mech.n
    data = model.createData()
    formula = form_graph(mech, p_form="formula")
    q, qd, qdd = states(n, 3, 6)
    a = evaluate_graph(formula, n, 0, q, qd, qdd)
    b = evaluate_graph(graph, n, 0, q, qd, qdd)
    for s in range(len(q)):
        assert rel_err(a["P"][s], pin.rnea(model, data, q[s], qd[s], qdd[s])) <= TOL
    for k in ("H", "C", "G", "P"):
        assert rel_err(a[k], b[k]) <= TOL


@pytest.mark.parametrize("seed,tree", [(3, False), (4, True)])
def test_c_iii_is_structurally_zero(seed: int, tree: bool) -> None:
    """C[i][i][i] = ½ ∂H_ii/∂q_i vanishes identically (H_ii does not depend on q_i): no
    element is stored (the Pinocchio polarisation tests above check the whole tensor,
    these entries included, against Pinocchio)."""
    from robosym.samples import random_mechanism

    mech = random_mechanism(seed, 6, tree=tree)
    g = form_graph(mech)
    assert not [e for e in g.elements if e.quantity == "C" and e.i == e.j == e.k]
    q = np.random.default_rng(seed).uniform(-3, 3, (2, mech.n))
    C = evaluate_graph(g, mech.n, 0, q)["C"]
    assert all(C[s, i, i, i] == 0.0 for s in range(2) for i in range(mech.n))


def _planar_3r() -> Mechanism:
    """A numeric planar 3R arm whose links have centres of mass on their x axes and only
    Izz: most of the 30 inertial parameters have nominal value 0."""
    z = np.array([0.0, 0.0, 1.0])
    bodies = [
        Body(name=f"link{i + 1}", joint_name=f"j{i + 1}", joint_kind="revolute", parent=i - 1,
             origin_rotation=np.eye(3), origin_translation=lin_vector([x, 0.0, 0.0]), axis=z,
             mass=Lin.of(m), com=lin_vector([c, 0.0, 0.0]),
             inertia=(lin_vector([0.0, 0.0, 0.0]), lin_vector([0.0, 0.0, 0.0]),
                      lin_vector([0.0, 0.0, izz])))
        for i, (x, m, c, izz) in enumerate([(0.0, 3.0, 0.35, 0.2), (0.8, 2.0, 0.25, 0.1),
                                            (0.6, 1.0, 0.2, 0.05)])
    ]
    return Mechanism("planar_3r", bodies, gravity=np.array([0.0, -9.81, 0.0]))


@pytest.mark.parametrize("p_form", ["recursive", "formula"])
def test_symbolic_inertia_keeps_all_ten_parameters_per_link(p_form: str) -> None:
    """Issue 9 item 19: --symbolic-inertia makes every link's m, MX..MZ, XX..ZZ a type-1
    variable, also those whose nominal value is 0, so the model is linear in all 10·n."""
    mech = _planar_3r()
    graph = form_graph(mech, symbolic_inertia=True, p_form=p_form)
    params = {v.name: v.value for v in graph.variables if v.type == PARAMETER}
    expected = {f"{k}{i}" for i in (1, 2, 3)
                for k in ("M", "MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ")}
    assert set(params) == expected and len(params) == 30
    assert params["MY2"] == 0.0 and params["M2"] == 2.0 and params["MX2"] == pytest.approx(0.5)
    model = model_from_mechanism(mech)
    data = model.createData()
    q, qd, qdd = states(3, 4, 11)
    out = evaluate_graph(graph, 3, 0, q, qd, qdd)
    for s in range(len(q)):
        assert rel_err(out["P"][s], pin.rnea(model, data, q[s], qd[s], qdd[s])) <= TOL
    # Linear in every parameter: P(2θ) = 2 P(θ), also with the zeros made nonzero.
    shifted = {k: v + 0.1 for k, v in params.items()}
    one = evaluate_graph(graph, 3, 0, q, qd, qdd, params=shifted)
    two = evaluate_graph(graph, 3, 0, q, qd, qdd, params={k: 2 * v for k, v in shifted.items()})
    assert rel_err(two["P"], 2 * one["P"]) <= TOL
