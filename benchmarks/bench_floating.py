"""The floating base complete, measured: printed C against Pinocchio C++ (free-flyer), side
by side in one program, and the time and peak memory of the whole job.

    python benchmarks/bench_floating.py [ROBOT ...] [--states N] [--repeats R] [--keep DIR]

Robots (example-robot-data): solo12, anymal_c, talos_reduced (default: all three).  For each:

* ``robosym run --floating --forward-dynamics --coriolis-matrix --centroidal --frame FOOT...``
  (every foot) in a child process into a temporary database: wall time and peak resident
  memory (``/usr/bin/time -f %M``; targets ANYmal C ≤ 60 s, talos_reduced ≤ 120 s, ≤ 2 GB);
* from that reduced model ``print --lang c`` of ``FD``, of the feet's ``J:FOOT`` (one
  function) and of ``Ag``, compiled with gcc as their own translation unit (no LTO);
* one C++ program (benchmarks/cpp/bench_floating.cpp, Pinocchio header-only with its URDF
  parser, ``urdf::buildModel(path, JointModelFreeFlyer())``) timing, interleaved in each of R
  passes over N random states (unit quaternions), ns per state = best pass / N: printed FD vs
  ``aba``, printed feet Jacobians vs ``computeJointJacobians`` + ``updateFramePlacements`` +
  ``getFrameJacobian(LOCAL_WORLD_ALIGNED)`` per foot, printed Ag vs ``computeCentroidalMap``;
  ``-O3 -march=native`` on both sides; the cross-check at state 0.

``--keep DIR``: the models in DIR/ROBOT.db; one that is there already is reused (its ``run``
not timed again: the second table says "reused"), else it is run and kept.  For measuring
the printed code again without the slow ``run`` of talos_reduced.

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
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_eval_speed import (  # noqa: E402
    CACHE,
    CFLAGS,
    CPP,
    PIN_DEFINES,
    PREFIX,
    compiler_version,
    glue,
    log,
    pin_version,
    rel_error,
    run,
)

import robosym  # noqa: E402

FILES = {
    "solo12": ("solo_description/robots/solo12.urdf",
               ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
    "anymal_c": ("anymal_c_simple_description/urdf/anymal.urdf",
                 ["LF_FOOT", "LH_FOOT", "RF_FOOT", "RH_FOOT"]),
    "talos_reduced": ("talos_data/robots/talos_reduced.urdf",
                      ["left_sole_link", "right_sole_link"]),
}


def robots_dir() -> Path:
    import pinocchio

    return Path(pinocchio.__file__).resolve().parents[4] / "share" / "example-robot-data" / "robots"


def build_main(name: str = "bench_floating") -> Path:
    """benchmarks/cpp/NAME.cpp (with floating_model.hpp) compiled to an object once (cached
    by sources and flags)."""
    src = CPP / f"{name}.cpp"
    cmd = ["g++", *CFLAGS, "-std=c++17", *PIN_DEFINES, f"-I{CPP}", f"-I{PREFIX / 'include'}",
           f"-I{PREFIX / 'include' / 'eigen3'}", "-c", str(src), "-o", "OUT"]
    key = hashlib.sha256((src.read_text() + (CPP / "floating_model.hpp").read_text()
                          + " ".join(cmd)).encode()).hexdigest()[:16]
    obj = CACHE / f"{name}-{key}.o"
    if not obj.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        log("  compiling the Pinocchio side (a few minutes) ...")
        tmp = obj.with_suffix(".tmp")
        run([str(tmp) if c == "OUT" else c for c in cmd])
        tmp.replace(obj)
    return obj


def ops_of(code: str) -> str:
    return re.search(r"operations: (mul \d+, add \d+, fn \d+, total \d+)", code).group(1)  # type: ignore[union-attr]


def timed_run(path: Path, feet: list[str], db: Path, out: Path) -> tuple[float, int]:
    """``robosym run`` with every option of the floating base: (wall s, peak KB)."""
    cmd = ["/usr/bin/time", "-f", "%M", sys.executable, "-m", "robosym", "run", str(path),
           "--db", f"sqlite:///{db}", "--floating", "--forward-dynamics", "--coriolis-matrix",
           "--centroidal", *[a for f in feet for a in ("--frame", f)], "-o", str(out), "-q"]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(res.stderr)
    return wall, int(res.stderr.strip().splitlines()[-1])


def model_text(model: object, feet: list[str]) -> str:
    """Pinocchio's free-flyer model as the numbers bench_floating.cpp builds it from."""
    import pinocchio as pin

    assert isinstance(model, pin.Model)
    kinds = {"JointModelFreeFlyer": 0}
    lines = [f"{model.njoints} {len(feet)} " + " ".join(repr(float(x))
                                                        for x in model.gravity.linear)]
    for i in range(1, model.njoints):
        j = model.joints[i]
        short = j.shortname()
        if short in kinds:
            kind, axis = 0, np.zeros(3)
        elif short.startswith("JointModelR"):
            kind = 1
            axis = (np.asarray(j.extract().axis) if "Unaligned" in short
                    else np.eye(3)["XYZ".index(short[-1])])
        elif short.startswith("JointModelP"):
            kind = 2
            axis = (np.asarray(j.extract().axis) if "Unaligned" in short
                    else np.eye(3)["XYZ".index(short[-1])])
        else:
            raise SystemExit(f"joint {model.names[i]}: {short} is not benchmarked")
        M, Y = model.jointPlacements[i], model.inertias[i]
        nums = [*axis, *M.rotation.reshape(-1), *M.translation, Y.mass, *Y.lever,
                *Y.inertia.reshape(-1)]
        lines.append(f"{model.parents[i]} {kind} " + " ".join(repr(float(x)) for x in nums))
    for f in feet:
        fr = model.frames[model.getFrameId(f)]
        P = fr.placement
        lines.append(f"{f} {fr.parentJoint} " + " ".join(
            repr(float(x)) for x in [*P.rotation.reshape(-1), *P.translation]))
    return "\n".join(lines) + "\n"


