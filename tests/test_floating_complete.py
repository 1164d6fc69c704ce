"""The floating base complete: frames of any link (links merged into their body included),
the forward dynamics, the Coriolis matrix, the centroidal quantities and the identification
model of a free-flyer, and the frames and centroidal quantities of a fixed base.

References (Pinocchio 4.1, ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``):
``getFrameJacobian(…, LOCAL_WORLD_ALIGNED)`` after ``computeJointJacobians`` and
``updateFramePlacements`` (T against ``data.oMf``), ``aba``, ``computeCoriolisMatrix``,
``centerOfMass``, ``jacobianCenterOfMass``, ``computeCentroidalMap`` and
``computeJointTorqueRegressor``; relative 1e-9 at random states with random unit
quaternions.  Random floating trees with prismatic joints get a Pinocchio model built
joint by joint (a ``JointModelFreeFlyer`` root carrying the base inertia)."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from robosym import samples
from robosym.app.model import Model
from robosym.core.mechanism import Base, Frame, Lin, Mechanism
from robosym.errors import InputError, RobosymWarning
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.floating import floating
from robosym.formation.newton_euler import form_graph
from robosym.formation.regressor import parameter_names
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests.conftest import ROBOTS
from tests.pinref import model_from_mechanism, urdf_friction

TOL = 1e-9
ROBOT_FILES = {
    "solo12": "solo_description/robots/solo12.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "talos_reduced": "talos_data/robots/talos_reduced.urdf",
    "a1": "a1_description/urdf/a1.urdf",
}
FEET = {
    "solo12": ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"],
    "anymal_c": ["LF_FOOT", "LH_FOOT", "RF_FOOT", "RH_FOOT"],
    "talos_reduced": ["left_sole_link", "right_sole_link"],
    "a1": ["FL_foot", "FR_foot", "RL_foot", "RR_foot"],
}
# a body's own link of each robot, beside the feet (links merged into their body)
BODY_LINK = {"solo12": "HR_LOWER_LEG", "anymal_c": "LF_SHANK", "talos_reduced": "arm_left_4_link",
             "a1": "FR_calf"}
PIN_ORDER = {"M": 0, "MX": 1, "MY": 2, "MZ": 3, "XX": 4, "XY": 5, "YY": 6, "XZ": 7, "YZ": 8,
             "ZZ": 9}
needs_erd = pytest.mark.skipif(not ROBOTS.is_dir(), reason="example-robot-data not installed")


def _states(nq: int, nv: int, count: int, seed: int, floating_base: bool = True
            ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(q, v, τ): base position in [-1, 1]³, a random unit quaternion, joints in [-1, 1]."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        if floating_base:
            quat = rng.normal(size=4)
            quat /= np.linalg.norm(quat)
            q = np.concatenate([rng.uniform(-1, 1, 3), quat, rng.uniform(-1, 1, nq - 7)])
        else:
            q = rng.uniform(-1, 1, nq)
        out.append((q, rng.uniform(-1, 1, nv), rng.uniform(-5, 5, nv)))
    return out


def _close(got: np.ndarray, want: np.ndarray, what: str) -> None:
    scale = max(1.0, float(np.abs(want).max()))
    err = float(np.abs(got - want).max())
    assert err <= TOL * scale, (what, err, scale)


def _reference(model: pin.Model, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
               frames: list[str], friction: np.ndarray | None = None) -> dict[str, np.ndarray]:
    data = model.createData()
    out: dict[str, np.ndarray] = {
        "FD": pin.aba(model, model.createData(), q, v,
                      tau - (friction if friction is not None else 0.0)).copy(),
        "Cm": pin.computeCoriolisMatrix(model, model.createData(), q, v).copy(),
        "com": pin.centerOfMass(model, model.createData(), q).copy(),
        "Jcom": pin.jacobianCenterOfMass(model, model.createData(), q).copy(),
        "Ag": pin.computeCentroidalMap(model, model.createData(), q).copy(),
    }
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for name in frames:
        fid = model.getFrameId(name)
        out[f"J:{name}"] = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        T = data.oMf[fid]
        out[f"T:{name}"] = np.hstack([T.rotation, T.translation[:, None]])
    return out


def _check(graph_out: dict[str, np.ndarray], ref: dict[str, np.ndarray], s: int) -> None:
    for key, want in ref.items():
        _close(graph_out[key][s], want, key)


def _robot(robot: str, floating_base: bool = True) -> None:
    path = str(ROBOTS / ROBOT_FILES[robot])
    fixed = load_mechanism(path)
    mech = floating(fixed) if floating_base else fixed
    frames = [*FEET[robot], BODY_LINK[robot]] + ([mech.base.name] if floating_base and
                                                  mech.base else [])
    graph = form_graph(mech, frames=frames, forward_dynamics=floating_base,
                       coriolis_matrix=floating_base, centroidal=True)
    model = (pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if floating_base
             else pin.buildModelFromUrdf(path))
    assert (model.nq, model.nv) == (mech.nq, mech.n_coordinates)
    states = _states(model.nq, model.nv, 2, seed=len(robot), floating_base=floating_base)
    qs, vs, taus = (np.array([x[k] for x in states]) for k in range(3))
    out = evaluate_graph(graph, model.nv, 0, qs, vs, tau=taus if floating_base else None,
                         nq=model.nq)
    for s, (q, v, tau) in enumerate(states):
        ref = _reference(model, q, v, tau, frames,
                         np.r_[np.zeros(6), urdf_friction(path, fixed, v[6:])]
                         if floating_base else None)
        if not floating_base:
            for key in ("FD", "Cm"):
                ref.pop(key)
        _check(out, ref, s)


@needs_erd
@pytest.mark.parametrize("robot", ["solo12", "anymal_c", "a1",
                                   pytest.param("talos_reduced", marks=pytest.mark.slow)])
def test_free_flyer_frames_fd_cm_centroidal_match_pinocchio(robot: str) -> None:
    _robot(robot)


@needs_erd
@pytest.mark.parametrize("robot", ["solo12", "anymal_c", "a1"])
def test_fixed_base_frames_of_merged_links_and_centroidal_match_pinocchio(robot: str) -> None:
    _robot(robot, floating_base=False)


def _identification(robot: str) -> None:
    path = str(ROBOTS / ROBOT_FILES[robot])
    mech = floating(load_mechanism(path))
    graph = form_graph(mech, identification=True)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    names = parameter_names(mech.n, True)
    assert names[:10] == [f"{k}0" for k in ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY",
                                            "MZ", "M")]
    states = _states(model.nq, model.nv, 2, seed=3)
    rng = np.random.default_rng(4)
    for q, v, _ in states:
        a = rng.uniform(-1, 1, model.nv)
        Y = evaluate_graph(graph, model.nv, 0, q, v, a, nq=model.nq)["Y"][0]
        assert Y.shape == (model.nv, 10 + 14 * mech.n)
        Yp = pin.computeJointTorqueRegressor(model, model.createData(), q, v, a)
        for body in range(mech.n + 1):
            for name, k in PIN_ORDER.items():
                _close(Y[:, names.index(f"{name}{body}")], Yp[:, 10 * body + k],
                       f"{name}{body}")


@needs_erd
@pytest.mark.parametrize("robot", ["solo12", pytest.param("anymal_c", marks=pytest.mark.full_run(
                                       "solo12's covers the default run")),
                                   pytest.param("talos_reduced", marks=pytest.mark.full_run(
                                       "its identification model forms in 80 s"))])
def test_free_flyer_regressor_matches_pinocchio(robot: str) -> None:
    _identification(robot)


# ---- random floating trees ------------------------------------------------------------------
def _with_base(mech: Mechanism, rng: np.random.Generator) -> Mechanism:
    """The mechanism with a base of its own inertia and a frame fixed to a body."""
    c = rng.uniform(-0.1, 0.1, 3)
    base = Base("base", Lin(2.0), (Lin(c[0]), Lin(c[1]), Lin(c[2])),
                ((Lin(0.05), Lin(0.001), Lin(0.0)), (Lin(0.001), Lin(0.06), Lin(0.0)),
                 (Lin(0.0), Lin(0.0), Lin(0.07))))
    R = pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3))
    t = rng.uniform(-0.3, 0.3, 3)
    body = int(rng.integers(0, mech.n))
    frames = {"tool": Frame(body, R, (Lin(t[0]), Lin(t[1]), Lin(t[2])))}
    return dataclasses.replace(mech, base=base, frames=frames)


def _pin_floating(mech: Mechanism) -> pin.Model:
    """Pinocchio's model of a floating random tree: a free-flyer joint carrying the base's
    inertia, then the bodies as in tests.pinref, and the frame "tool"."""
    fixed = model_from_mechanism(dataclasses.replace(mech, floating=False))
    model = pin.Model()
    model.gravity = fixed.gravity
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.addJointFrame(root)
    assert mech.base is not None
    I0 = np.array([[x.const for x in row] for row in mech.base.inertia])
    model.appendBodyToJoint(root, pin.Inertia(mech.base.mass.const,
                                              np.array([x.const for x in mech.base.com]), I0),
                            pin.SE3.Identity())
    for jid in range(1, fixed.njoints):
        parent = fixed.parents[jid] + 1
        new = model.addJoint(parent, fixed.joints[jid].extract(), fixed.jointPlacements[jid],
                             fixed.names[jid])
        model.appendBodyToJoint(new, fixed.inertias[jid], pin.SE3.Identity())
        model.addJointFrame(new)
    tool = mech.frames["tool"]
    placement = pin.SE3(np.asarray(tool.rotation), np.array([x.const for x in tool.translation]))
    model.addFrame(pin.Frame("tool", tool.body + 2, 0, placement, pin.FrameType.OP_FRAME))
    return model


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=[Phase.explicit, Phase.reuse, Phase.generate])  # shrinking a tree is slow
@given(seed=st.integers(0, 2**31), n=st.integers(1, 6), tree=st.booleans(),
       prismatic=st.sampled_from([0.0, 0.3, 1.0]))
def test_random_floating_trees_match_pinocchio(seed: int, n: int, tree: bool,
                                               prismatic: float) -> None:
    rng = np.random.default_rng(seed)
    mech = floating(_with_base(samples.random_mechanism(seed, n, tree=tree,
                                                        prismatic_fraction=prismatic), rng))
    model = _pin_floating(mech)
    frames = ["tool", mech.bodies[-1].name, "base"]
    graph = form_graph(mech, frames=frames, forward_dynamics=True, coriolis_matrix=True,
                       centroidal=True)
    names = {"tool": "tool", mech.bodies[-1].name: mech.bodies[-1].joint_name, "base": "root"}
    for q, v, tau in _states(model.nq, model.nv, 2, seed=seed % 997):
        out = evaluate_graph(graph, model.nv, 0, q, v, tau=tau, nq=model.nq)
        ref = _reference(model, q, v, tau, [names[f] for f in frames])
        for f in frames:  # Pinocchio's joint frames are named after the joints
            for kind in "TJ":
                ref[f"{kind}:{f}"] = ref.pop(f"{kind}:{names[f]}")
        _check(out, ref, 0)


_PLACED_URDF = """<robot name="placed">
  <link name="world"/>
  <link name="body"><inertial><origin xyz="0.01 0.02 0.03" rpy="0.2 0 0.1"/><mass value="3"/>
    <inertia ixx="0.1" ixy="0.01" ixz="0.002" iyy="0.2" iyz="0.003" izz="0.3"/></inertial></link>
  <joint name="root" type="floating"><parent link="world"/><child link="body"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/></joint>
  <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="body"/><child link="arm"/>
    <origin xyz="0.2 0 0.1" rpy="0 0.3 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
  <link name="hand"><inertial><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="j2" type="prismatic"><parent link="arm"/><child link="hand"/>
    <origin xyz="0.3 0 0" rpy="0.4 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="10"/></joint>
  <link name="tip"/>
  <joint name="fix" type="fixed"><parent link="hand"/><child link="tip"/>
    <origin xyz="0 0.05 0" rpy="0 0 0.5"/></joint>
