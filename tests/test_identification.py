"""Issue 12: joint friction and armature (F, H), the regressor Y, the base parameters.

References: Pinocchio 4.1 (``model.armature`` in crba and rnea; ``computeJointTorqueRegressor``;
the URDF parser's ``model.damping`` / ``model.friction``); the friction law
F = Fv q̇ + Fc sign(q̇) + Fo evaluated here with NumPy, independently of the graph.
"""

from __future__ import annotations

import copy
import ctypes
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from tests.pin_document import build_model
from tests.pinref import model_from_mechanism
from robosym import samples
from robosym.evaluate import State, evaluate_graph
from robosym.graph import PARAMETER
from robosym.loaders import load_mechanism, load_mechanism_text
from robosym.newton_euler import form_graph
from robosym.printing import PrintHeader, print_graph
from robosym.regressor import parameter_names
from tests.test_printing import GCC, c_parameters, c_signature, compile_c, run_python

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
ROBOTS = (Path(pin.__file__).resolve().parents[4] / "share" / "example-robot-data"
          / "robots")
TOL = 1e-9

# SCARA (RRPR) with friction and armature on every joint; Fv of joint 2 a named parameter.
FRICTION = [
    {"armature": 0.05, "friction": {"viscous": 0.8, "coulomb": 1.5, "offset": -0.2}},
    {"armature": 0.03, "friction": {"viscous": "fv2", "coulomb": 0.9}},
    {"armature": 0.4, "friction": {"viscous": 12.0, "coulomb": 7.0, "offset": 3.0}},
    {"friction": {"coulomb": 0.1}},
]


def scara_with_friction() -> dict:
    doc = yaml.safe_load((EXAMPLES / "scara.yaml").read_text())
    doc["parameters"] = {**doc.get("parameters", {}), "fv2": 0.6}
    for link, extra in zip(doc["links"], FRICTION, strict=True):
        link.update(copy.deepcopy(extra))
    return doc


def joint_arrays(doc: dict) -> tuple[np.ndarray, ...]:
    p = doc["parameters"]

    def num(x: object) -> float:
        return float(p[x]) if isinstance(x, str) else float(x)  # type: ignore[arg-type]

    ia = np.array([num(e.get("armature", 0.0)) for e in FRICTION])
    fv, fc, fo = (np.array([num(e["friction"].get(k, 0.0)) for e in FRICTION])
                  for k in ("viscous", "coulomb", "offset"))
    return ia, fv, fc, fo


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (count, n))
    qd = rng.normal(size=(count, n))
    qd[0, 1] = 0.0  # sign(0) = 0: no Coulomb torque on a joint at rest
    return q, qd, rng.normal(size=(count, n))


@pytest.mark.parametrize("p_form", ["recursive", "formula"])
def test_friction_and_armature_match_pinocchio(p_form: str) -> None:
    doc = scara_with_friction()
    mech = load_mechanism_text(yaml.safe_dump(doc), "yaml", "scara_friction.yaml")
    assert mech.warnings == []
    graph = form_graph(mech, p_form=p_form)
    model, _ = build_model(doc)
    ia, fv, fc, fo = joint_arrays(doc)
    model.armature = ia
    data = model.createData()
    n = mech.n
    q, qd, qdd = states(n, 4, 3)
    out = evaluate_graph(graph, n, 0, q, qd, qdd)
    for s in range(len(q)):
        friction = fv * qd[s] + fc * np.sign(qd[s]) + fo
        assert rel_err(out["F"][s], friction) <= TOL
        assert rel_err(out["H"][s], pin.crba(model, data, q[s])) <= TOL
        ref = pin.rnea(model, data, q[s], qd[s], qdd[s]) + friction
        assert rel_err(out["P"][s], ref) <= TOL
    # G and C do not see friction or armature
    model.armature = np.zeros(n)
    for s in range(len(q)):
        assert rel_err(out["G"][s], pin.computeGeneralizedGravity(model, data, q[s])) <= TOL
    # the named parameter acts: Fv2 doubled doubles the viscous term of joint 2
    two = evaluate_graph(graph, n, 0, q, qd, qdd, params={"fv2": 1.2})
    assert rel_err(two["F"][:, 1] - out["F"][:, 1], 0.6 * qd[:, 1]) <= TOL


def test_no_friction_no_F_and_no_sign_input() -> None:
    graph = form_graph(samples.puma560())
    assert not any(e.quantity == "F" for e in graph.elements)
    assert not any(v.input_kind == "sgn" for v in graph.variables)


