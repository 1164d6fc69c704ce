"""Identification figures (issue 12): the regressor Y and the base regressor Yb.

    PYTHONPATH=. python benchmarks/bench_identification.py [ROBOT ...]

For each robot (default: PUMA 560, Stanford arm, UR5 of example-robot-data, arm7.urdf), in
one run: ``form --identification`` + ``reduce`` + ``base`` into a temporary database, each
timed; the operations of the printed Yb (and of Y) after the reduction (the printed code's
header count, docs/DESIGN.md §5) and of the formed Yb before it; the standard parameters
(14 n), b, and the numerical rank of Pinocchio's ``computeJointTorqueRegressor`` stacked
over 40 random states with the columns of Ia, Fv, Fc, Fo appended (``np.linalg.matrix_rank``).
Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from robosym import Model  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402


def robots() -> dict[str, str]:
    import pinocchio as pin

    erd = (Path(pin.__file__).resolve().parents[4] / "share" / "example-robot-data" / "robots")
    return {
        "puma560": str(ROOT / "examples" / "puma560.yaml"),
        "stanford_arm": str(ROOT / "examples" / "stanford_arm.yaml"),
        "ur5": str(erd / "ur_description" / "urdf" / "ur5_robot.urdf"),
        "arm7": str(ROOT / "examples" / "arm7.urdf"),
    }


def pinocchio_rank(path: str, states: int = 40, seed: int = 7) -> int:
    import pinocchio as pin
    from pinref import model_from_mechanism

    mech = load_mechanism(path)
    model = model_from_mechanism(mech)
    data = model.createData()
    n = mech.n
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(states):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n)
        Yp = pin.computeJointTorqueRegressor(model, data, q, qd, qdd)
        extra = np.hstack([np.diag(x) for x in (qdd, qd, np.sign(qd), np.ones(n))])
        rows.append(np.hstack([Yp, extra]))
    return int(np.linalg.matrix_rank(np.vstack(rows)))


def printed_ops(code: str) -> int:
    m = re.search(r"operations: mul (\d+), add (\d+), fn (\d+), total (\d+)", code)
    assert m is not None
    return int(m.group(4))


def measure(name: str, path: str) -> dict[str, object]:
    with tempfile.TemporaryDirectory() as tmp, Model(str(Path(tmp) / "m.db")) as m:
        t0 = time.perf_counter()
        m.form(path, identification=True)
        t1 = time.perf_counter()
        base = m.base()
        t2 = time.perf_counter()
        formed_yb = printed_ops(m.print("c", ["Yb"]))
        formed_p = printed_ops(m.print("c", ["P"]))
        t3 = time.perf_counter()
        m.reduce()
        t4 = time.perf_counter()
        yb = printed_ops(m.print("c", ["Yb"]))
        y = printed_ops(m.print("c", ["Y"]))
        n = m.info().n
    return {"robot": name, "n": n, "p": 14 * n, "b": base.b, "rank": pinocchio_rank(path),
            "form": t1 - t0, "base": t2 - t1, "reduce": t4 - t3,
            "ops_yb_formed": formed_yb, "ops_yb": yb, "ops_y": y, "ops_p_formed": formed_p}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("robots", nargs="*", help="names among puma560 stanford_arm ur5 arm7")
    args = ap.parse_args()
    table = robots()
    chosen = args.robots or list(table)
    print("| robot | n | standard p | base b | Pinocchio rank | form s | reduce s | base s "
          "| ops Yb formed | ops Yb reduced | ops Y reduced | ops P formed |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in chosen:
        r = measure(name, table[name])
        print(f"| {r['robot']} | {r['n']} | {r['p']} | {r['b']} | {r['rank']} "
              f"| {r['form']:.2f} | {r['reduce']:.2f} | {r['base']:.2f} "
              f"| {r['ops_yb_formed']} | {r['ops_yb']} | {r['ops_y']} | {r['ops_p_formed']} |",
              flush=True)


if __name__ == "__main__":
    main()
