"""Forward dynamics, Coriolis matrix and frame Jacobian as printed C against Pinocchio C++
side by side in one program.

    python benchmarks/bench_fd.py [MECHANISM ...] [--states N] [--repeats R]

Default mechanisms: examples/puma560.yaml, examples/arm7.urdf, examples/torso_two_arms.yaml.
For each, in one run:

* ``Model.form(forward_dynamics=True, coriolis_matrix=True, frames=[last link])`` and
  ``Model.reduce()`` into a temporary database, then ``print --lang c`` of ``FD``, ``Cm`` and
  ``J:<last link>`` (their operation counts are the printed headers');
* one C++ program (benchmarks/cpp/bench_fd.cpp; the printed C compiled with gcc as its own
  translation unit, no LTO, so it is called and not inlined) that times, interleaved in each
  of R passes over N random states, ns per state = best pass / N:
  printed FD vs ``aba``, printed Cm vs ``computeCoriolisMatrix``, printed J vs
  ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` of a frame on the last joint's body;
* both sides compiled with ``-O3 -march=native`` (Pinocchio header-only, as in
  bench_eval_speed.py, model built in C++ from the numbers of robosym's Mechanism);
* the cross-check at state 0 (max abs error).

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
    SIGNATURE,
    compiler_version,
    glue,
    log,
    model_text,
    pin_version,
    run,
    write_states,
)

import robosym  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402

DEFAULT = ["examples/puma560.yaml", "examples/arm7.urdf", "examples/torso_two_arms.yaml"]


def build_main() -> Path:
    """bench_fd.cpp compiled to an object once (cached by the hash of sources and flags)."""
    src = CPP / "bench_fd.cpp"
    cmd = ["g++", *CFLAGS, "-std=c++17", *PIN_DEFINES, f"-I{CPP}", f"-I{PREFIX / 'include'}",
           f"-I{PREFIX / 'include' / 'eigen3'}", "-c", str(src), "-o", "OUT"]
    key = hashlib.sha256((src.read_text() + (CPP / "states.h").read_text()
                          + (CPP / "pin_model.hpp").read_text()
                          + " ".join(cmd)).encode()).hexdigest()[:16]
    obj = CACHE / f"bench_fd-{key}.o"
    if not obj.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        log("  compiling the Pinocchio side (a few minutes) ...")
        tmp = obj.with_suffix(".tmp")
        run([str(tmp) if c == "OUT" else c for c in cmd])
        tmp.replace(obj)
    return obj


def last_argument(code: str) -> str:
    """The printed C function's last argument (its output array: J_<link>)."""
    return SIGNATURE.search(code).group(2).split("*")[-1].strip()  # type: ignore[union-attr]


def ops_of(code: str) -> str:
    return re.search(r"operations: (mul \d+, add \d+, fn \d+, total \d+)", code).group(1)  # type: ignore[union-attr]


