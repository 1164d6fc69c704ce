"""The budget before expansion (cost_gate.expand_factor): `robosym run` (form + reduce +
print C) side by side on two source trees, one case at a time in fresh subprocesses (the
two trees alternate which runs first), so both see the same machine state.

    python benchmarks/bench_expansion_budget.py BEFORE_TREE AFTER_TREE CASE ... [--cap 900]
    # CASE: r:N (random_mechanism(1, N), serial), a name of bench_run_time.ROBOTS,
    # panda-full (panda.urdf as shipped, fingers included), a path, or float:ROBOT (solo12,
    # anymal_c, talos_reduced: the floating job of bench_floating.py, `run --floating
    # --forward-dynamics --coriolis-matrix --centroidal --frame FOOT...`)

BEFORE_TREE / AFTER_TREE: directories holding a `robosym` package (e.g. `git archive` of a
commit unpacked into /tmp, and the worktree).  Per tree: CPU s (user + system of the child,
``resource.getrusage``), peak MB (``ru_maxrss``), ops formed and after run (docs/DESIGN.md
§5, the whole model), and what exp_form / trig said they left recursive.  Prints Markdown.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_run_time import ERD, ROBOTS, fixed_fingers  # noqa: E402

CHILD = r"""
import json, re, resource, sys, time
import robosym
from robosym.core.opcount import graph_cost
db, spec = sys.argv[1], json.loads(sys.argv[2])
if "n" in spec:
    from robosym.samples import random_mechanism
    mech = random_mechanism(1, spec["n"], tree=False)
else:
    mech = spec["path"]
with robosym.Model(db) as m:
    f = m.form(mech, replace=True, **spec.get("options", {}))
    res = m.reduce()
    code = m.print("c")
    g = m.graph()
ru = resource.getrusage(resource.RUSAGE_SELF)
per = {q: graph_cost(g, [e.code for e in g.elements if e.quantity == q]).total
       for q in sorted({e.quantity for e in g.elements})}
def names(note, key):
    if key not in note:
        return []
    return re.findall(r"(?:^|, )([A-Za-z]+) \(", note.split(key, 1)[1])
first = [r for r in res]
notexp = sorted({q for r in res if r.method == "exp_form"
                 for q in names(r.note, "not expanded, cannot pay: ")})
trig = sorted({q for r in res if r.method == "trigonometric_ident"
               for q in names(r.note, "kept recursive, cannot pay: ")})
passes = {}
for r in res:
    passes[r.method] = passes.get(r.method, 0.0) + r.seconds
print(json.dumps({"cpu": ru.ru_utime + ru.ru_stime, "peak_mb": ru.ru_maxrss / 1024,
    "formed": f.cost.total, "after": graph_cost(g).total, "per": per,
    "not_expanded": notexp, "trig_stopped": trig, "passes": passes,
    "rounds": sum(1 for r in res if r.method == "graph_choice")}))
"""


# The floating job of bench_floating.py: the robot's URDF and its feet.
FLOATING = {"solo12": ("solo_description/robots/solo12.urdf",
                       ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
            "anymal_c": ("anymal_c_simple_description/urdf/anymal.urdf",
                         ["LF_FOOT", "LH_FOOT", "RF_FOOT", "RH_FOOT"]),
            "talos_reduced": ("talos_data/robots/talos_reduced.urdf",
                              ["left_sole_link", "right_sole_link"])}


def spec_of(case: str, work: Path) -> dict:
    if case.startswith("float:"):
        path, feet = FLOATING[case[6:]]
        return {"path": str(ERD / path), "options": {
            "floating": True, "forward_dynamics": True, "coriolis_matrix": True,
            "centroidal": True, "frames": feet}}
    if case.startswith("r:"):
        return {"n": int(case[2:])}
    if case == "panda-full":
        return {"path": str(ERD / "panda_description/urdf/panda.urdf")}
    if case == "panda":
        return {"path": str(fixed_fingers(ROBOTS["panda"], work / "panda_arm.urdf"))}
    if case in ROBOTS:
        return {"path": str(ROBOTS[case])}
    return {"path": str(Path(case).resolve())}


def child(tree: Path, spec: dict, work: Path, cap: float) -> dict | str:
    env = dict(os.environ, PYTHONPATH=str(tree))
    db = work / "m.db"
    db.unlink(missing_ok=True)
    try:
        r = subprocess.run([sys.executable, "-W", "ignore", "-c", CHILD, str(db),
                            json.dumps(spec)], capture_output=True, text=True, timeout=cap,
                           env=env, cwd=str(work))
    except subprocess.TimeoutExpired:
        return f"> {cap:.0f} s"
    if r.returncode != 0:
        return "failed: " + (r.stderr.strip().splitlines() or ["?"])[-1][:160]
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--cap", type=float, default=900.0)
    ap.add_argument("--jsonl", type=Path, help="append each case's raw results here")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        for i, case in enumerate(args.cases):
            spec = spec_of(case, work)
            order = [("before", args.before), ("after", args.after)]
            if i % 2:
                order.reverse()
            got = {}
            for label, tree in order:
                print(f"  {case} {label} ...", file=sys.stderr, flush=True)
                got[label] = child(tree.resolve(), spec, work, args.cap)
                print(f"    {json.dumps(got[label])}", file=sys.stderr, flush=True)
            rows.append((case, got))
            if args.jsonl:
                with args.jsonl.open("a") as fh:
                    fh.write(json.dumps({"case": case, **got}) + "\n")

    def cell(r: dict | str, key: str, fmt: str = "{:,}") -> str:
        return r if isinstance(r, str) else fmt.format(r[key])

    out = ["| case | CPU s before | CPU s after | peak MB before | peak MB after | ops formed "
           "| ops after run before | ops after run after | not expanded (after) | dropped in "
           "trig before / after |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---|---|"]
    for case, g in rows:
        b, a = g["before"], g["after"]
        formed = next((r["formed"] for r in (b, a) if isinstance(r, dict)), "")
        out.append(
            f"| {case} | {cell(b, 'cpu', '{:.1f}')} | {cell(a, 'cpu', '{:.1f}')} | "
            f"{cell(b, 'peak_mb', '{:.0f}')} | {cell(a, 'peak_mb', '{:.0f}')} | "
            f"{formed:,} | {cell(b, 'after')} | {cell(a, 'after')} | "
            f"{', '.join(a['not_expanded']) if isinstance(a, dict) else ''} | "
            f"{', '.join(b['trig_stopped']) if isinstance(b, dict) else ''} / "
            f"{', '.join(a['trig_stopped']) if isinstance(a, dict) else ''} |")
    print("\n".join(out))


if __name__ == "__main__":
    main()
