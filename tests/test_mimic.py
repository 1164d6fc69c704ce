"""Mimic joints (robosym.formation.mimic): the coupled model equals Pinocchio's
``buildModelFromUrdf(path, mimic=True)`` (H, C, G, P at random states), ``--mimic
independent`` equals Pinocchio without mimic, chains are resolved, bad couplings are refused,
and the printed Python and C (which compute the mimic inputs sin(k·q)) equal evaluate_graph.

Pinocchio 4.1's crba on a model with mimic joints leaves stale entries in a reused Data, so
every reference H below is computed on a fresh Data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym.app.model import Model
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.evaluation.states import State
from robosym.formation.mimic import independent, jacobian
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, print_graph
from tests.conftest import ROBOTS
from tests.pinref import urdf_friction
from tests.test_printing import GCC, compile_c, run_c, run_python

TOL = 1e-9
PANDA = ROBOTS / "panda_description" / "urdf" / "panda.urdf"

_LINK = ('<link name="{n}"><inertial><origin xyz="{c}"/><mass value="{m}"/>'
         '<inertia ixx="{i[0]}" iyy="{i[1]}" izz="{i[2]}" ixy="{i[3]}" ixz="{i[4]}" '
         'iyz="{i[5]}"/></inertial></link>')
_JOINT = ('<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
          '<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{ax}"/>'
          '<limit lower="-3" upper="3" effort="1" velocity="1"/>{extra}</joint>')


def urdf(mimic2: str = '<mimic joint="j1" multiplier="-1.7" offset="0.3"/>',
         mimic4: str = '<mimic joint="j3" multiplier="0.6" offset="-0.05"/>',
         extra: str = "") -> str:
    """Five links: j1 revolute, j2 revolute mimic of j1 (k = -1.7, o = 0.3), j3 prismatic,
    j4 prismatic mimic of j3 (k = 0.6, o = -0.05) on another branch, j5 revolute."""
    links = [
        ("a", "0.1 0 0.05", 1.2, (0.03, 0.02, 0.03, 0.001, 0, 0.002)),
        ("b", "0.2 0.01 0", 0.8, (0.02, 0.015, 0.015, 0, 0.001, 0)),
        ("c", "0 0.1 0.02", 0.5, (0.005, 0.004, 0.006, 0, 0, 0.0005)),
        ("d", "0.03 0 0.1", 0.3, (0.002, 0.003, 0.002, 0, 0, 0)),
        ("e", "0.05 0.02 0", 0.4, (0.003, 0.002, 0.004, 0.0002, 0, 0)),
    ]
    joints = [
        ("j1", "revolute", "base", "a", "0 0 0.1", "0 0 0", "0 0 1", ""),
        ("j2", "revolute", "a", "b", "0.3 0 0.1", "0.1 0.2 0", "0 1 0", mimic2),
        ("j3", "prismatic", "b", "c", "0.2 0 0", "0 0 0.3", "1 0 0", ""),
        ("j4", "prismatic", "a", "d", "0 0.1 0", "0 0 0", "0 0.6 0.8", mimic4),
        ("j5", "revolute", "c", "e", "0.1 0 0", "0.2 0 0", "1 0 0", ""),
    ]
    body = "".join(_LINK.format(n=n, c=c, m=m, i=i) for n, c, m, i in links)
    body += "".join(_JOINT.format(n=n, t=t, p=p, c=c, xyz=x, rpy=r, ax=a, extra=e)
                    for n, t, p, c, x, r, a, e in joints)
    return f'<robot name="mim"><link name="base"/>{body}{extra}</robot>'


def write(tmp: Path, text: str, name: str = "m.urdf") -> str:
    p = tmp / name
    p.write_text(text)
    return str(p)


def pin_reference(model: pin.Model, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
                  ) -> dict[str, np.ndarray]:
    """H (crba on a fresh Data), G, P (rnea) and C by polarisation of the velocity term
    c(x) = rnea(q, x, 0) − G: Cᵢⱼⱼ = c(eⱼ)ᵢ, Cᵢⱼₖ = (c(eⱼ + eₖ) − c(eⱼ) − c(eₖ))ᵢ / 2."""
    n = model.nv
    data = model.createData()
    H = pin.crba(model, model.createData(), q)
    H = np.triu(H) + np.triu(H, 1).T
    z = np.zeros(n)
    G = pin.rnea(model, data, q, z, z).copy()
    P = pin.rnea(model, data, q, qd, qdd).copy()

    def c(x: np.ndarray) -> np.ndarray:
        return pin.rnea(model, data, q, x, z) - G

    E = np.eye(n)
    C = np.zeros((n, n, n))
    for j in range(n):
        C[:, j, j] = c(E[j])
        for k in range(j + 1, n):
            C[:, j, k] = C[:, k, j] = (c(E[j] + E[k]) - c(E[j]) - c(E[k])) / 2
    return {"H": H, "C": C, "G": G, "P": P}


def compare(path: str, mimic: str, states: int = 3, seed: int = 0) -> None:
    mech = load_mechanism(path)
    graph = form_graph(mech, mimic=mimic)
    model = pin.buildModelFromUrdf(path, mimic=(mimic == "coupled"))
    n = model.nv
    assert n == (mech.n_coordinates if mimic == "coupled" else mech.n)
    rng = np.random.default_rng(seed)
    for _ in range(states):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, n) for _ in range(3))
        ours = evaluate_graph(graph, n, 0, q, qd, qdd)
        ref = pin_reference(model, q, qd, qdd)
        # joint friction (URDF <dynamics>) is in P (robosym.formation.friction), not in Pinocchio's rnea
        if mimic == "coupled":
            ref["P"] = ref["P"] + urdf_friction(path, mech, qd)
        else:
            ref["P"] = ref["P"] + model.damping * qd + model.friction * np.sign(qd)
        for key in "HCGP":
            err = np.abs(ours[key][0] - ref[key]).max()
            assert err < TOL * max(1.0, np.abs(ref[key]).max()), (key, err)


def compare_by_jacobian(path: str) -> None:
    """The coupled model against Pinocchio's model without mimic at q_f = J q + c:
    H' = Jᵀ H J, C' = C contracted with J thrice, G' = Jᵀ G, P' = Jᵀ P."""
    mech = load_mechanism(path)
    graph = form_graph(mech)
    model = pin.buildModelFromUrdf(path)
    Jm = np.zeros((mech.n, mech.n_coordinates))
    for i, row in enumerate(jacobian(mech)):
        for a, k in row:
            Jm[i, a] = k
    offsets = np.zeros(mech.n)
    for m in mech.mimics:
        offsets[m.joint] = m.offset
    # pin's joint order equals robosym's body order
    assert list(model.names[1:]) == mech.joint_names
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, mech.n_coordinates) for _ in range(3))
        ours = evaluate_graph(graph, mech.n_coordinates, 0, q, qd, qdd)
        ref = pin_reference(model, Jm @ q + offsets, Jm @ qd, Jm @ qdd)
        np.testing.assert_allclose(ours["H"][0], Jm.T @ ref["H"] @ Jm, atol=TOL)
        np.testing.assert_allclose(ours["G"][0], Jm.T @ ref["G"], atol=TOL)
        np.testing.assert_allclose(ours["P"][0], Jm.T @ ref["P"], atol=TOL)
        C = np.einsum("ia,jb,kc,ijk->abc", Jm, Jm, Jm, ref["C"])
        np.testing.assert_allclose(ours["C"][0], C, atol=TOL)


# -- against Pinocchio ---------------------------------------------------------------------


def test_loader_reads_the_couplings(tmp_path: Path) -> None:
    mech = load_mechanism(write(tmp_path, urdf()))
    assert [(m.joint, m.source, m.multiplier, m.offset) for m in mech.mimics] == [
        (1, 0, -1.7, 0.3), (4, 2, 0.6, -0.05)]  # body order: j1 j2 j3 j5 j4
    assert mech.coordinate_names == ["j1", "j3", "j5"]
    J = jacobian(mech)
    assert J[1] == [(0, -1.7)] and J[4] == [(1, 0.6)] and J[3] == [(2, 1.0)]


def test_coupled_matches_pinocchio_mimic(tmp_path: Path) -> None:
    """Revolute mimic (k = -1.7, o = 0.3) and prismatic mimic (k = 0.6, o = -0.05):
    H, C, G, P equal pin.buildModelFromUrdf(path, mimic=True) (nv = 3)."""
    compare(write(tmp_path, urdf()), "coupled")


def test_independent_matches_pinocchio_without_mimic(tmp_path: Path) -> None:
    compare(write(tmp_path, urdf()), "independent")


def test_unit_multiplier_reuses_the_source_inputs(tmp_path: Path) -> None:
    """k = 1, o = 0 (a gripper's fingers): no mimic input at all, S, C of the source."""
    path = write(tmp_path, urdf(mimic2='<mimic joint="j1"/>'))
    graph = form_graph(load_mechanism(path))
    kinds = {v.input_kind for v in graph.variables if v.type == 2}
    assert "msin" not in kinds
    compare(path, "coupled")


def test_revolute_mimic_of_a_later_prismatic_joint(tmp_path: Path) -> None:
    """j2 (revolute) follows j3 (prismatic, below it) with k = 2.5, o = 0: the input
    sin(2.5·q) of a prismatic q.  Pinocchio refuses a mimic whose source comes later, so
    the reference is Jᵀ H J (see :func:`compare_by_jacobian`)."""
    path = write(tmp_path, urdf(mimic2='<mimic joint="j3" multiplier="2.5"/>'))
    mech = load_mechanism(path)
    assert (mech.mimics[0].source, mech.mimics[0].offset) == (2, 0.0)
    compare_by_jacobian(path)


@pytest.mark.skipif(not PANDA.is_file(), reason="example-robot-data not installed")
def test_panda_fingers_match_pinocchio_mimic() -> None:
    compare(str(PANDA), "coupled", states=2)
    compare(str(PANDA), "independent", states=1)


def test_chain_of_mimics_is_resolved(tmp_path: Path) -> None:
    """j4 mimics j2, which mimics j1: q4 = 0.6(-1.7 q1 + 0.3) - 0.05.  Pinocchio 4.1
    refuses such a chain, so the reference is Jᵀ H J, Jᵀ G, Jᵀ P of its model without mimic."""
    path = write(tmp_path, urdf(mimic4='<mimic joint="j2" multiplier="0.6" offset="-0.05"/>'))
    mech = load_mechanism(path)
    m4 = mech.mimics[1]
    assert (m4.source, m4.multiplier) == (0, pytest.approx(-1.02))
    assert m4.offset == pytest.approx(0.6 * 0.3 - 0.05)
    compare_by_jacobian(path)


# -- refusals and notes --------------------------------------------------------------------


def test_mimic_on_a_fixed_joint_is_ignored_with_a_warning(tmp_path: Path) -> None:
    extra = ('<link name="f"/><joint name="jf" type="fixed"><parent link="e"/>'
             '<child link="f"/><mimic joint="j1"/></joint>')
    mech = load_mechanism(write(tmp_path, urdf(extra=extra)))
    assert any("'jf'" in w and "fixed joint is ignored" in w for w in mech.warnings)
    assert len(mech.mimics) == 2


@pytest.mark.parametrize(("mimic2", "message"), [
    ('<mimic joint="nope"/>', "mimic of unknown joint 'nope'"),
    ('<mimic joint="j1" multiplier="0"/>', "mimic multiplier 0 makes the joint fixed"),
    ('<mimic/>', "missing attribute 'joint'"),
    ('<mimic joint="j4"/>', "form a cycle"),
])
def test_bad_couplings_are_refused(tmp_path: Path, mimic2: str, message: str) -> None:
    text = urdf(mimic2=mimic2, mimic4='<mimic joint="j2"/>' if "j4" in mimic2 else
                '<mimic joint="j3" multiplier="0.6" offset="-0.05"/>')
    with pytest.raises(InputError, match=message):
        load_mechanism(write(tmp_path, text))


def test_mimic_of_a_fixed_joint_is_refused(tmp_path: Path) -> None:
    extra = '<link name="f"/><joint name="jf" type="fixed"><parent link="e"/><child link="f"/></joint>'
    with pytest.raises(InputError, match="mimic of the fixed joint 'jf'"):
        load_mechanism(write(tmp_path, urdf(mimic2='<mimic joint="jf"/>', extra=extra)))


# -- printed code, the database and the command line ---------------------------------------


def _state(n: int, count: int = 4, seed: int = 5) -> State:
    rng = np.random.default_rng(seed)
    return State(rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
                 rng.normal(size=(count, n)))


def test_printed_python_and_c_compute_the_mimic_inputs(tmp_path: Path) -> None:
    mech = load_mechanism(write(tmp_path, urdf()))
    graph = form_graph(mech)
    n = mech.n_coordinates
    header = PrintHeader.from_mechanism(mech)
    assert header.n == n
    st = _state(n)
    ref = evaluate_graph(graph, n, 0, st.q, st.qd, st.qdd)
    code = print_graph(graph, header, "python")
    assert "np.sin((-1.7)*q[..., 0])" in code
    py = run_python(code, st)
    for key in "HCGP":
        np.testing.assert_allclose(py[key], ref[key], atol=1e-12)
    if GCC is None:
        pytest.skip("gcc not on PATH (.ci/run installs it): the printed C is not compiled")
    ccode = print_graph(graph, header, "c")
    assert "sin((-1.7)*q[0])" in ccode
    cres = run_c(ccode, compile_c(ccode, tmp_path, "mimic"), n, 0, st)
    for key in "HCGP":
        np.testing.assert_allclose(cres[key], ref[key], atol=1e-12)


def test_stored_model_num_values_and_cli(tmp_path: Path) -> None:
    """The stored model has the independent coordinates; eval of one state (num_values, the
    mimic inputs kept in memory: their stored value is the multiplier) and of a batch agree
    with evaluate_graph, twice in a row; --mimic independent forms the 5-coordinate model."""
    path = write(tmp_path, urdf())
    db = str(tmp_path / "m.db")
    mech = load_mechanism(path)
    graph = form_graph(mech)
    q, qd, qdd = [0.3, -0.4, 0.5], [0.1, 0.2, -0.3], [0.5, -0.6, 0.7]
    ref = evaluate_graph(graph, 3, 0, q, qd, qdd)
    with Model(db) as m:
        r = m.form(path)
        assert r.joints == ["j1", "j3", "j5"]
        assert m.info().n == 3
        for _ in range(2):
            one = m.evaluate(q, qd, qdd)
            many = m.evaluate([q], [qd], [qdd])
            for key in "HCGP":
                np.testing.assert_allclose(one[key], ref[key][0], atol=1e-12)
                np.testing.assert_allclose(many[key], ref[key], atol=1e-12)
    res = CliRunner().invoke(cli, ["form", path, "--db", db, "--replace", "--mimic",
                                   "independent", "-q"])
    assert res.exit_code == 0, res.output
    with Model(db) as m:
        assert m.info().n == 5
    ind = independent(mech)
    assert ind.n_coordinates == 5 and mech.n_coordinates == 3
