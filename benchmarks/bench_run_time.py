"""CPU time, peak memory and operation counts of `robosym run` (form + reduce + print C) on
random serial robots with general axes and on real arms.

    python benchmarks/bench_run_time.py sweep [--n 3,4,...,12] [--cap 900] [--png FILE]
    python benchmarks/bench_run_time.py robots [CASE ...]   # ur5 z1 kinova arm7 panda ...
    python benchmarks/bench_run_time.py panda-urdf DST.urdf  # the Panda with fingers fixed

A CASE of ``robots`` is a name of ROBOTS, a path, or r:N / t:N (a random serial robot /
tree, ``random_mechanism(1, N)``).

Each case runs in a fresh subprocess (CPU time = its user + system time from
``resource.getrusage(RUSAGE_SELF)``, peak memory = its ``ru_maxrss``) doing what ``robosym
run`` does: ``Model.form`` (a random mechanism: ``robosym.samples.random_mechanism(1, n,
tree=False)``, about 30 % prismatic joints, random axes), ``Model.reduce`` (the whole
model, then its second round over P) and ``Model.print("c")``.  The operation counts are
docs/DESIGN.md §5 counts of each quantity's reachable subgraph (``graph_cost`` with that
quantity's elements as roots) and of the whole model.  ``sweep`` fits log(CPU s) against
log n by least squares and writes the picture; both print Markdown.

The generic recursive Newton–Euler count P is compared with is 130n − 68 multiplications +
101n − 56 additions.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ERD = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" \
    / "robots"
ROBOTS = {
    "ur5": ERD / "ur_description/urdf/ur5_robot.urdf",
    "z1": ERD / "z1_description/urdf/z1.urdf",
    "kinova": ERD / "kinova_description/robots/kinova.urdf",
    "arm7": ROOT / "examples/arm7.urdf",
    "panda": ERD / "panda_description/urdf/panda.urdf",
    "talos_left_arm": ERD / "talos_data/robots/talos_left_arm.urdf",
    "xarm7": ERD / "xarm_description/urdf/xarm7.urdf",
    "puma560": ROOT / "examples/puma560.yaml",
    "talos_reduced": ERD / "talos_data/robots/talos_reduced.urdf",
}

CHILD = r"""
import json, resource, sys, time
import robosym
from robosym.core.opcount import graph_cost
db, spec = sys.argv[1], json.loads(sys.argv[2])
if "n" in spec:
    from robosym.samples import random_mechanism
    mech = random_mechanism(1, spec["n"], tree=spec.get("tree", False))
else:
    mech = spec["path"]
t0 = time.perf_counter()
with robosym.Model(db) as m:
    f = m.form(mech, replace=True)
    t_form = time.perf_counter() - t0
    res = m.reduce()
    code = m.print("c")
    g = m.graph()
wall = time.perf_counter() - t0
ru = resource.getrusage(resource.RUSAGE_SELF)
per = {q: graph_cost(g, [e.code for e in g.elements if e.quantity == q]).as_dict()
       for q in sorted({e.quantity for e in g.elements})}
hg = graph_cost(g, [e.code for e in g.elements if e.quantity in ("H", "G")]).as_dict()
passes = {}
for r in res:
    passes[r.method] = passes.get(r.method, 0.0) + r.seconds
print(json.dumps({"n": f.joints and len(f.joints), "cpu": ru.ru_utime + ru.ru_stime,
    "wall": wall, "form_s": t_form, "peak_mb": ru.ru_maxrss / 1024, "formed": f.cost.total,
    "whole": graph_cost(g).as_dict(), "per": per, "HG": hg, "passes": passes}))