</robot>
"""


def test_urdf_floating_joint_with_an_origin_matches_pinocchio(tmp_path: Path) -> None:
    """A URDF's own floating joint with an <origin>: Pinocchio's free-flyer with that
    placement.  The dynamics are the same in any frame; T, J, com, Jcom and Ag are in the
    world (the placement applied), the base position q[0..2] in the joint's frame."""
    path = tmp_path / "placed.urdf"
    path.write_text(_PLACED_URDF)
    mech = load_mechanism(str(path))
    assert mech.floating and mech.base is not None and mech.base.placement is not None
    model = pin.buildModelFromUrdf(str(path))
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    assert not model.jointPlacements[1].isIdentity()
    frames = ["tip", "hand", "body"]
    graph = form_graph(mech, frames=frames, forward_dynamics=True, coriolis_matrix=True,
                       centroidal=True)
    names = {"tip": "tip", "hand": "hand", "body": "body"}
    for q, v, tau in _states(model.nq, model.nv, 3, seed=5):
        a = np.linspace(-1.0, 1.0, model.nv)
        out = evaluate_graph(graph, model.nv, 0, q, v, a, tau=tau, nq=model.nq)
        ref = _reference(model, q, v, tau, [names[f] for f in frames])
        _check(out, ref, 0)
        _close(out["P"][0], pin.rnea(model, model.createData(), q, v, a), "P")


