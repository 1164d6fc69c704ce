"""MJCF models (gymnasium's assets, dm_control's suite): form time, run time, operations.

    PYTHONPATH=$PWD python benchmarks/bench_mjcf.py                      # the whole corpus
    PYTHONPATH=$PWD python benchmarks/bench_mjcf.py --only dm_control/walker --timeout 600
    PYTHONPATH=$PWD python benchmarks/bench_mjcf.py --max-ops 60000 -o /tmp/mjcf_table.md

The corpus is tests/mjcf_corpus.py's (every ``*.xml`` of gymnasium's ``envs/mujoco/assets``
and dm_control's ``suite`` that MuJoCo compiles; dm_control's ``humanoid_CMU.xml`` and
``dog.xml`` are in the suite).  Each model runs in a fresh subprocess on a fresh SQLite
database: ``Model.form`` (form s: MuJoCo's compile + the loader + graph_form + write), then
``Model.reduce`` (every step) and ``Model.print('c')`` (run s: form + reduce + print, as
``robosym run``).  ``ops`` are the model's operation count after form and after the run.  A
model whose subprocess passes ``--timeout`` seconds is reported with its form figures; one
whose form has more than ``--max-ops`` operations is only formed.  dof: robosym's velocity
coordinates (MuJoCo's nv less the six of a free object left out, see the note).  Prints a
Markdown table (and writes it to ``-o`` when given).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def one(path: str, progress: Path, max_ops: int) -> None:
    """Form, reduce and print one model (in the child process); partial results are written
    to ``progress`` as they come, for the parent to report on a timeout."""
    from robosym import Model

    out: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp:
        m = Model(f"sqlite:///{tmp}/m.db")
        t0 = time.perf_counter()
        r = m.form(path)
        out.update(dof=len(r.joints), form_s=time.perf_counter() - t0, ops_form=r.cost.total,
                   floating=r.floating,
                   left_out=[w.split("'")[1] for w in r.warnings if w.startswith("free body")])
        progress.write_text(json.dumps(out))
        if r.cost.total > max_ops:
            return
        m.reduce()
        m.print("c")
        out["run_s"] = time.perf_counter() - t0
        out["ops_reduced"] = m.status().operations["total"]
    progress.write_text(json.dumps(out))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--max-ops", type=int, default=60000)
    ap.add_argument("--only", help="models whose id (gymnasium/ant.xml) contains this text")
    ap.add_argument("-o", "--output", help="also write the table to this file")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--progress", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        one(a.one, Path(a.progress), a.max_ops)
        return
    from tests.mjcf_corpus import corpus

    entries = [e for e in corpus() if not a.only or a.only in e.id]
    lines = ["| model | base | dof | form s | run s | ops after form | ops after run | note |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | --- |"]
    print("\n".join(lines), flush=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for e in entries:
        with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
            progress = Path(f.name)
        cmd = [sys.executable, __file__, "--one", str(e.path), "--progress", str(progress),
               "--max-ops", str(a.max_ops)]
        note = ""
        try:
            res = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout,
                                 env=env)
            if res.returncode != 0:
                note = "refused: " + (res.stderr.strip().splitlines() or ["?"])[-1][:120]
        except subprocess.TimeoutExpired:
            note = f"reduce not finished in {a.timeout:.0f} s"
        data = json.loads(progress.read_text() or "{}")
        progress.unlink()
        if "run_s" in data:
            note = ""
        if not note and "run_s" not in data and "ops_form" in data:
            note = f"reduce skipped: over {a.max_ops} operations after form"
        if data.get("left_out"):
            note = "; ".join(filter(None, [note, "left out: free object "
                                           + ", ".join(data["left_out"])]))  # type: ignore[arg-type]

        def cell(key: str, fmt: str, data: dict[str, object] = data) -> str:
            return format(data[key], fmt) if key in data else "–"

        base = "–" if "floating" not in data else ("floating" if data["floating"] else "fixed")
        line = (f"| {e.id} | {base} | {cell('dof', 'd')} | {cell('form_s', '.2f')} | "
                f"{cell('run_s', '.1f')} | {cell('ops_form', 'd')} | {cell('ops_reduced', 'd')}"
                f" | {note} |")
        lines.append(line)
        print(line, flush=True)
    if a.output:
        import mujoco

        head = (f"Measured {time.strftime('%Y-%m-%d')} on {platform.machine()}, "
                f"{os.cpu_count()} cores (shared), Python {platform.python_version()}, "
                f"MuJoCo {mujoco.__version__}: `PYTHONPATH=$PWD python benchmarks/bench_mjcf.py"
                f" --timeout {a.timeout:.0f} --max-ops {a.max_ops}`.\n\n")
        Path(a.output).write_text(head + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
