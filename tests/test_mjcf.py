"""MJCF (MuJoCo XML) input, with MuJoCo as the reference.

Every model of gymnasium's ``envs/mujoco/assets`` and dm_control's ``suite`` with 1 to 30 dofs
is read by robosym (through MuJoCo's compiler), formed, and its graph evaluated at random
states: H (with the armature) equals MuJoCo's mass matrix, G its ``qfrc_bias`` at q̇ = 0,
V = q̇ᵀCq̇ its ``qfrc_bias`` − G, P − F its M·q̈ + qfrc_bias and the viscous part of F its
−``qfrc_damper``, relative 1e-9, with the state mapping of robosym.loaders.mjcf_state.Coordinates
(free joints: the quaternion reordered, the linear velocity and acceleration in the base
frame; first at the identity orientation, then at random ones).  Small documents written here
check what the corpus may not: several joints in one body with anchors, refs, slides, euler
and axis-angle orientations in degrees, welded bodies, unnamed joints, and the refusals (one
line, exit status 2 through the CLI).  The CMU humanoid (62 dofs) and the dog (dm_control's,
85 dofs of which the ball's six are left out) are the slow cases.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robosym import Model
from robosym.errors import InputError
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism, load_mechanism_text
from tests import mjcf_corpus as mc

pytestmark = pytest.mark.skipif(not mc.HAVE_MUJOCO, reason="mujoco not installed")

CORPUS = mc.corpus()
SMALL = [e for e in CORPUS if 1 <= e.nv <= 30]


def _form(path: Path):  # type: ignore[no-untyped-def]
    from robosym.formation.newton_euler import form_graph

    mech = load_mechanism(path)
    return mech, form_graph(mech)


def _check(path: Path, states: int = 4, seed: int = 0) -> dict[str, float]:
    mech, graph = _form(path)
    model = mc.compile_quietly(path)
    return mc.compare(mech, graph, model, mc.random_states(model, states, seed))


# ---------------------------------------------------------------------------------------------
# The corpus


def test_the_corpus_is_there() -> None:
    if not SMALL:
        pytest.skip("neither gymnasium nor dm_control is installed")
    assert all(e.path.is_file() for e in SMALL)


@pytest.mark.parametrize("entry", SMALL, ids=[e.id for e in SMALL])
def test_corpus_model_matches_mujoco(entry: mc.Entry) -> None:
    mech, graph = _form(entry.path)
    model = mc.compile_quietly(entry.path)
    assert mech.source_format == "mjcf"
    left_out = sum(6 for w in mech.warnings if w.startswith("free body "))
    assert mech.n_coordinates == entry.nv - left_out
    mc.compare(mech, graph, model, mc.random_states(model, 4, seed=len(entry.id)))


def test_zero_dof_corpus_models_are_refused_in_one_line() -> None:
    zero = [e for e in CORPUS if e.nv == 0]
    for e in zero:
        with pytest.raises(InputError, match="no degree of freedom") as exc:
            load_mechanism(e.path)
        assert "\n" not in str(exc.value)


def _cmu_and_dog() -> list:  # type: ignore[type-arg]
    dog = pytest.mark.full_run("dog.xml: 20-24 s of CPU to form, over 30 s with the check")
    return [pytest.param(p, id=p.stem, marks=marks)
            for p, marks in ((mc.CMU_HUMANOID, ()), (mc.DOG, (dog,)))
            if p is not None and p.is_file()]


@pytest.mark.slow
@pytest.mark.parametrize("path", _cmu_and_dog())
def test_large_model_forms_in_30_s_and_matches_mujoco(path: Path) -> None:
    """humanoid_CMU.xml (62 dofs, about 9 s of CPU to load and form) and dog.xml (79 of its
    85 dofs: the ball is left out; about 20-24 s).  CPU time is asserted, the machine may be
    shared."""
    from robosym.formation.newton_euler import form_graph

    t0 = time.process_time()
    mech = load_mechanism(path)
    graph = form_graph(mech)
    seconds = time.process_time() - t0
    assert seconds <= 30.0, seconds
    model = mc.compile_quietly(path)
    assert mech.n_coordinates == model.nv - (6 if path.stem == "dog" else 0)
    mc.compare(mech, graph, model, mc.random_states(model, 2, seed=5))


# ---------------------------------------------------------------------------------------------
# Written documents: the compiler's forms, the joints, the names

FEATURES = """<mujoco model="features">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option gravity="0.3 -1 -9"/>
  <default><joint damping="0.2" armature="0.01"/><geom density="800"/></default>
  <worldbody>
    <body name="a" pos="0.1 0 0.5" euler="10 20 30">
      <joint name="a1" type="hinge" axis="0 1 1" pos="0.05 0 0" ref="30"/>
      <joint type="slide" axis="1 0 0" pos="0 0.1 0" ref="0.2"/>
      <joint name="a3" type="hinge" axis="1 0 0" pos="0 0 -0.1" frictionloss="0.3"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.04"/>
      <body name="welded" pos="0 0.1 -0.3" axisangle="1 0 0 90">
        <geom type="box" size="0.05 0.02 0.03" pos="0.01 0 0"/>
        <body name="b" pos="0 0 0.1" quat="0.9 0.1 0.3 0.2">
          <joint name="b1" axis="0 0 1" pos="0 0.02 0" armature="0.05" damping="1"/>
          <inertial pos="0.01 0.02 0.03" mass="0.7" diaginertia="0.01 0.02 0.025"
                    quat="0.8 0.2 0.1 0.4"/>
        </body>
      </body>
    </body>
    <body name="second_tree" pos="1 0 0" zaxis="0 1 1">
      <joint name="s" type="slide" axis="0 0 1"/>
      <geom type="sphere" size="0.1"/>
    </body>
  </worldbody>
