"""The example-robot-data corpus: form time, run time and operations after the reduction.

    PYTHONPATH=$PWD python benchmarks/bench_corpus.py                  # every URDF, fixed base
    PYTHONPATH=$PWD python benchmarks/bench_corpus.py --floating       # the floating robots too
    PYTHONPATH=$PWD python benchmarks/bench_corpus.py --only solo --floating --timeout 120
    PYTHONPATH=$PWD python benchmarks/bench_corpus.py --only ur5_robot,solo12 --floating

Each robot runs in a fresh subprocess on a fresh SQLite database: ``Model.form`` (form s:
load + graph_form + write), then ``Model.reduce`` (every step) and ``Model.print('c')``
(run s: form + reduce + print, as ``robosym run``).  ``ops`` are the model's operation count
(robosym.core.opcount) after form and after reduce.  A robot whose subprocess passes
``--timeout`` seconds is reported as skipped with its form figures when form finished; one
whose form has more than ``--max-ops`` operations is only formed (the reduction of such a
model takes longer than the timeout here: solo12 floating, 19,143 operations, takes 31 s).
Prints a Markdown table (robot, base, dof, form s, run s, ops after form, ops after reduce).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = Path(pin.__file__).resolve().parents[4] / "share" / "example-robot-data" / "robots"
# legged, humanoid and flying robots: also formed with a floating base (form --floating)
FLOATING = (
    "a1_description/", "anymal_b_simple_description/robots/anymal.urdf",
    "anymal_c_simple_description/", "b1_description/urdf/b1.urdf", "bolt_description/",
    "go1_description/", "go2_description/", "hector_description/", "hyq_description/",
    "iris_description/", "laikago_description/", "solo_description/", "talos_data/robots/talos_",
    "borinot_description/", "hextilt_description/", "simple_humanoid_description/",
    "romeo_description/urdf/romeo_small.urdf", "icub_description/robots/icub_reduced.urdf",
    "g1_description/urdf/g1_29dof_rev_1_0.urdf", "human_description/",
)


def one(path: str, floating: bool, progress: Path, max_ops: int) -> dict[str, object]:
    """Form, reduce and print one robot (in the child process); partial results are
    written to ``progress`` as they come, for the parent to report on a timeout."""
    from robosym import Model

    out: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp:
        m = Model(f"sqlite:///{tmp}/m.db")
        t0 = time.perf_counter()
        r = m.form(path, floating=floating)
        out.update(dof=len(r.joints), form_s=time.perf_counter() - t0, ops_form=r.cost.total)
        progress.write_text(json.dumps(out))
        if r.cost.total > max_ops:
            return out
        m.reduce()
        m.print("c")
        out["run_s"] = time.perf_counter() - t0
        out["ops_reduced"] = m.status().operations["total"]
    progress.write_text(json.dumps(out))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--max-ops", type=int, default=40000)
    ap.add_argument("--floating", action="store_true", help="add the floating-base rows")
    ap.add_argument("--floating-only", action="store_true")
    ap.add_argument("--only", help="robots whose path contains this text (or one of these "
                    "texts, comma-separated)")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--progress", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        one(a.one, a.floating, Path(a.progress), a.max_ops)
        return
    robots = sorted(str(p.relative_to(ROBOTS)) for p in ROBOTS.rglob("*.urdf"))
    if a.only:
        robots = [r for r in robots if any(t in r for t in a.only.split(","))]
    cases = [] if a.floating_only else [(r, False) for r in robots]
    if a.floating or a.floating_only:
        cases += [(r, True) for r in robots if any(r.startswith(f) for f in FLOATING)]
    print("| robot | base | dof | form s | run s | ops after form | ops after reduce | note |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | --- |")
    for robot, floating in cases:
        with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
            progress = Path(f.name)
        cmd = [sys.executable, __file__, "--one", str(ROBOTS / robot), "--progress",
               str(progress), "--max-ops", str(a.max_ops)] + (["--floating"] if floating else [])
        note = ""
        try:
            res = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
            if res.returncode != 0:
                note = "refused: " + (res.stderr.strip().splitlines() or ["?"])[-1][:120]
        except subprocess.TimeoutExpired:
            note = f"reduce skipped: over {a.timeout:.0f} s"
        data = json.loads(progress.read_text() or "{}")
        progress.unlink()
        if "run_s" in data:  # finished; only the process's exit came after the timeout
            note = ""
        if not note and "run_s" not in data and "ops_form" in data:
            note = f"reduce skipped: over {a.max_ops} operations after form"

        def cell(key: str, fmt: str, data: dict = data) -> str:  # type: ignore[type-arg]
            return format(data[key], fmt) if key in data else "–"

        print(f"| {robot} | {'floating' if floating else 'fixed'} | {cell('dof', 'd')} | "
              f"{cell('form_s', '.2f')} | {cell('run_s', '.1f')} | {cell('ops_form', 'd')} | "
              f"{cell('ops_reduced', 'd')} | {note} |", flush=True)


if __name__ == "__main__":
    main()
