"""URDF input: Pinocchio's joint order, fixed-joint merging, zero-mass links, refusals.

The reference for the dynamics is ``pin.buildModelFromUrdf``; robosym's Mechanism is turned
into a Pinocchio model by tests/pinref.py, so agreement of H, hG and rnea at random states
checks the origins, axes and merged inertias.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robosym.errors import InputError
from robosym.loaders import load_mechanism, load_mechanism_text
from tests.pin_document import rnea_gravity_inertia
from tests.pinref import model_from_mechanism, pin_configuration

ROOT = Path(__file__).resolve().parents[1]
URDFS = [ROOT / "examples" / "arm7.urdf", ROOT / "tests" / "data" / "tree.urdf"]


def load_urdf(text: str):
    return load_mechanism_text(text, "urdf", "t.urdf")


@pytest.mark.parametrize("path", URDFS, ids=lambda p: p.name)
def test_joint_order_is_pinocchios(path: Path) -> None:
    mech = load_mechanism(path)
    assert mech.source_format == "urdf"
    assert mech.joint_names == list(pin.buildModelFromUrdf(str(path)).names[1:])


def test_tree_file_order_differs_from_pinocchio_order() -> None:
    """The test tree is only a test of ordering if document order is not Pinocchio's."""
    path = URDFS[1]
    moving = [
        name
        for name, kind in re.findall(r'<joint name="(\w+)" type="(\w+)"', path.read_text())
        if kind != "fixed"
    ]
    assert moving != load_mechanism(path).joint_names
    assert sorted(moving) != load_mechanism(path).joint_names  # depth first, not sorted


@pytest.mark.parametrize("path", URDFS, ids=lambda p: p.name)
def test_dynamics_equal_pinocchio_urdf_model(path: Path) -> None:
    reference = pin.buildModelFromUrdf(str(path))
    converted = model_from_mechanism(load_mechanism(path))
    rng = np.random.default_rng(11)
    for _ in range(8):
        q, v, a = (rng.uniform(-2.0, 2.0, reference.nv) for _ in range(3))
        ours = rnea_gravity_inertia(converted, q, v, a)
        theirs = rnea_gravity_inertia(reference, pin_configuration(reference, q), v, a)
        for x, y in zip(ours, theirs, strict=True):
            assert np.max(np.abs(x - y)) < 1e-10


def test_fixed_joints_are_merged_by_the_parallel_axis_theorem() -> None:
    mech = load_mechanism(URDFS[0])
    assert mech.n == 7
    last = mech.bodies[-1]
    assert last.mass.const == pytest.approx(0.3129 + 0.2 + 0.9)
    # COM of link 7 + flange (z 0.045 + 0.005) + tool (at z 0.055 + rotated offset)
    Rz = pin.utils.rotate("z", np.pi / 4)
    tool_com = Rz @ np.array([0.01, -0.005, 0.06]) + np.array([0, 0, 0.055])
    expected = (
        0.3129 * np.array([0, 0, 0.02]) + 0.2 * np.array([0, 0, 0.05]) + 0.9 * tool_com
    ) / 1.4129
    assert [x.const for x in last.com] == pytest.approx(expected.tolist(), abs=1e-12)


def test_moving_joint_below_a_fixed_joint_hangs_from_the_right_body() -> None:
    mech = load_mechanism(URDFS[1])
    names = mech.joint_names
    elbow = mech.bodies[names.index("l_elbow")]
    assert elbow.parent == names.index("l_shoulder")
    # origin = T(l_plate_mount) · T(l_elbow): translation (0,0,-0.28) + R(0,0.3,0.2)·(0,0,-0.02)
    R = pin.rpy.rpyToMatrix(0.0, 0.3, 0.2)
    expected = np.array([0, 0, -0.28]) + R @ np.array([0, 0, -0.02])
    assert [x.const for x in elbow.origin_translation] == pytest.approx(
        expected.tolist(), abs=1e-15
    )
    assert np.allclose(elbow.origin_rotation, R)


