"""End-to-end identification of a planar 2R arm with joint friction and rotor inertia.

    PYTHONPATH=. python examples/identify.py [--noise 0.05] [--plot torques.png]

1. Form the identification model (``form --identification``: 14 standard parameters per
   joint) of examples/planar_2r.yaml with friction and armature added, and its base
   parameters (``robosym base``): β = π_b + K π_d, P = Yb β.
2. Simulate an excitation trajectory (a finite Fourier series per joint), the torques of
   the robot with *known* parameters — P = Y π_true, friction included — and add Gaussian
   noise of standard deviation ``--noise`` (N·m).
3. Estimate β by least squares from Yb stacked over the samples, with the standard errors
   σ̂·sqrt(diag((WᵀW)⁻¹)), and compare with β_true = π_b + K π_d of the true parameters:
   exact (to 1e-6) without noise, within a few standard errors with it.
4. With matplotlib: measured against predicted torques, written to ``--plot``.
"""

from __future__ import annotations

import argparse
import copy
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent

# The true joint friction and armature (the "unknown" robot).
JOINTS = [
    {"armature": 0.02, "friction": {"viscous": 0.35, "coulomb": 0.8, "offset": 0.1}},
    {"armature": 0.01, "friction": {"viscous": 0.2, "coulomb": 0.5, "offset": -0.05}},
]


@dataclass
class Identification:
    names: list[str]          # base parameters (ZZ1R, ...)
    relations: list[str]      # ZZ1R = ZZ1 + Ia1 + M2, ...
    true: np.ndarray          # β of the true parameters
    estimate: np.ndarray      # least-squares β
    std: np.ndarray           # standard errors of the estimate
    measured: np.ndarray      # (samples, n) noisy torques
    predicted: np.ndarray     # (samples, n) Yb β̂
    t: np.ndarray


def robot_document() -> str:
    doc = yaml.safe_load((HERE / "planar_2r.yaml").read_text())
    for link, extra in zip(doc["links"], JOINTS, strict=True):
        link.update(copy.deepcopy(extra))
    return yaml.safe_dump(doc)


def trajectory(n: int, samples: int, seed: int) -> tuple[np.ndarray, ...]:
    """q, q̇, q̈ of a 5-harmonic Fourier series per joint over 10 s (0.1 Hz base)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 10.0, samples)
    w = 2 * np.pi * 0.1
    q, qd, qdd = (np.zeros((samples, n)) for _ in range(3))
    for j in range(n):
        for k in range(1, 6):
            a, b = rng.normal(scale=0.5 / k, size=2)
            wk = w * k
            q[:, j] += a / wk * np.sin(wk * t) - b / wk * np.cos(wk * t)
            qd[:, j] += a * np.cos(wk * t) + b * np.sin(wk * t)
            qdd[:, j] += -a * wk * np.sin(wk * t) + b * wk * np.cos(wk * t)
    return t, q, qd, qdd


def identify(noise: float = 0.05, samples: int = 1000, seed: int = 1,
             db: str | None = None) -> Identification:
    from robosym import Model
    from robosym.formation.regressor import parameter_names

    with tempfile.TemporaryDirectory() as tmp:
        mech_path = Path(tmp) / "planar_2r_friction.yaml"
        mech_path.write_text(robot_document())
        with Model(db or str(Path(tmp) / "identify.db")) as m:
            m.form(str(mech_path), identification=True, replace=True)
            base = m.base()
            nominal = m.info().options["parameters"]
            n = m.info().n
            pi_true = np.array([nominal[x] for x in parameter_names(n)])
            t, q, qd, qdd = trajectory(n, samples, seed)
            out = m.evaluate(q, qd, qdd)
    Y, Yb = out["Y"], out["Yb"]
    torque = Y @ pi_true  # the robot's torques, friction included (P = Y π)
    rng = np.random.default_rng(seed + 1)
    measured = torque + rng.normal(scale=noise, size=torque.shape) if noise else torque
    W = Yb.reshape(-1, base.b)
    estimate, *_ = np.linalg.lstsq(W, measured.reshape(-1), rcond=None)
    residual = measured.reshape(-1) - W @ estimate
    dof = max(1, W.shape[0] - W.shape[1])
    sigma2 = float(residual @ residual) / dof
    std = np.sqrt(np.maximum(sigma2, 0.0) * np.diag(np.linalg.inv(W.T @ W)))
    # β of the true parameters, from the stored relations
    value = dict(zip(parameter_names(n), pi_true, strict=True))
    true = np.array([sum(k * value[p] for p, k in terms) for terms in base.relations])
    return Identification(base.names, base.lines(), true, estimate, std, measured,
                          (Yb @ estimate), t)


def report(r: Identification) -> str:
    lines = [f"{'base parameter':16} {'true':>12} {'estimate':>12} {'std error':>10}"]
    for name, a, b, s in zip(r.names, r.true, r.estimate, r.std, strict=True):
        lines.append(f"{name:16} {a:12.6f} {b:12.6f} {s:10.2e}")
    lines.append("relations (beta = pi_b + K pi_d):")
    lines += [f"  {x}" for x in r.relations]
    return "\n".join(lines)


def plot(r: Identification, path: str) -> bool:
    """Measured against predicted torques; False when matplotlib is not installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    n = r.measured.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.6 * n), sharex=True)
    for j, ax in enumerate(np.atleast_1d(axes)):
        ax.plot(r.t, r.measured[:, j], ".", ms=2, label="measured (with noise)")
        ax.plot(r.t, r.predicted[:, j], "-", lw=1, label="predicted Yb beta_hat")
        ax.set_ylabel(f"tau{j + 1} [N m]")
        ax.legend(loc="upper right", fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    fig.suptitle("planar 2R with friction: identified base parameters")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--noise", type=float, default=0.05, help="torque noise, N m (0: none)")
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--plot", help="PNG of measured vs predicted torques (needs matplotlib)")
    args = ap.parse_args(argv)
    r = identify(args.noise, args.samples, args.seed)
    print(report(r))
    err = np.abs(r.estimate - r.true)
    print(f"largest |estimate - true| = {err.max():.3g}; "
          f"largest error / std error = {np.max(err / np.maximum(r.std, 1e-300)):.3g}")
    if args.plot:
        print(f"plot: {args.plot}" if plot(r, args.plot) else "plot: matplotlib not installed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
