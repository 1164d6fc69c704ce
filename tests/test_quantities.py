"""Issue 13 (items 1, 4): the Coriolis matrix Cm and the links' poses T:<link> and Jacobians
J:<link>, formed, reduced, evaluated and printed; checked against Pinocchio."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym import samples
from robosym.core import quantities as Q
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.printing import PrintHeader, print_graph
from tests.pinref import model_from_mechanism

ROOT = Path(__file__).resolve().parent.parent
MECHS = {
    "planar_2r": samples.planar_2r_symbolic,
    "puma560": samples.puma560,
    "tree": lambda: samples.random_mechanism(6, 8, tree=True),
}


def _states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n))


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - b).max() / max(1.0, np.abs(b).max()))


# -- the table -----------------------------------------------------------------------------


def test_table_shapes_names_and_storage() -> None:
    assert Q.shape("H", 4, 2) == (4, 4) and Q.shape("B", 4, 2) == (4, 2)
    assert Q.shape("Cm", 3, 0) == (3, 3)
    assert Q.shape("T:link2", 5, 0) == (3, 4) and Q.shape("J:link2", 5, 0) == (6, 5)
    assert Q.mirrors("H", 0, 2, 0) == [(0, 2, 0), (2, 0, 0)]
    assert Q.mirrors("C", 1, 0, 2) == [(1, 0, 2), (1, 2, 0)]
    assert Q.mirrors("Cm", 1, 0, 0) == [(1, 0, 0)]
    assert Q.element_name("J:arm", 5, 1, 3) == "J:arm[6,2]"
    assert Q.element_name("C", 0, 1, 2) == "C[1][2][3]"
    assert Q.flat("J:arm", 5, 1, 3, 4, 0) == 5 * 4 + 1
    assert Q.expected_count("Cm", 3, 0) == 9 and Q.expected_count("J:a", 3, 0) == 18
    frames = {"arm": 3}
    assert Q.resolve("cm", frames) == "Cm" and Q.resolve("h", frames) == "H"
    assert Q.resolve("J:4", frames) == "J:arm" and Q.resolve("T:arm", frames) == "T:arm"
    with pytest.raises(InputError, match="no frame"):
        Q.resolve("T:hand", frames)
    assert [Q.order_key(q) for q in ("H", "C", "G", "B", "P", "Cm", "T:a", "J:a")] == sorted(
        Q.order_key(q) for q in ("H", "C", "G", "B", "P", "Cm", "T:a", "J:a"))


# -- Cm --------------------------------------------------------------------------------------


@pytest.mark.parametrize("which", sorted(MECHS))
def test_coriolis_matrix_matches_pinocchio(which: str) -> None:
    mech = MECHS[which]()
    n = mech.n
    graph = form_graph(mech, coriolis_matrix=True)
    model = model_from_mechanism(mech)
    data = model.createData()
    q, qd = _states(n, 3, 2)
    out = evaluate_graph(graph, n, 0, q, qd, params=mech.parameters)
    for s in range(len(q)):
        Cm = pin.computeCoriolisMatrix(model, data, q[s], qd[s]).copy()
        assert rel(out["Cm"][s], Cm) <= 1e-9
        # Cm q̇ = q̇ᵀCq̇ (the velocity torques) too
        assert rel(out["Cm"][s] @ qd[s], np.einsum("ijk,j,k->i", out["C"][s], qd[s], qd[s])
                   ) <= 1e-12


@pytest.mark.parametrize("which", sorted(MECHS))
def test_hdot_minus_2cm_is_skew(which: str) -> None:
    """Ḣ = dH/dt along q̇ by central differences of pin.crba; Ḣ − 2Cm = −(Ḣ − 2Cm)ᵀ."""
    mech = MECHS[which]()
    n = mech.n
    model = model_from_mechanism(mech)
    data = model.createData()
    graph = form_graph(mech, coriolis_matrix=True)
    q, qd = _states(n, 2, 3)
    out = evaluate_graph(graph, n, 0, q, qd, params=mech.parameters)
    h = 1e-6

    def M(x: np.ndarray) -> np.ndarray:
        A = pin.crba(model, data, x).copy()
        return np.triu(A) + np.triu(A, 1).T

    for s in range(len(q)):
        Hdot = (M(q[s] + h * qd[s]) - M(q[s] - h * qd[s])) / (2 * h)
        S = Hdot - 2 * out["Cm"][s]
        assert np.abs(S + S.T).max() <= 1e-6 * max(1.0, np.abs(Hdot).max())


# -- T and J ---------------------------------------------------------------------------------


@pytest.mark.parametrize("which", ["puma560", "tree"])
def test_poses_and_jacobians_match_pinocchio(which: str) -> None:
    mech = MECHS[which]()
    n = mech.n
    links = [b.name for b in mech.bodies]
    graph = form_graph(mech, frames=links)
    model = model_from_mechanism(mech)
    data = model.createData()
    q, qd = _states(n, 3, 4)
    out = evaluate_graph(graph, n, 0, q, qd)
    for s in range(len(q)):
        pin.forwardKinematics(model, data, q[s])
        pin.computeJointJacobians(model, data, q[s])
        for i, link in enumerate(links):
            M = data.oMi[i + 1]
            T = np.hstack([M.rotation, M.translation[:, None]])
            J = pin.getJointJacobian(model, data, i + 1, pin.LOCAL_WORLD_ALIGNED)
            assert rel(out[f"T:{link}"][s], T) <= 1e-12, link
            assert rel(out[f"J:{link}"][s], J) <= 1e-12, link


def test_frames_only_when_asked_and_by_number() -> None:
    mech = samples.puma560()
    plain = {e.quantity for e in form_graph(mech).elements}
    assert plain == {"H", "C", "G", "P"}  # Cm and the frames only when asked
    both = {e.quantity for e in form_graph(mech, frames=["3", "link5", "link5"]).elements}
    assert both == plain | {"T:link3", "J:link3", "T:link5", "J:link5"}
    with pytest.raises(InputError, match="unknown link 'hand'"):
        form_graph(mech, frames=["hand"])


GCC = shutil.which("gcc")


@pytest.mark.parametrize("which", ["puma560", "tree"])
def test_printed_python_and_c_of_t_and_j(which: str, tmp_path: Path) -> None:
    from tests.test_printing import compile_c

    mech = MECHS[which]()
    n = mech.n
    links = [mech.bodies[-1].name, mech.bodies[n // 2].name]
    graph = form_graph(mech, frames=links, coriolis_matrix=True)
    header = PrintHeader.from_mechanism(mech)
    chosen = [*(f"T:{x}" for x in links), *(f"J:{x}" for x in links), "Cm"]
    q, qd = _states(n, 3, 5)
    ref = evaluate_graph(graph, n, 0, q, qd)
    code = print_graph(graph, header, "python", chosen)
    ns: dict = {}
    exec(compile(code, "<printed>", "exec"), ns)
    got = ns[header.name](q, qd)
    assert sorted(got) == sorted(chosen)
    for key in chosen:
        assert rel(got[key], ref[key]) <= 1e-12, key
    if GCC is None:
        pytest.skip("gcc not on PATH (.ci/run installs it): the printed C is not compiled")
    import ctypes

    c = print_graph(graph, header, "c", chosen)
    lib = compile_c(c, tmp_path, "frames")
    fn = getattr(lib, header.name)
    fn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    order = sorted(chosen, key=Q.order_key)
    for s in range(len(q)):
        outs = [np.full(Q.shape(k, n, 0), np.nan) for k in order]
        ins = [np.ascontiguousarray(q[s]), np.ascontiguousarray(qd[s])]
        fn(ins[0].ctypes.data_as(ptr), ins[1].ctypes.data_as(ptr), None, None, None,
           *[a.ctypes.data_as(ptr) for a in outs])
        for k, a in zip(order, outs, strict=True):
            assert rel(a, ref[k][s]) <= 1e-12, k


def test_text_names_the_elements_one_based() -> None:
    mech = samples.puma560()
    graph = form_graph(mech, frames=["link3"], coriolis_matrix=True)
    text = print_graph(graph, PrintHeader.from_mechanism(mech), "text",
                       ["J:3[6,1]", "Cm[1,2]"])
    assert "J:link3[6,1] = 1.0" in text and "Cm[1,2] = " in text


# -- the pipeline: form --frame, run (reduced), eval --json, print -------------------------------


def test_run_with_a_frame_reduces_and_matches_pinocchio(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    r = CliRunner()
    res = r.invoke(cli, ["run", str(ROOT / "examples" / "puma560.yaml"), "--db", db,
                         "--frame", "link6", "--coriolis-matrix", "--lang", "python", "-o", str(tmp_path / "p.py"),
                         "--quiet"])
    assert res.exit_code == 0, res.output
    from robosym.loaders import load_mechanism

    mech = load_mechanism(str(ROOT / "examples" / "puma560.yaml"))
    link = mech.bodies[5].name
    model = model_from_mechanism(mech)
    data = model.createData()
    q, qd = _states(6, 1, 6)
    res = r.invoke(cli, ["eval", "--db", db, "--q", json.dumps(q[0].tolist()), "--qd",
                         json.dumps(qd[0].tolist()), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert {"Cm", f"T:{link}", f"J:{link}"} <= set(out)
    pin.forwardKinematics(model, data, q[0])
    pin.computeJointJacobians(model, data, q[0])
    M = data.oMi[6]
    assert rel(np.array(out[f"T:{link}"]), np.hstack([M.rotation, M.translation[:, None]])
               ) <= 1e-12
    assert rel(np.array(out[f"J:{link}"]),
               pin.getJointJacobian(model, data, 6, pin.LOCAL_WORLD_ALIGNED)) <= 1e-12
    assert rel(np.array(out["Cm"]), pin.computeCoriolisMatrix(model, data, q[0], qd[0])
               ) <= 1e-9
    res = r.invoke(cli, ["eval", "--db", db, "--q", json.dumps(q[0].tolist()), "--json"])
    assert "Cm" not in json.loads(res.output)  # Cm needs q̇
    for sel in (["--quantity", "Cm"], ["--quantity", f"J:{link}"], ["--quantity", "J:6"]):
        res = r.invoke(cli, ["print", "--db", db, "--lang", "python", *sel])
        assert res.exit_code == 0, res.output
    st = r.invoke(cli, ["status", "--db", db, "--json"])
    elements = json.loads(st.output)["elements"]
    assert elements["Cm"]["distinct"] == 36 and elements[f"J:{link}"]["distinct"] == 36


def test_eval_gives_cm_from_c_without_the_formed_cm(tmp_path: Path) -> None:
    from robosym.app.model import Model

    mech = samples.puma560()
    model = model_from_mechanism(mech)
    data = model.createData()
    q, qd = _states(6, 1, 8)
    with Model(str(tmp_path / "m.db")) as m:
        m.form(mech)
        out = m.evaluate(q[0], qd[0])
        assert "Cm" not in m.status().elements
    assert rel(out["Cm"], pin.computeCoriolisMatrix(model, data, q[0], qd[0])) <= 1e-9
