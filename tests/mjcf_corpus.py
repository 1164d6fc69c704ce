"""The MJCF corpus and MuJoCo as the reference, for tests/test_mjcf.py and
benchmarks/bench_mjcf.py.

``corpus()``: gymnasium's ``envs/mujoco/assets/*.xml`` and dm_control's ``suite/*.xml`` (those
installed), with MuJoCo's number of dofs.  ``reference(model, qpos, qvel, qacc)``: MuJoCo's
mass matrix (``mj_fullM`` after ``mj_forward``), ``qfrc_bias`` at q̇ = 0 (G) and at q̇, the
inverse dynamics M·q̈ + qfrc_bias and ``qfrc_damper``.  ``compare(...)``: robosym's formed
graph evaluated at the same states (mapped by :class:`robosym.loaders.mjcf_state.Coordinates`)
against those, relative 1e-9.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

TOL = 1e-9
HAVE_MUJOCO = importlib.util.find_spec("mujoco") is not None


def _package_dir(name: str) -> Path | None:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)))


GYM = _package_dir("gymnasium")
DMC = _package_dir("dm_control")
GYM_ASSETS = GYM / "envs" / "mujoco" / "assets" if GYM else None
DMC_SUITE = DMC / "suite" if DMC else None
CMU_HUMANOID = DMC_SUITE / "humanoid_CMU.xml" if DMC_SUITE else None
DOG = DMC_SUITE / "dog.xml" if DMC_SUITE else None


@dataclass(frozen=True)
class Entry:
    id: str      # "gymnasium/ant.xml"
    path: Path
    nv: int      # MuJoCo's dofs


def corpus() -> list[Entry]:
    """Every gymnasium asset and dm_control suite model that MuJoCo compiles, sorted."""
    if not HAVE_MUJOCO:
        return []
    import mujoco

    out = []
    for label, folder in (("gymnasium", GYM_ASSETS), ("dm_control", DMC_SUITE)):
        if folder is None or not folder.is_dir():
            continue
        for path in sorted(folder.glob("*.xml")):
            if "<mujoco" not in path.read_text(errors="replace"):
                continue
            previous = mujoco.get_mju_user_warning()
            mujoco.set_mju_user_warning(lambda _msg: None)
            try:
                nv = mujoco.MjModel.from_xml_path(str(path)).nv
            except ValueError:
                continue
            finally:
                mujoco.set_mju_user_warning(previous)
            out.append(Entry(f"{label}/{path.name}", path, int(nv)))
    return out


def compile_quietly(path: Path) -> Any:
    import mujoco

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda _msg: None)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    finally:
        mujoco.set_mju_user_warning(previous)


def full_mass_matrix(model: Any, data: Any) -> np.ndarray:
    import mujoco

    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)          # MuJoCo ≥ 3.3: (m, d, dst)
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)       # older: (m, dst, qM)
    return M


def reference(model: Any, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray
              ) -> dict[str, np.ndarray]:
    """MuJoCo's M, G = qfrc_bias(q̇ = 0), bias = qfrc_bias(q̇), M·q̈ + bias, qfrc_damper."""
    import mujoco

    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    M = full_mass_matrix(model, d)
    G = d.qfrc_bias.copy()
    d.qvel[:] = qvel
    mujoco.mj_forward(model, d)
    bias = d.qfrc_bias.copy()
    return {"M": M, "G": G, "bias": bias, "inverse": M @ qacc + bias,
            "damper": d.qfrc_damper.copy()}


def random_states(model: Any, count: int, seed: int, identity_first: bool = True
                  ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(qpos, qvel, qacc): hinge and slide joints at qpos0 + U(−1, 1), free joints at a random
    position and a random unit quaternion (the first state at the identity orientation when
    ``identity_first``), qvel and qacc U(−1, 1)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        qpos = np.asarray(model.qpos0, dtype=float) + rng.uniform(-1, 1, model.nq)
        for j in range(model.njnt):
            if int(model.jnt_type[j]) == 0:
                a = int(model.jnt_qposadr[j])
                quat = (np.array([1.0, 0.0, 0.0, 0.0]) if k == 0 and identity_first
                        else rng.normal(size=4))
                qpos[a + 3:a + 7] = quat / np.linalg.norm(quat)
        out.append((qpos, rng.uniform(-1, 1, model.nv), rng.uniform(-1, 1, model.nv)))
    return out


def _close(key: str, got: np.ndarray, want: np.ndarray, state: int, floor: float) -> float:
    """|got − want| ≤ 1e-9 · max(|want|, floor) (the floor: for a quantity that vanishes,
    1e-6 of the state's largest reference entry)."""
    scale = max(float(np.abs(want).max(initial=0.0)), floor)
    err = float(np.abs(got - want).max(initial=0.0))
    assert err <= TOL * scale, (key, state, err, scale)
    return err / scale


def compare(mech: Any, graph: Any, model: Any,
            states: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> dict[str, float]:
    """robosym's graph of ``mech`` (read from ``model``) against MuJoCo at ``states``: H
    (with the armature) = M, G = qfrc_bias at q̇ = 0, V = qfrc_bias − G, P − F =
    M·q̈ + qfrc_bias, the viscous part of F = −qfrc_damper; the rows of left-out free objects
    uncoupled in M.  Returns the largest relative error of each."""
    from robosym.evaluation.evaluate import evaluate_graph
    from robosym.loaders.mjcf_state import Coordinates

    co = Coordinates.of(model)
    dofs = list(co.dofs)
    q = np.array([co.q(s[0]) for s in states])
    v = np.array([co.v(s[0], s[1]) for s in states])
    vd = np.array([co.vd(*s) for s in states])
    out = evaluate_graph(graph, mech.n_coordinates, 0, q, v, vd, nq=mech.nq)
    worst: dict[str, float] = {}
    rest = [d for d in range(model.nv) if d not in set(dofs)]
    fc = np.array([0.0] * mech.v_offset + [b.coulomb.const for b in mech.bodies])
    for i, (qpos, qvel, _) in enumerate(states):
        ref = reference(model, *states[i])
        H, G, P = (out[k][i] for k in ("H", "G", "P"))
        V = np.einsum("ijk,j,k->i", out["C"][i], v[i], v[i])  # q̇ᵀCq̇
        F = out["F"][i] if "F" in out else np.zeros(len(dofs))
        got = {
            "H": co.mass_matrix(qpos, H),
            "G": co.force(qpos, G),
            "V": co.bias(qpos, qvel, H, V, G) - co.force(qpos, G),
            "P": co.force(qpos, P - F),
            "Fv": F - fc * np.sign(v[i]),
        }
        want = {
            "H": ref["M"][np.ix_(dofs, dofs)],
            "G": ref["G"][dofs],
            "V": (ref["bias"] - ref["G"])[dofs],
            "P": ref["inverse"][dofs],
            "Fv": -ref["damper"][dofs],
        }
        floor = 1e-6 * max(float(np.abs(x).max(initial=0.0)) for x in want.values()) + 1e-300
        for key in got:
            worst[key] = max(worst.get(key, 0.0), _close(key, got[key], want[key], i, floor))
        if rest:  # left-out free objects: uncoupled from the model's coordinates in M
            assert not np.any(ref["M"][np.ix_(dofs, rest)])
    return worst