def one(robot: str, work: Path, main_obj: Path, N: int, repeats: int, seed: int,
        keep: Path | None = None) -> dict:  # type: ignore[type-arg]
    rel, feet = FILES[robot]
    path = robots_dir() / rel
    db = (keep / f"{robot}.db") if keep is not None else work / "model.db"
    wall: float | None = None
    peak = 0
    if not db.exists():
        wall, peak = timed_run(path, feet, db, work / "model.c")
    m = robosym.Model(str(db))
    fd = m.print("c", ["FD"])
    jac = m.print("c", [f"J:{f}" for f in feet])
    ag = m.print("c", ["Ag"])
    status = m.status()
    m.close()
    outs = ["J0", "J1", "J2", "J3"]
    src = "\n".join(["/* written by benchmarks/bench_floating.py */",
                     glue(fd, "rs_fd_impl", "rs_fd", ["FD"], {"tau": "qdd"}),
                     glue(jac, "rs_j_impl", "rs_j", outs,
                          {f"J_{f}": outs[k] for k, f in enumerate(feet)}),
                     glue(ag, "rs_ag_impl", "rs_ag", ["Ag"])])
    (work / "glue.c").write_text(src)
    run(["gcc", *CFLAGS, "-std=c99", "-c", str(work / "glue.c"), "-o", str(work / "glue.o")])
    exe = work / "bench_floating"
    run(["g++", str(main_obj), str(work / "glue.o"), "-o", str(exe), f"-L{PREFIX / 'lib'}",
         f"-Wl,-rpath,{PREFIX / 'lib'}", "-lpinocchio_default", "-lm"])
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    nq, nv = model.nq, model.nv
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=(N, 4))
    quat /= np.linalg.norm(quat, axis=1)[:, None]
    q = np.hstack([rng.uniform(-1, 1, (N, 3)), quat, rng.uniform(-1, 1, (N, nq - 7))])
    v = rng.normal(size=(N, nv))
    tau = rng.normal(scale=5.0, size=(N, nv))
    with open(work / "states.bin", "wb") as fh:
        fh.write(np.array([N, nq, nv], dtype=np.int32).tobytes())
        for a in (q, v, tau):
            fh.write(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    (work / "model.txt").write_text(model_text(model, feet))
    r = json.loads(run([str(exe), str(work / "model.txt"), str(work / "states.bin"), str(repeats), *feet]))

    def err(a: str, b: str) -> float:
        return rel_error(r[a], r[b])

    # the printed FD subtracts the URDF's joint friction F = damping·q̇ + friction·sign(q̇)
    # (robosym.formation.friction), which aba leaves out: its reference gets τ − F
    friction = np.r_[np.zeros(6), np.asarray(model.damping)[6:] * v[0, 6:]
                     + np.asarray(model.friction)[6:] * np.sign(v[0, 6:])]
    r["aba"] = pin.aba(model, model.createData(), q[0], v[0], tau[0] - friction).tolist()
    return {"name": robot, "nv": nv, "feet": feet, "wall": wall, "peak_kb": peak,
            "total_ops": status.operations["total"],
            "ops": {"FD": ops_of(fd), "J": ops_of(jac), "Ag": ops_of(ag)},
            "err": {"FD": err("FD", "aba"), "J": err("J", "frame_jacobians"),
                    "Ag": err("Ag", "centroidal_map")}, **r}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robots", nargs="*", default=list(FILES))
    ap.add_argument("--states", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--keep", type=Path, default=None,
                    help="keep the models in DIR/ROBOT.db and reuse those there")
    args = ap.parse_args(argv)
    if args.keep is not None:
        args.keep.mkdir(parents=True, exist_ok=True)
    main_obj = build_main()
    rows = []
    for robot in args.robots:
        log(f"  {robot} ...")
        with tempfile.TemporaryDirectory() as d:
            rows.append(one(robot, Path(d), main_obj, args.states, args.repeats, args.seed,
                            args.keep))
    o: list[str] = []
    w = o.append
    w("### Floating base: printed C vs Pinocchio C++ (free-flyer), and the whole job")
    w("")
    w(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), {compiler_version('gcc')}, Pinocchio "
      f"{pin_version()}.  Command: `python benchmarks/bench_floating.py "
      f"{' '.join(args.robots)}`.  {args.states:,} random states (unit quaternions, joints "
      f"and base position uniform in [−1, 1], v standard normal, τ normal with σ = 5, seed "
      f"{args.seed}); one program, the six candidates interleaved in each of {args.repeats} "
      f"passes, ns per state = best pass / N; `{' '.join(CFLAGS)}` on both sides.")
    w("")
    w("| robot (nv) | printed FD | `aba` | ratio | printed feet J | Pinocchio feet J | ratio "
      "| printed Ag | `computeCentroidalMap` | ratio |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} ({r['nv']}) | {r['ns_rs_fd']:.0f} | {r['ns_aba']:.0f} | "
          f"{r['ns_rs_fd'] / r['ns_aba']:.2f} | {r['ns_rs_j']:.0f} | "
          f"{r['ns_frame_jacobians']:.0f} | {r['ns_rs_j'] / r['ns_frame_jacobians']:.2f} | "
          f"{r['ns_rs_ag']:.0f} | {r['ns_centroidal_map']:.0f} | "
          f"{r['ns_rs_ag'] / r['ns_centroidal_map']:.2f} |")
    w("")
    w("`robosym run --floating --forward-dynamics --coriolis-matrix --centroidal --frame "
      "FOOT...` (every foot; form, reduce, print C), and the printed functions' counts:")
    w("")
    w("| robot | run (s) | peak memory (MB) | model after reduce | FD | feet J | Ag |")
    w("|---|---:|---:|---:|---|---|---|")
    for r in rows:
        run_s, peak_mb = (("reused", "–") if r["wall"] is None
                          else (f"{r['wall']:.1f}", f"{r['peak_kb'] / 1024:.0f}"))
        w(f"| {r['name']} | {run_s} | {peak_mb} | {r['total_ops']:,} "
          f"| {r['ops']['FD']} | {r['ops']['J']} | {r['ops']['Ag']} |")
    w("")
    w("Cross-check at state 0 (max abs error / max(1, largest |entry|)): " + "; ".join(
        f"{r['name']} FD {r['err']['FD']:.1e}, J {r['err']['J']:.1e}, Ag {r['err']['Ag']:.1e}"
        for r in rows) + ".")
    print("\n".join(o))


if __name__ == "__main__":
    main()
