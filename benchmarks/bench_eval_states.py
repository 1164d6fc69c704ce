"""`robosym eval --states` of many PUMA 560 states against a Pinocchio loop writing the same
thing: time and peak memory.

    python benchmarks/bench_eval_states.py [--states 100000] [--before REV] [--keep]

In one run: `robosym run examples/puma560.yaml` (the reduced model) into a temporary
database, N random states (q, qd, qdd) into a JSON file, then each case in a fresh
subprocess, wall time and peak memory (the child's ru_maxrss from os.wait4; Linux counts in it the
memory of this process when it spawned the child, so this process writes the states file
one state at a time and stays smaller than any child):

* robosym: `eval --states FILE --json -o out.json` (all outputs: H, C, G, V, P, Cm), the same
  with `--quantity H,G`, and `-o out.npz` with and without `--quantity H,G`;
* Pinocchio (Python API, one call per state in a loop) computing the same outputs — H by
  crba, G by computeGeneralizedGravity, P by rnea, V by nonLinearEffects − G, Cm by
  computeCoriolisMatrix and the tensor C[i][j][k] as the symmetric part in (j, k) of
  computeCoriolisMatrix at q̇ = e_k — reading the same JSON file and writing the same JSON
  (one state at a time with Python's json: the same values, its spacing) or .npz (np.savez
  of the arrays);
* with ``--before REV``: `eval --states FILE --json` of the code at git revision REV,
  exported by `git archive` into a temporary directory.

The outputs are cross-checked (robosym's .npz against Pinocchio's, max abs difference).
Prints Markdown.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

PIN_LOOP = r'''
import json, sys
import numpy as np
import pinocchio as pin
sys.path.insert(0, sys.argv[4])
from robosym.loaders import load_mechanism
from tests.pinref import model_from_mechanism

states_path, out_path, what = sys.argv[1], sys.argv[2], sys.argv[3]
model = model_from_mechanism(load_mechanism(sys.argv[4] + "/examples/puma560.yaml"))
data = model.createData()
states = json.load(open(states_path))
n = model.nv
eye = np.eye(n)
joints = [f"q{i + 1}" for i in range(n)]

def one(s):
    q, qd, qdd = np.array(s["q"]), np.array(s["qd"]), np.array(s["qdd"])
    H = pin.crba(model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    G = pin.computeGeneralizedGravity(model, data, q).copy()
    if what == "HG":
        return {"H": H, "G": G}
    C = np.empty((n, n, n))
    for k in range(n):
        C[:, :, k] = pin.computeCoriolisMatrix(model, data, q, eye[k])
    C = 0.5 * (C + C.transpose(0, 2, 1))
    V = pin.nonLinearEffects(model, data, q, qd) - G
    P = pin.rnea(model, data, q, qd, qdd).copy()
    Cm = pin.computeCoriolisMatrix(model, data, q, qd).copy()
    return {"H": H, "C": C, "G": G, "V": V, "P": P, "Cm": Cm}

if out_path.endswith(".json"):
    with open(out_path, "w") as fh:
        fh.write('{"samples": [')
        for i, s in enumerate(states):
            d = {"joints": joints, **{k: v.tolist() for k, v in one(s).items()}}
            fh.write((", " if i else "") + json.dumps(d))
        fh.write("]}\n")
else:
    first = one(states[0])
    arrays = {k: np.empty((len(states), *v.shape)) for k, v in first.items()}
    for i, s in enumerate(states):
        for k, v in one(s).items():
            arrays[k][i] = v
    np.savez(out_path, joints=np.array(joints), **arrays)
'''


def measure(cmd: list[str], env: dict[str, str] | None = None,
            cwd: Path = ROOT) -> tuple[float, float]:
    """(wall seconds, peak RSS MB) of one subprocess (run in ``cwd``: ``python -m`` puts
    the working directory first on sys.path)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, cwd=cwd)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"failed ({status}): {' '.join(cmd)}")
    return wall, usage.ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=100_000)
    ap.add_argument("--before", help="git revision to measure too (its eval --states --json)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary files (~2 GB)")
    args = ap.parse_args()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    tmp = Path(tempfile.mkdtemp(prefix="robosym-bench-states-"))
    db = tmp / "puma.db"
    subprocess.run([sys.executable, "-m", "robosym", "run", str(ROOT / "examples/puma560.yaml"),
                    "--db", str(db), "-o", str(tmp / "puma.c"), "-q"], env=env, check=True)
    rng = np.random.default_rng(14)
    N = args.states
    st = {"q": rng.uniform(-np.pi, np.pi, (N, 6)), "qd": rng.normal(size=(N, 6)),
          "qdd": rng.normal(size=(N, 6))}
    states = tmp / "states.json"
    # Written one state at a time: a child's ru_maxrss starts from the memory of the process
    # that spawned it (Linux keeps the peak across the exec), so this process stays small.
    with open(states, "w") as fh:
        fh.write("[")
        for i in range(N):
            fh.write((", " if i else "") + json.dumps({k: v[i].tolist() for k, v in st.items()}))
        fh.write("]")
    del st
    loop = tmp / "pin_loop.py"
    loop.write_text(PIN_LOOP)
    rs = [sys.executable, "-m", "robosym", "eval", "--db", str(db), "--states", str(states)]
    cases = [
        ("all (H, C, G, V, P, Cm)", "JSON", [*rs, "--json", "-o", str(tmp / "r.json")],
         "all", "p.json"),
        ("H, G", "JSON", [*rs, "--quantity", "H,G", "--json", "-o", str(tmp / "rhg.json")],
         "HG", "phg.json"),
        ("all (H, C, G, V, P, Cm)", ".npz", [*rs, "-o", str(tmp / "r.npz")], "all", "p.npz"),
        ("H, G", ".npz", [*rs, "--quantity", "H,G", "-o", str(tmp / "rhg.npz")], "HG",
         "phg.npz"),
    ]
    rows = []
    for label, fmt, cmd, what, pout in cases:
        t_r, m_r = measure(cmd, env)
        t_p, m_p = measure([sys.executable, str(loop), str(states), str(tmp / pout), what,
                            str(ROOT)], env)
        rows.append((label, fmt, t_r, m_r, t_p, m_p))
    before = None
    if args.before:
        old = tmp / "before"
        old.mkdir()
        subprocess.run(f"git -C {ROOT} archive {args.before} | tar -x -C {old}", shell=True,
                       check=True)
        before = measure([sys.executable, "-m", "robosym", "eval", "--db", str(db),
                          "--states", str(states), "--json"],
                         {**os.environ, "PYTHONPATH": str(old)}, cwd=old)
    # cross-check
    r, p = np.load(tmp / "r.npz"), np.load(tmp / "p.npz")
    err = max(float(np.abs(r[k] - p[k]).max()) for k in ("H", "C", "G", "V", "P", "Cm"))
    print(f"### eval --states of {N:,} PUMA 560 states ({datetime.date.today()}, "
          f"{os.cpu_count()} cores)\n")
    print("| outputs | format | robosym s | robosym peak MB | Pinocchio loop s | "
          "Pinocchio peak MB | time ratio | memory ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for label, fmt, t_r, m_r, t_p, m_p in rows:
        print(f"| {label} | {fmt} | {t_r:.1f} | {m_r:.0f} | {t_p:.1f} | {m_p:.0f} | "
              f"{t_r / t_p:.2f} | {m_r / m_p:.2f} |")
    if before:
        print(f"\nBefore ({args.before}), `eval --states FILE --json` to stdout, all outputs: "
              f"{before[0]:.1f} s, {before[1]:.0f} MB.")
    print(f"\nmax |robosym − Pinocchio| over all outputs and states (.npz): {err:.2e}")
    if args.keep:
        print(f"\n(files in {tmp})")
    else:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
