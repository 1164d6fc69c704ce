"""One Gauss–Newton step of a shooting MPC for the 7-DOF arm7.urdf with the printed derivatives
of its forward dynamics, beside the same step with Pinocchio's computeABADerivatives.

robosym forms the model with the forward dynamics and its derivatives (``form
--forward-dynamics --derivatives``) and prints, as one Python function, q̈ = FD(q, q̇, τ) and
∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ (``print --lang python --quantity FD,dFD_dq,dFD_dqd,dFD_dtau``).
The problem: from a state (q0, q̇0), T steps of semi-implicit Euler

    q̇ₖ₊₁ = q̇ₖ + h·FD(qₖ, q̇ₖ, uₖ),    qₖ₊₁ = qₖ + h·q̇ₖ₊₁,

controls u₀…u_{T−1} (joint torques), residuals rₖ = (qₖ − q_ref, w_v q̇ₖ) for k = 1…T and
w_u (uₖ − g(q0)) (g: the gravity torque), cost ½‖r‖².  One Gauss–Newton step
ΔU = −(JᵀJ)⁻¹Jᵀr from U = g(q0) repeated, J = ∂r/∂U propagated through the linearised
dynamics Aₖ = ∂xₖ₊₁/∂xₖ, Bₖ = ∂xₖ₊₁/∂uₖ (from dFD_dq, dFD_dqd, dFD_dtau).  The script
prints how far the two steps are apart, the cost before and after each, and how long the
T derivative evaluations took with each.

    PYTHONPATH=. python examples/mpc_step.py                 # T = 20, h = 10 ms
    PYTHONPATH=. python examples/mpc_step.py --horizon 5 --no-reduce
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
URDF = HERE / "arm7.urdf"
# (q, qd, tau) -> (qdd, dqdd/dq, dqdd/dqd, dqdd/dtau)
Derivatives = Callable[[np.ndarray, np.ndarray, np.ndarray],
                       tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def printed_derivatives(workdir: Path, reduce: bool = True) -> tuple[Derivatives, str]:
    """Form (and reduce) arm7's FD with its derivatives, print them as Python; the function
    and the printed header's operation count."""
    from robosym import Model

    with Model(f"sqlite:///{workdir / 'model.db'}") as m:
        m.form(str(URDF), forward_dynamics=True, derivatives=True)
        if reduce:
            m.reduce()
        code = m.print("python", ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"], name="arm7_fd")
    path = workdir / "arm7_fd.py"
    path.write_text(code)
    spec = importlib.util.spec_from_file_location("arm7_fd", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fn = module.arm7_fd

    def f(q: np.ndarray, qd: np.ndarray, tau: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        out = fn(q, qd=qd, tau=tau)
        return out["FD"], out["dFD_dq"], out["dFD_dqd"], out["dFD_dtau"]

    ops = next(line for line in code.splitlines() if "operations:" in line)
    return f, ops.lstrip("# ")


def pinocchio_derivatives() -> tuple[Derivatives, Callable[[np.ndarray], np.ndarray]]:
    """computeABADerivatives of Pinocchio's own model of the URDF, and its gravity torque."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()

    def f(q: np.ndarray, qd: np.ndarray, tau: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        pin.computeABADerivatives(model, data, q, qd, tau)
        Minv = np.triu(data.Minv)
        return (np.array(data.ddq), data.ddq_dq.copy(), data.ddq_dv.copy(),
                Minv + np.triu(Minv, 1).T)

    def gravity(q: np.ndarray) -> np.ndarray:
        return np.array(pin.computeGeneralizedGravity(model, data, q))

    return f, gravity


def gauss_newton_step(f: Derivatives, q0: np.ndarray, qd0: np.ndarray, U: np.ndarray,
                      q_ref: np.ndarray, h: float, w_v: float, w_u: float, u0: np.ndarray
                      ) -> tuple[np.ndarray, float, float]:
    """(ΔU, seconds spent in f, cost ½‖r‖² at U) of one Gauss–Newton step."""
    T, n = U.shape
    q, qd = q0.copy(), qd0.copy()
    dq = np.zeros((n, T * n))     # ∂qₖ/∂U
    dqd = np.zeros((n, T * n))    # ∂q̇ₖ/∂U
    res, jac = [], []
    spent = 0.0
    for k in range(T):
        t0 = time.perf_counter()
        qdd, A_q, A_qd, B = f(q, qd, U[k])
        spent += time.perf_counter() - t0
        dqdd = A_q @ dq + A_qd @ dqd
        dqdd[:, k * n:(k + 1) * n] += B
        qd = qd + h * qdd
        dqd = dqd + h * dqdd
        q = q + h * qd
        dq = dq + h * dqd
        res += [q - q_ref, w_v * qd]
        jac += [dq.copy(), w_v * dqd.copy()]
    for k in range(T):
        res.append(w_u * (U[k] - u0))
        J = np.zeros((n, T * n))
        J[:, k * n:(k + 1) * n] = w_u * np.eye(n)
        jac.append(J)
    r, J = np.concatenate(res), np.vstack(jac)
    step = -np.linalg.solve(J.T @ J, J.T @ r)
    return step.reshape(T, n), spent, 0.5 * float(r @ r)


def rollout_cost(f: Derivatives, q0: np.ndarray, qd0: np.ndarray, U: np.ndarray,
                 q_ref: np.ndarray, h: float, w_v: float, w_u: float, u0: np.ndarray) -> float:
    q, qd = q0.copy(), qd0.copy()
    c = 0.0
    for u in U:
        qd = qd + h * f(q, qd, u)[0]
        q = q + h * qd
        c += float((q - q_ref) @ (q - q_ref) + w_v**2 * qd @ qd)
    return 0.5 * (c + w_u**2 * float(((U - u0) ** 2).sum()))


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=int, default=20)
    ap.add_argument("--step", type=float, default=0.01)
    ap.add_argument("--no-reduce", action="store_true", help="print the formed model")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    n, T, h = 7, args.horizon, args.step
    q0 = rng.uniform(-1.0, 1.0, n)
    qd0 = rng.normal(scale=0.3, size=n)
    q_ref = q0 + rng.uniform(-0.3, 0.3, n)
    w_v, w_u = 0.1, 0.01
    pin_f, gravity = pinocchio_derivatives()
    u0 = gravity(q0)
    U = np.tile(u0, (T, 1))
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        rs_f, ops = printed_derivatives(Path(d), reduce=not args.no_reduce)
        t_make = time.perf_counter() - t0
    steps, spent, costs = {}, {}, {}
    for name, f in (("robosym", rs_f), ("pinocchio", pin_f)):
        for _ in range(2):  # the first call of each warms up
            steps[name], spent[name], c0 = gauss_newton_step(f, q0, qd0, U, q_ref, h, w_v, w_u,
                                                             u0)
        costs[name] = rollout_cost(f, q0, qd0, U + steps[name], q_ref, h, w_v, w_u, u0)
    diff = float(np.abs(steps["robosym"] - steps["pinocchio"]).max()
                 / np.abs(steps["pinocchio"]).max())
    print(f"arm7.urdf, horizon {T} x {h * 1000:g} ms; the printed FD + derivatives ({ops}) "
          f"formed{'' if args.no_reduce else ', reduced'} and printed in {t_make:.1f} s")
    print(f"cost at U0 (gravity torques): {c0:.6g}; after one Gauss-Newton step: robosym "
          f"{costs['robosym']:.6g}, Pinocchio {costs['pinocchio']:.6g}")
    print(f"the two steps differ by {diff:.2e} (max |difference| / max |step|)")
    print(f"{T} derivative evaluations: printed Python {spent['robosym'] * 1e3:.2f} ms "
          f"({spent['robosym'] / T * 1e6:.0f} us each), Pinocchio computeABADerivatives "
          f"{spent['pinocchio'] * 1e3:.2f} ms ({spent['pinocchio'] / T * 1e6:.0f} us each)")
    return {"diff": diff, "cost0": c0, "cost_robosym": costs["robosym"],
            "cost_pinocchio": costs["pinocchio"], "t_robosym": spent["robosym"],
            "t_pinocchio": spent["pinocchio"]}


if __name__ == "__main__":
    main()
