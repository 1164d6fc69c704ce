"""What a controller calls: the printed H, V, G in one C function against Pinocchio's
``crba`` + ``nonLinearEffects``, on the 7-DOF arms and two random general-axis arms.

    python benchmarks/bench_hvg.py [--states N] [--repeats R] [--rounds K] [--only NAME ...]

Robots: examples/arm7.urdf; example-robot-data's panda (its fingers fixed: the 7 arm
joints), kinova (6 joints), xarm7, talos_left_arm; ``random1`` and ``random2``:
``robosym.samples.random_mechanism(seed, 7, tree=False, prismatic_fraction=0.0)``, revolute
joints about random general axes.  For each:

* robosym as ``robosym run`` does it (``Model.form`` + ``Model.reduce``, friction as the
  file has it: V and G never hold it), then ``print("c", ["H", "V", "G"])`` — the printed
  header gives its operations and the form V was printed in;
* one C++ program (benchmarks/cpp/bench_hvg.cpp; the printed C its own translation unit, no
  LTO) timing, interleaved in each of R passes over N random states, the printed function,
  ``crba`` + ``nonLinearEffects`` and ``crba`` + ``nonLinearEffects`` +
  ``computeGeneralizedGravity``; ns per state = best pass / N, the program run K times
  (best kept); ``-O3 -march=native`` on both sides, Pinocchio header-only (its templates
  compiled in the driver), its model built from robosym's Mechanism numbers
  (benchmarks/cpp/pin_model.hpp: aligned joints where the axis is a coordinate axis);
* the fair pair is ``crba`` + ``nonLinearEffects``: it gives H and V + G, everything the
  printed function gives but V and G apart (a controller adds them back); splitting them
  costs Pinocchio a ``computeGeneralizedGravity`` more (third column, for information);
* the check over every state: the printed H against ``crba``, V against
  ``nonLinearEffects − computeGeneralizedGravity``, G against ``computeGeneralizedGravity``
  (max abs error / largest |entry| of Pinocchio's quantity; 1e-9 is the bar).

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
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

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
    model_text,
    pin_version,
    run,
    write_states,
)
from bench_run_time import ROBOTS, fixed_fingers  # noqa: E402

import robosym  # noqa: E402
from robosym import samples  # noqa: E402
from robosym.core.mechanism import Mechanism  # noqa: E402
from robosym.core.opcount import graph_cost  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402
from robosym.printing.velocity import with_velocity_torques  # noqa: E402

NAMES = ["arm7", "panda", "kinova", "xarm7", "talos_left_arm", "random1", "random2"]
TARGET = 0.3


def mechanism(name: str, work: Path) -> Mechanism:
    if name.startswith("random"):
        return samples.random_mechanism(int(name[6:]), 7, tree=False, prismatic_fraction=0.0)
    path = fixed_fingers(ROBOTS[name], work / "panda7.urdf") if name == "panda" \
        else ROBOTS[name]
    return load_mechanism(str(path))


def build_main() -> Path:
    """bench_hvg.cpp compiled to an object once (cached by sources and flags)."""
    src = CPP / "bench_hvg.cpp"
    cmd = ["g++", *CFLAGS, "-std=c++17", *PIN_DEFINES, f"-I{CPP}", f"-I{PREFIX / 'include'}",
           f"-I{PREFIX / 'include' / 'eigen3'}", "-c", str(src), "-o", "OUT"]
    key = hashlib.sha256((src.read_text() + (CPP / "states.h").read_text()
                          + (CPP / "pin_model.hpp").read_text()
                          + " ".join(cmd)).encode()).hexdigest()[:16]
    obj = CACHE / f"bench_hvg-{key}.o"
    if not obj.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        log("  compiling the Pinocchio side (a few minutes) ...")
        tmp = obj.with_suffix(".tmp")
        run([str(tmp) if c == "OUT" else c for c in cmd])
        tmp.replace(obj)
    return obj


OPS = re.compile(r"^ \* operations: mul (\d+), add (\d+), fn (\d+), total (\d+)", re.M)
WAY = re.compile(r"^ \* V = .*?, from (.*?)(?:; its lines|$)", re.M)


def one(name: str, work: Path, main_obj: Path, N: int, repeats: int, rounds: int,
        seed: int) -> dict[str, Any]:
    mech = mechanism(name, work)
    n = mech.n
    log(f"  {name}: form + reduce ...")
    t0 = time.perf_counter()
    with robosym.Model(str(work / "model.db")) as m:
        m.form(mech, replace=True)
        m.reduce()
        t_run = time.perf_counter() - t0
        code = m.print("c", ["H", "V", "G"])
        g = m.graph()
    ops = OPS.search(code)
    if not ops:
        raise SystemExit(f"{name}: no operation count in the printed header")
    way = WAY.search(code)

    def alone(qs: list[str]) -> int:
        return graph_cost(g, [e.code for e in g.elements if e.quantity in qs]).total

    hg = [e.code for e in g.elements if e.quantity in ("H", "G")]
    parts = {"H": alone(["H"]), "G": alone(["G"]), "H,G": alone(["H", "G"]),
             "P": alone(["P"]), "V": with_velocity_torques(g, n).cost.total,
             "V beside H,G": with_velocity_torques(g, n, hg).cost.total - alone(["H", "G"])}
    (work / "glue.c").write_text("/* written by benchmarks/bench_hvg.py */\n"
                                 + glue(code, "rs_hvg_impl", "rs_hvg", ["H", "V", "G"]))
    run(["gcc", *CFLAGS, "-std=c99", "-c", str(work / "glue.c"), "-o", str(work / "glue.o")])
    exe = work / "bench_hvg"
    run(["g++", str(main_obj), str(work / "glue.o"), "-o", str(exe), f"-L{PREFIX / 'lib'}",
         f"-Wl,-rpath,{PREFIX / 'lib'}", "-lpinocchio_default", "-lm"])
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (N, n))
    qd = rng.normal(size=(N, n))
    qdd = np.zeros((N, n))
    (work / "model.txt").write_text(model_text(mech))
    write_states(work / "s.bin", q, qd, qdd)
    log(f"  {name}: C++ timing ...")
    best: dict[str, Any] = {}
    for _ in range(rounds):
        r = json.loads(run([str(exe), str(work / "model.txt"), str(work / "s.bin"),
                            str(repeats)]))
        for k, v in r.items():
            best[k] = min(best.get(k, float("inf")), v) if k.startswith("ns_") else v
    return {"name": name, "n": n, "t_run": t_run, "ops": [int(x) for x in ops.groups()],
            "way": way.group(1) if way else "?", "parts": parts, **best}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=5_000)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", nargs="*", default=NAMES)
    args = ap.parse_args(argv)
    main_obj = build_main()
    rows = []
    for name in args.only:
        with tempfile.TemporaryDirectory() as d:
            rows.append(one(name, Path(d), main_obj, args.states, args.repeats, args.rounds,
                            args.seed))
    cmd = "python benchmarks/bench_hvg.py" + "".join(
        f" --{k} {getattr(args, k)}" for k in ("states", "repeats", "rounds", "seed")
        if getattr(args, k) != ap.get_default(k))
    if args.only != NAMES:
        cmd += " --only " + " ".join(args.only)
    o: list[str] = []
    w = o.append
    w("### What a controller calls: printed H, V, G vs Pinocchio's crba + nonLinearEffects")
    w("")
    w(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), {compiler_version('gcc')}, Pinocchio "
      f"{pin_version()}.  Command: `{cmd}`.  {args.states:,} random states (q uniform in "
      f"[−π, π], q̇ standard normal, seed {args.seed}); one program, the printed function "
      f"and Pinocchio's calls interleaved in each of {args.repeats} passes, ns per state = "
      f"best pass / N, best of {args.rounds} runs; `{' '.join(CFLAGS)}` on both sides.  "
      f"Target: printed ≤ {TARGET} × `crba` + `nonLinearEffects` (H and V + G: the fair "
      "pair; the last column adds `computeGeneralizedGravity`, which V and G apart would "
      "cost Pinocchio).")
    w("")
    w("| robot (n) | ops H,V,G printed | printed ns | `crba` + `nonLinearEffects` ns | "
      "ratio | + `computeGeneralizedGravity` ns |")
    w("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} ({r['n']}) | {r['ops'][3]:,} | {r['ns_rs_hvg']:.0f} | "
          f"{r['ns_crba_nle']:.0f} | {r['ns_rs_hvg'] / r['ns_crba_nle']:.2f} | "
          f"{r['ns_crba_nle_gravity']:.0f} |")
    w("")
    w("Operations (robosym's count) of each part alone after `run`, V in the form the "
      "printer chose beside H and G, and the check over every state (max abs error / "
      "largest |entry| of Pinocchio's H, V = nonLinearEffects − gravity, G):")
    w("")
    w("| robot | H | G | H,G | V alone | V beside H,G | P | V printed from | "
      "err H | err V | err G | run s |")
    w("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|")
    for r in rows:
        p = r["parts"]
        w(f"| {r['name']} | {p['H']:,} | {p['G']:,} | {p['H,G']:,} | {p['V']:,} | "
          f"{p['V beside H,G']:,} | {p['P']:,} | {r['way']} | {r['rel_err_H']:.1e} | "
          f"{r['rel_err_V']:.1e} | {r['rel_err_G']:.1e} | {r['t_run']:.1f} |")
    bad = [r["name"] for r in rows
           if max(r["rel_err_H"], r["rel_err_V"], r["rel_err_G"]) > 1e-9]
    over = [r["name"] for r in rows if r["ns_rs_hvg"] / r["ns_crba_nle"] > TARGET]
    w("")
    w(f"Above {TARGET}: {', '.join(over) or 'none'}.  Check above 1e-9: "
      f"{', '.join(bad) or 'none'}.")
    print("\n".join(o))


if __name__ == "__main__":
    main()
