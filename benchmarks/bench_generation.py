"""Generation time of H, hG and the C tensor: robosym (form + reduce of H, C, G) against the
SymPy baseline (benchmarks/sympy_baseline.py: recursive Newton–Euler, coefficients by differentiation, one
`cse`), side by side in one run.

    python benchmarks/bench_generation.py [MECHANISM ...]   # default: examples/puma560.yaml
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sympy_baseline import Count, run_recursive, symbols_for

import robosym
from robosym.loaders import load_mechanism

ROOT = Path(__file__).resolve().parent.parent


def robosym_time(path: str, tmp: Path) -> tuple[float, object]:
    db = str(tmp / f"g{time.perf_counter_ns()}.db")
    t0 = time.perf_counter()
    with robosym.Model(db) as m:
        m.form(path, numeric=True)
        res = m.reduce(quantities=["H", "C", "G"])
    return time.perf_counter() - t0, res[-1].after


def main() -> None:
    paths = sys.argv[1:] or [str(ROOT / "examples" / "puma560.yaml")]
    tmp = Path(tempfile.mkdtemp())
    print(f"date: {time.strftime('%Y-%m-%d %H:%M')}; machine: {platform.node()} "
          f"{platform.machine()}, {os.cpu_count()} cores; load {os.getloadavg()[0]:.1f}")
    print("| mechanism | robosym form + reduce H,C,G (s, best of 3) | SymPy NE + diff + cse (s) "
          "| SymPy H+C+hG ops | ratio |")
    print("|---|---:|---:|---:|---:|")
    for path in paths:
        robosym_time(path, tmp)  # warm-up: imports, caches
        t_r = min(robosym_time(path, tmp)[0] for _ in range(3))
        mech = load_mechanism(path).numeric()
        counts: dict[str, Count] = {}
        secs: dict[str, float] = {}
        run_recursive(mech, symbols_for(mech), counts, secs)
        c = counts["H+C+hG rec"]
        print(f"| {Path(path).name} | {t_r:.2f} | {secs['generation rec']:.2f} | "
              f"{c.mul}/{c.add} | {secs['generation rec'] / t_r:.1f}× |")


if __name__ == "__main__":
    main()
