"""Tests of robosym.loaders for YAML / JSON documents: conventions, parameters, validation.

Numerical agreement of the converted frames and inertias with an independent Pinocchio
model is in test_pin_document.py; URDF is in test_urdf.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym.core.mechanism import Lin, Mechanism
from robosym.errors import InputError
from robosym.loaders import load_mechanism, load_mechanism_text
from robosym.loaders.common import MAX_BYTES, MAX_LINKS
from robosym.loaders.document import parse_yaml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
BAD = Path(__file__).resolve().parent / "bad_inputs"
DOCUMENT_EXAMPLES = sorted(EXAMPLES.glob("*.yaml"))

# Every file in tests/bad_inputs and a fragment its one-line message must contain.
BAD_EXPECTED = {
    "alias_bomb.yaml": "more than",
    "angle_parameter.json": "link 1 ('a'): gamma: angles",
    "angle_parameter.yaml": "link 1 ('a'): alpha: angles",
    "asymmetric_inertia.yaml": "not symmetric",
    "bad_gravity.json": "gravity:",
    "bad_joint_type.yaml": "link 1 ('a'): type",
    "bad_number.urdf": "not a list of numbers",
    "bool_mass.json": "link 1 ('a'): mass",
    "closure_bad_type.yaml": "closure 1: type",
    "closure_same_body.yaml": "same body",
    "closure_unknown_body.yaml": "closure 1: b.body: unknown link 'ghost'",
    "cycle.json": "cycle",
    "cycle.urdf": "cycle",
    "cycle.yaml": "cycle",
    "duplicate_joint.urdf": "duplicate joint name 'j1'",
    "duplicate_joint.yaml": "duplicate joint name 'j'",
    "duplicate_link.json": "duplicate link name 'a'",
    "duplicate_link.urdf": "duplicate link name 'a'",
    "duplicate_link.yaml": "duplicate link name 'l1'",
    "empty.yaml": "document:",
    "entities.urdf": "DTD",
    "external_entity.urdf": "DTD",
    "frame_missing_axis.yaml": "'axis' is a required property",
    "huge_number.json": "link 1 ('a'): com.x",
    "huge_number.yaml": "link 1 ('a'): mass",
    "huge_origin.urdf": "exceeds",
    "indefinite_inertia.json": "not positive semi-definite",
    "indefinite_inertia.urdf": "not positive semi-definite",
    "indefinite_inertia.yaml": "not positive semi-definite",
    "inf_com.yaml": "link 1 ('a'): com.y: -inf is not a finite number",
    "inf_mass.urdf": "not a finite number",
    "infinity.json": "link 1 ('a'): com.y: inf is not a finite number",
    "link_named_base.yaml": "reserved",
    "mimic.urdf": "mimic of unknown joint 'j9'",
    "missing_child.urdf": "child link",
    "missing_name.urdf": "missing attribute 'name'",
    "nan.json": "link 1 ('a'): mass: nan is not a finite number",
    "nan_gravity.yaml": "gravity.z: nan",
    "nan_mass.yaml": "link 1 ('a'): mass: nan",
    "nan_origin.urdf": "nan is not a finite number",
    "negative_mass.json": "link 2 ('b'): mass: -0.5 is less than the minimum of 0",
    "negative_mass.urdf": "negative",
    "negative_mass.yaml": "link 3 ('l3'): mass: -1 is less than the minimum of 0",
    "negative_mass_parameter.yaml": "link 1 ('l1'): mass: mass -2 is negative",
    "non_string_key.yaml": "not a string",
    "not_a_mapping.yaml": "document:",
    "not_robot.urdf": "<robot>",
    "parent_after_child.yaml": "before its parent",
    "planar.urdf": "planar joints are not supported",
    "python_tag.yaml": "YAML",
    "revolute_offset_parameter.yaml": "link 1 ('a'): offset",
    "rpy_parameter.yaml": "link 1 ('a'): rpy.roll: angles",
    "self_parent.yaml": "cycle",
    "short_vector.urdf": "expected 3 numbers",
    "syntax_error.json": "JSON syntax error at line 1",
    "syntax_error.urdf": "XML syntax error",
    "syntax_error.yaml": "YAML syntax error at line",
    "two_parents.urdf": "child of joints",
    "two_roots.urdf": "several root links",
    "unknown_field.yaml": "lenght",
    "unknown_link.urdf": "unknown child link 'ghost'",
    "unknown_parameter.json": "unknown parameter 'm_missing'",
    "unknown_parameter.yaml": "link 1 ('a'): a: unknown parameter 'l2'",
    "unknown_parent.json": "link 1 ('a'): parent: unknown link 'torso'",
    "unknown_parent.yaml": "link 2 ('l2'): parent: unknown link 'nowhere'",
    "unknown_type.urdf": "unknown joint type 'ball'",
    "wrong_geometry.yaml": "geometry:",
    "zero_axis.urdf": "zero length",
    "zero_axis.yaml": "link 1 ('a'): axis",
}


def load_yaml(text: str) -> Mechanism:
    return load_mechanism_text(text, "yaml", "test.yaml")


def raises_one_line(text: str, fmt: str, fragment: str) -> str:
    with pytest.raises(InputError) as info:
        load_mechanism_text(text, fmt, f"test.{fmt}")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"test.{fmt}: ")
    assert fragment in message, message
    return message


def as_json(yaml_text: str) -> str:
    return json.dumps(parse_yaml(yaml_text))


# ---------------------------------------------------------------------------------------------
# Examples


@pytest.mark.parametrize("path", DOCUMENT_EXAMPLES, ids=lambda p: p.name)
def test_examples_load_with_parent_before_child(path: Path) -> None:
    mech = load_mechanism(path)
    assert mech.source_format == "yaml"
    assert mech.n >= 2
    for i, b in enumerate(mech.bodies):
        assert -1 <= b.parent < i
        assert np.allclose(b.origin_rotation @ b.origin_rotation.T, np.eye(3))
        assert np.isclose(np.linalg.norm(b.axis), 1.0)


def test_every_example_is_documented() -> None:
    readme = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    for path in EXAMPLES.iterdir():
        if path.suffix in {".yaml", ".urdf", ".json"}:
            assert path.name in readme


def test_puma_is_numeric_snapped_and_warns_about_triangle_inequality() -> None:
    mech = load_mechanism(EXAMPLES / "puma560.yaml")
    assert mech.n == 6 and mech.parameters == {}
    assert mech.joint_names == ["q1", "q2", "q3", "q4", "q5", "q6"]
    for b in mech.bodies:
        assert set(np.unique(b.origin_rotation)) <= {-1.0, 0.0, 1.0}
        assert b.mass.is_numeric
    # link 1 (m = 0, diag(0, 0.35, 0)) and link 3 break the triangle inequality: warnings only
    assert any(w.startswith("link 1 ('link1'): inertia") for w in mech.warnings)
    assert any(w.startswith("link 3 ('link3'): inertia") for w in mech.warnings)
    # body 2's origin: F_1 = Tx(0) Rx(pi/2), then Tz(0) Rz(0)
    assert np.array_equal(mech.bodies[1].origin_rotation, [[1, 0, 0], [0, 0, -1], [0, 1, 0]])


def test_planar_2r_keeps_every_parameter_symbolic() -> None:
    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    assert set(mech.parameters) == {"l1", "m1", "m2", "lc1", "lc2", "I1", "I2"}
    b1, b2 = mech.bodies
    assert b1.mass == Lin.of("m1") and b2.mass == Lin.of("m2")
    assert b1.com[0] == Lin.of("lc1") and b2.com[0] == Lin.of("lc2")
    assert b2.origin_translation[0] == Lin.of("l1")
    assert b1.inertia[2][2] == Lin.of("I1") and b2.inertia[2][2] == Lin.of("I2")
    assert np.allclose(mech.gravity, [0, -9.81, 0])
    assert mech.warnings == []


def test_closures_of_the_loop_examples() -> None:
    four = load_mechanism(EXAMPLES / "fourbar.yaml")
    (cut,) = four.closures
    assert (cut.kind, cut.body_a, cut.body_b) == ("revolute", 2, -1)
    # DH frame 3 = body frame 3 · Tx(0.3): the rocker's tip
    assert [x.const for x in cut.translation_a] == [0.3, 0.0, 0.0]
    assert [x.const for x in cut.translation_b] == [0.4, 0.0, 0.0]
    five = load_mechanism(EXAMPLES / "fivebar.yaml")
    (cut,) = five.closures
    assert (cut.body_a, cut.body_b) == (1, 3)
    assert [b.parent for b in five.bodies] == [-1, 0, -1, 2]


def test_torso_two_arms_is_a_tree() -> None:
    mech = load_mechanism(EXAMPLES / "torso_two_arms.yaml")
    assert [b.parent for b in mech.bodies] == [-1, 0, 1, 2, 0, 4, 5]
    assert mech.children(0) == [1, 4]


# ---------------------------------------------------------------------------------------------
# Conventions


DH_SYMBOLIC = """
name: dh_symbolic
geometry: dh
parameters: {a1: 0.3, d2: 0.1, m1: 2.0, c: 0.05}
links:
  - {name: l1, a: a1, alpha: 1.5707963267948966, mass: m1, com: [c, 0, "-2*c"],
     inertia: {xx: 0.1, yy: 0.2, zz: 0.15, xy: 0.01}}
  - {name: l2, type: prismatic, d: "-d2", theta: 0.5, mass: 1}
