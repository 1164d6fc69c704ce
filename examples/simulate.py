"""Simulate the PUMA 560 with its printed forward dynamics, side by side with Pinocchio.

robosym forms the model with the forward dynamics (``form --forward-dynamics``), reduces it
and prints FD as a Python function qdd = f(q, qd, tau).  This script integrates
q̈ = FD(q, q̇, τ) with a fixed-step RK4 from rest at q0 under gravity, with the joints
lightly damped (τ = −d·q̇), and does the same integration with ``pinocchio.aba``; it prints
the largest difference between the two trajectories and, when matplotlib is there, plots the
joint angles into a PNG: out/simulate_puma560.png in the repository (out/ is ignored by git)
unless --png names another file.

    PYTHONPATH=. python examples/simulate.py                      # 2 s, h = 1 ms
    PYTHONPATH=. python examples/simulate.py --png /tmp/puma.png
    PYTHONPATH=. python examples/simulate.py --duration 0.05 --png none
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_PNG = HERE.parent / "out" / "simulate_puma560.png"  # out/ is in .gitignore
Rhs = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def printed_forward_dynamics(mechanism: Path, workdir: Path) -> Rhs:
    """Form, reduce and print FD of ``mechanism`` as Python; return qdd = f(q, qd, tau)."""
    from robosym import Model

    m = Model(f"sqlite:///{workdir / 'model.db'}")
    m.form(str(mechanism), forward_dynamics=True)
    m.reduce()
    code = m.print("python", ["FD"], name="forward_dynamics")
    path = workdir / "forward_dynamics.py"
    path.write_text(code)
    spec = importlib.util.spec_from_file_location("forward_dynamics", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fd = module.forward_dynamics

    def rhs(q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        out: np.ndarray = fd(q, qd=qd, tau=tau)["FD"]
        return out

    return rhs


def pinocchio_forward_dynamics(mechanism: Path) -> Rhs:
    """qdd = pin.aba(q, qd, tau) of the same mechanism (tests/pinref.py builds the model)."""
    import pinocchio as pin

    sys.path.insert(0, str(HERE.parent))
    from robosym.loaders import load_mechanism
    from tests import pinref

    mech = load_mechanism(mechanism)
    model = pinref.model_from_mechanism(mech)
    data = model.createData()

    def rhs(q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        out: np.ndarray = pin.aba(model, data, pinref.pin_configuration(model, q), qd, tau)
        return np.array(out)

    return rhs


def integrate(f: Rhs, q0: np.ndarray, duration: float, h: float, damping: float
              ) -> np.ndarray:
    """RK4 with fixed step h of q̈ = f(q, q̇, −d·q̇) from rest; returns q at every step."""
    steps = int(round(duration / h))
    q, qd = q0.astype(float), np.zeros_like(q0, dtype=float)

    def acc(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return f(q, qd, -damping * qd)

    out = [q.copy()]
    for _ in range(steps):
        k1q, k1v = qd, acc(q, qd)
        k2q, k2v = qd + 0.5 * h * k1v, acc(q + 0.5 * h * k1q, qd + 0.5 * h * k1v)
        k3q, k3v = qd + 0.5 * h * k2v, acc(q + 0.5 * h * k2q, qd + 0.5 * h * k2v)
        k4q, k4v = qd + h * k3v, acc(q + h * k3q, qd + h * k3v)
        q = q + h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        out.append(q.copy())
    return np.array(out)


def plot(t: np.ndarray, q: np.ndarray, q_ref: np.ndarray, path: Path) -> bool:
    """Joint angles against time (printed FD solid, Pinocchio dashed); False without
    matplotlib."""
    if importlib.util.find_spec("matplotlib") is None:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i in range(q.shape[1]):
        line, = ax.plot(t, q[:, i], label=f"q{i + 1}")
        ax.plot(t, q_ref[:, i], "--", color=line.get_color(), linewidth=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [rad]")
    ax.set_title("PUMA 560, RK4: printed forward dynamics (solid) and pinocchio.aba (dashed)")
    ax.legend(ncol=3, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--mechanism", type=Path, default=HERE / "puma560.yaml")
    ap.add_argument("--duration", type=float, default=2.0, help="seconds (default 2)")
    ap.add_argument("--step", type=float, default=1e-3, help="RK4 step h in s (default 1e-3)")
    ap.add_argument("--damping", type=float, default=1e-3, help="joint damping d in N·m·s/rad (the wrist inertias are 1e-4: keep it small for h)")
    ap.add_argument("--png", default=str(DEFAULT_PNG),
                    help="plot file ('none': no plot; default: out/simulate_puma560.png in "
                    "the repository)")
    args = ap.parse_args(argv)
    q0 = np.array([0.0, -0.3, 0.4, 0.5, 0.6, 0.7])
    with tempfile.TemporaryDirectory() as tmp:
        fd = printed_forward_dynamics(args.mechanism, Path(tmp))
        ref = pinocchio_forward_dynamics(args.mechanism)
        t0 = time.perf_counter()
        q = integrate(fd, q0, args.duration, args.step, args.damping)
        t1 = time.perf_counter()
        q_ref = integrate(ref, q0, args.duration, args.step, args.damping)
        t2 = time.perf_counter()
    diff = float(np.abs(q - q_ref).max())
    print(f"{len(q) - 1} RK4 steps of {args.step} s: printed FD {t1 - t0:.2f} s, "
          f"pinocchio.aba {t2 - t1:.2f} s; max |q - q_pin| = {diff:.3e} rad; "
          f"final q = {np.round(q[-1], 4).tolist()}")
    if args.png != "none":
        t = np.arange(len(q)) * args.step
        png = Path(args.png)
        png.parent.mkdir(parents=True, exist_ok=True)
        if plot(t, q, q_ref, png):
            print(f"plot: {args.png}")
        else:
            print("matplotlib is not installed: no plot")
    return {"max_diff": diff, "range": float(np.abs(q - q0).max())}


if __name__ == "__main__":
    main()
