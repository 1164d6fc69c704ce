"""The printed C with and without its fused multiply-adds (``ROBOSYM_FMA``), side by side.

    python benchmarks/bench_fma.py [EXAMPLE ...] [--states N] [--repeats R] [--rounds K]

For each bundled open-chain example (default: puma560 planar_2r scara stanford_arm arm7
torso_two_arms; a stem of examples/): ``form`` + ``reduce`` into a temporary database,
``print --lang c`` of H, C, G and of P twice — as printed (sums of products as chains of
``ROBOSYM_FMA(a, b, c)``) and with the printer's ``fma`` template emptied (the plain
``a*b + c``) — each compiled with benchmarks/cpp/bench_generated.c (``-O3 -march=native``:
``fma`` where the machine has FP_FAST_FMA), the two drivers alternated K times over the
same N random states, ns per state = best pass.  Prints Markdown.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_eval_speed import build_generated, log, run, write_states  # noqa: E402

import robosym  # noqa: E402
from robosym.printing.c_languages import CPrinter  # noqa: E402

DEFAULT = ["puma560", "planar_2r", "scara", "stanford_arm", "arm7", "torso_two_arms"]


def one(stem: str, N: int, repeats: int, rounds: int) -> dict[str, float]:
    path = next(p for p in (ROOT / "examples").iterdir() if p.stem == stem)
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        m = robosym.Model(str(work / "m.db"))
        m.form(str(path))
        m.reduce()
        n = len(m.status().joints)
        fused = CPrinter.fma
        codes = {}
        try:
            for tag, template in (("fused", fused), ("plain", "")):
                CPrinter.fma = template
                codes[tag] = (m.print("c", ["H", "C", "G"]), m.print("c", ["P"]))
        finally:
            CPrinter.fma = fused
        m.close()
        rng = np.random.default_rng(0)
        write_states(work / "states.bin", rng.uniform(-np.pi, np.pi, (N, n)),
                     rng.normal(size=(N, n)), rng.normal(size=(N, n)))
        exes = {}
        for tag, (hcg, p) in codes.items():
            (work / tag).mkdir()
            exes[tag] = build_generated(work / tag, hcg, p)
        best: dict[str, float] = {}
        for _ in range(rounds):
            for tag, exe in exes.items():
                r = json.loads(run([str(exe), str(work / "states.bin"), str(repeats)]))
                for k in ("ns_hcg", "ns_p"):
                    best[f"{tag}_{k}"] = min(best.get(f"{tag}_{k}", 1e300), r[k])
        return best


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("examples", nargs="*", default=DEFAULT)
    ap.add_argument("--states", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    rows = []
    for stem in args.examples:
        log(f"  {stem} ...")
        rows.append((stem, one(stem, args.states, args.repeats, args.rounds)))
    print("| example | H, C, G plain (ns) | fused | ratio | P plain (ns) | fused | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for stem, b in rows:
        print(f"| {stem} | {b['plain_ns_hcg']:.0f} | {b['fused_ns_hcg']:.0f} | "
              f"{b['fused_ns_hcg'] / b['plain_ns_hcg']:.2f} | {b['plain_ns_p']:.0f} | "
              f"{b['fused_ns_p']:.0f} | {b['fused_ns_p'] / b['plain_ns_p']:.2f} |")


if __name__ == "__main__":
    main()
