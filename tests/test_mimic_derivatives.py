"""Derivatives of a model with coupled mimic joints (form --derivatives, with and without
--forward-dynamics) in the independent coordinates, Pinocchio's
``buildModelFromUrdf(path, mimic=True)`` convention.

Pinocchio 4.1 runs rnea and crba on a mimic model but refuses aba, computeRNEADerivatives
and computeABADerivatives ("does not support Joint Mimic type"), so the references are
central differences of Pinocchio's own functions on the mimic model: P(q, q̇, q̈) = rnea
(+ the URDF friction, which robosym's P carries) and FD(q, q̇, τ) = crba⁻¹(τ − rnea(q, q̇, 0)
− friction) (crba on a fresh Data, see tests/test_mimic.py), and dFD_dtau = crba⁻¹; and, exactly,
Pinocchio's analytic derivatives of the model without mimic carried to the independent
coordinates by the chain rule (random trees with random couplings, the floating panda,
and the printed MATLAB/Octave, SymPy and C++ code of the URDF below, to 1e-9)."""

from __future__ import annotations

import ctypes
import dataclasses
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from robosym import Model, samples
from robosym.core.mechanism import Mimic
from robosym.errors import InputError
from robosym.evaluation.evaluate import evaluate_graph
from robosym.formation.mimic import coupled_parents, jacobian
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, print_graph
from robosym.printing.sympy_export import graph_to_sympy
from tests import pinref
from tests.pinref import urdf_friction
from tests.test_derivatives import GCC, _c_function
from tests.test_mimic import _JOINT, _LINK, PANDA, urdf, write
from tests.test_printers import OCTAVE, _run_octave_fd

H_STEP = 1e-6
TOL = 1e-6  # central differences: O(h²) truncation, O(ε/h) rounding


