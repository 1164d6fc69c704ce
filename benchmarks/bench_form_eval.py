"""Benchmark of graph_form and num_values.

    python benchmarks/bench_form_eval.py            # PUMA 560 and the 32-DOF Talos tree
    python benchmarks/bench_form_eval.py --puma-only --states 1000   # the quick check

Measures, each in a fresh subprocess (so peak memory, ru_maxrss, is the step's own):
form time, variables / addends / rows, peak memory; one PUMA state by level-ordered queries
(num_values); 100,000 PUMA states by the batch NumPy plan.  Prints a Markdown table.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def without_mimic(src: Path, dst: Path) -> Path:
    """The URDF with its mimic joints made fixed, as Pinocchio's buildModelFromUrdf treats
    them (robosym refuses mimic joints); Talos's grippers have 24 of them."""
    import xml.etree.ElementTree as ET  # the file is a trusted benchmark input

    tree = ET.parse(src)
    for joint in tree.getroot().iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            joint.remove(mimic)
            joint.set("type", "fixed")
    tree.write(dst)
    return dst


def talos_urdf() -> Path:
    """example-robot-data ships the URDF under site-packages/cmeel.prefix."""
    import sysconfig

    base = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data"
    return base / "robots" / "talos_data" / "robots" / "talos_reduced.urdf"


CHILD = r"""
import json, resource, sys, time
import robosym
db, path = sys.argv[1], sys.argv[2]
with robosym.Model(db) as m:
    t0 = time.perf_counter()
    r = m.form(path, replace=True)
    dt = time.perf_counter() - t0
    st = m.status()
rows = sum(st.tables[k] for k in ("graph_variable", "graph_addend", "graph_factor", "model_element"))
print(json.dumps({"seconds": dt, "form_seconds_in_api": r.seconds, "variables": r.variables,
    "addends": r.addends, "factors": r.factors, "rows": rows, "joints": len(r.joints),
    "ops": r.cost.total, "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

EVAL_CHILD = r"""
import json, sys, time
import numpy as np
import robosym
db, N = sys.argv[1], int(sys.argv[2])
m = robosym.Model(db)
rng = np.random.default_rng(0)
n = m.info().n
one = (rng.uniform(-3, 3, n), rng.normal(size=n), rng.normal(size=n))
m.evaluate(*one, batch=False)  # warm-up
times = []
for _ in range(5):
    t0 = time.perf_counter(); m.evaluate(*one, batch=False); times.append(time.perf_counter() - t0)
many = (rng.uniform(-3, 3, (N, n)), rng.normal(size=(N, n)), rng.normal(size=(N, n)))
t0 = time.perf_counter(); m.evaluate(*many, batch=True); tb = time.perf_counter() - t0
m.close()
print(json.dumps({"one_state_ms": 1000 * min(times), "batch_s": tb, "N": N}))
"""


def run_child(code: str, *args: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--puma-only", action="store_true", help="skip the 32-DOF Talos tree")
    ap.add_argument("--states", type=int, default=100_000,
                    help="PUMA states for the batch NumPy plan (default 100,000)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    print(f"date: {time.strftime('%Y-%m-%d')}; machine: {platform.node()} {platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}")
    rows = []
    mechanisms: list[tuple[str, Path]] = [("puma560", ROOT / "examples" / "puma560.yaml")]
    if not args.puma_only:
        mechanisms.append(("talos_reduced (32 DOF tree)",
                           without_mimic(talos_urdf(), tmp / "talos_reduced.urdf")))
    for name, path in mechanisms:
        db = str(tmp / f"{name.split()[0]}.db")
        r = run_child(CHILD, db, str(path))
        rows.append((name, r))
        if name == "puma560":
            ev = run_child(EVAL_CHILD, db, str(args.states))
    print("| mechanism | joints | form (s) | variables | addends | factors | rows | ops | peak MB |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in rows:
        print(f"| {name} | {r['joints']} | {r['form_seconds_in_api']:.2f} | {r['variables']} | "
              f"{r['addends']} | {r['factors']} | {r['rows']} | {r['ops']} | {r['peak_mb']:.0f} |")
    print()
    print(f"PUMA 560 one state, level-ordered queries (num_values): {ev['one_state_ms']:.1f} ms")
    print(f"PUMA 560 {ev['N']:,} states, batch NumPy plan: {ev['batch_s']:.2f} s")


if __name__ == "__main__":
    main()
