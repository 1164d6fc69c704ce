"""Scaling of graph_form and reduce with the number of joints.

    python benchmarks/bench_scaling.py [--cap 300] [--quantity H,C,G,P] [--png FILE.png]

Mechanisms: random serial chains n = 2..12 (``robosym.samples.random_mechanism(seed, n,
tree=False)``), random trees n = 4..32 (``tree=True``) and the 32-DOF Talos
(talos_reduced.urdf from example-robot-data, mimic joints made fixed as in
benchmarks/bench_form_eval.py).  For each, in fresh subprocesses (so peak memory is that
step's ``ru_maxrss``): form time (form_graph + save_model into a new database), rows
(graph_variable + graph_addend + graph_factor + model_element), operation count (docs/DESIGN.md §5)
after form; then ``Model.reduce`` with a per-model time cap (the child is killed at the cap and
the row says so; once a model of a family hits the cap, the larger ones of that family are not
reduced), reduce time, rows and operation count after reduce.

Prints a Markdown table and writes a log-log PNG of the times and operation counts vs n.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

SERIAL = list(range(2, 13))
TREES = [4, 8, 12, 16, 24, 32]
SEED = 1

FORM_CHILD = r"""
import json, resource, sys, time
import robosym
from robosym.db import store
from robosym.core import phases
from robosym.db.database import init_database, open_engine, transaction
from robosym.formation.newton_euler import form_graph
from robosym.core.opcount import graph_cost
db, spec = sys.argv[1], json.loads(sys.argv[2])
t0 = time.perf_counter()
if spec["kind"] == "random":
    from robosym.samples import random_mechanism
    mech = random_mechanism(spec["seed"], spec["n"], tree=spec["tree"])
else:
    from robosym.loaders import load_mechanism
    mech = load_mechanism(spec["path"])
t_load = time.perf_counter() - t0
t0 = time.perf_counter()
graph = form_graph(mech)
init_database(db)
engine = open_engine(db, write=True)
with transaction(engine) as s:
    store.save_model(s, mech, graph, phases.STARTING_GRAPH, {})
engine.dispose()
dt = time.perf_counter() - t0
cost = graph_cost(graph)
with robosym.Model(db) as m:
    st = m.status()
rows = sum(st.tables[k]
           for k in ("graph_variable", "graph_addend", "graph_factor", "model_element"))