"""


def fixed_fingers(src: Path, dst: Path) -> Path:
    """The URDF with its finger joints (names containing 'finger') made fixed: the 7-DOF
    Panda arm (Pinocchio and CasADi's script have no mimic coupling)."""
    import xml.etree.ElementTree as ET  # a trusted benchmark input

    tree = ET.parse(src)
    for joint in tree.getroot().iter("joint"):
        if "finger" in joint.get("name", ""):
            for tag in ("mimic", "axis", "limit"):
                for el in joint.findall(tag):
                    joint.remove(el)
            joint.set("type", "fixed")
    tree.write(dst)
    return dst


def case_mechanism(case: str, work: Path) -> object:
    """The mechanism of a benchmark case: r:N / t:N a random serial robot / tree
    (random_mechanism(1, N)), a name of ROBOTS (panda: fingers fixed, written into
    ``work``) or a path."""
    if case.startswith(("r:", "t:")):
        from robosym.samples import random_mechanism
        return random_mechanism(1, int(case[2:]), tree=case.startswith("t:"))
    if case in ROBOTS:
        return str(fixed_fingers(ROBOTS[case], work / "p.urdf") if case == "panda"
                   else ROBOTS[case])
    return case


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def child(spec: dict, work: Path, cap: float) -> dict | str:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    db = work / "m.db"
    db.unlink(missing_ok=True)
    try:
        r = subprocess.run([sys.executable, "-W", "ignore", "-c", CHILD, str(db),
                            json.dumps(spec)], capture_output=True, text=True, timeout=cap,
                           env=env)
    except subprocess.TimeoutExpired:
        return f"> {cap:.0f} s (killed)"
    if r.returncode != 0:
        return "failed: " + (r.stderr.strip().splitlines() or ["?"])[-1][:160]
    return json.loads(r.stdout.strip().splitlines()[-1])


def generic(n: int) -> int:
    return (130 * n - 68) + (101 * n - 56)


def header(cmd: str) -> list[str]:
    return [f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on "
            f"{platform.node()} ({os.cpu_count()} CPUs, {platform.machine()}), Python "
            f"{platform.python_version()}.  Command: `{cmd}`.", ""]


def sweep(args: argparse.Namespace) -> None:
    import numpy as np

    ns = [int(x) for x in args.n.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for n in ns:
            log(f"  random serial n={n} ...")
            r = child({"n": n}, Path(d), args.cap)
            rows.append((n, r))
            log(f"    {json.dumps(r)}")
    ok = [(n, r) for n, r in rows if isinstance(r, dict)]
    fit = ""
    if len(ok) >= 3:
        x = np.log([n for n, _ in ok])
        y = np.log([r["cpu"] for _, r in ok])
        k, _ = np.polyfit(x, y, 1)
        k6 = [(a, b) for a, b in zip(x, y, strict=True) if a >= np.log(6)]
        fit = f"Fitted exponent (least squares of log CPU s on log n, n = {ok[0][0]}..{ok[-1][0]}): **{k:.2f}**"
        if len(k6) >= 3:
            k2, _ = np.polyfit([a for a, _ in k6], [b for _, b in k6], 1)
            fit += f"; over n ≥ 6 only: {k2:.2f}"
        fit += "."
    out = header("python benchmarks/bench_run_time.py sweep " + " ".join(sys.argv[2:]))
    out += ["| n | CPU s | wall s | peak MB | ops formed | ops after run | P ops | generic RNEA "
            "130n−68 + 101n−56 | P / generic | H ops | H,G ops | slowest pass (s) |",
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for n, r in rows:
        if isinstance(r, str):
            out.append(f"| {n} | {r} | | | | | | {generic(n):,} | | | | |")
            continue
        p = r["per"].get("P", {}).get("total", 0)
        slow = max(r["passes"].items(), key=lambda kv: kv[1])
        out.append(f"| {n} | {r['cpu']:.1f} | {r['wall']:.1f} | {r['peak_mb']:.0f} | "
                   f"{r['formed']:,} | {r['whole']['total']:,} | {p:,} | {generic(n):,} | "
                   f"{p / generic(n):.2f} | {r['per'].get('H', {}).get('total', 0):,} | "
                   f"{r['HG']['total']:,} | {slow[0]} {slow[1]:.1f} |")
    out += ["", fit]
    print("\n".join(out))
    if ok and args.png:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11, 4.4), dpi=110, layout="constrained")
        a1, a2 = fig.subplots(1, 2)
        n_ok = [n for n, _ in ok]
        a1.loglog(n_ok, [r["cpu"] for _, r in ok], "o-", label="robosym run (CPU s)")
        if len(ok) >= 2:
            c0 = ok[0][1]["cpu"] / ok[0][0] ** 2.5
            a1.loglog(n_ok, [c0 * n ** 2.5 for n in n_ok], "k:", label="∝ n^2.5")
        a1.set_xlabel("joints n")
        a1.set_ylabel("CPU seconds")
        a1.set_title("run time, random serial, general axes")
        a1.legend(fontsize=8)
        a2.plot(n_ok, [r["per"]["P"]["total"] for _, r in ok], "o-", label="P after run")
        a2.plot(n_ok, [generic(n) for n in n_ok], "k--", label="generic RNEA 231n − 124")
        a2.plot(n_ok, [0.7 * generic(n) for n in n_ok], "k:", label="0.7 × generic")
        a2.plot(n_ok, [r["per"]["H"]["total"] for _, r in ok], "s-", label="H after run")
        a2.set_xlabel("joints n")
        a2.set_ylabel("operations")
        a2.set_title("operation counts")
        a2.legend(fontsize=8)
        for ax in (a1, a2):
            ax.grid(alpha=0.3, which="both")
        fig.savefig(args.png, format="png")


def robots(args: argparse.Namespace) -> None:
    names = args.names or ["ur5", "z1", "kinova", "arm7", "panda", "talos_left_arm", "xarm7"]
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for name in names:
            log(f"  {name} ...")
            if name.startswith(("r:", "t:")):
                spec = {"n": int(name[2:]), "tree": name.startswith("t:")}
            else:
                spec = {"path": str(case_mechanism(name, Path(d)))}
            r = child(spec, Path(d), args.cap)
            rows.append((name, r))
            log(f"    {json.dumps(r)}")
    out = header("python benchmarks/bench_run_time.py robots " + " ".join(sys.argv[2:]))
    out += ["| robot | n | CPU s | wall s | peak MB | ops formed | ops after run | P | H | H,G "
            "| C | slowest pass (s) |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for name, r in rows:
        if isinstance(r, str):
            out.append(f"| {name} | | {r} | | | | | | | | | |")
            continue
        per = r["per"]
        slow = max(r["passes"].items(), key=lambda kv: kv[1])
        out.append(f"| {name} | {r['n']} | {r['cpu']:.1f} | {r['wall']:.1f} | "
                   f"{r['peak_mb']:.0f} | {r['formed']:,} | {r['whole']['total']:,} | "
                   f"{per.get('P', {}).get('total', 0):,} | {per.get('H', {}).get('total', 0):,} | "
                   f"{r['HG']['total']:,} | {per.get('C', {}).get('total', 0):,} | "
                   f"{slow[0]} {slow[1]:.1f} |")
    print("\n".join(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    s = sub.add_parser("sweep")
    s.add_argument("--n", default=",".join(map(str, range(3, 13))))
    s.add_argument("--cap", type=float, default=900.0)
    s.add_argument("--png", default=str(ROOT / "benchmarks" / "scaling.png"))
    r = sub.add_parser("robots")
    r.add_argument("names", nargs="*")
    r.add_argument("--cap", type=float, default=900.0)
    u = sub.add_parser("panda-urdf", help="write the Panda URDF with its fingers fixed")
    u.add_argument("dst")
    args = ap.parse_args()
    if args.what == "panda-urdf":
        print(fixed_fingers(ROBOTS["panda"], Path(args.dst)))
    else:
        sweep(args) if args.what == "sweep" else robots(args)


if __name__ == "__main__":
    main()