</mujoco>
"""

FREE_BASE = """<mujoco model="free">
  <worldbody>
    <body name="torso" pos="0 0 1" euler="0.1 0.2 0.3">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.1 0.05" pos="0.03 0.01 0"/>
      <body name="arm" pos="0.2 0 0">
        <joint name="shoulder" axis="0 1 0" pos="0.02 0 0" damping="0.5"/>
        <joint name="twist" axis="1 0 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _write(tmp_path: Path, text: str, name: str = "m.xml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_compiler_forms_and_joints_in_one_body_match_mujoco(tmp_path: Path) -> None:
    path = _write(tmp_path, FEATURES)
    mech = load_mechanism(path)
    assert mech.name == "m" and mech.source_format == "mjcf"
    assert mech.joint_names == ["a1", "a_joint2", "a3", "b1", "s"]
    assert [b.name for b in mech.bodies] == ["a/a1", "a/a_joint2", "a", "b", "second_tree"]
    assert [b.parent for b in mech.bodies] == [-1, 0, 1, 2, -1]  # two trees under the world
    assert [b.joint_kind for b in mech.bodies] == ["revolute", "prismatic", "revolute",
                                                   "revolute", "prismatic"]
    np.testing.assert_allclose(mech.gravity, [0.3, -1, -9])
    assert mech.bodies[0].mass.const == 0.0 and mech.bodies[1].mass.const == 0.0
    assert [b.armature.const for b in mech.bodies] == [0.01, 0.01, 0.01, 0.05, 0.01]
    assert [b.viscous.const for b in mech.bodies] == [0.2, 0.2, 0.2, 1.0, 0.2]
    assert [b.coulomb.const for b in mech.bodies] == [0.0, 0.0, 0.3, 0.0, 0.0]
    assert any("'welded' into 'a'" in w for w in mech.warnings)
    worst = _check(path, states=5)
    assert set(worst) == {"H", "G", "V", "P", "Fv"}