def one(path: str, work: Path, main_obj: Path, N: int, repeats: int, seed: int) -> dict:  # type: ignore[type-arg]
    mech = load_mechanism(ROOT / path)
    n = mech.n
    link = mech.bodies[-1].name
    m = robosym.Model(str(work / "model.db"))
    t0 = time.perf_counter()
    m.form(str(ROOT / path), replace=True, forward_dynamics=True, coriolis_matrix=True,
           frames=[link])
    m.reduce()
    t_reduce = time.perf_counter() - t0
    fd, cm, jac = (m.print("c", [q]) for q in ("FD", "Cm", f"J:{link}"))
    m.close()
    src = "\n".join(["/* written by benchmarks/bench_fd.py */",
                     glue(fd, "rs_fd_impl", "rs_fd", ["FD"], {"tau": "qdd"}),
                     glue(cm, "rs_cm_impl", "rs_cm", ["Cm"]),
                     glue(jac, "rs_j_impl", "rs_j", ["J"], {last_argument(jac): "J"})])
    (work / "glue.c").write_text(src)
    run(["gcc", *CFLAGS, "-std=c99", "-c", str(work / "glue.c"), "-o", str(work / "glue.o")])
    exe = work / "bench_fd"
    run(["g++", str(main_obj), str(work / "glue.o"), "-o", str(exe), f"-L{PREFIX / 'lib'}",
         f"-Wl,-rpath,{PREFIX / 'lib'}", "-lpinocchio_default", "-lm"])
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (N, n))
    qd = rng.normal(size=(N, n))
    tau = rng.normal(scale=5.0, size=(N, n))
    (work / "model.txt").write_text(model_text(mech))
    write_states(work / "states.bin", q, qd, tau)
    r = json.loads(run([str(exe), str(work / "model.txt"), str(work / "states.bin"),
                        str(repeats)]))

    def err(a: str, b: str) -> float:
        x, y = np.array(r[a]), np.array(r[b])
        return float(np.abs(x - y).max() / max(1.0, np.abs(y).max()))

    return {"name": mech.name, "n": n, "link": link, "t_reduce": t_reduce,
            "ops": {"FD": ops_of(fd), "Cm": ops_of(cm), "J": ops_of(jac)},
            "err": {"FD": err("FD", "aba"), "Cm": err("Cm", "C"),
                    "J": err("J", "frame_jacobian")}, **r}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mechanisms", nargs="*", default=DEFAULT)
    ap.add_argument("--states", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    main_obj = build_main()
    rows = []
    for path in args.mechanisms:
        log(f"  {path} ...")
        with tempfile.TemporaryDirectory() as d:
            rows.append(one(path, Path(d), main_obj, args.states, args.repeats, args.seed))
    extra = "" if args.mechanisms == DEFAULT else " " + " ".join(args.mechanisms)
    o: list[str] = []
    w = o.append
    w("### Forward dynamics, Coriolis matrix, frame Jacobian: printed C vs Pinocchio C++")
    w("")
    w(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), {compiler_version('gcc')}, Pinocchio "
      f"{pin_version()}.  Command: `python benchmarks/bench_fd.py{extra}`.  "
      f"{args.states:,} random states (q uniform in [−π, π], q̇ standard normal, τ normal "
      f"with σ = 5, seed {args.seed}); one program, the six candidates interleaved in each of "
      f"{args.repeats} passes, ns per state = best pass / N; `{' '.join(CFLAGS)}` on both "
      "sides.  Ratio = printed / Pinocchio.")
    w("")
    w("| robot (n) | printed FD | `aba` | ratio | printed Cm | `computeCoriolisMatrix` | ratio "
      "| printed J | `computeFrameJacobian` | ratio |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        w(f"| {r['name']} ({r['n']}) | {r['ns_rs_fd']:.0f} | {r['ns_aba']:.0f} | "
          f"{r['ns_rs_fd'] / r['ns_aba']:.2f} | {r['ns_rs_cm']:.0f} | {r['ns_coriolis']:.0f} | "
          f"{r['ns_rs_cm'] / r['ns_coriolis']:.2f} | {r['ns_rs_j']:.0f} | "
          f"{r['ns_frame_jacobian']:.0f} | {r['ns_rs_j'] / r['ns_frame_jacobian']:.2f} |")
    w("")
    w("Operation counts of the printed functions after `reduce` (FD: the graph's H and "
      "right-hand side plus the unrolled LTDL solve, a division counted as a "
      "multiplication):")
    w("")
    w("| robot | FD | Cm | J (last link) | reduce (s) |")
    w("|---|---|---|---|---:|")
    for r in rows:
        w(f"| {r['name']} | {r['ops']['FD']} | {r['ops']['Cm']} | {r['ops']['J']} "
          f"(`J:{r['link']}`) | {r['t_reduce']:.1f} |")
    w("")
    w("Cross-check at state 0 (max abs error / max(1, largest |entry|)): " + "; ".join(
        f"{r['name']} FD {r['err']['FD']:.1e}, Cm {r['err']['Cm']:.1e}, J {r['err']['J']:.1e}"
        for r in rows) + ".")
    print("\n".join(o))


if __name__ == "__main__":
    main()
