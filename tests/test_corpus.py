"""Every URDF shipped with example-robot-data: it loads, forms (form_graph) and evaluates
(evaluate_graph), and H, G and P at 2 random states equal Pinocchio's model of the same file
(relative 1e-9), or robosym refuses it for the reason listed in REFUSED.  No file is skipped:
the test fails on a URDF that is in neither list (a new file of a new example-robot-data).

The reference is ``pin.buildModelFromUrdf(path, mimic=True)`` for files with mimic joints
(robosym's default, the independent coordinates); where Pinocchio 4.1 refuses that (a mimic
whose source joint comes later in its order, PIN_MIMIC_REFUSES) it is Jᵀ H J, Jᵀ G, Jᵀ P of
Pinocchio's model without mimic at q_f = J q + offsets.

The legged, humanoid and flying robots (FLOATING) are also formed with a floating base
(robosym.formation.floating, ``form --floating``) and compared with
``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer(), mimic=...)`` at random unit
quaternions (solo12, anymal_c and talos_reduced also run in tests/test_floating.py).  Their
derivatives dP_dq, dP_dqd, fixed and floating, equal computeRNEADerivatives (with the URDF
damping) of the model without mimic carried to the independent coordinates.  A URDF
without a moving joint loads and is refused by formation with a fixed base; with a floating
base it is a free body.

The default run (CI) takes every file of at most 24 joints (every arm, hand, quadruped and
flying robot, the mimic files baxter and panda, both free bodies) and romeo.urdf, the
smallest file that needs the J path (55 joints, 22 mimics); the humanoids and mobile
manipulators of 25 to 101 joints (LARGE) run, with and without a floating base, only with
ROBOSYM_SLOW=1: they check nothing the others do not but size, and take 4/5 of the time."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.floating import floating
from robosym.formation.mimic import jacobian
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from tests.conftest import ROBOTS
from tests.pinref import urdf_damping, urdf_friction

TOL = 1e-9

# robot (path under robots/) -> the message robosym refuses it with (loading, or forming
# with a fixed base)
REFUSED = {
    "hector_description/robots/quadrotor_base.urdf":
        r"no moving joint \(revolute, continuous or prismatic\) below the root link",
    "iris_description/robots/iris_simple.urdf":
        r"no moving joint \(revolute, continuous or prismatic\) below the root link",
    # an empty <robot name="ur3"/> (xacro output); Pinocchio refuses it too
    "ur_description/urdf/ur3.urdf": "the <robot> has no <link>",
    # the merged inertia of LHipPitch_link has eigenvalue -0.0027: really indefinite
    "romeo_description/urdf/romeo_laas_small.urdf":
        "'LHipPitch_link' .*inertia tensor is not positive semi-definite",
    # Left_index_q2 mimics 'index_q1', a joint the file does not have
    "alex_description/urdf/alex_psyonic_hands.urdf":
        "joint 'Left_index_q2': mimic of unknown joint 'index_q1'",
}
# files with mimic joints that buildModelFromUrdf(mimic=True) refuses ("The parent joint of
# the mimic joint is not in the kinematic tree"): compared through J and the plain model
PIN_MIMIC_REFUSES = {
    "romeo_description/urdf/romeo.urdf",
    "talos_data/robots/talos_full_v2.urdf",
    "talos_data/robots/talos_full_v2_box.urdf",
}
# the files of more than 24 joints, but romeo.urdf (the J path): only with ROBOSYM_SLOW=1
LARGE = {
    "centauro_description/urdf/centauro.urdf",
    "g1_description/urdf/g1_29dof_rev_1_0.urdf",
    "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf",
    "human_description/robots/human.urdf",
    "icub_description/robots/icub.urdf",
    "icub_description/robots/icub_reduced.urdf",
    "pr2_description/urdf/pr2.urdf",
    "romeo_description/urdf/romeo_small.urdf",
    "simple_humanoid_description/urdf/simple_humanoid.urdf",
    "simple_humanoid_description/urdf/simple_humanoid_classical.urdf",
    "talos_data/robots/talos_full_v2.urdf",
    "talos_data/robots/talos_full_v2_box.urdf",
    "talos_data/robots/talos_reduced.urdf",
    "talos_data/robots/talos_reduced_box.urdf",
    "talos_data/robots/talos_reduced_corrected.urdf",
    "tiago_description/robots/tiago.urdf",
    "tiago_description/robots/tiago_dual.urdf",
    "tiago_pro_description/robots/tiago_pro.urdf",
}
MAX_CI_JOINTS = 24
_large = pytest.mark.full_run("a file of more than 24 joints (the corpus subset runs in CI)")


def _params(robots: list[str]) -> list[object]:
    return [pytest.param(r, marks=[pytest.mark.slow, _large]) if r in LARGE else r
            for r in robots]

ALL = sorted(str(p.relative_to(ROBOTS)) for p in ROBOTS.rglob("*.urdf")) \
    if ROBOTS.is_dir() else []
needs_erd = pytest.mark.skipif(not ALL, reason="example-robot-data not installed")


def configuration(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration for one coordinate per velocity: a continuous joint is
    (cos q, sin q), a mimic joint (nq = 0) has no entry of its own."""
    out: list[float] = []
    for joint in model.joints[1:]:
        if joint.nq == 0:
            continue
        qi = float(q[joint.idx_v])
        if joint.nq == 2 and joint.nv == 1:
            out.extend((np.cos(qi), np.sin(qi)))
        else:
            assert joint.nq == 1, joint.shortname()
            out.append(qi)
    return np.array(out)