def test_q_is_mujocos_qpos_also_with_a_ref(tmp_path: Path) -> None:
    """The ref of a joint is folded into its origin: robosym's q is MuJoCo's qpos, and the
    model at q = qpos0 is the one MuJoCo compiled."""
    from robosym.loaders.mjcf_state import Coordinates

    path = _write(tmp_path, FEATURES)
    model = mc.compile_quietly(path)
    co = Coordinates.of(model)
    qpos = np.asarray(model.qpos0, dtype=float) + 0.3
    np.testing.assert_array_equal(co.q(qpos), qpos)
    assert model.qpos0[0] == pytest.approx(np.pi / 6) and model.qpos0[1] == 0.2
    _check(path, states=3, seed=4)


def test_free_joint_is_the_floating_base(tmp_path: Path) -> None:
    path = _write(tmp_path, FREE_BASE)
    mech = load_mechanism(path)
    assert mech.floating and mech.base is not None and mech.base.name == "torso"
    assert mech.coordinate_names == ["base_vx", "base_vy", "base_vz", "base_wx", "base_wy",
                                     "base_wz", "shoulder", "twist"]
    model = mc.compile_quietly(path)
    identity = mc.random_states(model, 1, seed=1)
    assert np.array_equal(identity[0][0][3:7], [1, 0, 0, 0])
    mc.compare(mech, load_and_form(path), model, identity)         # conventions agree
    mc.compare(mech, load_and_form(path), model,
               mc.random_states(model, 4, seed=2, identity_first=False))


def load_and_form(path: Path):  # type: ignore[no-untyped-def]
    return _form(path)[1]


def test_free_base_rows_hold_the_whole_body(tmp_path: Path) -> None:
    """Physical identities in robosym's own coordinates: G[0:3] = −M·Rᵀg (the base frame),
    H[0:3, 0:3] = M·1, M MuJoCo's total mass."""
    from robosym.evaluation.evaluate import evaluate_graph
    from robosym.loaders.mjcf_state import Coordinates

    path = _write(tmp_path, FREE_BASE)
    mech, graph = _form(path)
    model = mc.compile_quietly(path)
    co = Coordinates.of(model)
    total = float(sum(model.body_mass))
    for qpos, _, _ in mc.random_states(model, 3, seed=3, identity_first=False):
        out = evaluate_graph(graph, mech.n_coordinates, 0, co.q(qpos), nq=mech.nq)
        R = co.rotation(qpos)
        np.testing.assert_allclose(out["G"][0, :3], -total * R.T @ model.opt.gravity,
                                   atol=1e-12 * total * 9.81)
        np.testing.assert_allclose(out["H"][0, :3, :3], total * np.eye(3), atol=1e-12 * total)


def test_unnamed_bodies_and_joints_get_stable_names() -> None:
    text = """<mujoco><worldbody><body><joint/><joint type="slide"/><geom size=".1"/>
      <body name="x"><joint/><geom size=".1"/></body></body></worldbody></mujoco>"""
    mech = load_mechanism_text(text, "mjcf", "u.xml")
    assert mech.joint_names == ["body1_joint1", "body1_joint2", "x_joint1"]
    assert [b.name for b in mech.bodies] == ["body1/body1_joint1", "body1", "x"]
    assert mech.name == "u"


def test_an_xml_file_with_a_robot_root_is_urdf(tmp_path: Path) -> None:
    urdf = (Path(__file__).resolve().parent.parent / "examples" / "arm7.urdf").read_text()
    mech = load_mechanism(_write(tmp_path, urdf, "arm7.xml"))
    assert mech.source_format == "urdf"
    assert mech.joint_names == load_mechanism_text(urdf, "urdf", "arm7.urdf").joint_names


def test_includes_are_read_beside_the_file(tmp_path: Path) -> None:
    (tmp_path / "arm.xml").write_text(
        '<mujocoinclude><body name="l"><joint name="j"/><geom size=".1" pos=".2 0 0"/>'
        "</body></mujocoinclude>")
    path = _write(tmp_path, '<mujoco><worldbody><include file="arm.xml"/></worldbody>'
                            "</mujoco>", "main.mjcf")
    assert load_mechanism(path).joint_names == ["j"]
    _check(path, states=2)


