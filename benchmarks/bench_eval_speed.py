"""Evaluation speed of the printed model against Pinocchio, C/C++ and Python.

    python benchmarks/bench_eval_speed.py [MECHANISM] [--states N] [--repeats R]

For the PUMA 560 (default ``examples/puma560.yaml``), in one run:

* ``robosym form`` + ``robosym reduce`` into a temporary database (timed), then
  ``print --lang c --quantity H,C,G`` and ``--quantity P``;
* a C driver (benchmarks/cpp/bench_generated.c) calling the printed functions over N random
  states, R times, ns per state = best pass / N (clock_gettime, CLOCK_MONOTONIC);
* a C++ driver (benchmarks/cpp/bench_pinocchio.cpp) building the same ``pinocchio::Model``
  from the numbers of robosym's Mechanism (joint placements, axes, inertias; aligned
  RX/RY/RZ joints where the axis is a coordinate axis, as a URDF would give) and calling
  ``crba`` + ``nonLinearEffects`` and ``rnea`` on the same states, the same way;
* both compiled with ``-O3 -march=native`` (Pinocchio header-only, its templates instantiated
  in the driver with those flags; linked against cmeel.prefix/lib for the rest);
* the cross-check at state 0: H vs ``crba``, q̇ᵀCq̇ + G vs ``nonLinearEffects``, G vs
  ``computeGeneralizedGravity``, P vs ``rnea`` (max abs error);
* in Python: the batch NumPy plan (``Model.evaluate(q, qd, qdd, batch=True)``, and a
  :class:`robosym.evaluation.evaluate.Plan` compiled once), the printed Python modules called on (N, n)
  arrays, and Pinocchio's Python API (``pin.crba``, ``pin.nonLinearEffects``, ``pin.rnea``)
  in a Python loop — all per state.

Prints Markdown.  The C++ build takes about two minutes; its binary is cached in
``$TMPDIR/robosym-bench-cpp`` keyed by the hash of the sources and flags.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import hashlib
import json
import os
import platform
import re
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CPP = ROOT / "benchmarks" / "cpp"
sys.path.insert(0, str(ROOT))

import robosym  # noqa: E402
from robosym.core.mechanism import Mechanism  # noqa: E402
from robosym.evaluation.evaluate import Plan  # noqa: E402
from robosym.evaluation.states import make_state  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402

PREFIX = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
CFLAGS = ["-O3", "-march=native"]
# Pinocchio's exported compile definitions (lib/cmake/pinocchio), without
# PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION so that crba / rnea / nonLinearEffects are
# compiled here with CFLAGS rather than called in the wheel's prebuilt library.
PIN_DEFINES = ["-DNDEBUG", "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
               "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
CACHE = Path(tempfile.gettempdir()) / "robosym-bench-cpp"


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# -- the model for Pinocchio ---------------------------------------------------------------


def model_text(mech: Mechanism) -> str:
    """The numbers of tests/pinref.py model_from_mechanism, one joint a line, for the C++
    builder (see bench_pinocchio.cpp)."""
    p = mech.parameters
    g = np.asarray(mech.gravity, dtype=float)
    lines = [f"{mech.n} {g[0]:.17g} {g[1]:.17g} {g[2]:.17g}"]
    for b in mech.bodies:
        head = f"{b.parent} {0 if b.joint_kind == 'revolute' else 1}"
        nums = [float(x) for x in np.asarray(b.axis, dtype=float)]
        nums += [float(x) for x in np.asarray(b.origin_rotation, dtype=float).ravel()]
        nums += [x.value(p) for x in b.origin_translation]
        nums += [b.mass.value(p)] + [x.value(p) for x in b.com]
        nums += [x.value(p) for row in b.inertia for x in row]
        lines.append(head + " " + " ".join(f"{float(x):.17g}" for x in nums))
    return "\n".join(lines) + "\n"


def pin_model(mech: Mechanism):  # type: ignore[no-untyped-def]
    """The same pinocchio.Model in Python (aligned joints where the C++ side uses them)."""
    import pinocchio as pin

    p = mech.parameters
    model = pin.Model()
    model.gravity = pin.Motion(np.asarray(mech.gravity, dtype=float), np.zeros(3))
    for b in mech.bodies:
        axis = np.asarray(b.axis, dtype=float)
        placement = pin.SE3(np.asarray(b.origin_rotation, dtype=float),
                            np.array([x.value(p) for x in b.origin_translation]))
        aligned = [k for k in range(3) if axis[k] == 1.0 and np.sum(np.abs(axis)) == 1.0]
        if b.joint_kind == "revolute":
            joint = ([pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ][aligned[0]]()
                     if aligned else pin.JointModelRevoluteUnaligned(axis))
        else:
            joint = ([pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ][aligned[0]]()
                     if aligned else pin.JointModelPrismaticUnaligned(axis))
        jid = model.addJoint(b.parent + 1, joint, placement, b.joint_name)
        inertia = np.array([[x.value(p) for x in row] for row in b.inertia])
        model.appendBodyToJoint(jid, pin.Inertia(b.mass.value(p),
                                                 np.array([x.value(p) for x in b.com]),
                                                 inertia), pin.SE3.Identity())
    return model


# -- building ------------------------------------------------------------------------------


def run(cmd: list[str], **kw) -> str:  # type: ignore[no-untyped-def]
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise SystemExit(f"command failed: {' '.join(cmd)}\n{r.stderr[-4000:]}")
    return r.stdout


SIGNATURE = re.compile(r"^ \* void (\w+)\((.*)\);$", re.M)
PARAM_LINE = re.compile(r"^ \* param\[(\d+)\] = \w+ \(nominal ([^;)]+)", re.M)


def glue(code: str, impl: str, wrapper: str, outs: tuple[str, ...] | list[str],
         inputs: dict[str, str] | None = None) -> str:
    """The printed function renamed ``impl`` (static) and a wrapper ``wrapper(q, qd, qdd,
    outs...)`` with the drivers' fixed signature: parameters at their nominal values, no
    closure reactions (sigma = NULL: the benchmarked robots are open chains).  ``inputs``
    passes a wrapper argument for a printed one (the forward dynamics: {"tau": "qdd"})."""
    m = SIGNATURE.search(code)
    if not m:
        raise SystemExit("no signature in the printed header")
    name, params = m.group(1), m.group(2)
    args = [a.split("*")[-1].strip() for a in params.split(",")]
    nominal = [float(v) for _, v in sorted(PARAM_LINE.findall(code), key=lambda t: int(t[0]))]
    # the function and its sin/cos kernel NAME__sincosK renamed: several in one file
    code = code.replace(f"{name}__sincos", f"{impl}__sincos")
    out = [code.replace(f"void {name}(", f"static void {impl}(")]
    if "param" in args:
        out.append(f"static const double {impl}_param[{max(1, len(nominal))}] = "
                   "{" + ", ".join(repr(v) for v in nominal or [0.0]) + "};")
    call = ", ".join(f"{impl}_param" if a == "param" else "0" if a == "sigma" else
                     (inputs or {}).get(a, a) for a in args)
    out.append(f"void {wrapper}(const double *q, const double *qd, const double *qdd, "
               + ", ".join(f"double *{o}" for o in outs) + ")\n{\n"
               "    (void)q; (void)qd; (void)qdd;\n"
               f"    {impl}({call});\n}}\n")
    return "\n".join(out)


def glue_source(hcg: str, p: str) -> str:
    """The two printed functions renamed, and wrappers with the driver's fixed signature."""
    return "\n".join(["/* written by benchmarks/bench_eval_speed.py */",
                      glue(hcg, "rs_hcg_impl", "rs_hcg", ("H", "C", "G")),
                      glue(p, "rs_p_impl", "rs_p", ("P",))])