class PinMimic:
    """Pinocchio's P and FD of the mimic model (module docstring)."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.mech = load_mechanism(path)
        self.model = pin.buildModelFromUrdf(path, mimic=True)
        self.n = self.model.nv

    def P(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        tau = pin.rnea(self.model, self.model.createData(), q, qd, qdd)
        return tau + urdf_friction(self.path, self.mech, qd)

    def H(self, q: np.ndarray) -> np.ndarray:
        H = pin.crba(self.model, self.model.createData(), q)
        return np.triu(H) + np.triu(H, 1).T

    def FD(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.linalg.solve(self.H(q), tau - self.P(q, qd, np.zeros(self.n)))

    def reference(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray
                  ) -> dict[str, np.ndarray]:
        E = np.eye(self.n) * H_STEP

        def diff(f) -> np.ndarray:  # type: ignore[no-untyped-def]
            return np.array([(f(E[j]) - f(-E[j])) / (2 * H_STEP) for j in range(self.n)]).T

        return {"dP_dq": diff(lambda d: self.P(q + d, qd, qdd)),
                "dP_dqd": diff(lambda d: self.P(q, qd + d, qdd)),
                "dFD_dq": diff(lambda d: self.FD(q + d, qd, tau)),
                "dFD_dqd": diff(lambda d: self.FD(q, qd + d, tau)),
                "dFD_dtau": np.linalg.inv(self.H(q)),
                "FD": self.FD(q, qd, tau), "P": self.P(q, qd, qdd)}


def chain_rule(model: pin.Model, Jm: np.ndarray, c: np.ndarray, q: np.ndarray, qd: np.ndarray,
               qdd: np.ndarray, tau: np.ndarray, friction: bool = False
               ) -> dict[str, np.ndarray]:
    """Pinocchio's analytic derivatives of the model without mimic at q_f = J q + c carried
    to the independent coordinates (J constant, rows in Pinocchio's v order): ∂P'/∂q =
    Jᵀ dtau_dq J, ∂P'/∂q̇ = Jᵀ (dtau_dv + Fv) J at q̈_f = J q̈; H' = Jᵀ crba J, FD' =
    H'⁻¹(τ' − Jᵀ (nle + F)), ∂FD'/∂(q, q̇) = −H'⁻¹ Jᵀ (dtau_dq, dtau_dv + Fv) J at q̈_f =
    J FD', ∂FD'/∂τ' = H'⁻¹; friction: the model's URDF damping Fv and Coulomb friction,
    F = Fv q̇_f + Fc sign(q̇_f) (away from q̇_f = 0), else none."""
    data = model.createData()
    qf, qdf = pinref.pin_configuration(model, Jm @ q + c), Jm @ qd
    fv = np.diag(model.damping) if friction else np.zeros((model.nv, model.nv))
    fric = fv @ qdf + (np.asarray(model.friction) * np.sign(qdf) if friction else 0.0)
    pin.computeRNEADerivatives(model, data, qf, qdf, Jm @ qdd)
    ref = {"dP_dq": Jm.T @ data.dtau_dq @ Jm, "dP_dqd": Jm.T @ (data.dtau_dv + fv) @ Jm}
    H = np.triu(pin.crba(model, model.createData(), qf))
    Hc = Jm.T @ (H + np.triu(H, 1).T) @ Jm
    nle = pin.rnea(model, data, qf, qdf, np.zeros(model.nv)) + fric
    fd = np.linalg.solve(Hc, tau - Jm.T @ nle)
    pin.computeRNEADerivatives(model, data, qf, qdf, Jm @ fd)
    return ref | {"FD": fd, "dFD_dtau": np.linalg.inv(Hc),
                  "dFD_dq": -np.linalg.solve(Hc, Jm.T @ data.dtau_dq @ Jm),
                  "dFD_dqd": -np.linalg.solve(Hc, Jm.T @ (data.dtau_dv + fv) @ Jm)}


def _states(n: int, count: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return (*(rng.uniform(-1.5, 1.5, (count, n)) for _ in range(3)),
            rng.normal(scale=3.0, size=(count, n)))


def _check(out: dict[str, np.ndarray], ref: dict[str, np.ndarray], s: int = 0) -> None:
    for key, want in ref.items():
        err = np.abs(out[key][s] - want).max() / max(1.0, np.abs(want).max())
        assert err < TOL, (key, err)


def compare(path: str, states: int = 2, seed: int = 0) -> None:
    pm = PinMimic(path)
    graph = form_graph(pm.mech, derivatives=True, forward_dynamics=True)
    q, qd, qdd, tau = _states(pm.n, states, seed)
    out = evaluate_graph(graph, pm.n, 0, q, qd, qdd, tau=tau)
    for s in range(states):
        _check(out, pm.reference(q[s], qd[s], qdd[s], tau[s]), s)


def test_revolute_and_prismatic_mimics_equal_differences_of_pinocchio(tmp_path: Path) -> None:
    """A revolute mimic (k = −1.7, o = 0.3: inputs sin, cos(k·q₁)) and a prismatic mimic
    on another branch (k = 0.6, o = −0.05): every derivative and FD itself."""
    compare(write(tmp_path, urdf()))


def test_unit_multiplier_and_friction(tmp_path: Path) -> None:
    """k = 1, o = 0 (the source's own S, C) with URDF damping and Coulomb friction on the
    mimic joint: ∂F/∂q̇ = Jᵀ Fv J (away from q̇ = 0)."""
    text = urdf(mimic2='<mimic joint="j1"/>').replace(
        '<mimic joint="j1"/>', '<mimic joint="j1"/><dynamics damping="0.3" friction="0.2"/>')
    compare(write(tmp_path, text), seed=4)


def test_prismatic_mimic_of_a_revolute_source(tmp_path: Path) -> None:
    """j4 (prismatic) follows j1 (revolute) with k = 0.4: q₄ = 0.4·q₁ + o reads an input
    q₁ beside S₁, C₁, seeded too."""
    compare(write(tmp_path, urdf(mimic4='<mimic joint="j1" multiplier="0.4" offset="0.1"/>')),
            seed=2)


def test_a_joint_on_a_mimic_link_gets_the_coupled_parent(tmp_path: Path) -> None:
    """λ' of H' = JᵀHJ (the LTDL chains of the solve): j6 hangs on j4's link, j4 mimics
    j3 (another branch), so H'(j6, j3) ≠ 0 and j6's parent coordinate is j3, not j1 (its
    link's nearest independent ancestor); j5 (below j3) is a sibling of j6 in λ'."""
    j6 = _LINK.format(n="f", c="0.02 0 0.03", m=0.2, i=(0.002, 0.001, 0.002, 0, 0.0001, 0))
    j6 += _JOINT.format(n="j6", t="revolute", p="d", c="f", xyz="0 0.05 0.1", rpy="0.3 0 0",
                        ax="0 1 0", extra="")
    path = write(tmp_path, urdf(extra=j6))
    mech = load_mechanism(path)
    assert mech.coordinate_names == ["j1", "j3", "j5", "j6"]
    assert coupled_parents(mech) == [-1, 0, 1, 1]
    compare(path, seed=5)


@pytest.mark.skipif(not PANDA.is_file(), reason="example-robot-data not installed")
def test_panda_with_its_mimic_finger() -> None:
    compare(str(PANDA), states=1, seed=3)


def test_cli_run_eval_and_printed_python(tmp_path: Path) -> None:
    """run --derivatives --forward-dynamics (form + reduce), eval at CLI level (JSON), the
    printed Python and C (gcc) of the reduced model against the differences of Pinocchio."""
    path = write(tmp_path, urdf())
    db = f"sqlite:///{tmp_path / 'm.db'}"
    runner = CliRunner()
    res = runner.invoke(cli, ["run", path, "--db", db, "-q", "--derivatives",
                              "--forward-dynamics", "-o", str(tmp_path / "m.c")])
    assert res.exit_code == 0, res.output
    pm = PinMimic(path)
    q, qd, qdd, tau = (x[0] for x in _states(pm.n, 1, 8))
    ref = pm.reference(q, qd, qdd, tau)
    res = runner.invoke(cli, ["eval", "--db", db, "--json"] + [
        a for k, v in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau))
        for a in (f"--{k}", json.dumps(v.tolist()))])
    assert res.exit_code == 0, res.output
    got = {k: np.asarray(v)[None] for k, v in json.loads(res.output).items() if k in ref}
    assert set(got) == set(ref)
    _check(got, ref)
    with Model(db) as m:
        for quantities, inputs in ((["dP_dq", "dP_dqd"], {"qdd": qdd}),
                                   (["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"], {"tau": tau})):
            ns: dict[str, object] = {}
            py = m.print("python", quantities)
            exec(compile(py, "m.py", "exec"), ns)
            fname = re.search(r"^def (\w+)\(", py, re.M).group(1)  # type: ignore[union-attr]
            out = ns[fname](q[None], qd=qd[None], **{k: v[None] for k, v in inputs.items()})  # type: ignore[operator]
            _check({k: np.asarray(out[k]) for k in quantities},
                   {k: ref[k] for k in quantities})
        if GCC is None:
            return
        ptr = ctypes.POINTER(ctypes.c_double)
        n = pm.n
        fn = _c_function(m.print("c", ["dP_dq", "dP_dqd"]), tmp_path, "mimic_dp")
        outs = [np.full((n, n), np.nan) for _ in range(2)]
        ins = [np.ascontiguousarray(x) for x in (q, qd, qdd)]
        fn(*[x.ctypes.data_as(ptr) for x in ins], None, None, *[o.ctypes.data_as(ptr)
                                                                for o in outs])
        fd = _c_function(m.print("c", ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"]), tmp_path,
                         "mimic_dfd")
        outs += [np.full(n, np.nan)] + [np.full((n, n), np.nan) for _ in range(3)]
        ins = [np.ascontiguousarray(x) for x in (q, qd, tau)]
        fd(*[x.ctypes.data_as(ptr) for x in ins], None, *[o.ctypes.data_as(ptr)
                                                         for o in outs[2:]])
        names = ["dP_dq", "dP_dqd", "FD", "dFD_dq", "dFD_dqd", "dFD_dtau"]
        _check({k: o[None] for k, o in zip(names, outs, strict=True)}, {k: ref[k] for k in names})


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 7), st.booleans())
def test_random_trees_with_mimics_equal_pinocchio_by_the_chain_rule(seed: int, n: int,
                                                                     tree: bool) -> None:
    """A random robot (prismatic joints too) with two random couplings q_m = k·q_s + o
    (any source, also a later one): Pinocchio's analytic derivatives of the model without
    mimic at q_f = J q + c, carried to the independent coordinates by the chain rule
    (:func:`chain_rule`)."""
    full = samples.random_mechanism(seed, n, tree=tree, prismatic_fraction=0.4)
    rng = np.random.default_rng(seed)
    joints = rng.choice(n, size=3, replace=False)
    mimics = [Mimic(int(m), int(joints[2]), float(rng.uniform(-2, 2)) or 1.0,
                    float(rng.uniform(-0.5, 0.5))) for m in joints[:2]]
    mech = dataclasses.replace(full, mimics=mimics)
    model = pinref.model_from_mechanism(full)
    Jm = np.zeros((n, mech.n_coordinates))
    for i, row in enumerate(jacobian(mech)):
        for a, k in row:
            Jm[i, a] = k
    c = np.zeros(n)
    for m in mimics:
        c[m.joint] = m.offset
    graph = form_graph(mech, derivatives=True, forward_dynamics=True)
    q, qd, qdd, tau = _states(mech.n_coordinates, 2, seed)
    out = evaluate_graph(graph, mech.n_coordinates, 0, q, qd, qdd, tau=tau)
    for s in range(2):
        ref = chain_rule(model, Jm, c, q[s], qd[s], qdd[s], tau[s])
        for key, want in ref.items():
            err = np.abs(out[key][s] - want).max() / max(1.0, np.abs(want).max())
            assert err < 1e-9, (key, err)


@pytest.mark.skipif(not PANDA.is_file(), reason="example-robot-data not installed")
def test_floating_panda_with_its_mimic_finger_by_the_chain_rule() -> None:
    """A floating base with a mimic joint: the chain rule of the test above with
    J = diag(1₆, J) over Pinocchio's free-flyer model without mimic (tangent-space base
    columns), friction left out on both sides."""
    from robosym.formation.floating import floating
    from tests.test_derivatives import dataclasses_without_friction

    mech = floating(dataclasses_without_friction(load_mechanism(str(PANDA))))
    model = pin.buildModelFromUrdf(str(PANDA), pin.JointModelFreeFlyer())
    assert list(model.names[2:]) == mech.joint_names
    nv = mech.n_coordinates
    Jm = np.zeros((model.nv, nv))
    Jm[:6, :6] = np.eye(6)
    for i, row in enumerate(jacobian(mech)):
        for a, k in row:
            Jm[6 + i, 6 + a] = k
    c = np.zeros(mech.n)
    for m in mech.mimics:
        c[m.joint] = m.offset
    graph = form_graph(mech, derivatives=True, forward_dynamics=True)
    rng = np.random.default_rng(9)
    data = model.createData()
    for _ in range(2):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        qj = rng.uniform(-1, 1, nv - 6)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat, qj])
        v, a, tau = (rng.normal(size=nv) for _ in range(3))
        out = evaluate_graph(graph, nv, 0, q[None], v[None], a[None], tau=tau[None],
                             nq=nv + 1)
        qf = np.concatenate([q[:7], Jm[6:, 6:] @ qj + c])
        pin.computeRNEADerivatives(model, data, qf, Jm @ v, Jm @ a)
        ref = {"dP_dq": Jm.T @ data.dtau_dq @ Jm, "dP_dqd": Jm.T @ data.dtau_dv @ Jm}
        H = np.triu(pin.crba(model, model.createData(), qf))
        Hc = Jm.T @ (H + np.triu(H, 1).T) @ Jm
        fd = np.linalg.solve(Hc, tau - Jm.T @ pin.rnea(model, data, qf, Jm @ v, 0 * qf[1:]))
        pin.computeRNEADerivatives(model, data, qf, Jm @ v, Jm @ fd)
        ref |= {"FD": fd, "dFD_dtau": np.linalg.inv(Hc),
                "dFD_dq": -np.linalg.solve(Hc, Jm.T @ data.dtau_dq @ Jm),
                "dFD_dqd": -np.linalg.solve(Hc, Jm.T @ data.dtau_dv @ Jm)}
        for key, want in ref.items():
            err = np.abs(out[key][0] - want).max() / max(1.0, np.abs(want).max())
            assert err < 1e-9, (key, err)


def test_forward_dynamics_of_a_closed_chain_with_mimics_is_refused() -> None:
    """No file gives both (mimics come from URDF, closures from the documents), but a
    Mechanism in memory can: one line naming what, before anything is formed."""
    from tests.conftest import EXAMPLES

    mech = dataclasses.replace(load_mechanism(EXAMPLES / "fourbar.yaml"),
                               mimics=[Mimic(1, 0, 0.5, 0.0)])
    with pytest.raises(InputError, match="closed chain with coupled mimic joints"):
        form_graph(mech, forward_dynamics=True)


# -- the printed MATLAB/Octave, SymPy and C++ of a mimic model, to 1e-9 ----------------------

P_SIDE, FD_SIDE = ["dP_dq", "dP_dqd"], ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"]


@dataclasses.dataclass
class Printed:
    n: int
    states: tuple[np.ndarray, ...]  # q, qd, qdd, tau: 3 x n each
    ref: list[dict[str, np.ndarray]]  # at each state
    code: dict[str, list[str]]  # language: [P side, FD side]
    matrices: dict[str, Any]  # Model.to_sympy / graph_to_sympy of the P side (no FD there)


@pytest.fixture(scope="module", params=["formed", "reduced", "friction"])
def printed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
            ) -> Printed:
    """The test file's revolute + prismatic mimic URDF formed with --derivatives
    --forward-dynamics (in memory; or by the CLI's run, form + reduce, into a database; or,
    formed, with URDF damping and Coulomb friction on both mimic joints, k = −1.7 and 0.6:
    sign(q̇_f) = sign(k)·sign(q̇_s)), the printed code of each language (P side, FD side),
    and the exact reference of :func:`chain_rule` over Pinocchio's model without mimic at
    three states."""
    tmp = tmp_path_factory.mktemp("mimicprint")
    friction = request.param == "friction"
    m2, m4 = ('<mimic joint="j1" multiplier="-1.7" offset="0.3"/>',
              '<mimic joint="j3" multiplier="0.6" offset="-0.05"/>')
    path = write(tmp, urdf(m2 + '<dynamics damping="0.3" friction="0.2"/>',
                           m4 + '<dynamics damping="0.1" friction="0.4"/>') if friction
                 else urdf())
    mech = load_mechanism(path)
    model = pin.buildModelFromUrdf(path)  # without mimic: q_f = J q + c in its v order
    Jm = np.zeros((model.nv, mech.n_coordinates))
    c = np.zeros(model.nv)
    idx = [model.joints[model.getJointId(name)].idx_v for name in mech.joint_names]
    for i, row in enumerate(jacobian(mech)):
        for a, k in row:
            Jm[idx[i], a] = k
    for m in mech.mimics:
        c[idx[m.joint]] = m.offset
    langs = ("matlab", "sympy", "cpp")
    if request.param != "reduced":
        graph = form_graph(mech, derivatives=True, forward_dynamics=True)
        header = PrintHeader.from_mechanism(mech)
        code = {lang: [print_graph(graph, header, lang, qs) for qs in (P_SIDE, FD_SIDE)]
                for lang in langs}
        matrices = graph_to_sympy(graph, header, P_SIDE)
    else:
        db = f"sqlite:///{tmp / 'm.db'}"
        res = CliRunner().invoke(cli, ["run", path, "--db", db, "-q", "--derivatives",
                                       "--forward-dynamics", "-o", str(tmp / "m.c")])
        assert res.exit_code == 0, res.output
        with Model(db) as m:
            code = {lang: [m.print(lang, qs) for qs in (P_SIDE, FD_SIDE)] for lang in langs}
            matrices = m.to_sympy(P_SIDE)
    assert ("sgn1" in code["cpp"][1]) == friction  # sign(q̇₁) in FD (not in ∂P/∂q̇)
    n = mech.n_coordinates
    q, qd, qdd, tau = _states(n, 3, 17)
    return Printed(n, (q, qd, qdd, tau),
                   [chain_rule(model, Jm, c, *(x[s] for x in (q, qd, qdd, tau)), friction)
                    for s in range(3)], code, matrices)


def _exact(got: list[dict[str, np.ndarray]], printed: Printed, what: str) -> None:
    refs = printed.ref
    assert len(got) == len(refs)
    for s, (g, ref) in enumerate(zip(got, refs, strict=True)):
        assert set(g) == set(P_SIDE + FD_SIDE), what
        for key, have in g.items():
            want = ref[key]
            err = np.abs(np.reshape(have, want.shape) - want).max() / max(1.0, np.abs(want).max())
            assert err < 1e-9, (what, s, key, err)


@pytest.mark.skipif(OCTAVE is None, reason="octave-cli not on PATH (.ci/run installs it)")
def test_printed_matlab_in_octave(printed: Printed, tmp_path: Path) -> None:
    """Both printed function files run in octave-cli (the P side's sigma and param, the FD
    side's param left out)."""
    n = printed.n
    q, qd, qdd, tau = printed.states
    p_code, fd_code = printed.code["matlab"]
    assert p_code.startswith("function [dP_dq, dP_dqd] = mim(q, qd, qdd, sigma, param)\n")
    assert fd_code.startswith("function [FD, dFD_dq, dFD_dqd, dFD_dtau] = mim(q, qd, tau, "
                              "param)\n")
    for d in ("p", "fd"):
        (tmp_path / d).mkdir()
    p = _run_octave_fd(p_code, tmp_path / "p", list(zip(q, qd, qdd, strict=True)),
                       [(k, n, n) for k in P_SIDE])
    fd = _run_octave_fd(fd_code, tmp_path / "fd", list(zip(q, qd, tau, strict=True)),
                        [("FD", n, 1)] + [(k, n, n) for k in FD_SIDE[1:]])
    _exact([a | b for a, b in zip(p, fd, strict=True)], printed, "octave")


def test_printed_sympy_statements(printed: Printed) -> None:
    """The printed SymPy module's statements run with every input symbol a sympy.Float (no
    lambdify): the P and the FD side at each state."""
    pytest.importorskip("sympy")
    from tests.test_closed_derivatives import _sympy_numeric

    q, qd, qdd, tau = printed.states
    p_code, fd_code = printed.code["sympy"]
    assert "    {'dP_dq': 3 x 3, 'dP_dqd': 3 x 3} (the chosen ones)" in p_code  # the docstring
    got = []
    for s in range(len(q)):
        values = {f"{a}{i + 1}": float(x[s][i]) for a, x in
                  (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)) for i in range(printed.n)}
        got.append(_sympy_numeric(p_code, values) | _sympy_numeric(fd_code, values))
    _exact(got, printed, "sympy")
    # the same P side as SymPy matrices in memory (to_sympy), at the numbers by xreplace
    import sympy

    assert set(printed.matrices) == set(P_SIDE)
    for s in range(len(q)):
        at = {sympy.Symbol(f"{a}{i + 1}", real=True): sympy.Float(float(x[s][i])) for a, x in
              (("q", q), ("qd", qd), ("qdd", qdd)) for i in range(printed.n)}
        for key, mat in printed.matrices.items():
            want = printed.ref[s][key]
            err = np.abs(np.array(mat.xreplace(at).evalf(), dtype=float) - want).max()
            assert err / max(1.0, np.abs(want).max()) < 1e-9, ("to_sympy", s, key, err)


def test_printed_cpp_p_and_fd_derivatives(printed: Printed, tmp_path: Path) -> None:
    """The printed C++/Eigen dP_dq, dP_dqd (q, qd, qdd, sigma) and FD, dFD_dq, dFD_dqd,
    dFD_dtau (q, qd, tau) compiled with g++ and run at each state."""
    from tests.test_printers import EIGEN, GXX, _run_cpp_fd

    if GXX is None or EIGEN is None:
        pytest.skip("g++ or the cmeel-eigen headers missing")
    n = printed.n
    q, qd, qdd, tau = printed.states
    p_code, fd_code = printed.code["cpp"]
    assert "// 0-based, n = 3: dP_dq(i, j), dP_dqd(i, j); every output" in p_code
    (tmp_path / "p").mkdir()
    p = _run_cpp_fd(p_code, tmp_path / "p", list(zip(q, qd, qdd, strict=True)),
                    [(k, n, n) for k in P_SIDE], third="qdd")
    fd = _run_cpp_fd(fd_code, tmp_path, list(zip(q, qd, tau, strict=True)),
                     [("FD", n, 1)] + [(k, n, n) for k in FD_SIDE[1:]])
    _exact([a | b for a, b in zip(p, fd, strict=True)], printed, "c++")