def test_warnings_name_what_is_left_out(tmp_path: Path) -> None:
    text = """<mujoco><worldbody>
      <body name="a"><joint name="j" stiffness="3" springref="0.2" range="-1 1" limited="true"/>
        <geom size=".1" pos=".2 0 0"/><site name="s1"/></body>
      <body name="b" pos="1 0 0"><joint name="k"/><geom size=".1" pos=".2 0 0"/><site name="s2"/>
      </body></worldbody>
      <tendon><spatial><site site="s1"/><site site="s2"/></spatial></tendon>
      <equality><joint joint1="j" joint2="k"/></equality>
      <actuator><motor joint="j"/></actuator></mujoco>"""
    mech = load_mechanism_text(text, "mjcf", "w.xml")
    assert any(w.startswith("the joint springs") and "'j'" in w and "'k'" not in w
               for w in mech.warnings)
    [left] = [w for w in mech.warnings if w.startswith("left out")]
    for what in ("1 tendon", "1 equality constraint", "1 actuator", "contacts",
                 "joint limits"):
        assert what in left


def test_a_mocap_body_carrying_a_tree_is_welded_to_the_world(tmp_path: Path) -> None:
    text = """<mujoco><worldbody><body mocap="true" name="hand" pos="0 0.2 1" euler="0 0 1">
      <body name="f" pos="0.1 0 0"><joint name="j"/><geom size=".1" pos=".1 0 0"/></body>
      </body></worldbody></mujoco>"""
    path = _write(tmp_path, text)
    mech = load_mechanism(path)
    assert any(w.startswith("mocap body 'hand' with moving bodies below") for w in mech.warnings)
    _check(path, states=2)


def test_disabled_gravity_damper_and_frictionloss() -> None:
    text = """<mujoco><option><flag gravity="disable" damper="disable"
      frictionloss="disable"/></option><worldbody><body><joint damping="2" frictionloss="1"/>
      <geom size=".1" pos=".2 0 0"/></body></worldbody></mujoco>"""
    mech = load_mechanism_text(text, "mjcf", "d.xml")
    assert not mech.gravity.any()
    assert mech.bodies[0].viscous.const == 0.0 and mech.bodies[0].coulomb.const == 0.0


def test_mujoco_warnings_become_mechanism_warnings() -> None:
    text = """<mujoco><compiler settotalmass="3"/><worldbody><body><joint/>
      <geom size=".1" pos=".2 0 0"/></body></worldbody></mujoco>"""
    mech = load_mechanism_text(text, "mjcf", "s.xml")
    assert mech.bodies[0].mass.const == pytest.approx(3.0)
    assert all("\n" not in w for w in mech.warnings)


def test_a_free_object_beside_a_robot_is_left_out(tmp_path: Path) -> None:
    text = FREE_BASE.replace("</worldbody>", """<body name="ball" pos="2 0 0.1">
      <freejoint name="ball_root"/><geom type="sphere" size="0.1"/></body></worldbody>""")
    path = _write(tmp_path, text)
    mech = load_mechanism(path)
    assert mech.floating and mech.n_coordinates == 8
    assert any(w.startswith("free body 'ball'") for w in mech.warnings)
    _check(path, states=3)


# ---------------------------------------------------------------------------------------------
# The library and the commands


def test_model_form_and_evaluate_through_the_database(tmp_path: Path) -> None:
    from robosym.loaders.mjcf_state import Coordinates

    path = _write(tmp_path, FREE_BASE, "free.xml")
    model = mc.compile_quietly(path)
    co = Coordinates.of(model)
    with Model(str(tmp_path / "m.db")) as m:
        r = m.form(str(path))
        assert r.floating and r.joints[6:] == ["shoulder", "twist"]
        for qpos, qvel, qacc in mc.random_states(model, 2, seed=9):
            ref = mc.reference(model, qpos, qvel, qacc)
            out = m.evaluate(co.q(qpos), co.v(qpos, qvel), co.vd(qpos, qvel, qacc))
            np.testing.assert_allclose(co.mass_matrix(qpos, out["H"]), ref["M"],
                                       rtol=0, atol=1e-9 * np.abs(ref["M"]).max())
            np.testing.assert_allclose(co.force(qpos, out["P"] - out["F"]), ref["inverse"],
                                       rtol=0, atol=1e-9 * np.abs(ref["inverse"]).max())
        assert m.info().n == 8