def build_generated(work: Path, hcg: str, p: str) -> Path:
    (work / "glue.c").write_text(glue_source(hcg, p))
    exe = work / "bench_generated"
    # two translation units (no LTO): the printed code is called, not inlined into the loop
    run(["gcc", *CFLAGS, "-std=c99", "-D_POSIX_C_SOURCE=199309L", f"-I{CPP}",
         str(CPP / "bench_generated.c"), str(work / "glue.c"), "-o", str(exe), "-lm"])
    return exe


def build_pinocchio() -> Path:
    src = CPP / "bench_pinocchio.cpp"
    cmd = ["g++", *CFLAGS, "-std=c++17", *PIN_DEFINES, f"-I{CPP}", f"-I{PREFIX / 'include'}",
           f"-I{PREFIX / 'include' / 'eigen3'}", str(src), "-o", "OUT",
           f"-L{PREFIX / 'lib'}", f"-Wl,-rpath,{PREFIX / 'lib'}", "-lpinocchio_default"]
    key = hashlib.sha256((src.read_text() + (CPP / "states.h").read_text()
                          + (CPP / "pin_model.hpp").read_text()
                          + " ".join(cmd)).encode()).hexdigest()[:16]
    exe = CACHE / f"bench_pinocchio-{key}"
    if not exe.exists():
        if not (PREFIX / "include" / "eigen3").exists():
            raise SystemExit("Eigen headers missing: pip install cmeel-eigen")
        CACHE.mkdir(parents=True, exist_ok=True)
        log("  compiling the Pinocchio driver (about two minutes) ...")
        tmp = exe.with_suffix(".tmp")
        run([str(tmp) if c == "OUT" else c for c in cmd])
        tmp.replace(exe)
    return exe


