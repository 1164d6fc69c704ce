"""Derivatives of a floating-base robot, measured: printed C against Pinocchio C++
(free-flyer), side by side in one program, for both formations of dP_dq, dP_dqd.

    python benchmarks/bench_floating_derivatives.py [ROBOT ...] [--states N] [--repeats R]

Robots (example-robot-data, benchmarks/bench_floating.FILES): solo12, anymal_c (default:
both).  For each, with its joint friction removed (Pinocchio's derivatives have none) and a
free-flyer base, and for each formation of the derivatives (the analytical recursion of
robosym/formation/rnea_derivatives.py, and forward-mode differentiation of the graph, the
formation used where the recursion does not apply):

* ``Model.form(..., derivatives=True, forward_dynamics=True)`` and ``reduce``; ``print
  --lang c`` of ``dP_dq, dP_dqd`` and of ``FD, dFD_dq, dFD_dqd, dFD_dtau``, compiled with gcc
  as their own translation unit (no LTO);
* one C++ program (benchmarks/cpp/bench_floating_derivatives.cpp) timing, interleaved in
  each of R passes over N random states (unit quaternions), ns per state = best pass / N:
  printed dP vs ``computeRNEADerivatives``, printed FD + dFD vs ``computeABADerivatives``;
  ``-O3 -march=native`` on both sides; the cross-check at state 0.

Prints Markdown.  The C++ object is cached in ``$TMPDIR/robosym-bench-cpp``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import tempfile
from pathlib import Path
from unittest import mock

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_eval_speed import (  # noqa: E402
    CFLAGS,
    PREFIX,
    compiler_version,
    glue,
    log,
    pin_version,
    rel_error,
    run,
)
from bench_floating import FILES, build_main, model_text, ops_of, robots_dir  # noqa: E402
from casadi_baseline import without_friction  # noqa: E402

import robosym  # noqa: E402
from robosym.formation import derivatives  # noqa: E402
from robosym.formation.floating import floating  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402

FORMATIONS = ("analytical recursion", "forward mode")


def printed(mech: object, formation: str, db: Path) -> tuple[str, str]:
    """The printed C of dP and of FD + dFD of ``mech`` formed by ``formation``, reduced."""
    with mock.patch.object(derivatives, "analytic",
                           derivatives.analytic if formation == FORMATIONS[0]
                           else (lambda mech, inputs: False)):
        m = robosym.Model(str(db))
        m.form(mech, replace=True, derivatives=True, forward_dynamics=True)
    m.reduce()
    dp = m.print("c", ["dP_dq", "dP_dqd"])
    dfd = m.print("c", ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"])
    m.close()
    return dp, dfd


def one(robot: str, formation: str, work: Path, main_obj: Path, N: int, repeats: int,
        seed: int) -> dict:  # type: ignore[type-arg]
    import pinocchio as pin

    path = robots_dir() / FILES[robot][0]
    mech = without_friction(floating(load_mechanism(str(path))))
    dp, dfd = printed(mech, formation, work / "model.db")
    src = "\n".join(["/* written by benchmarks/bench_floating_derivatives.py */",
                     glue(dp, "rs_dp_impl", "rs_dp", ["dP_dq", "dP_dqd"]),
                     glue(dfd, "rs_dfd_impl", "rs_dfd", ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"],
                          {"tau": "qdd"})])
    (work / "glue.c").write_text(src)
    run(["gcc", *CFLAGS, "-std=c99", "-c", str(work / "glue.c"), "-o", str(work / "glue.o")])
    exe = work / "bench_floating_derivatives"
    run(["g++", str(main_obj), str(work / "glue.o"), "-o", str(exe), f"-L{PREFIX / 'lib'}",
         f"-Wl,-rpath,{PREFIX / 'lib'}", "-lpinocchio_default", "-lm"])
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    nq, nv = model.nq, model.nv
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=(N, 4))
    quat /= np.linalg.norm(quat, axis=1)[:, None]
    q = np.hstack([rng.uniform(-1, 1, (N, 3)), quat, rng.uniform(-1, 1, (N, nq - 7))])
    v, a = rng.normal(size=(N, nv)), rng.normal(size=(N, nv))
    tau = rng.normal(scale=5.0, size=(N, nv))
    with open(work / "states.bin", "wb") as fh:
        fh.write(np.array([N, nq, nv], dtype=np.int32).tobytes())
        for x in (q, v, a, tau):
            fh.write(np.ascontiguousarray(x, dtype=np.float64).tobytes())
    (work / "model.txt").write_text(model_text(model, []))
    r = json.loads(run([str(exe), str(work / "model.txt"), str(work / "states.bin"),
                        str(repeats)]))

    def err(a: str, b: str) -> float:
        return rel_error(r[a], r[b])

    return {"name": robot, "nv": nv, "formation": formation,
            "ops": {"dP": ops_of(dp), "dFD": ops_of(dfd)},
            "err": {"dP_dq": err("dP_dq", "dtau_dq"), "dP_dqd": err("dP_dqd", "dtau_dv"),
                    "FD": err("FD", "ddq"), "dFD_dq": err("dFD_dq", "ddq_dq"),
                    "dFD_dqd": err("dFD_dqd", "ddq_dv"), "dFD_dtau": err("dFD_dtau", "Minv")},
            **{k: v for k, v in r.items() if k.startswith("ns_")}}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robots", nargs="*", default=["solo12", "anymal_c"])
    ap.add_argument("--states", type=int, default=5_000)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    main_obj = build_main("bench_floating_derivatives")
    rows = []
    for robot in args.robots:
        for formation in FORMATIONS:
            log(f"  {robot}, {formation} ...")
            with tempfile.TemporaryDirectory() as d:
                rows.append(one(robot, formation, Path(d), main_obj, args.states,
                                args.repeats, args.seed))
    o: list[str] = []
    w = o.append
    w("### Floating base: printed derivatives vs Pinocchio C++ (free-flyer)")
    w("")
    w(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), {compiler_version('gcc')}, Pinocchio "
      f"{pin_version()}.  Command: `python benchmarks/bench_floating_derivatives.py "
      f"{' '.join(args.robots)}`.  {args.states:,} random states (unit quaternions, joints "
      f"and base position uniform in [−1, 1], v, a standard normal, τ normal with σ = 5, "
      f"seed {args.seed}); joint friction removed; one program per formation, the four "
      f"candidates interleaved in each of {args.repeats} passes, ns per state = best pass / "
      f"N (Pinocchio's: the recursion's program; each ratio against its own program's); "
      f"`{' '.join(CFLAGS)}` on both sides.")
    w("")
    w("| robot (nv) | printed dP: recursion / forward mode | `computeRNEADerivatives` | "
      "ratios | printed FD + dFD: recursion / forward mode | `computeABADerivatives` | ratios "
      "| operations dP, FD + dFD: recursion / forward mode |")
    w("|---|---:|---:|---:|---:|---:|---:|---|")
    for robot in args.robots:
        a, f = (next(r for r in rows if r["name"] == robot and r["formation"] == x)
                for x in FORMATIONS)
        tot = {k: [r["ops"][k].split("total ")[1] for r in (a, f)] for k in ("dP", "dFD")}
        w(f"| {robot} ({a['nv']}) | {a['ns_rs_dp']:.0f} / {f['ns_rs_dp']:.0f} | "
          f"{a['ns_rnea_derivatives']:.0f} | {a['ns_rs_dp'] / a['ns_rnea_derivatives']:.2f} / "
          f"{f['ns_rs_dp'] / f['ns_rnea_derivatives']:.2f} | {a['ns_rs_dfd']:.0f} / "
          f"{f['ns_rs_dfd']:.0f} | {a['ns_aba_derivatives']:.0f} | "
          f"{a['ns_rs_dfd'] / a['ns_aba_derivatives']:.2f} / "
          f"{f['ns_rs_dfd'] / f['ns_aba_derivatives']:.2f} | {tot['dP'][0]}, {tot['dFD'][0]} / "
          f"{tot['dP'][1]}, {tot['dFD'][1]} |")
    w("")
    w("Cross-check at state 0 (max abs error / max(1, largest |entry|)): " + "; ".join(
        f"{r['name']} ({r['formation']}) " + ", ".join(f"{k} {e:.1e}"
                                                     for k, e in r["err"].items())
        for r in rows) + ".")
    print("\n".join(o))


if __name__ == "__main__":
    main()