PENDULUM = """<mujoco><worldbody><body name="upper"><joint name="shoulder" axis="0 1 0"/>
  <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03"/>
  <body name="lower" pos="0 0 -0.3"><joint name="elbow" axis="0 1 0" damping="0.1"/>
  <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03"/></body></body></worldbody>
</mujoco>"""


def test_cli_form_run_and_run_many(tmp_path: Path) -> None:
    a = _write(tmp_path, PENDULUM, "pendulum.xml")
    b = _write(tmp_path, FEATURES, "features.xml")
    db = tmp_path / "m.db"
    res = CliRunner().invoke(cli, ["form", str(b), "--db", str(db)])
    assert res.exit_code == 0, res.output
    assert "a1, a_joint2, a3, b1, s" in res.stdout
    res = CliRunner().invoke(cli, ["run", str(a), "--db", str(db), "--lang", "python",
                                   "-o", str(tmp_path / "pendulum.py"), "-q"])
    assert res.exit_code == 0, res.output
    assert "def pendulum" in (tmp_path / "pendulum.py").read_text()
    c = _write(tmp_path, PENDULUM.replace("shoulder", "hip"), "leg.mjcf")
    res = CliRunner().invoke(cli, ["run-many", str(a), str(c), "--db",
                                   str(tmp_path / "many.db"), "--workers", "1", "--json"])
    assert res.exit_code == 0, res.output
    assert '"pendulum"' in res.stdout and '"leg"' in res.stdout


def _refused(tmp_path: Path, text: str, word: str) -> str:
    path = _write(tmp_path, text, "bad.xml")
    with pytest.raises(InputError) as exc:
        load_mechanism(path)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("bad.xml: ") and word in msg, msg
    db = tmp_path / "r.db"
    res = CliRunner().invoke(cli, ["form", str(path), "--db", str(db), "-q"])
    assert res.exit_code == 2 and not db.exists()
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and word in err and "Traceback" not in err
    return msg


ONE_BODY = '<mujoco><worldbody><body name="p">{joint}<geom size=".1" pos=".2 0 0"/>' \
           "</body>{more}</worldbody></mujoco>"
TWO_LINKS = '<body>{joint}<geom size=".1"/><body><joint/><geom size=".1"/></body></body>'


@pytest.mark.parametrize(("text", "word"), [
    (ONE_BODY.format(joint='<joint type="nonsense"/>', more=""), "MuJoCo refused it: XML Error"),
    ("<mujoco><worldbody><body>", "MuJoCo refused it"),
    (ONE_BODY.format(joint='<joint type="ball" name="sh"/>', more=""),
     "ball joint 'sh' of body 'p' is not formed yet"),
    (ONE_BODY.format(joint="", more=""), "no degree of freedom"),
    ('<mujoco><worldbody><body mocap="true" name="target"><geom size=".1"/></body>'
     "</worldbody></mujoco>", "only moving bodies are mocap bodies ('target')"),
    (ONE_BODY.format(joint="", more=2 * TWO_LINKS.format(joint="<freejoint/>")),
     "one floating base"),
    (ONE_BODY.format(joint="", more=TWO_LINKS.format(joint="<freejoint/>") + TWO_LINKS.format(
        joint="<joint/>")), "a floating base with other trees moving"),
    (ONE_BODY.format(joint='<joint pos="nan 0 0"/>', more=""), "not a finite number"),
    ("<robot2/>", "found <robot2>"),
    ("not xml at all", "no root element"),
])
def test_bad_input_is_one_line(tmp_path: Path, text: str, word: str) -> None:
    _refused(tmp_path, text, word)


