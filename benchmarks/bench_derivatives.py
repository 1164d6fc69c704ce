"""Derivatives of the dynamics (form --derivatives): the printed C against the CasADi
baseline (operations) and against Pinocchio C++'s analytic derivatives (time), and
``run --derivatives`` against ``run``, side by side in one run.

    python benchmarks/bench_derivatives.py [--states N] [--repeats R] [--only NAME ...]

Robots: examples/puma560.yaml, examples/arm7.urdf, example-robot-data's ur5_robot.urdf and
panda.urdf as the 7-DOF arm (``panda7``: its fingers fixed, as benchmarks/bench_run_time.py
has it; ``--only panda``: the fingers' mimic joint independent, 9 coordinates) and a random
7-DOF arm
(robosym.samples.random_mechanism(7, 7, revolute), general axes).  Joint friction is left
out on every side (the CasADi and Pinocchio functions have none).  For each:

* robosym: ``Model.form(derivatives=True, forward_dynamics=True)`` + ``Model.reduce()``
  (the ``run`` path), ``print("c", ["dP_dq", "dP_dqd"])`` and
  ``print("c", ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"])``;
* CasADi (benchmarks/casadi_baseline.py's textbook SX RNEA and CRBA of Pinocchio's model,
  benchmarks/casadi_aba.py's textbook SX ABA, checked against ``pin.aba`` to 1e-10):
  ``jacobian(rnea, [q, qd])`` for dP; for dFD ``jacobian(aba, [q, qd, tau])`` with FD itself
  (the baseline of the target) and, beside it, ``jacobian(solve(H, tau - rnea(q, qd, 0)),
  [q, qd, tau])`` (SX, CasADi's symbolic solve of the CRBA's H); ``cse`` and
  ``Function(..., {"cse": True})``, C by ``CodeGenerator``; its C text counted by
  casadi_baseline.count_ops (``*``, ``/``, binary ``+ -``, sin, cos), robosym's by its
  printed header (the same rule, docs/DESIGN.md §5);
* time: one C++ program (benchmarks/cpp/bench_derivatives.cpp; the printed C its own
  translation unit, no LTO) timing printed dP vs ``computeRNEADerivatives`` and printed dFD
  vs ``computeABADerivatives``, interleaved, best of R passes over N random states, ns per
  state, ``-O3 -march=native`` on both sides, Pinocchio's model built from robosym's
  Mechanism numbers (benchmarks/cpp/pin_model.hpp); cross-checked at state 0;
* ``robosym run`` and ``robosym run --derivatives`` of arm7.urdf as subprocesses: CPU
  seconds (user + sys) and wall seconds.

Prints Markdown.  The C++ object is cached in ``$TMPDIR/robosym-bench-cpp``.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import platform
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import casadi_aba as caba  # noqa: E402
import casadi_baseline as cb  # noqa: E402
from bench_eval_speed import (  # noqa: E402
    CACHE,
    CFLAGS,
    CPP,
    PIN_DEFINES,
    PREFIX,
    compiler_version,
    glue,
    log,
    model_text,
    pin_version,
    rel_error,
    run,
    write_states,
)

import robosym  # noqa: E402
from robosym import samples  # noqa: E402
from robosym.core.mechanism import Mechanism  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402

ERD = Path(pin.__file__).resolve().parents[4] / "share" / "example-robot-data" / "robots"
ROBOTS: dict[str, tuple[Any, str]] = {
    "puma560": (ROOT / "examples" / "puma560.yaml", "coupled"),
    "arm7": (ROOT / "examples" / "arm7.urdf", "coupled"),
    "ur5": (ERD / "ur_description" / "urdf" / "ur5_robot.urdf", "coupled"),
    "panda": (ERD / "panda_description" / "urdf" / "panda.urdf", "independent"),
    "random7": (None, "coupled"),
    "panda7": (ERD / "panda_description" / "urdf" / "panda.urdf", "fingers fixed"),
}
DEFAULT = ["puma560", "arm7", "ur5", "panda7", "random7"]


def mechanism(name: str) -> Mechanism:
    path, mimic = ROBOTS[name]
    if path is None:
        mech = samples.random_mechanism(7, 7, tree=False, prismatic_fraction=0.0)
    elif mimic == "fingers fixed":
        from bench_run_time import fixed_fingers

        with tempfile.TemporaryDirectory() as d:
            mech = load_mechanism(str(fixed_fingers(path, Path(d) / "panda7.urdf")))
    else:
        mech = load_mechanism(str(path))
    if mimic == "independent":
        from robosym.formation.mimic import independent

        mech = independent(mech)
    return cb.without_friction(mech)


def build_main() -> Path:
    """bench_derivatives.cpp compiled to an object once (cached by sources and flags)."""
    src = CPP / "bench_derivatives.cpp"
    cmd = ["g++", *CFLAGS, "-std=c++17", *PIN_DEFINES, f"-I{CPP}", f"-I{PREFIX / 'include'}",
           f"-I{PREFIX / 'include' / 'eigen3'}", "-c", str(src), "-o", "OUT"]
    key = hashlib.sha256((src.read_text() + (CPP / "states.h").read_text()
                          + (CPP / "pin_model.hpp").read_text()
                          + " ".join(cmd)).encode()).hexdigest()[:16]
    obj = CACHE / f"bench_derivatives-{key}.o"
    if not obj.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        log("  compiling the Pinocchio side (a few minutes) ...")
        tmp = obj.with_suffix(".tmp")
        run([str(tmp) if c == "OUT" else c for c in cmd])
        tmp.replace(obj)
    return obj


def casadi_ops(mech: Mechanism, work: Path) -> dict[str, dict[str, int]]:
    """Operations of CasADi's printed jacobians (dP: of the RNEA; dFD_aba: of the SX ABA,
    checked against pin.aba to 1e-10 first; dFD: of solve(H, τ − b))."""
    model = pin_from(mech)
    n = model.nv
    joints = [cb.Joint(model, i) for i in range(1, model.njoints)]
    g = [float(x) for x in cb.rnd(model.gravity.linear)]
    q, qd, qdd, tau = (ca.SX.sym(s, n) for s in ("q", "qd", "qdd", "tau"))
    qs, qds, qdds, taus = ([x[i] for i in range(n)] for x in (q, qd, qdd, tau))
    P = ca.vertcat(*[cb.sx(t) for t in cb.rnea(joints, g, qs, qds, qdds)])
    bias = ca.vertcat(*[cb.sx(t) for t in cb.rnea(joints, g, qs, qds, [0.0] * n)])
    H = ca.vertcat(*[ca.horzcat(*[cb.sx(x) for x in row]) for row in cb.crba(joints, qs)])
    dq, dqd = ca.jacobian(P, q), ca.jacobian(P, qd)
    fd = ca.solve(H, tau - bias)
    fq, fqd, ft = ca.jacobian(fd, q), ca.jacobian(fd, qd), ca.jacobian(fd, tau)
    caba.verify_aba(model)
    ab = ca.vertcat(*[cb.sx(x) for x in caba.aba(joints, g, qs, qds, taus)])
    aq, aqd, at = ca.jacobian(ab, q), ca.jacobian(ab, qd), ca.jacobian(ab, tau)
    out = {}
    for name, ins, outs in (("dP", [q, qd, qdd], [dq, dqd]),
                            ("dFD", [q, qd, tau], [fd, fq, fqd, ft]),
                            ("dFD_aba", [q, qd, tau], [ab, aq, aqd, at])):
        cse = ca.cse(outs)
        f = ca.Function(f"ca_{name}", ins, [ca.densify(x) for x in cse], {"cse": True})
        cg = ca.CodeGenerator(f"ca_{name}.c", {"with_header": False, "casadi_real": "double"})
        cg.add(f)
        code = cg.dump()
        (work / f"ca_{name}.c").write_text(code)
        out[name] = cb.count_ops(code, cb.casadi_body_name(code, f"ca_{name}"))
        # a check of the function itself against Pinocchio at one state
        rng = np.random.default_rng(1)
        x = [rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n)]
        data = model.createData()
        vals = [np.array(v) for v in f(*x)]
        if name == "dP":
            pin.computeRNEADerivatives(model, data, *x)
            refs = [data.dtau_dq, data.dtau_dv]
        else:
            pin.computeABADerivatives(model, data, *x)
            minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
            refs = [data.ddq, data.ddq_dq, data.ddq_dv, minv]
        for v, r in zip(vals, refs, strict=True):
            r = np.asarray(r)
            err = float(np.abs(v.reshape(r.shape) - r).max() / max(1.0, np.abs(r).max()))
            if err > 1e-8:
                raise SystemExit(f"CasADi {name} disagrees with Pinocchio: {err:.2e}")
    return out


def printed_ops(code: str) -> dict[str, int]:
    """The operations of a printed C function as its header counts them (docs/DESIGN.md §5:
    a division as a multiplication; the text counter cb.count_ops reads straight-line bodies
    only, and the C body holds the sin/cos kernel's #if and the solves' column loops)."""
    m = re.search(r"operations: mul (\d+), add (\d+), fn (\d+), total (\d+)", code)
    if m is None:
        raise SystemExit("no operation count in the printed header")
    return dict(zip(("mul", "add", "fn", "total"), map(int, m.groups()), strict=True))


def pin_from(mech: Mechanism) -> pin.Model:
    from tests.pinref import model_from_mechanism

    return model_from_mechanism(mech)


def one(name: str, work: Path, main_obj: Path, N: int, repeats: int, seed: int) -> dict[str, Any]:
    mech = mechanism(name)
    n = mech.n
    log(f"  {name}: robosym form + reduce ...")
    m = robosym.Model(str(work / "model.db"))
    t0 = time.perf_counter()
    formed = m.form(mech, replace=True, derivatives=True, forward_dynamics=True)
    t_form = time.perf_counter() - t0
    m.reduce()
    t_reduce = time.perf_counter() - t0 - t_form
    dp = m.print("c", ["dP_dq", "dP_dqd"])
    dfd = m.print("c", ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"])
    by_q = m.status().operations_by_quantity
    m.close()
    rs = {"dP": printed_ops(dp), "dFD": printed_ops(dfd)}
    log(f"  {name}: CasADi jacobians ...")
    t0 = time.perf_counter()
    ca_ops = casadi_ops(mech, work)
    t_casadi = time.perf_counter() - t0
    log(f"  {name}: C++ timing ...")
    src = "\n".join(["/* written by benchmarks/bench_derivatives.py */",
                     glue(dp, "rs_dp_impl", "rs_dp", ["dP_dq", "dP_dqd"]),
                     glue(dfd, "rs_dfd_impl", "rs_dfd", ["FD", "dFD_dq", "dFD_dqd", "dFD_dtau"],
                          {"tau": "qdd"})])
    (work / "glue.c").write_text(src)
    run(["gcc", *CFLAGS, "-std=c99", "-c", str(work / "glue.c"), "-o", str(work / "glue.o")])
    exe = work / "bench_derivatives"
    run(["g++", str(main_obj), str(work / "glue.o"), "-o", str(exe), f"-L{PREFIX / 'lib'}",
         f"-Wl,-rpath,{PREFIX / 'lib'}", "-lpinocchio_default", "-lm"])
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (N, n))
    qd = rng.normal(size=(N, n))
    qdd = rng.normal(size=(N, n))
    tau = rng.normal(scale=5.0, size=(N, n))
    (work / "model.txt").write_text(model_text(mech))
    write_states(work / "s.bin", q, qd, qdd)
    write_states(work / "t.bin", q, qd, tau)
    r = json.loads(run([str(exe), str(work / "model.txt"), str(work / "s.bin"),
                        str(work / "t.bin"), str(repeats)]))

    def err(a: str, b: str) -> float:
        return rel_error(r[a], r[b])

    errs = {"dP_dq": err("dP_dq", "dtau_dq"), "dP_dqd": err("dP_dqd", "dtau_dv"),
            "dFD_dq": err("dFD_dq", "ddq_dq"), "dFD_dqd": err("dFD_dqd", "ddq_dv"),
            "dFD_dtau": err("dFD_dtau", "Minv")}
    return {"name": name, "n": n, "t_form": t_form, "t_reduce": t_reduce,
            "t_casadi": t_casadi, "formed": formed.cost.total, "by_q": by_q, "rs": rs,
            "ca": ca_ops, "err": errs, **{k: v for k, v in r.items() if k.startswith("ns_")}}


def cli_run(path: Path, work: Path, derivatives: bool, k: int) -> tuple[float, float, str]:
    """(CPU s of the child, wall s, the printed header's operations) of ``robosym run`` into
    a fresh database (``k``: its number; a database that holds the model would be resumed)."""
    db = work / f"run{k}.db"
    out = work / f"run{k}.c"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "robosym", "run", str(path), "--db", str(db), "-o",
                    str(out), "-q", *(["--derivatives"] if derivatives else [])],
                   check=True, cwd=ROOT, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    ops = cb.header_ops(out.read_text())
    return cpu, wall, ops


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=5_000)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", nargs="*", default=DEFAULT, choices=list(ROBOTS))
    ap.add_argument("--no-run", action="store_true", help="skip the run timing")
    args = ap.parse_args(argv)
    main_obj = build_main()
    rows = []
    for name in args.only:
        with tempfile.TemporaryDirectory() as d:
            rows.append(one(name, Path(d), main_obj, args.states, args.repeats, args.seed))
    runs = []
    if not args.no_run:
        with tempfile.TemporaryDirectory() as d:
            log("  robosym run arm7.urdf, with and without --derivatives ...")
            for k, deriv in enumerate((False, True, False, True)):
                runs.append((deriv, *cli_run(ROOT / "examples" / "arm7.urdf", Path(d), deriv,
                                             k)))
    o: list[str] = []
    w = o.append
    w("### Derivatives of the dynamics: printed C vs CasADi (operations) and Pinocchio C++ "
      "(time)")
    w("")
    w(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), {compiler_version('gcc')}, Pinocchio "
      f"{pin_version()}, CasADi {ca.__version__}.  Command: `python "
      f"benchmarks/bench_derivatives.py`.  {args.states:,} random states (q uniform in "
      f"[−π, π], q̇, q̈ standard normal, τ normal with σ = 5, seed {args.seed}); one program, "
      f"the four candidates interleaved in each of {args.repeats} passes, ns per state = "
      f"best pass / N; `{' '.join(CFLAGS)}` on both sides.  Targets: printed C ≤ 0.3 × "
      "Pinocchio's time, operations ≤ 0.6 × CasADi's.")
    w("")
    w("| robot (n) | printed dP | `computeRNEADerivatives` | ratio | printed dFD | "
      "`computeABADerivatives` | ratio |")
    w("|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} ({r['n']}) | {r['ns_rs_dp']:.0f} | {r['ns_rnea_derivatives']:.0f} | "
          f"{r['ns_rs_dp'] / r['ns_rnea_derivatives']:.2f} | {r['ns_rs_dfd']:.0f} | "
          f"{r['ns_aba_derivatives']:.0f} | {r['ns_rs_dfd'] / r['ns_aba_derivatives']:.2f} |")
    w("")
    w("Operations of the printed C (robosym's: its header's count, docs/DESIGN.md §5; "
      "CasADi's: casadi_baseline.count_ops of its text; robosym's dFD includes FD, H, its "
      "LTDL factorization and the 3n column solves; CasADi's dFD includes FD):")
    w("")
    w("| robot | robosym dP_dq+dP_dqd | CasADi jacobian(rnea) | ratio | robosym FD+dFD | "
      "CasADi jacobian(aba) | ratio | CasADi jacobian(solve(H, τ − b)) | ratio | "
      "form / reduce / CasADi (s) |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        a, b = r["rs"], r["ca"]
        w(f"| {r['name']} | {a['dP']['total']:,} | {b['dP']['total']:,} | "
          f"{a['dP']['total'] / b['dP']['total']:.2f} | {a['dFD']['total']:,} | "
          f"{b['dFD_aba']['total']:,} | {a['dFD']['total'] / b['dFD_aba']['total']:.2f} | "
          f"{b['dFD']['total']:,} | {a['dFD']['total'] / b['dFD']['total']:.2f} | "
          f"{r['t_form']:.1f} / {r['t_reduce']:.1f} / {r['t_casadi']:.1f} |")
    w("")
    w("Cross-check at state 0 (max abs error / max(1, largest |entry|)): " + "; ".join(
        f"{r['name']} " + ", ".join(f"{k} {v:.1e}" for k, v in r["err"].items())
        for r in rows) + ".")
    if runs:
        best = {d: min(c for dd, c, _, _ in runs if dd == d) for d in (False, True)}
        ops = {d: next(o for dd, _, _, o in runs if dd == d) for d in (False, True)}
        w("")
        w(f"`robosym run examples/arm7.urdf` without and with `--derivatives` (a fresh database "
          f"each, {len(runs) // 2} times each, alternated), the best CPU s (user + sys of the "
          f"child): {best[False]:.1f} and {best[True]:.1f}, ratio "
          f"**{best[True] / best[False]:.2f}** (target ≤ 2); printed operations "
          f"{ops[False].split('total ')[1]} and {ops[True].split('total ')[1]}.")
    print("\n".join(o))


if __name__ == "__main__":
    main()
