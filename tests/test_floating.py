"""Floating base (robosym.formation.floating): the model in Pinocchio's free-flyer convention.

References: ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer(), mimic=...)`` for the
example-robot-data robots, Pinocchio's own reading of a URDF with a ``floating`` root joint,
and for the YAML example a Pinocchio model built straight from the document with a
``JointModelFreeFlyer`` root (tests/pin_document.py).  H = crba, G = rnea(q, 0, 0),
P = rnea(q, v, v̇), q̇ᵀCq̇ = rnea(q, v, 0) − G, at random states with random unit quaternions,
relative 1e-9.  Physical identities: the base rows of G hold the whole robot against gravity,
G[0:3] = −M·Rᵀg, and H[0:3, 0:3] = M·1 (M the total mass) in every configuration."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from click.testing import CliRunner

from robosym import Model
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.evaluation.states import State
from robosym.formation.floating import floating
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests.conftest import EXAMPLES, ROBOTS
from tests.pin_document import build_model
from tests.pinref import urdf_friction
from tests.test_printing import GCC, compile_c, run_c, run_python, run_text

TOL = 1e-9
FLOATING_ROBOTS = {
    "solo12": "solo_description/robots/solo12.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "talos_reduced": "talos_data/robots/talos_reduced.urdf",
    "panda": "panda_description/urdf/panda.urdf",  # a mimic finger: coupled, mimic=True
}
needs_erd = pytest.mark.skipif(not ROBOTS.is_dir(), reason="example-robot-data not installed")


def random_states(model: pin.Model, count: int, seed: int
                  ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(q, v, v̇): base position in [-1, 1]³, a random unit quaternion, joints in [-1, 1]."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat, rng.uniform(-1, 1, model.nq - 7)])
        out.append((q, rng.uniform(-1, 1, model.nv), rng.uniform(-1, 1, model.nv)))
    return out


def reference(model: pin.Model, q: np.ndarray, v: np.ndarray, vd: np.ndarray
              ) -> dict[str, np.ndarray]:
    z = np.zeros(model.nv)
    H = pin.crba(model, model.createData(), q)
    G = pin.rnea(model, model.createData(), q, z, z).copy()
    return {"H": np.triu(H) + np.triu(H, 1).T, "G": G,
            "P": pin.rnea(model, model.createData(), q, v, vd).copy(),
            "V": pin.rnea(model, model.createData(), q, v, z) - G}


def assert_close(ours: dict[str, np.ndarray], ref: dict[str, np.ndarray], v: np.ndarray
                 ) -> None:
    got = dict(ours)
    got["V"] = np.einsum("ijk,j,k->i", ours["C"], v, v)
    for key, want in ref.items():
        scale = max(1.0, float(np.abs(want).max()))
        err = float(np.abs(got[key] - want).max())
        assert err <= TOL * scale, (key, err, scale)


@needs_erd
@pytest.mark.parametrize("robot", sorted(FLOATING_ROBOTS))
def test_free_flyer_matches_pinocchio(robot: str) -> None:
    path = str(ROBOTS / FLOATING_ROBOTS[robot])
    mech = floating(load_mechanism(path))
    graph = form_graph(mech)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer(), mimic=bool(mech.mimics))
    assert (model.nq, model.nv) == (mech.nq, mech.n_coordinates)
    assert (robot == "panda") == bool(mech.mimics)
    fixed = load_mechanism(path)  # the joints' URDF <dynamics> friction enters P
    for q, v, vd in random_states(model, 3, seed=len(robot)):
        ours = evaluate_graph(graph, model.nv, 0, q, v, vd, nq=model.nq)
        ref = reference(model, q, v, vd)
        ref["P"] = ref["P"] + np.concatenate([np.zeros(6), urdf_friction(path, fixed, v[6:])])
        assert_close({k: a[0] for k, a in ours.items()}, ref, v)


@needs_erd
def test_base_rows_hold_the_whole_robot() -> None:
    """G[0:3] = −M Rᵀg and H[0:3, 0:3] = M·1, whatever the joints and the orientation."""
    path = str(ROBOTS / FLOATING_ROBOTS["solo12"])
    mech = floating(load_mechanism(path))
    graph = form_graph(mech)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    M = sum(inertia.mass for inertia in model.inertias)
    for q, _, _ in random_states(model, 3, seed=7):
        out = evaluate_graph(graph, mech.n_coordinates, 0, q, nq=mech.nq)
        R = pin.Quaternion(q[3:7]).matrix()  # Eigen: from (x, y, z, w) coefficients
        g = np.array([0.0, 0.0, -9.81])
        np.testing.assert_allclose(out["G"][0, :3], -M * R.T @ g, atol=1e-9 * M * 9.81)
        np.testing.assert_allclose(out["H"][0, :3, :3], M * np.eye(3), atol=1e-12 * M)


def _floating_urdf(tmp_path: Path) -> Path:
    """solo12 under a 'world' link through a floating joint with a turned origin."""
    text = (ROBOTS / FLOATING_ROBOTS["solo12"]).read_text()
    i = text.index("<link")
    text = text[:i] + """<link name="world"/>
  <joint name="free" type="floating">
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/>
    <parent link="world"/><child link="base_link"/>
  </joint>
  """ + text[i:]
    path = tmp_path / "solo12_floating.urdf"
    path.write_text(text)
    return path


@needs_erd
def test_urdf_floating_root_joint_matches_pinocchio(tmp_path: Path) -> None:
    path = str(_floating_urdf(tmp_path))
    mech = load_mechanism(path)
    assert mech.floating and mech.base is not None and mech.base.name == "base_link"
    graph = form_graph(mech)
    model = pin.buildModelFromUrdf(path)  # Pinocchio reads the floating joint: free-flyer
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    for q, v, vd in random_states(model, 2, seed=3):
        ours = evaluate_graph(graph, model.nv, 0, q, v, vd, nq=model.nq)
        assert_close({k: a[0] for k, a in ours.items()}, reference(model, q, v, vd), v)


def _document(tmp_path: Path, doc: dict) -> tuple[str, pin.Model]:  # type: ignore[type-arg]
    path = tmp_path / f"{doc['name']}.yaml"
    path.write_text(yaml.safe_dump(doc))
    model, _ = build_model(doc)
    return str(path), model


def _planar_floating(tmp_path: Path) -> tuple[str, pin.Model]:
    """examples/planar_2r.yaml on a floating base of its own (mass, COM, inertia)."""
    doc = yaml.safe_load((EXAMPLES / "planar_2r.yaml").read_text())
    doc["name"] = "planar_floating"
    doc["base"] = {"floating": True, "mass": 3.0, "com": [0.05, -0.02, 0.01],
                   "inertia": {"xx": 0.04, "yy": 0.05, "zz": 0.06, "xy": 0.001}}
    return _document(tmp_path, doc)


def test_yaml_floating_example_matches_pinocchio(tmp_path: Path) -> None:
    """examples/floating_biped.yaml (base: floating: true) through the database, formed and
    evaluated by num_values and by the batch plan."""
    path = str(EXAMPLES / "floating_biped.yaml")
    model, _ = build_model(yaml.safe_load(Path(path).read_text()))
    m = Model(f"sqlite:///{tmp_path / 'biped.db'}")
    r = m.form(path)
    assert len(r.joints) == 12 and r.joints[:6] == ["base_vx", "base_vy", "base_vz",
                                                    "base_wx", "base_wy", "base_wz"]
    states = random_states(model, 3, seed=11)
    qs, vs, vds = (np.array([s[k] for s in states]) for k in range(3))
    batch = m.evaluate(qs, vs, vds)
    for i, (q, v, vd) in enumerate(states):
        assert_close({k: a[i] for k, a in batch.items()}, reference(model, q, v, vd), v)
    assert_close(m.evaluate(*states[0]), reference(model, *states[0]), states[0][1])


def _reduced_and_printed(tmp_path: Path, path: str, model: pin.Model) -> None:
    m = Model(f"sqlite:///{tmp_path / 'reduce.db'}")
    m.form(path)
    m.reduce()
    assert m.status().reduced
    states = random_states(model, 3, seed=5)
    qs, vs, vds = (np.array([s[k] for s in states]) for k in range(3))
    refs = [reference(model, q, v, vd) for q, v, vd in states]
    batch = m.evaluate(qs, vs, vds)
    for i in range(3):
        assert_close({k: a[i] for k, a in batch.items()}, refs[i], vs[i])
    assert_close(m.evaluate(*states[1]), refs[1], vs[1])  # num_values, one state
    st = State(qs, vs, vds)
    py = run_python(m.print("python"), st)
    for i in range(3):
        assert_close({k: a[i] for k, a in py.items()}, refs[i], vs[i])
    # the text form, executed: its names follow the array positions (q1…q{nq}, qd1…qd{nv})
    nv, nq = model.nv, model.nq
    pad = State(qs, np.c_[vs, np.zeros(3)], np.c_[vds, np.zeros(3)])
    text = run_text(m.print("text"), nq, pad)
    for i in range(3):
        got = {"H": text["H"][i][:nv, :nv], "C": text["C"][i][:nv, :nv, :nv],
               "G": text["G"][i][:nv], "P": text["P"][i][:nv]}
        assert_close(got, refs[i], vs[i])
    for lang, size in (("cpp", f"Eigen::Matrix<double, {nq}, 1>& q"), ("matlab", f"q ({nq})"),
                       ("sympy", "floating base")):
        assert size in m.print(lang), lang
    if GCC is None:
        pytest.skip("gcc not on PATH (.ci/run installs it): the printed C is not compiled")
    code = m.print("c")
    assert f"q[{model.nq}]" in code  # the array lengths line: q has nq = nv + 1 entries
    out = run_c(code, compile_c(code, tmp_path, "floating"), model.nv, 0, st)
    for i in range(3):
        assert_close({k: a[i] for k, a in out.items()}, refs[i], vs[i])


def test_reduced_floating_model_and_printed_code_match_pinocchio(tmp_path: Path) -> None:
    """A small floating model reduced by every step, evaluated and printed as Python and C."""
    _reduced_and_printed(tmp_path, *_planar_floating(tmp_path))


@pytest.mark.slow
def test_reduced_floating_biped_matches_pinocchio(tmp_path: Path) -> None:
    path = str(EXAMPLES / "floating_biped.yaml")
    model, _ = build_model(yaml.safe_load(Path(path).read_text()))
    _reduced_and_printed(tmp_path, path, model)


def test_cli_floating_form_and_eval(tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'cli.db'}"
    run = CliRunner().invoke
    res = run(cli, ["form", str(EXAMPLES / "planar_2r.yaml"), "--floating", "--db", db])
    assert res.exit_code == 0, res.output
    assert "base: floating" in res.output  # form says which base the model has
    # it counts coordinates, not joints: the base twist's 6 and the arm's 2
    assert "8 velocity coordinates (the base twist's 6 and 2 joints)" in res.output
    fixed = run(cli, ["form", str(EXAMPLES / "planar_2r.yaml"), "--db",
                      f"sqlite:///{tmp_path / 'fixed.db'}"])
    assert fixed.exit_code == 0 and "base: fixed to the world (--floating" in fixed.output
    assert "formed the model of planar_2r: 2 joints (" in fixed.output
    res = run(cli, ["eval", "--db", db, "--q", "[0, 0]"])
    assert res.exit_code == 2
    assert "q must have 9 entries per state" in res.output
    assert len(res.output.strip().splitlines()) == 1
    res = run(cli, ["eval", "--db", db, "--json", "--q", "[0, 0, 0, 0, 0, 0, 1, 0.3, 0.2]"])
    assert res.exit_code == 0, res.output
    # the planar arm floating: the base force against gravity is the total weight
    G = yaml.safe_load(res.output)["G"]
    assert len(G) == 8
    np.testing.assert_allclose(G[:3], [0.0, 3.5 * 9.81, 0.0], atol=1e-9)  # gravity along −y


def test_refusals() -> None:
    mech = load_mechanism(str(EXAMPLES / "planar_2r.yaml"))
    with pytest.raises(InputError, match="nearest link names: link"):
        form_graph(floating(mech), frames=["lnk1"])
    with pytest.raises(InputError, match="closed chains"):
        floating(load_mechanism(str(EXAMPLES / "fourbar.yaml")))


def test_urdf_floating_joint_not_at_the_root_is_refused(tmp_path: Path) -> None:
    from robosym.loaders.urdf import load_urdf_text

    links = "".join(f'<link name="{n}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" '
                    f'izz="1"/></inertial></link>' for n in ("a", "b", "c"))
    deep = (f'<robot name="r">{links}<joint name="j1" type="revolute"><parent link="a"/>'
            '<child link="b"/><axis xyz="0 0 1"/></joint><joint name="f" type="floating">'
            '<parent link="b"/><child link="c"/></joint></robot>')
    with pytest.raises(InputError, match="joint 'f': a floating joint must join the root"):
        load_urdf_text(deep)
    beside = (f'<robot name="r">{links}<joint name="f" type="floating"><parent link="a"/>'
              '<child link="b"/></joint><joint name="j1" type="revolute"><parent link="a"/>'
              '<child link="c"/><axis xyz="0 0 1"/></joint></robot>')
    with pytest.raises(InputError, match="joint 'j1' moves relative to the root link 'a'"):
        load_urdf_text(beside)


def test_free_body_without_joints(tmp_path: Path) -> None:
    """A URDF without a moving joint: refused with a fixed base (one true line that says
    what to do), a free body with --floating, as Pinocchio's free-flyer of the same file."""
    text = ('<robot name="box"><link name="box"><inertial><origin xyz="0.1 0 0.05"/>'
            '<mass value="2"/><inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0.01" ixz="0" '
            'iyz="0"/></inertial></link><link name="lid"><inertial><mass value="0.5"/>'
            '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
            '</link><joint name="f" type="fixed"><origin xyz="0 0 0.2"/><parent link="box"/>'
            '<child link="lid"/></joint></robot>')
    path = tmp_path / "box.urdf"
    path.write_text(text)
    db = f"sqlite:///{tmp_path / 'box.db'}"
    res = CliRunner().invoke(cli, ["form", str(path), "--db", db])
    assert res.exit_code == 2 and "form it with --floating" in res.output
    assert len(res.output.strip().splitlines()) == 1
    mech = floating(load_mechanism(str(path)))
    assert mech.n == 0 and mech.n_coordinates == 6
    assert any("'lid' into the base 'box'" in w for w in mech.warnings) is False  # fixed
    graph = form_graph(mech)
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    for q, v, vd in random_states(model, 2, seed=2):
        ours = evaluate_graph(graph, 6, 0, q, v, vd, nq=7)
        assert_close({k: a[0] for k, a in ours.items()}, reference(model, q, v, vd), v)