"""


def test_dh_moves_inertial_data_into_the_body_frame() -> None:
    mech = load_yaml(DH_SYMBOLIC)
    b1, b2 = mech.bodies
    # F_1 = Tx(a1) Rx(pi/2): com_b = Rx(pi/2)·(c, 0, -2c) + (a1, 0, 0) = (c + a1, 2c, 0)
    assert b1.com == (
        Lin.combine([(1, Lin.of("c")), (1, Lin.of("a1"))]),
        Lin.of("c").scale(2),
        Lin(),
    )
    I = np.array([[x.const for x in row] for row in b1.inertia])
    assert np.allclose(I, [[0.1, 0, 0.01], [0, 0.15, 0], [0.01, 0, 0.2]])
    # body 2: origin = F_1 · Tz(-d2) Rz(0.5), translation a1 e_x + Rx(pi/2)(0, 0, -d2)
    assert b2.joint_kind == "prismatic"
    assert b2.origin_translation == (Lin.of("a1"), Lin.of("d2"), Lin())
    assert np.allclose(b2.axis, [0, 0, 1])


def test_reference_forms() -> None:
    text = DH_SYMBOLIC.replace('"-2*c"', '" - 2.5e0 * c "')
    mech = load_yaml(text)
    assert mech.bodies[0].com[1] == Lin.of("c").scale(2.5)


def test_yaml_and_json_give_the_same_mechanism() -> None:
    a = load_yaml(DH_SYMBOLIC)
    b = load_mechanism_text(as_json(DH_SYMBOLIC), "json", "t.json")
    assert b.source_format == "json"
    for x, y in zip(a.bodies, b.bodies, strict=True):
        assert (
            x.com == y.com
            and x.inertia == y.inertia
            and x.origin_translation == y.origin_translation
        )
        assert np.array_equal(x.origin_rotation, y.origin_rotation)


def test_yaml_12_floats_are_numbers() -> None:
    mech = load_yaml("name: t\ngeometry: dh\nlinks:\n  - {name: a, mass: 2e0, d: 1E-1}\n")
    assert mech.bodies[0].mass == Lin(2.0)


def test_mdh_tree_parameters_and_frame_offsets() -> None:
    mech = load_yaml(
        "name: t\ngeometry: mdh\nlinks:\n"
        "  - {name: a, mass: 1, gamma: 1.5707963267948966, b: 0.2, a: 0.1, theta: 0.0, d: 0.3}\n"
    )
    (b,) = mech.bodies
    # Rz(pi/2) Tz(0.2) Tx(0.1) Tz(0.3): translation (0, 0.1, 0.5)
    assert [x.const for x in b.origin_translation] == pytest.approx([0.0, 0.1, 0.5])
    assert np.array_equal(b.origin_rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    frame = load_yaml(
        "name: t\ngeometry: frame\nparameters: {s: 0.2}\nlinks:\n"
        "  - {name: a, mass: 1, type: prismatic, axis: [0, 2, 0], offset: s}\n"
    )
    (b,) = frame.bodies
    assert np.array_equal(b.axis, [0, 1, 0])
    assert b.origin_translation == (Lin(), Lin.of("s"), Lin())


def test_default_parent_joint_names_and_gravity() -> None:
    mech = load_yaml(
        "name: t\ngeometry: dh\nlinks:\n  - {name: a, mass: 1}\n  - {name: b, mass: 1}\n"
    )
    assert [b.parent for b in mech.bodies] == [-1, 0]
    assert mech.joint_names == ["joint1", "joint2"]
    assert np.allclose(mech.gravity, [0, 0, -9.81])


def test_unused_parameter_is_a_warning() -> None:
    mech = load_yaml(
        "name: t\ngeometry: dh\nparameters: {k: 1.0}\nlinks:\n  - {name: a, mass: 1}\n"
    )
    assert mech.warnings == ["parameters: k not used"]


def test_load_mechanism_chooses_by_extension(tmp_path: Path) -> None:
    text = (EXAMPLES / "puma560.yaml").read_text()
    for suffix in (".yml", ".YAML"):
        p = tmp_path / f"puma{suffix}"
        p.write_text(text)
        assert load_mechanism(p).n == 6
    p = tmp_path / "puma.json"
    p.write_text(as_json(text))
    assert load_mechanism(str(p)).source_format == "json"


# ---------------------------------------------------------------------------------------------
# Validation


GOOD = (
    "name: t\ngeometry: dh\nlinks:\n"
    "  - {name: a, mass: 1}\n  - {name: b, mass: 1}\n  - {name: c, mass: 1}\n"
)

INVALID = [
    # (yaml text, fragment of the message); each also checked as JSON
    (
        GOOD.replace("{name: c, mass: 1}", "{name: c, mass: -1}"),
        "link 3 ('c'): mass: -1 is less than the minimum of 0",
    ),
    (
        GOOD.replace("mass: 1}\n  - {name: c", "mass: 1, parent: zz}\n  - {name: c"),
        "link 2 ('b'): parent: unknown link 'zz'",
    ),
    (GOOD.replace("{name: c, mass: 1}", "{name: a, mass: 1}"), "link 3 ('a'): duplicate link name 'a'"),
    (
        GOOD.replace("{name: a, mass: 1}", "{name: a, joint: j, mass: 1}").replace(
            "{name: b, mass: 1}", "{name: b, joint: j, mass: 1}"
        ),
        "link 2 ('b'): duplicate joint name 'j'",
    ),
    (GOOD.replace("{name: a, mass: 1}", "{name: a, mass: 1, parent: c}"), "cycle"),
    (
        GOOD.replace(
            "{name: a, mass: 1}", "{name: a, mass: 1, inertia: [[1, 0, 0], [0.5, 1, 0], [0, 0, 1]]}"
        ),
        "link 1 ('a'): inertia: inertia tensor",
    ),
    (
        GOOD.replace(
            "{name: a, mass: 1}", "{name: a, mass: 1, inertia: {xx: 1, yy: 1, zz: 1, xy: 2}}"
        ),
        "not positive semi-definite",
    ),
    (
        GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, alpha: al}"),
        "link 2 ('b'): alpha: angles and axes must be numbers",
    ),
    (GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, theta: th}"), "link 2 ('b'): theta: angles"),
    (
        GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, a: l9}"),
        "link 2 ('b'): a: unknown parameter 'l9'",
    ),
    (
        GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, a: 2e13}"),
        "link 2 ('b'): a: |2e+13| exceeds the limit 1e+12",
    ),
    (
        GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, a: '3 4'}"),
        "neither a number nor a parameter",
    ),
    (
        GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, com: [0, 0]}"),
        "link 2 ('b'): com: [0, 0] is too short",
    ),
    (
        GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, inertia: {xx: 1}}"),
        "link 2 ('b'): inertia",
    ),
    (
        GOOD.replace("geometry: dh", "geometry: dh\ngravity: [0, 0, 1, 2]"),
        "gravity: [0, 0, 1, 2] is too long",
    ),
    (GOOD.replace("geometry: dh\n", ""), "'geometry' is a required property"),
    (
        GOOD + "closures:\n  - {type: revolute, a: {body: c}, b: {body: nowhere}}\n",
        "closure 1: b.body: unknown link",
    ),
    (
        GOOD + "closures:\n  - {type: revolute, a: {body: c, rpy: [p, 0, 0]}, b: {body: base}}\n",
        "closure 1: a.rpy.roll: angles",
    ),
    (
        GOOD + "closures:\n  - {type: revolute, a: {body: c, xyz: [p, 0, 0]}, b: {body: base}}\n",
        "closure 1: a.xyz.x: unknown parameter 'p'",
    ),
]


@pytest.mark.parametrize("fmt", ["yaml", "json"])
@pytest.mark.parametrize(("text", "fragment"), INVALID)
def test_invalid_documents_raise_one_line(text: str, fragment: str, fmt: str) -> None:
    raises_one_line(text if fmt == "yaml" else as_json(text), fmt, fragment)


@pytest.mark.parametrize(
    ("fmt", "text", "fragment"),
    [
        ("yaml", GOOD.replace("{name: b, mass: 1}", "{name: b, mass: .nan}"), "link 2 ('b'): mass: nan"),
        (
            "yaml",
            GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, d: .inf}"),
            "link 2 ('b'): d: inf",
        ),
        (
            "yaml",
            GOOD.replace("{name: b, mass: 1}", "{name: b, mass: 1, alpha: -.Inf}"),
            "link 2 ('b'): alpha: -inf",
        ),
        (
            "json",
            '{"name": "t", "geometry": "dh", "links": [{"name": "a", "mass": NaN}]}',
            "link 1 ('a'): mass: nan",
        ),
        (
            "json",
            '{"name": "t", "geometry": "dh", "gravity": [0, 0, -Infinity], "links": []}',
            "gravity.z: -inf",
        ),
    ],
)
def test_non_finite_numbers(fmt: str, text: str, fragment: str) -> None:
    raises_one_line(text, fmt, fragment)


def test_negative_mass_through_a_parameter() -> None:
    raises_one_line(
        GOOD.replace("geometry: dh", "geometry: dh\nparameters: {m: -3}").replace(
            "{name: c, mass: 1}", "{name: c, mass: m}"
        ),
        "yaml",
        "link 3 ('c'): mass: mass -3 is negative",
    )


def test_too_many_links() -> None:
    links = "".join(f"  - {{name: l{i}, mass: 1}}\n" for i in range(MAX_LINKS + 1))
    raises_one_line(f"name: t\ngeometry: dh\nlinks:\n{links}", "yaml", "too many links")


def test_exactly_the_link_limit_is_accepted() -> None:
    links = [{"name": f"l{i}", "mass": 1} for i in range(MAX_LINKS)]
    text = json.dumps({"name": "t", "geometry": "dh", "links": links})
    assert load_mechanism_text(text, "json", "t.json").n == MAX_LINKS


def test_file_too_large(tmp_path: Path) -> None:
    p = tmp_path / "big.yaml"
    p.write_text(GOOD + "#" * (MAX_BYTES + 1))
    with pytest.raises(InputError, match=r"big\.yaml: file is"):
        load_mechanism(p)
    with pytest.raises(InputError, match="larger than the limit"):
        load_mechanism_text(p.read_text(), "yaml", "big.yaml")


def test_unreadable_and_unknown_files(tmp_path: Path) -> None:
    (tmp_path / "robot.txt").write_text(GOOD)
    with pytest.raises(InputError, match=r"unknown mechanism format '\.txt'"):
        load_mechanism(tmp_path / "robot.txt")
    with pytest.raises(InputError, match=r"missing\.yaml: no such file"):
        load_mechanism(tmp_path / "missing.yaml")
    (tmp_path / "latin.yaml").write_bytes(b"name: \xe9\n")
    with pytest.raises(InputError, match="not UTF-8"):
        load_mechanism(tmp_path / "latin.yaml")
    with pytest.raises(InputError, match="unknown mechanism format 'sdf'"):
        load_mechanism_text("", "sdf", "x")


def test_bad_inputs_corpus_is_complete() -> None:
    assert sorted(p.name for p in BAD.iterdir()) == sorted(BAD_EXPECTED)


@pytest.mark.parametrize("name", sorted(BAD_EXPECTED))
def test_bad_inputs_raise_one_line(name: str) -> None:
    with pytest.raises(InputError) as info:
        load_mechanism(BAD / name)
    message = str(info.value)
    assert "\n" not in message and len(message) < 400
    assert message.startswith(f"{name}: ")
    assert BAD_EXPECTED[name] in message, message


# ---------------------------------------------------------------------------------------------
# Robustness: whatever the input, a Mechanism or an InputError, never another exception

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-10, 10)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from(["base", "a", "b", "dh", "mdh", "frame", "revolute", "m", "-m", "x y"]),
    lambda kids: (
        st.lists(kids, max_size=4)
        | st.dictionaries(
            st.sampled_from(
                [
                    "name",
                    "geometry",
                    "links",
                    "mass",
                    "parent",
                    "a",
                    "alpha",
                    "d",
                    "theta",
                    "com",
                    "inertia",
                    "xx",
                    "yy",
                    "zz",
                    "axis",
                    "xyz",
                    "rpy",
                    "closures",
                    "body",
                    "type",
                    "parameters",
                    "gravity",
                    "m",
                ]
            ),
            kids,
            max_size=6,
        )
    ),
    max_leaves=30,
)


def load_or_input_error(text: str, fmt: str) -> None:
    try:
        load_mechanism_text(text, fmt, "fuzz")
    except InputError as e:
        assert "\n" not in str(e)


@settings(max_examples=100, deadline=None)
@given(json_values)
def test_random_documents_never_leak_other_exceptions(doc: object) -> None:
    load_or_input_error(json.dumps(doc), "json")


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 4000), st.text(max_size=5))
def test_mutated_example_text_never_leaks_other_exceptions(position: int, insert: str) -> None:
    text = (EXAMPLES / "torso_two_arms.yaml").read_text()
    position %= len(text)
    load_or_input_error(text[:position] + insert + text[position + len(insert) :], "yaml")


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10000), st.text(max_size=4))
def test_mutated_urdf_never_leaks_other_exceptions(position: int, insert: str) -> None:
    text = (EXAMPLES / "arm7.urdf").read_text()
    position %= len(text)
    load_or_input_error(text[:position] + insert + text[position + len(insert) :], "urdf")