def test_negative_friction_is_refused() -> None:
    doc = scara_with_friction()
    doc["links"][0]["friction"]["viscous"] = -1.0
    with pytest.raises(Exception, match="viscous"):
        load_mechanism_text(yaml.safe_dump(doc), "yaml", "bad.yaml")


@pytest.mark.skipif(not ROBOTS.is_dir(), reason="example-robot-data not installed")
def test_urdf_dynamics_is_pinocchios_damping_and_friction() -> None:
    path = ROBOTS / "z1_description" / "urdf" / "z1.urdf"
    mech = load_mechanism(str(path))
    model = pin.buildModelFromUrdf(str(path))
    assert np.any(model.damping) and np.any(model.friction)
    assert [b.viscous.const for b in mech.bodies] == pytest.approx(list(model.damping))
    assert [b.coulomb.const for b in mech.bodies] == pytest.approx(list(model.friction))
    graph = form_graph(mech)
    n = mech.n
    q, qd, qdd = states(n, 2, 5)
    out = evaluate_graph(graph, n, 0, q, qd, qdd)
    data = model.createData()
    for s in range(2):
        friction = model.damping * qd[s] + model.friction * np.sign(qd[s])
        ref = pin.rnea(model, data, q[s], qd[s], qdd[s]) + friction
        assert rel_err(out["P"][s], ref) <= TOL


def run_printed_c(code: str, tmp: Path, shapes: dict[str, tuple[int, ...]],
                  st: State) -> dict[str, np.ndarray]:
    """Compile printed C (strict flags) and call it per state; outputs by ``shapes``."""
    lib = compile_c(code, tmp, "ident")
    name, args = c_signature(code)
    fn = getattr(lib, name)
    fn.restype = None
    param = np.array([v for _, v in c_parameters(code)])
    outs: dict[str, list[np.ndarray]] = {a: [] for a in args if a in shapes}
    dbl = ctypes.POINTER(ctypes.c_double)
    for s in range(st.count):
        inputs = {"q": st.q[s], "qd": st.qd[s], "qdd": st.qdd[s], "sigma": None,
                  "param": param}
        call: list[object] = []
        keep: list[np.ndarray] = []
        for a in args:
            if a in shapes:
                arr = np.full(shapes[a], np.nan)
                outs[a].append(arr)
            elif inputs[a] is None or inputs[a].size == 0:  # type: ignore[union-attr]
                call.append(None)
                continue
            else:
                arr = np.ascontiguousarray(inputs[a], dtype=float)
            keep.append(arr)
            call.append(arr.ctypes.data_as(dbl))
        fn(*call)
    return {a: np.array(v) for a, v in outs.items()}


def test_printed_python_and_c_compute_sign_and_friction(tmp_path: Path) -> None:
    """The sign(q̇) input in each printer's prologue: Python (NumPy) and C agree with the
    friction law and Pinocchio, with sign(0) = 0."""
    doc = scara_with_friction()
    mech = load_mechanism_text(yaml.safe_dump(doc), "yaml", "scara_friction.yaml")
    graph, header = form_graph(mech), PrintHeader.from_mechanism(mech)
    model, _ = build_model(doc)
    ia, fv, fc, fo = joint_arrays(doc)
    model.armature = ia
    data = model.createData()
    n = mech.n
    q, qd, qdd = states(n, 3, 8)
    st = State(q, qd, qdd)
    friction = fv * qd + fc * np.sign(qd) + fo
    ref_p = np.array([pin.rnea(model, data, q[s], qd[s], qdd[s]) for s in range(3)]) + friction
    py = run_python(print_graph(graph, header, "python", ["F", "P"]), st)
    assert rel_err(py["F"], friction) <= TOL and rel_err(py["P"], ref_p) <= TOL
    for lang in ("text", "matlab", "cpp", "sympy"):
        assert "sgn2" in print_graph(graph, header, lang, ["F"])
    if GCC is None:
        pytest.skip("gcc not on PATH")
    c = print_graph(graph, header, "c", ["F", "P"])
    assert "(double)((qd[0] > 0.0) - (qd[0] < 0.0))" in c
    out = run_printed_c(c, tmp_path, {"F": (n,), "P": (n,)}, st)
    assert rel_err(out["F"], friction) <= TOL and rel_err(out["P"], ref_p) <= TOL
