"""The independent Pinocchio model of a document (tests/pin_document.py) against published
test vectors, and against the model of robosym's converted Mechanism (tests/pinref.py).

Agreement of H, hG and rnea at random states for every YAML example proves the loaders'
frame conventions (DH / MDH / frame) and the moving of inertial data into body frames.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robosym.loaders import load_mechanism, load_mechanism_text
from robosym.loaders.document import parse_yaml
from tests.pin_document import build_model, rnea_gravity_inertia
from tests.pinref import closure_frames, model_from_mechanism

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
# floating_biped.yaml (a free-flyer base) is compared with this document model in
# tests/test_floating.py, in the free-flyer's q (nq = nv + 1)
DOCUMENT_EXAMPLES = sorted(p for p in EXAMPLES.glob("*.yaml") if p.name != "floating_biped.yaml")
QN = np.array([0.0, np.pi / 4, np.pi, 0.0, np.pi / 4, 0.0])


def puma() -> pin.Model:
    model, closures = build_model(parse_yaml((EXAMPLES / "puma560.yaml").read_text()))
    assert closures == []
    return model


def test_puma_gravity_vectors() -> None:
    model = puma()
    data = model.createData()
    g0 = pin.computeGeneralizedGravity(model, data, np.zeros(6))
    assert g0 == pytest.approx([0, 37.4837, 0.248929, 0, 0, 0], abs=1e-4)
    gn = pin.computeGeneralizedGravity(model, data, QN)
    assert gn == pytest.approx([0, 31.6399, 6.03514, 0, 0.0282528, 0], abs=1e-4)


def test_puma_inertia_matrix() -> None:
    # docs/DESIGN.md's "H(qn)[1,1] = 2.87535" is 1-based (joint 1), i.e. H[0, 0] here.
    H, _, _ = rnea_gravity_inertia(puma(), QN, np.zeros(6), np.zeros(6))
    assert H[0, 0] == pytest.approx(2.87535, abs=1e-5)


def test_gravity_identity_of_the_document_model() -> None:
    model = puma()
    q = np.random.default_rng(1).uniform(-2, 2, 6)
    H, g, tau = rnea_gravity_inertia(model, q, np.zeros(6), np.eye(6)[2])
    assert tau - g == pytest.approx(H[:, 2], abs=1e-12)


def random_states(n: int, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [tuple(rng.uniform(-2.0, 2.0, n) for _ in range(3)) for _ in range(count)]  # type: ignore[misc]


@pytest.mark.parametrize("path", DOCUMENT_EXAMPLES, ids=lambda p: p.name)
def test_loaded_mechanism_matches_the_document_model(path: Path) -> None:
    reference, _ = build_model(parse_yaml(path.read_text()))
    converted = model_from_mechanism(load_mechanism(path))
    assert converted.nv == reference.nv
    for q, v, a in random_states(reference.nv, 8, seed=len(path.name)):
        for x, y in zip(
            rnea_gravity_inertia(converted, q, v, a),
            rnea_gravity_inertia(reference, q, v, a),
            strict=True,
        ):
            assert np.max(np.abs(x - y)) < 1e-10


@pytest.mark.parametrize("path", DOCUMENT_EXAMPLES, ids=lambda p: p.name)
def test_closure_frames_match_the_document_model(path: Path) -> None:
    reference, ref_closures = build_model(parse_yaml(path.read_text()))
    mech = load_mechanism(path)
    converted = model_from_mechanism(mech)
    ours = closure_frames(mech)
    assert len(ours) == len(ref_closures)
    for q, _, _ in random_states(reference.nq, 4, seed=7):
        d_ref, d_our = reference.createData(), converted.createData()
        pin.forwardKinematics(reference, d_ref, q)
        pin.forwardKinematics(converted, d_our, q)
        for (kind, *ref_ends), (our_kind, *our_ends) in zip(ref_closures, ours, strict=True):
            assert kind == our_kind
            for (jr, Mr), (jo, Mo) in zip(ref_ends, our_ends, strict=True):
                world_ref = d_ref.oMi[jr] * Mr
                world_our = d_our.oMi[jo] * Mo
                assert np.max(np.abs(world_ref.homogeneous - world_our.homogeneous)) < 1e-12


def closing_configuration(path: Path, q0: np.ndarray) -> tuple[pin.Model, list, np.ndarray]:
    """Newton on the cut's position error (planar loops: x, y) from q0."""
    model, closures = build_model(parse_yaml(path.read_text()))
    ((_, (ja, Ma), (jb, Mb)),) = closures

    def error(q: np.ndarray) -> np.ndarray:
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        return ((data.oMi[ja] * Ma).translation - (data.oMi[jb] * Mb).translation)[:2]

    q = q0.astype(float)
    for _ in range(50):
        e = error(q)
        J = np.column_stack([(error(q + 1e-7 * ei) - e) / 1e-7 for ei in np.eye(len(q))])
        q = q - np.linalg.pinv(J) @ e
    return model, closures, error(q)