def reference(model: pin.Model, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
              ) -> dict[str, np.ndarray]:
    """H (crba on a fresh Data: Pinocchio 4.1's crba with mimic joints leaves stale
    entries in a reused one), G = rnea(q, 0, 0), P = rnea(q, q̇, q̈)."""
    x = configuration(model, q)
    H = pin.crba(model, model.createData(), x)
    data = model.createData()
    z = np.zeros(model.nv)
    return {"H": np.triu(H) + np.triu(H, 1).T, "G": pin.rnea(model, data, x, z, z).copy(),
            "P": pin.rnea(model, data, x, qd, qdd).copy()}


@needs_erd
def test_the_lists_name_shipped_files() -> None:
    for name in [*REFUSED, *PIN_MIMIC_REFUSES, *LARGE]:
        assert name in ALL, name
    assert PIN_MIMIC_REFUSES - LARGE, "the default run needs a file of the J path"


@needs_erd
@pytest.mark.parametrize("robot", [r for r in ALL if r in REFUSED])
def test_refused_for_the_stated_reason(robot: str) -> None:
    with pytest.raises(InputError, match=REFUSED[robot]):
        form_graph(load_mechanism(str(ROBOTS / robot)))


@needs_erd
@pytest.mark.parametrize("robot", _params([r for r in ALL if r not in REFUSED]))
def test_matches_pinocchio(robot: str) -> None:
    path = str(ROBOTS / robot)
    mech = load_mechanism(path)
    # LARGE is the rule above: a new file of more than 24 joints is to be listed there
    assert (mech.n > MAX_CI_JOINTS) == (robot in LARGE or robot in PIN_MIMIC_REFUSES), mech.n
    graph = form_graph(mech)
    n = mech.n_coordinates
    via_jacobian = robot in PIN_MIMIC_REFUSES
    assert via_jacobian == (bool(mech.mimics) and robot in PIN_MIMIC_REFUSES)
    model = pin.buildModelFromUrdf(path, mimic=bool(mech.mimics) and not via_jacobian)
    J = np.eye(n)
    offsets = np.zeros(model.nv)
    if via_jacobian:
        assert list(model.names[1:]) == mech.joint_names
        J = np.zeros((mech.n, n))
        for i, row in enumerate(jacobian(mech)):
            for a, k in row:
                J[i, a] = k
        for m in mech.mimics:
            offsets[m.joint] = m.offset
    assert model.nv == J.shape[0]
    rng = np.random.default_rng(0)
    for _ in range(2):
        q, qd, qdd = (rng.uniform(-1.0, 1.0, n) for _ in range(3))
        ours = evaluate_graph(graph, n, 0, q, qd, qdd)
        ref = reference(model, J @ q + offsets, J @ qd, J @ qdd)
        # joint friction (URDF <dynamics>) is in P (robosym.formation.friction), not in Pinocchio's rnea
        expect = {"H": J.T @ ref["H"] @ J, "G": J.T @ ref["G"],
                  "P": J.T @ ref["P"] + urdf_friction(path, mech, qd)}
        for key, want in expect.items():
            scale = max(1.0, float(np.abs(want).max()))
            err = float(np.abs(ours[key][0] - want).max())
            assert err <= TOL * scale, (key, err, scale)