def test_symbolic_inertia_and_formula_p_agree_with_the_numeric_floating_model() -> None:
    """--symbolic-inertia makes the base's ten parameters M0, MX0, …, ZZ0 too; P by the
    formula over H, C, G equals P by the recursive algorithm's root stage."""
    path = str(EXAMPLES / "floating_biped.yaml")
    mech = floating(load_mechanism(path))
    model, _ = build_model(yaml.safe_load(Path(path).read_text()))
    sym = form_graph(mech, symbolic_inertia=True)
    names = {v.name for v in sym.variables if v.type == 1}
    assert {"M0", "MX0", "MY0", "MZ0", "XX0", "XY0", "XZ0", "YY0", "YZ0", "ZZ0"} <= names
    formula = form_graph(mech.numeric(), p_form="formula")
    for q, v, vd in random_states(model, 2, seed=9):
        ref = reference(model, q, v, vd)
        for graph in (sym, formula):
            ours = evaluate_graph(graph, 12, 0, q, v, vd, nq=13)
            assert_close({k: a[0] for k, a in ours.items()}, ref, v)


def test_eval_gives_no_cm_from_c_for_a_floating_base(tmp_path: Path) -> None:
    """Σₖ Cᵢⱼₖ vₖ is not Pinocchio's Cm on a floating base (C's base rows are no Christoffel
    symbols): eval leaves Cm out of a model formed without --coriolis-matrix and refuses to
    be asked for it; with --coriolis-matrix it is computeCoriolisMatrix."""
    path = str(EXAMPLES / "floating_biped.yaml")
    model, _ = build_model(yaml.safe_load(Path(path).read_text()))
    (q, v, _vd), = random_states(model, 1, seed=3)
    db = f"sqlite:///{tmp_path / 'f.db'}"
    with Model(db) as m:
        m.form(path)
        out = m.evaluate(q, qd=v)
        assert "Cm" not in out and "V" in out
        assert "Cm" not in m.evaluate(np.array([q, q]), qd=np.array([v, v]))  # batch path
    res = CliRunner().invoke(cli, ["eval", "--db", db, "--q", json.dumps(q.tolist()), "--qd",
                                   json.dumps(v.tolist()), "--quantity", "Cm"])
    assert res.exit_code == 2 and "form it with --coriolis-matrix" in res.output
    assert len(res.output.strip().splitlines()) == 1
    with Model(f"sqlite:///{tmp_path / 'g.db'}") as m:
        m.form(path, coriolis_matrix=True)
        cm = m.evaluate(q, qd=v, quantities=["Cm"])["Cm"]
    ref = pin.computeCoriolisMatrix(model, model.createData(), q, v)
    np.testing.assert_allclose(cm, ref, atol=1e-9 * max(1.0, float(np.abs(ref).max())))
