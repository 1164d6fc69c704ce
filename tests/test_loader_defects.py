"""Loader defects found in use, each at the level where a user meets it.

Bad input is one clear line (an InputError), every message counts links, joints and closures
from 1, and every warning is collected in ``Mechanism.warnings`` (nothing is printed).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism, load_mechanism_text
from tests.conftest import ROBOTS
from tests.pinref import model_from_mechanism, pin_configuration

BAD = Path(__file__).resolve().parent / "bad_inputs"
TIAGO = ROBOTS / "tiago_description" / "robots" / "tiago_no_hand.urdf"


def urdf(text: str) -> Mechanism:
    return load_mechanism_text(text, "urdf", "t.urdf")


def message(text: str, fmt: str) -> str:
    with pytest.raises(InputError) as info:
        load_mechanism_text(text, fmt, f"t.{fmt}")
    m = str(info.value)
    assert "\n" not in m and m.startswith(f"t.{fmt}: ")
    return m


def inertial(m: float = 1.0, ixx: float = 0.1, iyy: float = 0.1, izz: float = 0.1,
             ixy: float = 0.0) -> str:
    return (f'<inertial><mass value="{m}"/><inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" '
            f'ixy="{ixy}" ixz="0" iyz="0"/></inertial>')


def chain(b: str, c: str, extra_j2: str = "") -> str:
    """base -j1(z)-> b -j2(z)-> c, with the inner XML of links b and c."""
    return (
        '<robot name="r"><link name="base"/>'
        f'<link name="b">{b}</link><link name="c">{c}</link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint>'
        '<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>'
        f'<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>{extra_j2}</joint></robot>'
    )


def pin_h(mech: Mechanism, q: np.ndarray) -> np.ndarray:
    model = model_from_mechanism(mech)
    return pin.crba(model, model.createData(), pin_configuration(model, q))


# ---------------------------------------------------------------------------------------------
# 9.17: links without <inertial>


def test_link_without_inertial_warns_and_names_the_massless_joint() -> None:
    mech = urdf(chain(inertial(), ""))
    assert "1 link without <inertial>, so massless (H may be rank-deficient): 'c' (moved by joint " \
        "'j2')" in mech.warnings
    assert any(
        w.startswith("H is structurally singular: joint 2 ('j2') moves no mass")
        for w in mech.warnings
    ), mech.warnings
    # What the warning says is true: H[2,2] (1-based) is zero.
    H = pin_h(mech, np.array([0.3, -0.7]))
    assert H[1, 1] == 0.0 and H[0, 0] > 0.0


def test_massless_link_with_a_massive_child_is_not_singular() -> None:
    mech = urdf(chain("", inertial()))
    assert any("without <inertial>" in w and "'b' (moved by joint 'j1')" in w
               for w in mech.warnings)
    assert not any("singular" in w for w in mech.warnings)


def test_root_link_without_inertial_is_not_warned_about() -> None:
    mech = urdf(chain(inertial(), inertial()))
    assert mech.warnings == []


def test_massless_document_link_is_structurally_singular() -> None:
    text = (
        "name: t\ngeometry: dh\nlinks:\n  - {name: a, mass: 1, a: 1}\n"
        "  - {name: b, mass: 0, type: prismatic, inertia: {xx: 1, yy: 1, zz: 1}}\n"
    )
    mech = load_mechanism_text(text, "yaml", "t.yaml")
    assert any(
        w.startswith("H is structurally singular: joint 2 ('joint2') moves no mass")
        for w in mech.warnings
    ), mech.warnings


# ---------------------------------------------------------------------------------------------
# 9.18: <dynamics>


def test_dynamics_is_the_joint_friction_and_not_warned_about() -> None:
    """Issue 12: damping -> viscous Fv, friction -> Coulomb Fc of the joint (quantity F)."""
    mech = urdf(chain(inertial(), inertial(), '<dynamics damping="0.1" friction="0.2"/>'))
    assert mech.warnings == []
    b = mech.bodies[-1]
    assert (b.viscous.const, b.coulomb.const, b.armature.const) == (0.1, 0.2, 0.0)


def test_negative_dynamics_is_refused() -> None:
    m = message(chain(inertial(), inertial(), '<dynamics damping="-1"/>'), "urdf")
    assert "dynamics damping=-1> is negative" in m


def test_zero_dynamics_changes_nothing_and_is_silent() -> None:
    mech = urdf(chain(inertial(), inertial(), '<dynamics damping="0" friction="0.0"/>'))
    assert mech.warnings == []


def test_bad_dynamics_value_is_one_line() -> None:
    m = message(chain(inertial(), inertial(), '<dynamics damping="lots"/>'), "urdf")
    assert "joint 'j2' dynamics damping" in m and "not a list of numbers" in m


# ---------------------------------------------------------------------------------------------
# 9.10 (a): directories and missing files


def test_a_directory_is_not_a_mechanism_file(tmp_path: Path) -> None:
    d = tmp_path / "robots.yaml"
    d.mkdir()
    for path in (d, tmp_path):
        with pytest.raises(InputError) as info:
            load_mechanism(path)
        assert str(info.value) == f"{path} is a directory, not a mechanism file"


def test_a_missing_file(tmp_path: Path) -> None:
    for name in ("gone.yaml", "gone"):
        with pytest.raises(InputError) as info:
            load_mechanism(tmp_path / name)
        assert str(info.value) == f"{tmp_path / name}: no such file"


# ---------------------------------------------------------------------------------------------
# 9.10 (b): everything a person reads counts from 1


@pytest.mark.parametrize("path", sorted(BAD.iterdir()), ids=lambda p: p.name)
def test_no_message_counts_from_zero(path: Path) -> None:
    with pytest.raises(InputError) as info:
        load_mechanism(path)
    m = str(info.value)
    assert not re.search(r"\[\d+\]", m), m
    assert "links[" not in m and "closures[" not in m


GOOD = "name: t\ngeometry: frame\nlinks:\n  - {name: a, mass: 1, axis: [0, 0, 1]}\n"


@pytest.mark.parametrize(
    ("link", "expected"),
    [
        ("{name: upper, mass: -1, axis: [0, 0, 1]}",
         "t.yaml: link 2 ('upper'): mass: -1 is less than the minimum of 0"),
        ("{name: upper, mass: 1, axis: [0, 0, 1], com: [0, .nan, 0]}",
         "t.yaml: link 2 ('upper'): com.y: nan is not a finite number"),
        ("{name: upper, mass: 1, axis: [0, 0, 1], rpy: [0, 0, r]}",
         "t.yaml: link 2 ('upper'): rpy.yaw: angles and axes must be numbers, got 'r' "
         "(rotations are numeric; a parameter cannot be used here)"),
        ("{name: upper, mass: 1, axis: [0, 0, 1], inertia: [[1, 0, 0], [0, 1, 0], [0, 0, x y]]}",
         "t.yaml: link 2 ('upper'): inertia row 3 column 3: 'x y' is neither a number nor a "
         "parameter reference ('name', '-name' or 'k*name')"),
        ("{name: a, mass: 1, axis: [0, 0, 1]}",
         "t.yaml: link 2 ('a'): duplicate link name 'a' (also that of link 1)"),
        ("{name: upper, mass: 1, axis: [0, 0, 1], parent: ghost}",
         "t.yaml: link 2 ('upper'): parent: unknown link 'ghost'"),
    ],
)
def test_link_messages_are_one_based(link: str, expected: str) -> None:
    assert message(GOOD + f"  - {link}\n", "yaml") == expected


def test_closure_messages_are_one_based() -> None:
    text = GOOD + "closures:\n  - {name: loop, type: revolute, a: {body: a}, b: {body: ghost}}\n"
    assert message(text, "yaml") == "t.yaml: closure 1 ('loop'): b.body: unknown link 'ghost'"
    text = text.replace("name: loop, ", "")
    assert message(text, "yaml") == "t.yaml: closure 1: b.body: unknown link 'ghost'"


def test_warnings_are_one_based() -> None:
    mech = load_mechanism(Path(__file__).resolve().parents[1] / "examples" / "puma560.yaml")
    assert mech.warnings
    assert not any(re.search(r"\[\d+\]", w) for w in mech.warnings), mech.warnings


# ---------------------------------------------------------------------------------------------
# 9.10 (c): inertia typos name the field and what is wrong


@pytest.mark.parametrize(
    ("inertia", "expected"),
    [
        ("{xx: 1, yy: 1, zz: 1, ixy: 0}",
         "inertia: unknown key 'ixy'; the keys allowed here are xx, yy, zz, xy, xz, yz"),
        ("{ixx: 1, iyy: 1, izz: 1}",
         "inertia: unknown keys 'ixx', 'iyy', 'izz'; the keys allowed here are "
         "xx, yy, zz, xy, xz, yz"),
        ("{xx: 1, yy: '1.0e-3 ', zz: 1}",
         "inertia.yy: '1.0e-3 ' is neither a number nor a parameter reference"),
        ("{xx: 1, yy: [1], zz: 1}", "inertia.yy: [1] is not a number"),
        ("[[1, 0, 0], [0, 1, 0]]", "inertia: [[1, 0, 0], [0, 1, 0]] is too short (2 items, "
         "expected 3)"),
        ("[[1, 0, 0], [0, 1, 0], [0, 0]]", "inertia row 3: [0, 0] is too short (2 items, "
         "expected 3)"),
        ("{xx: 1, yy: 1}", "inertia: 'zz' is a required property"),
        ("abc", "inertia: 'abc' is neither a 3×3 matrix (a list of 3 rows of 3 numbers) nor a "
         "mapping {xx, yy, zz, xy, xz, yz}"),
    ],
)
@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_inertia_typos(inertia: str, expected: str, fmt: str) -> None:
    import json

    from robosym.loaders.document import parse_yaml

    text = GOOD + f"  - {{name: upper, mass: 1, axis: [0, 0, 1], inertia: {inertia}}}\n"
    if fmt == "json":
        text = json.dumps(parse_yaml(text))
    m = message(text, fmt)
    assert f"t.{fmt}: link 2 ('upper'): {expected}" in m, m
    assert "not valid under any of the given schemas" not in m


def test_unknown_link_key_lists_the_allowed_keys() -> None:
    m = message(GOOD + "  - {name: upper, mass: 1, axis: [0, 0, 1], lenght: 2}\n", "yaml")
    assert m.startswith("t.yaml: link 2 ('upper'): unknown key 'lenght'; the keys allowed here "
                        "are xyz, rpy, axis, offset, name, joint, type, parent, mass, com"), m


# ---------------------------------------------------------------------------------------------
# Issue 11 item 2: positive semi-definite up to round-off; merged before the check


def test_inertia_indefinite_by_round_off_loads_with_a_warning() -> None:
    # eigenvalues of [[a, b], [b, a]] are a ± b: smallest -3.5e-8, largest 0.1 (3.5e-7 of it)
    a = 0.05
    mech = urdf(chain(inertial(ixx=a, iyy=a, izz=a, ixy=a + 3.5e-8), inertial()))
    w = mech.warnings[0]  # then the triangle inequality, which a negative eigenvalue breaks
    assert len(mech.warnings) == 2 and "triangle inequality" in mech.warnings[1]
    assert w.startswith("link 'b' inertia: inertia tensor is positive semi-definite only up to "
                        "round-off (smallest eigenvalue -3.5e-08, largest 0.1"), w
    # Absolute bound: -5e-10 on a tiny tensor (relative 0.5) is also round-off.
    mech = urdf(chain(inertial(ixx=5e-10, iyy=5e-10, izz=2e-9, ixy=1e-9), inertial()))
    assert "positive semi-definite only up to round-off" in mech.warnings[0]


def test_tiagos_antenna_inertia_is_refused_on_a_moving_link() -> None:
    # tiago's base_antenna_left_link: smallest eigenvalue -3.5e-8 of a largest ~1.1e-7, not
    # round-off; tiago loads because that link is fixed to the root (see below).
    antenna = ('<inertial><mass value="0.0001"/><inertia ixx="0.00000002371" '
               'ixy="0.00000006119" ixz="0.00000001179" iyy="0.00000002833" '
               'iyz="0.00000000774" izz="0.00000003849"/></inertial>')
    m = message(chain(antenna, inertial()), "urdf")
    assert "link 'b' inertia: inertia tensor is not positive semi-definite (smallest " \
        "eigenvalue -3.53486e-08" in m, m


def test_float_noise_in_a_tiny_inertia_is_silent() -> None:
    # icub's r_upper_leg: smallest eigenvalue -1.8e-22 of a largest 4e-18 kg m²
    mech = urdf(chain(inertial(ixx=2e-18, iyy=2e-18, izz=1e-18, ixy=2.0000001e-18), inertial()))
    assert mech.warnings == []


def test_clearly_indefinite_inertia_is_still_refused() -> None:
    m = message(chain(inertial(ixx=1, iyy=1, izz=1, ixy=1.01), inertial()), "urdf")
    assert "link 'b' inertia: inertia tensor is not positive semi-definite" in m
    m = message(GOOD.replace("mass: 1,", "mass: 1, inertia: {xx: 1, yy: 1, zz: -1e-5},"), "yaml")
    assert m.startswith("t.yaml: link 1 ('a'): inertia: inertia tensor is not positive semi")


def test_round_off_document_inertia_loads_with_a_warning() -> None:
    mech = load_mechanism_text(
        GOOD.replace("mass: 1,", "mass: 1, inertia: {xx: 1, yy: 1, zz: -1e-7},"), "yaml", "t.yaml"
    )
    assert any(w.startswith("link 1 ('a'): inertia: inertia tensor is positive semi-definite "
                            "only up to round-off") for w in mech.warnings), mech.warnings


FIXED = (
    '<robot name="r"><link name="base"/><link name="b">{b}</link><link name="plate">{p}</link>'
    '<joint name="j1" type="revolute"><parent link="base"/><child link="b"/>'
    '<axis xyz="0 0 1"/></joint>'
    '<joint name="fix" type="fixed"><parent link="{parent}"/><child link="plate"/>'
    '<origin xyz="0 0 0.1"/></joint></robot>'
)


def test_indefinite_link_fixed_to_the_root_is_dropped_not_refused() -> None:
    # Pinocchio drops the inertia of links fixed to the root, so robosym does not check it.
    mech = urdf(FIXED.format(b=inertial(), p=inertial(ixx=1, iyy=1, izz=1, ixy=1.5),
                             parent="base"))
    assert mech.n == 1 and mech.bodies[0].mass.const == 1.0
    assert mech.warnings == []


def test_inertia_is_checked_after_merging_fixed_links() -> None:
    # The plate alone is slightly indefinite (-1e-4); merged with b it is positive definite.
    mech = urdf(FIXED.format(b=inertial(ixx=1, iyy=1, izz=1),
                             p=inertial(ixx=1e-3, iyy=1e-3, izz=1e-3, ixy=1.1e-3),
                             parent="b"))
    assert mech.n == 1 and mech.bodies[0].mass.const == 2.0
    assert mech.warnings == ["1 link fixed to another: inertia merged through the fixed "
                             "joints (as Pinocchio does): 'plate' into 'b'"]
    m = message(FIXED.format(b=inertial(ixx=1, iyy=1, izz=1, ixy=1.5),
                             p=inertial(), parent="b"), "urdf")
    assert "link 'b' (with the fixed links 'plate' merged) inertia: inertia tensor is not " \
        "positive semi-definite" in m, m


@pytest.mark.skipif(not TIAGO.is_file(), reason="example-robot-data not installed")
def test_tiago_no_hand_loads_and_matches_pinocchio(capsys: pytest.CaptureFixture[str]) -> None:
    from robosym.evaluation.evaluate import evaluate_graph
    from robosym.formation.newton_euler import form_graph

    mech = load_mechanism(TIAGO)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""  # 9.16: warnings are collected, never printed
    # <dynamics damping=1.0 friction=1.0> is the joint friction, no warning
    assert not any("dynamics" in w for w in mech.warnings)
    assert any(b.viscous.const == 1.0 and b.coulomb.const == 1.0 for b in mech.bodies)
    reference = pin.buildModelFromUrdf(str(TIAGO))
    assert mech.joint_names == list(reference.names[1:])
    graph = form_graph(mech)
    data = reference.createData()
    rng = np.random.default_rng(17)
    for _ in range(2):
        q = rng.uniform(-1.5, 1.5, mech.n)
        values = evaluate_graph(graph, mech.n, 0, q[None])
        H = values["H"][0]
        G = values["G"][0]
        qp = pin_configuration(reference, q)
        H_ref = pin.crba(reference, data, qp)
        H_ref = np.triu(H_ref) + np.triu(H_ref, 1).T
        G_ref = pin.computeGeneralizedGravity(reference, data, qp)
        assert np.max(np.abs(H - H_ref)) <= 1e-9 * max(1.0, np.max(np.abs(H_ref)))
        assert np.max(np.abs(G - G_ref)) <= 1e-9 * max(1.0, np.max(np.abs(G_ref)))


def test_an_empty_robot_is_not_called_a_cycle() -> None:
    # example-robot-data's ur_description/urdf/ur3.urdf is an empty <robot>
    m = message('<?xml version="1.0"?><robot xmlns:xacro="http://wiki.ros.org/xacro"></robot>',
                "urdf")
    assert m == "t.urdf: the <robot> has no <link> (is it an unexpanded xacro file?)"
    fixed_only = urdf('<robot name="r"><link name="a"/><link name="b"/><joint name="f" '
                      'type="fixed"><parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(InputError) as info:
        form_graph(fixed_only)
    assert str(info.value) == (
        "no moving joint (revolute, continuous or prismatic) below the root link 'a': a fixed "
        "base has nothing to model; form it with --floating to model the root link as a free "
        "body")
