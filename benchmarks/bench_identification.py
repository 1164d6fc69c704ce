"""Identification figures: the regressor Y and the base regressor Yb.

    PYTHONPATH=. python benchmarks/bench_identification.py [ROBOT ...]

For each robot (default: PUMA 560, Stanford arm, UR5 of example-robot-data, arm7.urdf), in
one run: ``form --identification`` + ``reduce`` + ``base`` into a temporary database, each
timed; the operations of the printed Yb (and of Y) after the reduction (the printed code's
header count, docs/DESIGN.md §5) and of the formed Yb before it; the standard parameters
(14 n), b, and the numerical rank of Pinocchio's ``computeJointTorqueRegressor`` stacked
over 40 random states with the columns of Ia, Fv, Fc, Fo appended (``np.linalg.matrix_rank``).
Prints a Markdown table.

With ``--cpp``: ns per state of the printed C Yb (after reduce, ``-O3 -march=native``, its own
translation unit) against Pinocchio's C++ ``computeJointTorqueRegressor`` on the same 1000
random states, in one program (benchmarks/cpp/bench_regressor.cpp, which reuses the model
builder of bench_pinocchio.cpp and the build of bench_eval_speed.py), with the cross-check
Yb = Pinocchio's regressor (mapped to π's order) columns π_b at state 0.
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
from robosym.formation.regressor import parameter_names  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402

PIN_ORDER = {"M": 0, "MX": 1, "MY": 2, "MZ": 3, "XX": 4, "XY": 5, "YY": 6, "XZ": 7, "YZ": 8,
             "ZZ": 9}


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


def driver_object(be) -> Path:  # type: ignore[no-untyped-def]
    """bench_regressor.cpp compiled once (minutes), cached by the hash of sources and flags."""
    import hashlib

    src = be.CPP / "bench_regressor.cpp"
    cmd = ["g++", *be.CFLAGS, "-std=c++17", *be.PIN_DEFINES, f"-I{be.CPP}",
           f"-I{be.PREFIX / 'include'}", f"-I{be.PREFIX / 'include' / 'eigen3'}", "-c",
           str(src), "-o", "OUT"]
    text = "".join((be.CPP / f).read_text() for f in ("bench_regressor.cpp",
                                                       "bench_pinocchio.cpp", "states.h"))
    key = hashlib.sha256((text + " ".join(cmd)).encode()).hexdigest()[:16]
    obj = be.CACHE / f"bench_regressor-{key}.o"
    if not obj.exists():
        be.CACHE.mkdir(parents=True, exist_ok=True)
        be.log("  compiling the regressor driver (minutes) ...")
        tmp = obj.with_suffix(".tmp.o")
        be.run([str(tmp) if c == "OUT" else c for c in cmd])
        tmp.replace(obj)
    return Path(obj)


def cpp_timing(path: str, c_yb: str, base: list[int], work: Path, repeats: int = 20,
               states: int = 1000) -> dict[str, float]:
    """ns per state of the printed C Yb and of Pinocchio's regressor (one program)."""
    import json

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_eval_speed as be

    mech = load_mechanism(path)
    n, b = mech.n, len(base)
    (work / "model.txt").write_text(be.model_text(mech))
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-np.pi, np.pi, (states, n)), rng.normal(size=(states, n)),
                  rng.normal(size=(states, n)))
    be.write_states(work / "states.bin", q, qd, qdd)
    (work / "glue.c").write_text(be.glue(c_yb, "rs_yb_impl", "rs_yb", ("Yb",)))
    be.run(["gcc", *be.CFLAGS, "-std=c99", "-c", str(work / "glue.c"), "-o",
            str(work / "glue.o")])
    exe = work / "bench_regressor"
    obj = driver_object(be)
    be.run(["g++", str(obj), str(work / "glue.o"), "-o", str(exe),
            f"-L{be.PREFIX / 'lib'}", f"-Wl,-rpath,{be.PREFIX / 'lib'}",
            "-lpinocchio_default", "-lm"])
    out = json.loads(be.run([str(exe), str(work / "model.txt"), str(work / "states.bin"),
                             str(repeats), str(b)]))
    Yp = np.array(out["Y_pinocchio"]).reshape(n, 10 * n)
    names = parameter_names(n)
    Y = np.zeros((n, 14 * n))
    for j in range(n):
        for k, col in PIN_ORDER.items():
            Y[:, names.index(f"{k}{j + 1}")] = Yp[:, 10 * j + col]
        for x, v in zip(("Ia", "Fv", "Fc", "Fo"), (qdd[0, j], qd[0, j], np.sign(qd[0, j]), 1.0),
                        strict=True):
            Y[j, names.index(f"{x}{j + 1}")] = v
    err = float(np.max(np.abs(np.array(out["Yb"]).reshape(n, b) - Y[:, base])))
    return {"ns_yb": out["ns_yb"], "ns_pin": out["ns_pinocchio_regressor"], "err": err}