def compiler_version(cc: str) -> str:
    return run([cc, "--version"]).splitlines()[0]


# -- measurements --------------------------------------------------------------------------


def rel_error(got: object, want: object) -> float:
    """max |got − want| / max(1, max |want|): the cross-checks of the C++ programs."""
    x, y = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    return float(np.abs(x - y).max() / max(1.0, np.abs(y).max()))


def write_states(path: Path, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
    N, n = q.shape
    with open(path, "wb") as f:
        f.write(np.array([N, n], dtype="<i4").tobytes())
        for a in (q, qd, qdd):
            f.write(np.ascontiguousarray(a, dtype="<f8").tobytes())


def best_of(fn, repeats: int) -> float:  # type: ignore[no-untyped-def]
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def python_side(m: robosym.Model, mech: Mechanism, q, qd, qdd, repeats: int, n_loop: int) -> dict:  # type: ignore[no-untyped-def]
    import pinocchio as pin

    N, n = q.shape
    out: dict = {"N": N, "n_loop": n_loop}
    st = make_state(n, 0, q, qd, qdd)
    graph = m.graph()
    plan = Plan(graph)
    res = plan.evaluate(n, 0, st)

    mods = {}
    for key, qs in (("hcg", ["H", "C", "G"]), ("p", ["P"])):
        code = m.print("python", qs)
        ns: dict = {}
        exec(compile(code, f"<printed {key}>", "exec"), ns)  # our own generated module
        name = re.search(r"^def (\w+)\(", code, re.M).group(1)  # type: ignore[union-attr]
        mods[key] = ns[name]
    py_hcg, py_p = mods["hcg"](q[:1]), mods["p"](q[:1], qd[:1], qdd[:1])

    model = pin_model(mech)
    data = model.createData()
    qs, vs, as_ = list(q[:n_loop]), list(qd[:n_loop]), list(qdd[:n_loop])

    def crba_nle() -> None:
        for a, b in zip(qs, vs, strict=True):
            pin.crba(model, data, a)
            pin.nonLinearEffects(model, data, a, b)

    def rnea() -> None:
        for a, b, c in zip(qs, vs, as_, strict=True):
            pin.rnea(model, data, a, b, c)

    # interleaved (the machine is shared): each round times every candidate once
    jobs = {"api_evaluate": (lambda: m.evaluate(q, qd, qdd, batch=True), N),
            "plan": (lambda: plan.evaluate(n, 0, st), N),
            "py_hcg": (lambda: mods["hcg"](q), N),
            "py_p": (lambda: mods["p"](q, qd, qdd), N),
            "pin_crba_nle": (crba_nle, n_loop),
            "pin_rnea": (rnea, n_loop)}
    for key in jobs:
        out[key] = float("inf")
    for _ in range(repeats):
        for key, (fn, count) in jobs.items():
            out[key] = min(out[key], best_of(fn, 1) / count)
    # cross-check at state 0
    M = np.triu(pin.crba(model, data, q[0]))
    M = M + np.triu(M, 1).T
    nle = pin.nonLinearEffects(model, data, q[0], qd[0])
    tau = pin.rnea(model, data, q[0], qd[0], qdd[0])

    def nle_of(C, G):  # type: ignore[no-untyped-def]
        return np.einsum("ijk,j,k->i", C, qd[0], qd[0]) + G

    out["err_plan"] = max(np.abs(res["H"][0] - M).max(),
                          np.abs(nle_of(res["C"][0], res["G"][0]) - nle).max(),
                          np.abs(res["P"][0] - tau).max())
    out["err_py"] = max(np.abs(py_hcg["H"][0] - M).max(),
                        np.abs(nle_of(py_hcg["C"][0], py_hcg["G"][0]) - nle).max(),
                        np.abs(py_p["P"][0] - tau).max())
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mechanism", nargs="?", default=str(ROOT / "examples" / "puma560.yaml"))
    ap.add_argument("--states", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=20, help="C/C++ passes (best is kept)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="C/C++ driver runs, alternated (best is kept)")
    ap.add_argument("--py-repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    mech = load_mechanism(args.mechanism)
    n = mech.n
    if mech.closures:
        raise SystemExit("closed chains are not part of this benchmark")
    rng = np.random.default_rng(args.seed)
    N = args.states
    q = rng.uniform(-np.pi, np.pi, (N, n))
    qd = rng.normal(size=(N, n))
    qdd = rng.normal(size=(N, n))

    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        model = robosym.Model(str(work / "model.db"))
        log("  form + reduce ...")
        t0 = time.perf_counter()
        fr = model.form(args.mechanism)
        t_form = time.perf_counter() - t0
        t0 = time.perf_counter()
        model.reduce()
        t_reduce = time.perf_counter() - t0
        t0 = time.perf_counter()
        hcg = model.print("c", ["H", "C", "G"])
        p = model.print("c", ["P"])
        t_print = time.perf_counter() - t0
        ops = {k: re.search(r"operations: (.*)", c).group(1)  # type: ignore[union-attr]
               for k, c in (("hcg", hcg), ("p", p))}
        sigs = {k: SIGNATURE.search(c).group(0)[3:] for k, c in (("hcg", hcg), ("p", p))}  # type: ignore[union-attr]

        log("  compiling the generated code ...")
        gen_exe = build_generated(work, hcg, p)
        pin_exe = build_pinocchio()
        (work / "model.txt").write_text(model_text(mech))
        write_states(work / "states.bin", q, qd, qdd)
        log("  running the C and C++ drivers ...")
        # alternate the two drivers (the machine is shared): best figure of each over rounds
        gen: dict = {}
        pin: dict = {}
        for _ in range(args.rounds):
            g1 = json.loads(run([str(gen_exe), str(work / "states.bin"), str(args.repeats)]))
            p1 = json.loads(run([str(pin_exe), str(work / "model.txt"), str(work / "states.bin"),
                                 str(args.repeats)]))
            for dst, src, keys in ((gen, g1, ("ns_hcg", "ns_p")),
                                   (pin, p1, ("ns_crba_nle", "ns_rnea"))):
                best = {k: min(dst.get(k, float("inf")), src[k]) for k in keys}
                dst.update(src)
                dst.update(best)
        H = np.array(gen["H"]).reshape(n, n)
        C = np.array(gen["C"]).reshape(n, n, n)
        G = np.array(gen["G"])
        nle = np.einsum("ijk,j,k->i", C, qd[0], qd[0]) + G
        err = {"H": np.abs(H - np.array(pin["H"]).reshape(n, n)).max(),
               "nle": np.abs(nle - np.array(pin["nle"])).max(),
               "G": np.abs(G - np.array(pin["G"])).max(),
               "P": np.abs(np.array(gen["P"]) - np.array(pin["P"])).max()}
        scale = max(np.abs(np.array(pin["H"])).max(), np.abs(np.array(pin["P"])).max())

        log("  Python side ...")
        py = python_side(model, mech, q, qd, qdd, args.py_repeats, min(N, 10_000))
        model.close()

    rel = Path(args.mechanism).resolve()
    with contextlib.suppress(ValueError):
        rel = rel.relative_to(ROOT)
    cmd = "python benchmarks/bench_eval_speed.py" + (
        "" if str(rel) == "examples/puma560.yaml" else f" {rel}")
    o: list[str] = []
    w = o.append
    w(f"### Evaluation speed: printed model vs Pinocchio ({fr.name}, n = {n})")
    w("")
    w(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), Python {platform.python_version()}, "
      f"{compiler_version('gcc')}.  Command: `{cmd}`.")
    w(f"{N:,} random states (q uniform in [−π, π], q̇, q̈ standard normal, seed {args.seed}); "
      f"C/C++: ns per state = best of {args.repeats} passes over all states / {N:,}, the two "
      f"drivers run alternately {args.rounds} times, best kept; "
      f"flags `{' '.join(CFLAGS)}` for both; Pinocchio {pin_version()} header-only (its "
      "templates compiled in the driver with these flags), model built in C++ from the same "
      "numbers as robosym's Mechanism (aligned RZ joints).")
    w("")
    w(f"robosym: form {t_form:.2f} s, reduce {t_reduce:.2f} s, print (both) {t_print:.2f} s.  "
      f"Printed H,C,G: {ops['hcg']}; printed P: {ops['p']}.")
    w("")
    w(f"- `{sigs['hcg']}` (H, C tensor, G)")
    w(f"- `{sigs['p']}` (P)")
    w("")
    w("| C / C++ | ns / state | Pinocchio ns / state | Pinocchio / generated |")
    w("|---|---:|---:|---:|")
    w(f"| generated H + C (tensor) + G vs `crba` + `nonLinearEffects` | {gen['ns_hcg']:.1f} | "
      f"{pin['ns_crba_nle']:.1f} | {pin['ns_crba_nle'] / gen['ns_hcg']:.2f}× |")
    w(f"| generated P vs `rnea` | {gen['ns_p']:.1f} | {pin['ns_rnea']:.1f} | "
      f"{pin['ns_rnea'] / gen['ns_p']:.2f}× |")
    w("")
    w("Note: the generated H + C + G fills the whole C tensor (n³ = "
      f"{n ** 3} entries, {C.astype(bool).sum()} non-zero) and H; `nonLinearEffects` gives "
      "only the "
      "vector C(q, q̇)q̇ + G for one q̇.")
    w("")
    w(f"Cross-check at state 0 (max abs error, largest |entry| {scale:.3g}): "
      f"H vs `crba` {err['H']:.2e}; q̇ᵀCq̇ + G vs `nonLinearEffects` {err['nle']:.2e}; "
      f"G vs `computeGeneralizedGravity` {err['G']:.2e}; P vs `rnea` {err['P']:.2e}.")
    w("")
    us = 1e6
    w(f"| Python (µs / state) | robosym | Pinocchio Python API, Python loop over "
      f"{py['n_loop']:,} states | Pinocchio / robosym |")
    w("|---|---:|---:|---:|")
    pin_all = py["pin_crba_nle"] + py["pin_rnea"]
    w(f"| batch NumPy plan, whole model H, C, G, P and q̇ᵀCq̇ (`Model.evaluate(q, qd, qdd, batch=True)`, "
      f"includes loading the graph) vs `crba` + `nonLinearEffects` + `rnea` | "
      f"{py['api_evaluate'] * us:.2f} | {pin_all * us:.2f} | {pin_all / py['api_evaluate']:.2f}× |")
    w(f"| batch NumPy plan, whole model, `Plan` compiled once | {py['plan'] * us:.2f} | "
      f"{pin_all * us:.2f} | {pin_all / py['plan']:.2f}× |")
    w(f"| printed Python module H, C, G on q of shape ({N}, {n}) vs `crba` + "
      f"`nonLinearEffects` | {py['py_hcg'] * us:.2f} | {py['pin_crba_nle'] * us:.2f} | "
      f"{py['pin_crba_nle'] / py['py_hcg']:.2f}× |")
    w(f"| printed Python module P on ({N}, {n}) arrays vs `rnea` | {py['py_p'] * us:.2f} | "
      f"{py['pin_rnea'] * us:.2f} | {py['pin_rnea'] / py['py_p']:.2f}× |")
    w("")
    w(f"Python figures: best of {args.py_repeats} interleaved rounds; the NumPy paths "
      f"evaluate all {N:,} states in "
      "one call (time / N), Pinocchio is called once per state.  Cross-check at state 0 "
      f"against Pinocchio (H, q̇ᵀCq̇ + G, P): plan {py['err_plan']:.2e}, printed Python "
      f"{py['err_py']:.2e}.")
    print("\n".join(o))


def pin_version() -> str:
    try:
        import pinocchio as pin

        return pin.__version__
    except ImportError:  # pragma: no cover
        return "?"


if __name__ == "__main__":
    main()