# legged, humanoid and flying robots: their models with a floating base
FLOATING = sorted(r for r in ALL if r not in REFUSED or "no moving joint" in REFUSED[r]
                  if r.startswith((
    "a1_description/", "anymal_b_simple_description/", "anymal_c_simple_description/",
    "b1_description/", "bolt_description/", "go1_description/", "go2_description/",
    "hector_description/", "hyq_description/", "iris_description/", "laikago_description/",
    "solo_description/", "talos_data/robots/talos_full", "talos_data/robots/talos_reduced",
    "borinot_description/", "hextilt_description/", "simple_humanoid_description/",
    "romeo_description/", "icub_description/", "g1_description/", "human_description/",
    "cassie_description/", "centauro_description/", "alexander_description/")))


@needs_erd
def test_the_floating_list_is_not_empty() -> None:
    assert len(FLOATING) >= 30, FLOATING


@needs_erd
@pytest.mark.parametrize("robot", _params(FLOATING))
def test_floating_matches_pinocchio(robot: str) -> None:
    """H, G, P and q̇ᵀCq̇ in Pinocchio's free-flyer coordinates (q: position, quaternion
    x y z w, joints), 2 random states, relative 1e-9; via Jᵀ·J with the base rows the
    identity where Pinocchio refuses mimic=True."""
    path = str(ROBOTS / robot)
    fixed = load_mechanism(path)
    mech = floating(fixed)
    graph = form_graph(mech)
    nv = mech.n_coordinates
    via_jacobian = robot in PIN_MIMIC_REFUSES
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer(),
                                   mimic=bool(mech.mimics) and not via_jacobian)
    J = np.eye(nv)
    offsets = np.zeros(model.nv)
    if via_jacobian:
        J = np.zeros((6 + mech.n, nv))
        J[:6, :6] = np.eye(6)
        for i, row in enumerate(jacobian(mech)):
            for a, k in row:
                J[6 + i, 6 + a] = k
        for m in mech.mimics:
            offsets[6 + m.joint] = m.offset
    assert model.nv == J.shape[0]
    rng = np.random.default_rng(1)
    for _ in range(2):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        qj, qd, qdd = rng.uniform(-1.0, 1.0, nv - 6), *rng.uniform(-1.0, 1.0, (2, nv))
        q = np.concatenate([rng.uniform(-1.0, 1.0, 3), quat, qj])
        ours = evaluate_graph(graph, nv, 0, q, qd, qdd, nq=nv + 1)
        vf, af = J @ qd, J @ qdd
        x = np.concatenate([q[:7], configuration_after_base(model, (J @ np.r_[np.zeros(6),
                                                                             qj] + offsets)[6:])])
        z = np.zeros(model.nv)
        Hp = pin.crba(model, model.createData(), x)
        G = pin.rnea(model, model.createData(), x, z, z)
        ref = {"H": np.triu(Hp) + np.triu(Hp, 1).T, "G": G,
               "P": pin.rnea(model, model.createData(), x, vf, af),
               "V": pin.rnea(model, model.createData(), x, vf, z) - G}
        got = {"H": ours["H"][0], "G": ours["G"][0], "P": ours["P"][0],
               "V": np.einsum("ijk,j,k->i", ours["C"][0], qd, qd)}
        expect = {"H": J.T @ ref["H"] @ J, "G": J.T @ ref["G"], "P": J.T @ ref["P"],
                  "V": J.T @ ref["V"]}
        # the joints' URDF <dynamics> friction enters P (robosym.formation.friction)
        expect["P"] = expect["P"] + np.r_[np.zeros(6), urdf_friction(path, fixed, qd[6:])]
        for key, want in expect.items():
            scale = max(1.0, float(np.abs(want).max()))
            err = float(np.abs(got[key] - want).max())
            assert err <= TOL * scale, (key, err, scale)