@pytest.mark.parametrize(
    ("name", "q0"),
    [
        ("fourbar.yaml", np.array([1.2, -0.6, -2.0])),
        ("fivebar.yaml", np.array([1.8, -1.6, 1.3, 1.6])),
    ],
)
def test_loop_examples_can_be_assembled(name: str, q0: np.ndarray) -> None:
    _, _, residual = closing_configuration(EXAMPLES / name, q0)
    assert np.max(np.abs(residual)) < 1e-10


def test_symbolic_mdh_and_frame_documents_match() -> None:
    text = """
name: mixed
geometry: mdh
gravity: [0.3, -9.0, 1.0]
parameters: {b1: 0.15, a2: 0.4, d3: 0.12, m: 1.3, c: 0.05}
links:
  - {name: l1, gamma: 0.3, b: b1, alpha: 0.2, a: 0.1, theta: 0.4, d: 0.2, mass: m,
     com: [c, 0.01, 0.02], inertia: {xx: 0.1, yy: 0.12, zz: 0.09, xy: 0.01, yz: -0.005}}
  - {name: l2, alpha: -1.5707963267948966, a: a2, theta: -0.3, mass: 2.0, com: ["-c", 0, 0.1],
     inertia: [[0.05, 0, 0.002], [0, 0.06, 0], [0.002, 0, 0.04]]}
  - {name: l3, type: prismatic, alpha: 1.5707963267948966, d: "-d3", theta: 0.7, mass: 0.5,
     com: [0, 0, "0.5*d3"], inertia: {xx: 0.01, yy: 0.01, zz: 0.002}}
  - {name: l4, parent: l1, gamma: 1.0, b: 0.05, alpha: 0.5, a: 0.2, mass: 0.7,
     com: [0.05, 0, 0], inertia: {xx: 0.003, yy: 0.004, zz: 0.005}}
"""
    frame_text = """
name: frames
geometry: frame
parameters: {x: 0.3, s0: 0.05}
links:
  - {name: l1, xyz: [0.1, x, 0.2], rpy: [0.3, -0.2, 1.1], axis: [1, 2, 3], offset: 0.25,
     mass: 1.5, com: [0.01, 0.02, 0.03], inertia: {xx: 0.02, yy: 0.03, zz: 0.025, xz: 0.001}}
  - {name: l2, type: prismatic, xyz: ["-x", 0, 0.1], rpy: [0, 1.5707963267948966, 0],
     axis: [0, 1, 1], offset: s0, mass: 0.8, com: [0, 0, 0.1],
     inertia: {xx: 0.01, yy: 0.01, zz: 0.004}}
"""
    dh_text = """
name: dh_tree
geometry: dh
parameters: {a1: 0.3, d2: 0.1}
links:
  - {name: l1, a: a1, alpha: 0.4, theta: 0.2, d: 0.05, mass: 2, com: [-0.1, 0.01, 0.02],
     inertia: {xx: 0.1, yy: 0.2, zz: 0.15, xy: 0.01}}
  - {name: l2, type: prismatic, d: "-d2", theta: 0.5, a: 0.2, alpha: -0.7, mass: 1,
     com: [0, 0.05, -0.1], inertia: {xx: 0.02, yy: 0.03, zz: 0.04}}
  - {name: l3, parent: l1, d: 0.3, a: 0.1, alpha: 1.2, theta: -0.4, mass: 0.5,
     com: [0.02, 0, 0], inertia: {xx: 0.004, yy: 0.005, zz: 0.006}}
"""
    for doc_text in (text, frame_text, dh_text):
        reference, _ = build_model(parse_yaml(doc_text))
        mech = load_mechanism_text(doc_text, "yaml", "t.yaml")
        assert mech.parameters and any(
            not b.origin_translation[k].is_numeric for b in mech.bodies for k in range(3)
        )
        converted = model_from_mechanism(mech)
        for q, v, a in random_states(reference.nv, 6, seed=3):
            for x, y in zip(
                rnea_gravity_inertia(converted, q, v, a),
                rnea_gravity_inertia(reference, q, v, a),
                strict=True,
            ):
                assert np.max(np.abs(x - y)) < 1e-10