def test_links_without_inertial_have_zero_mass_and_joint_kinds() -> None:
    mech = load_mechanism(URDFS[1])
    by_joint = {b.joint_name: b for b in mech.bodies}
    assert by_joint["neck"].mass.is_zero
    assert all(x.is_zero for row in by_joint["neck"].inertia for x in row)
    assert by_joint["r_extend"].joint_kind == "prismatic"
    assert np.array_equal(by_joint["r_extend"].axis, [0, 0, -1])
    assert by_joint["waist"].joint_kind == "revolute"  # continuous
    assert by_joint["r_wrist"].axis == pytest.approx([0.6, 0, 0.8])
    assert mech.parameters == {} and np.allclose(mech.gravity, [0, 0, -9.81])


def test_rotations_are_snapped() -> None:
    mech = load_mechanism(URDFS[0])
    R2 = mech.bodies[1].origin_rotation  # rpy (pi/2, 0, pi)
    assert set(np.unique(R2)) <= {-1.0, 0.0, 1.0}


def minimal(joint: str, link_b: str = '<link name="b"/>') -> str:
    return f'<robot name="r"><link name="a"/>{link_b}{joint}</robot>'


J = (
    '<joint name="j" type="{t}"><parent link="a"/><child link="b"/>'
    '<axis xyz="0 0 1"/>{extra}</joint>'
)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (minimal(J.format(t="planar", extra="")), "planar joints are not supported"),
        (
            minimal(J.format(t="revolute", extra='<mimic joint="k"/>')),
            "mimic of unknown joint 'k'",
        ),
        (minimal(J.format(t="screw", extra="")), "unknown joint type 'screw'"),
        (
            minimal(J.format(t="revolute", extra='<origin xyz="0 0 nan"/>')),
            "nan is not a finite number",
        ),
        (
            minimal(J.format(t="revolute", extra='<origin rpy="0 inf 0"/>')),
            "inf is not a finite number",
        ),
        (
            minimal(
                J.format(t="revolute", extra=""),
                '<link name="b"><inertial><mass value="-2"/></inertial></link>',
            ),
            "mass -2 is negative",
        ),
        (
            minimal(
                J.format(t="revolute", extra=""),
                '<link name="b"><inertial><mass value="1"/>'
                '<inertia ixx="1" iyy="1" izz="-1"/></inertial></link>',
            ),
            "not positive semi-definite",
        ),
        (
            minimal(
                J.format(t="revolute", extra=""),
                '<link name="b"><inertial><mass value="NaN"/></inertial></link>',
            ),
            "not a finite number",
        ),
        (
            minimal(J.format(t="revolute", extra="")).replace(
                '"a"/><link', '"a"/><link name="b"/><link'
            ),
            "duplicate link name 'b'",
        ),
        ('<robot name="r"><link name="a"/></robot', "XML syntax error"),
        ('<!DOCTYPE r [<!ENTITY e "x">]><robot name="&e;"><link name="a"/></robot>', "DTD"),
        ('<robot name="r"><link name="a"/><link name="b"/></robot>', "several root links"),
    ],
)
def test_invalid_urdf(text: str, fragment: str) -> None:
    with pytest.raises(InputError) as info:
        load_urdf(text)
    message = str(info.value)
    assert "\n" not in message and message.startswith("t.urdf: ")
    assert fragment in message, message


def test_too_many_urdf_joints() -> None:
    n = 1001
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/></joint>'
        for i in range(n)
    )
    with pytest.raises(InputError, match="too many links"):
        load_urdf(f'<robot name="r">{links}{joints}</robot>')


def test_a_fixed_chain_to_the_base_drops_its_inertia() -> None:
    text = (
        '<robot name="r"><link name="a"/>'
        '<link name="pedestal"><inertial><mass value="50"/>'
        '<inertia ixx="1" iyy="1" izz="1"/></inertial></link>'
        '<link name="b"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>'
        '<joint name="fix" type="fixed"><parent link="a"/><child link="pedestal"/>'
        '<origin xyz="0 0 1"/></joint>'
        '<joint name="j" type="revolute"><parent link="pedestal"/><child link="b"/>'
        '<origin xyz="0 0 0.5"/></joint>'
        "</robot>"
    )
    (body,) = load_urdf(text).bodies
    assert body.mass.const == 1.0
    assert [x.const for x in body.origin_translation] == [0.0, 0.0, 1.5]
    assert body.axis.tolist() == [1.0, 0.0, 0.0]  # URDF's default axis