def configuration_after_base(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of the joints after the free-flyer (joint coordinates
    ``q``, one per velocity after the base's six)."""
    out: list[float] = []
    for joint in model.joints[2:]:
        if joint.nq == 0:
            continue
        qi = float(q[joint.idx_v - 6])
        if joint.nq == 2 and joint.nv == 1:
            out.extend((np.cos(qi), np.sin(qi)))
        else:
            assert joint.nq == 1, joint.shortname()
            out.append(qi)
    return np.array(out)


def _mimic_map(mech: Mechanism, base: int) -> tuple[np.ndarray, np.ndarray]:
    """(J, offsets): the full coordinates q_f = J q + offsets of the model's (independent)
    coordinates, with ``base`` leading base coordinates mapped one to one."""
    J = np.zeros((base + mech.n, mech.n_coordinates))
    J[:base, :base] = np.eye(base)
    for i, row in enumerate(jacobian(mech)):
        for a, k in row:
            J[base + i, base + a] = k
    offsets = np.zeros(base + mech.n)
    for m in mech.mimics:
        offsets[base + m.joint] = m.offset
    return J, offsets


def _derivative_params() -> list[object]:
    """(robot, floating base) of every file formed with a fixed base and of FLOATING, the
    LARGE ones marked as :func:`_params` marks them."""
    cases = [(r, False) for r in ALL if r not in REFUSED] + [(r, True) for r in FLOATING]
    return [pytest.param(r, f, marks=[pytest.mark.slow, _large]) if r in LARGE
            else pytest.param(r, f) for r, f in cases]


@needs_erd
@pytest.mark.parametrize(("robot", "floating_base"), _derivative_params())
def test_derivatives_match_pinocchio(robot: str, floating_base: bool) -> None:
    """dP_dq, dP_dqd (the analytical recursion; forward mode with coupled mimic joints)
    against computeRNEADerivatives of Pinocchio's model without mimic, carried to the
    independent coordinates (Jᵀ dτ/dq J; Pinocchio 4.1 has no derivatives of mimic joints),
    with the URDF damping's ∂F/∂q̇; fixed base, and free-flyer for the FLOATING files."""
    path = str(ROBOTS / robot)
    fixed = load_mechanism(path)
    mech = floating(fixed) if floating_base else fixed
    graph = form_graph(mech, derivatives=True)
    nv, base = mech.n_coordinates, 6 if floating_base else 0
    model = pin.buildModelFromUrdf(path, *([pin.JointModelFreeFlyer()] if floating_base else []))
    data = model.createData()
    J, offsets = _mimic_map(mech, base)
    assert model.nv == J.shape[0] and list(model.names[1 + (1 if base else 0):]) == \
        mech.joint_names
    damping = urdf_damping(path, fixed)
    rng = np.random.default_rng(2)
    for _ in range(2):
        qj, qd, qdd = rng.uniform(-1.0, 1.0, nv - base), *rng.uniform(-1.0, 1.0, (2, nv))
        qf = (J @ np.r_[np.zeros(base), qj] + offsets)[base:]
        if floating_base:
            quat = rng.normal(size=4)
            quat /= np.linalg.norm(quat)
            q = np.concatenate([rng.uniform(-1.0, 1.0, 3), quat, qj])
            ours = evaluate_graph(graph, nv, 0, q, qd, qdd, nq=nv + 1)
            x = np.concatenate([q[:7], configuration_after_base(model, qf)])
        else:
            ours = evaluate_graph(graph, nv, 0, qj, qd, qdd)
            x = configuration(model, qf)
        pin.computeRNEADerivatives(model, data, x, J @ qd, J @ qdd)
        want = {"dP_dq": J.T @ data.dtau_dq @ J, "dP_dqd": J.T @ data.dtau_dv @ J}
        want["dP_dqd"][base:, base:] += damping
        for key, ref in want.items():
            got = ours[key][0] if key in ours else np.zeros_like(ref)  # all structurally 0
            scale = max(1.0, float(np.abs(ref).max()))
            err = float(np.abs(got - ref).max())
            assert err <= TOL * scale, (key, err, scale)