def measure(name: str, path: str, cpp: bool = False, reduce: bool = True) -> dict[str, object]:
    with tempfile.TemporaryDirectory() as tmp, Model(str(Path(tmp) / "m.db")) as m:
        t0 = time.perf_counter()
        m.form(path, identification=True)
        t1 = time.perf_counter()
        base = m.base()
        t2 = time.perf_counter()
        formed_yb = printed_ops(m.print("c", ["Yb"]))
        formed_p = printed_ops(m.print("c", ["P"]))
        t3 = time.perf_counter()
        if reduce:
            m.reduce()
        t4 = time.perf_counter()
        c_yb = m.print("c", ["Yb"])
        yb = printed_ops(c_yb)
        y = printed_ops(m.print("c", ["Y"]))
        n = m.info().n
        names = parameter_names(n)
        cols = [names.index(r[0][0]) for r in base.relations]
        timing = cpp_timing(path, c_yb, cols, Path(tmp)) if cpp else {}
    return {"robot": name, "n": n, "p": 14 * n, "b": base.b, "rank": pinocchio_rank(path),
            "form": t1 - t0, "base": t2 - t1, "reduce": t4 - t3,
            "ops_yb_formed": formed_yb, "ops_yb": yb, "ops_y": y, "ops_p_formed": formed_p,
            **timing}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("robots", nargs="*", help="names among puma560 stanford_arm ur5 arm7")
    ap.add_argument("--cpp", action="store_true",
                    help="also time the printed C Yb against Pinocchio's C++ regressor")
    ap.add_argument("--no-reduce", action="store_true",
                    help="skip reduce (the 'reduced' columns are then the formed model's)")
    args = ap.parse_args()
    table = robots()
    chosen = args.robots or list(table)
    print("| robot | n | standard p | base b | Pinocchio rank | form s | reduce s | base s "
          "| ops Yb formed | ops Yb reduced | ops Y reduced | ops P formed |"
          + (" ns Yb (C) | ns Pinocchio regressor | ratio | max err |" if args.cpp else ""))
    print("|---|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" * 4 if args.cpp else ""))
    for name in chosen:
        r = measure(name, table[name], args.cpp, not args.no_reduce)
        red = "-" if args.no_reduce else f"{r['reduce']:.2f}"
        line = (f"| {r['robot']} | {r['n']} | {r['p']} | {r['b']} | {r['rank']} "
                f"| {r['form']:.2f} | {red} | {r['base']:.2f} "
                f"| {r['ops_yb_formed']} | {r['ops_yb']} | {r['ops_y']} | {r['ops_p_formed']} |")
        if args.cpp:
            ratio = float(r["ns_yb"]) / float(r["ns_pin"])  # type: ignore[arg-type]
            line += (f" {float(r['ns_yb']):.0f} | {float(r['ns_pin']):.0f} | {ratio:.2f} "  # type: ignore[arg-type]
                     f"| {float(r['err']):.1e} |")  # type: ignore[arg-type]
        print(line, flush=True)


if __name__ == "__main__":
    main()