def test_two_lone_free_bodies_are_refused(tmp_path: Path) -> None:
    two = ('<mujoco><worldbody><body name="a"><freejoint/><geom size=".1"/></body>'
           '<body name="b"><freejoint/><geom size=".1"/></body></worldbody></mujoco>')
    _refused(tmp_path, two, "several free joints")


def test_without_mujoco_the_message_says_what_to_install(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)
    path = _write(tmp_path, FREE_BASE)
    with pytest.raises(InputError, match=r"pip install 'robosym\[mjcf\]'") as exc:
        load_mechanism(path)
    assert "\n" not in str(exc.value)


# ---------------------------------------------------------------------------------------------
# Fuzzing: mutated copies of corpus files load or are refused in one line

def _seeds() -> dict[str, bytes]:
    out = {"features.xml": FEATURES.encode(), "free.xml": FREE_BASE.encode()}
    if mc.GYM_ASSETS is not None:
        for name in ("inverted_pendulum.xml", "reacher.xml", "hopper.xml"):
            path = mc.GYM_ASSETS / name
            if path.is_file():
                out[name] = path.read_bytes()
    return out


SEEDS = _seeds()
TOKENS = [b"<", b">", b"/>", b'"', b"nan", b"1e300", b"-1", b"0", b"<freejoint/>",
          b'<joint type="ball"/>', b"<body>", b"</body>", b'type="slide"', b"<include file=\"x\"/>",
          b"&amp;", b"<!--", b"\xff\xfe", b"mocap=\"true\""]
FUZZ_DIR = Path(tempfile.mkdtemp(prefix="robosym_mjcf_fuzz_"))


@st.composite
def mutated(draw):  # type: ignore[no-untyped-def]
    name = draw(st.sampled_from(sorted(SEEDS)))
    data = bytearray(SEEDS[name])
    for _ in range(draw(st.integers(1, 4))):
        n = len(data)
        i = draw(st.integers(0, max(0, n - 1)))
        op = draw(st.sampled_from(["flip", "delete", "duplicate", "insert", "token"]))
        if op == "flip" and n:
            data[i] ^= 1 << draw(st.integers(0, 7))
        elif op == "delete":
            del data[i:i + draw(st.integers(1, 64))]
        elif op == "duplicate":
            j = min(n, i + draw(st.integers(1, 200)))
            data[i:i] = data[i:j] * draw(st.integers(1, 3))
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=8))
        else:
            data[i:i] = draw(st.sampled_from(TOKENS))
    return bytes(data)


@settings(max_examples=int(os.environ.get("ROBOSYM_MJCF_FUZZ_EXAMPLES", "120")),
          deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=mutated())
def test_mutated_corpus_files_load_or_are_refused_in_one_line(data: bytes) -> None:
    path = FUZZ_DIR / "fuzz.xml"
    path.write_bytes(data)
    t0 = time.perf_counter()
    try:
        mech = load_mechanism(path)
    except InputError as e:
        assert "\n" not in str(e) and str(e).startswith("fuzz.xml: "), str(e)
    else:
        from robosym.formation.newton_euler import form_graph

        if mech.n_coordinates <= 12:
            with contextlib.suppress(InputError):
                form_graph(mech)
    assert time.perf_counter() - t0 < 10.0


@settings(max_examples=int(os.environ.get("ROBOSYM_MJCF_CLI_FUZZ_EXAMPLES", "12")),
          deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=mutated())
def test_mutated_corpus_files_through_the_cli(data: bytes, tmp_path: Path) -> None:
    path = tmp_path / "m.xml"
    path.write_bytes(data)
    db = tmp_path / "fuzz.db"
    db.unlink(missing_ok=True)
    res = CliRunner().invoke(cli, ["form", str(path), "--db", str(db), "-q"])
    if res.exit_code == 0:
        assert db.exists()
        return
    assert res.exit_code == 2, (res.exception, res.stderr)
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and err.startswith("robosym: error: "), err
    assert not db.exists()


def teardown_module() -> None:
    shutil.rmtree(FUZZ_DIR, ignore_errors=True)