# ---- refusals and the CLI -------------------------------------------------------------------
def test_refusals() -> None:
    solo = load_mechanism(str(ROBOTS / ROBOT_FILES["solo12"])) if ROBOTS.is_dir() else None
    if solo is not None:
        with pytest.raises(InputError, match="nearest link names: FL_FOOT"):
            form_graph(floating(solo), frames=["FL_FOTO"])
        with pytest.raises(InputError, match="fixed to the fixed base"):
            form_graph(solo, frames=["base_link"])
    sym = samples.random_mechanism(3, 3, tree=False)
    with pytest.raises(InputError, match="symbolic total mass"):
        form_graph(sym, centroidal=True, symbolic_inertia=True)


@needs_erd
def test_cli_floating_frames_centroidal_fd(tmp_path: Path) -> None:
    """form --floating --frame FL_FOOT --centroidal --forward-dynamics, eval JSON (FD, J,
    Ag), printed Python (FD alone, then the rest), a bad quaternion and an unknown link."""
    path = str(ROBOTS / ROBOT_FILES["solo12"])
    db = f"sqlite:///{tmp_path / 'solo.db'}"
    run = CliRunner().invoke
    res = run(cli, ["form", path, "--db", db, "--floating", "--frame", "FL_FOOT",
                    "--centroidal", "--forward-dynamics", "-q"])
    assert res.exit_code == 0, res.output
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    (q, v, tau), = _states(model.nq, model.nv, 1, seed=8)
    res = run(cli, ["eval", "--db", db, "--json", "--q", json.dumps(q.tolist()), "--qd",
                    json.dumps(v.tolist()), "--tau", json.dumps(tau.tolist())])
    assert res.exit_code == 0, res.output
    got = json.loads(res.output)
    ref = _reference(model, q, v, tau, ["FL_FOOT"])
    for key in ("FD", "J:FL_FOOT", "T:FL_FOOT", "com", "Jcom", "Ag"):
        _close(np.array(got[key]), ref[key], key)
    # printed Python: the forward dynamics alone, then the frames and centroidal quantities
    with Model(db) as m:
        fd_code = m.print("python", quantities=["FD"])
        code = m.print("python", quantities=["com", "Jcom", "Ag", "J:FL_FOOT"])
    for text, stem in ((fd_code, "fd"), (code, "cen")):
        (tmp_path / f"{stem}.py").write_text(text)
    spec = importlib.util.spec_from_file_location("fd", tmp_path / "fd.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    _close(mod.solo(q, qd=v, tau=tau)["FD"], ref["FD"], "printed FD")
    spec = importlib.util.spec_from_file_location("cen", tmp_path / "cen.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.solo(q)
    for key in ("com", "Jcom", "Ag", "J:FL_FOOT"):
        _close(out[key], ref[key], f"printed {key}")
    # a quaternion of norm 2: normalised with one warning line; a zero one refused
    q2 = q.copy()
    q2[3:7] *= 2.0
    res = run(cli, ["eval", "--db", db, "--json", "--q", json.dumps(q2.tolist()),
                    "--quantity", "com"])
    assert res.exit_code == 0, res.output
    assert "warning: the base quaternion q[3..6] is not unit (norm 2): normalised" in res.output
    with Model(db) as m, pytest.warns(RobosymWarning, match="normalised"):
        _close(m.evaluate(q2, quantities=["com"])["com"], ref["com"], "normalised com")
    q2[3:7] = 0.0
    res = run(cli, ["eval", "--db", db, "--q", json.dumps(q2.tolist())])
    assert res.exit_code == 2 and "quaternion q[3..6] of state 1 is zero" in res.output
    assert len(res.output.strip().splitlines()) == 1
    res = run(cli, ["form", path, "--db", f"sqlite:///{tmp_path / 'x.db'}", "--floating",
                    "--frame", "FL_FOTO"])
    assert res.exit_code == 2 and "nearest link names: FL_FOOT" in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "x.db").exists()


@pytest.mark.slow
def test_base_parameters_of_a_floating_biped(tmp_path: Path) -> None:
    """robosym base on a free-flyer: b is the rank of Pinocchio's stacked joint-torque
    regressor (the base body's ten columns included) with the joints' Ia, Fv, Fc, Fo
    columns, and Yb β = Y π."""
    import yaml

    from tests.pin_document import build_model

    path = str(Path(__file__).parents[1] / "examples" / "floating_biped.yaml")
    model, _ = build_model(yaml.safe_load(Path(path).read_text()))
    with Model(f"sqlite:///{tmp_path / 'b.db'}") as m:
        m.form(path, identification=True)
        r = m.base()
        nj = model.nv - 6
        assert r.standard[:10] == parameter_names(nj, True)[:10]
        rows = []
        for q, v, a in _states(model.nq, model.nv, 30, seed=2):
            Yp = pin.computeJointTorqueRegressor(model, model.createData(), q, v, a)
            joint = [np.vstack([np.zeros((6, nj)), np.diag(x)])
                     for x in (a[6:], v[6:], np.sign(v[6:]), np.ones(nj))]
            rows.append(np.hstack([Yp, *joint]))
        assert len(r.names) == np.linalg.matrix_rank(np.vstack(rows))