print(json.dumps({"name": mech.name, "n": mech.n, "seconds": dt, "load_seconds": t_load,
    "rows": rows, "ops": cost.as_dict(),
    "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

REDUCE_CHILD = r"""
import json, resource, sys, time
import robosym
db, quantities = sys.argv[1], sys.argv[2]
with robosym.Model(db) as m:
    t0 = time.perf_counter()
    res = m.reduce(quantities=quantities.split(",") if quantities else [])
    dt = time.perf_counter() - t0
    st = m.status()
rows = sum(st.tables[k]
           for k in ("graph_variable", "graph_addend", "graph_factor", "model_element"))
print(json.dumps({"seconds": dt, "rows": rows, "ops": res[-1].after.as_dict(),
    "passes": [[r.method, round(r.seconds, 3)] for r in res],
    "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def child(code: str, args: list[str], timeout: float | None) -> dict | str:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    try:
        r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                           timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return f"> {timeout:.0f} s (killed)"
    if r.returncode != 0:
        return "failed: " + (r.stderr.strip().splitlines() or ["?"])[-1][:120]
    return json.loads(r.stdout.strip().splitlines()[-1])


def talos_spec(work: Path) -> dict:
    from bench_form_eval import talos_urdf, without_mimic

    return {"kind": "urdf", "path": str(without_mimic(talos_urdf(), work / "talos_nomimic.urdf")),
            "label": "Talos (talos_reduced, mimic fixed)", "family": "talos"}


def measure(specs: list[dict], cap: float, quantities: str, work: Path) -> list[dict]:
    rows = []
    capped: set[str] = set()
    for i, spec in enumerate(specs):
        db = str(work / f"m{i}.db")
        log(f"  {spec['label']}: form ...")
        f = child(FORM_CHILD, [db, json.dumps(spec)], None)
        row = {"spec": spec, "form": f}
        if isinstance(f, dict):
            if spec["family"] in capped:
                row["reduce"] = "not run (a smaller model of this family hit the cap)"
            else:
                log(f"  {spec['label']}: reduce (cap {cap:.0f} s) ...")
                r = child(REDUCE_CHILD, [db, quantities], cap)
                row["reduce"] = r
                if isinstance(r, str) and r.startswith(">"):
                    capped.add(spec["family"])
        rows.append(row)
        Path(db).unlink(missing_ok=True)
    return rows


def table(rows: list[dict], cap: float, quantities: str) -> list[str]:
    out = ["| mechanism | n | form s | form peak MB | rows after form | ops after form | "
           "reduce s | reduce peak MB | rows after reduce | ops after reduce | ops ratio |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for row in rows:
        f, r, spec = row["form"], row.get("reduce"), row["spec"]
        if not isinstance(f, dict):
            out.append(f"| {spec['label']} | {spec.get('n', '')} | {f} | | | | | | | | |")
            continue
        cells = [spec["label"], str(f["n"]), f"{f['seconds']:.2f}", f"{f['peak_mb']:.0f}",
                 f"{f['rows']:,}", f"{f['ops']['total']:,}"]
        if isinstance(r, dict):
            cells += [f"{r['seconds']:.2f}", f"{r['peak_mb']:.0f}", f"{r['rows']:,}",
                      f"{r['ops']['total']:,}", f"{r['ops']['total'] / f['ops']['total']:.2f}"]
        else:
            cells += [str(r), "", "", "", ""]
        out.append("| " + " | ".join(cells) + " |")
    return out


def plot(rows: list[dict], path: Path, quantities: str) -> None:
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    fig = Figure(figsize=(11, 4.6), dpi=110, layout="constrained")
    ax_t, ax_o = fig.subplots(1, 2)
    styles = {"serial": ("o", "#4c72b0", "random serial"), "tree": ("s", "#55a868", "random tree"),
              "talos": ("*", "#c44e52", "Talos 32-DOF")}
    for fam, (mk, col, label) in styles.items():
        rs = [r for r in rows if r["spec"]["family"] == fam and isinstance(r["form"], dict)]
        if not rs:
            continue
        ns = [r["form"]["n"] for r in rs]
        ms = 10 if mk == "*" else 5
        ax_t.plot(ns, [r["form"]["seconds"] for r in rs], mk + "--", color=col, ms=ms,
                  label=f"{label}: form", mfc="white")
        red = [(r["form"]["n"], r["reduce"]["seconds"]) for r in rs
               if isinstance(r.get("reduce"), dict)]
        if red:
            ax_t.plot(*zip(*red, strict=True), mk + "-", color=col, ms=ms, label=f"{label}: reduce")
        ax_o.plot(ns, [r["form"]["ops"]["total"] for r in rs], mk + "--", color=col, ms=ms,
                  mfc="white", label=f"{label}: after form")
        red_o = [(r["form"]["n"], r["reduce"]["ops"]["total"]) for r in rs
                 if isinstance(r.get("reduce"), dict)]
        if red_o:
            ax_o.plot(*zip(*red_o, strict=True), mk + "-", color=col, ms=ms,
                      label=f"{label}: after reduce")
    for ax, ylabel, title in ((ax_t, "seconds", "form and reduce time"),
                              (ax_o, "operations (docs/DESIGN.md §5)",
                               f"operation count ({quantities or 'H, C, G, P'})")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("joints n")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.set_xlim(1.8, 36)
        ax.set_xticks([2, 4, 8, 16, 32], ["2", "4", "8", "16", "32"])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.grid(which="both", alpha=0.25)
        ax.legend(fontsize=7)
    fig.savefig(path, format="png")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cap", type=float, default=300.0, help="reduce time cap per model, s")
    ap.add_argument("--quantity", default="", help="quantities to reduce (default: all)")
    ap.add_argument("--png", default=str(ROOT / "benchmarks" / "scaling.png"))
    ap.add_argument("--serial", default=",".join(map(str, SERIAL)))
    ap.add_argument("--trees", default=",".join(map(str, TREES)))
    ap.add_argument("--no-talos", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        specs = [{"kind": "random", "seed": SEED, "n": n, "tree": False, "family": "serial",
                  "label": f"random serial n={n}"} for n in map(int, args.serial.split(",")) if n]
        specs += [{"kind": "random", "seed": SEED, "n": n, "tree": True, "family": "tree",
                   "label": f"random tree n={n}"} for n in map(int, args.trees.split(",")) if n]
        if not args.no_talos:
            specs.append(talos_spec(work))
        rows = measure(specs, args.cap, args.quantity, work)
    plot(rows, Path(args.png), args.quantity)
    argstr = " ".join(a for a in (argv if argv is not None else sys.argv[1:]))
    o = ["### Scaling of form and reduce with n",
         "",
         f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
         f"({os.cpu_count()} CPUs, {platform.machine()}), Python {platform.python_version()}. "
         f"Command: `python benchmarks/bench_scaling.py{' ' + argstr if argstr else ''}`.  "
         f"Random mechanisms: `random_mechanism({SEED}, n, tree=...)` (about 30 % prismatic "
         "joints, random axes and placements, symbolic-free numbers).  Each step in a fresh "
         "subprocess (peak MB = its ru_maxrss); reduce = `Model.reduce` of "
         f"{args.quantity or 'the whole model (H, C tensor, G, P)'}, capped at {args.cap:.0f} s "
         "per model.  Ops = docs/DESIGN.md §5 count of the whole model (`graph_cost` after form, the "
         f"last pass's count after reduce).  Plot: `{Path(args.png).name}`.",
         "", *table(rows, args.cap, args.quantity)]
    print("\n".join(o))


if __name__ == "__main__":
    main()
