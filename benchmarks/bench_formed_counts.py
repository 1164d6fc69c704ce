"""Operation counts of the formed model per quantity (no reduction; docs/DESIGN.md §5 counts
of each quantity's reachable subgraph), and the formation time.  Formation takes
milliseconds, so the counts of many robots come in seconds; the reduction's cost gate never
leaves a quantity costlier than formed, so these bound the counts after `run` from above.

    PYTHONPATH=$PWD python benchmarks/bench_formed_counts.py r:4 r:6 puma560 ur5 z1 arm7 ...
    # CASE as benchmarks/bench_run_time.py: r:N random serial (random_mechanism(1, N)),
    # t:N random tree, a name of bench_run_time.ROBOTS (panda: fingers fixed) or a path

"generic" is the count of the textbook recursive Newton–Euler on n general joints,
(130n − 68) multiplications + (101n − 56) additions = 231n − 124.  Prints Markdown.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_run_time import case_mechanism, generic

from robosym.core.opcount import graph_cost
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism

DEFAULT = ["r:4", "r:6", "r:8", "r:10", "r:12", "t:8", "puma560", "ur5", "z1", "kinova", "arm7",
           "panda", "talos_left_arm", "xarm7"]


def main(argv: list[str] | None = None) -> None:
    cases = (sys.argv[1:] if argv is None else argv) or DEFAULT
    print("| case | n | form s | P | P / generic | H | G | H,G | C | whole model |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as d:
        for c in cases:
            mech = case_mechanism(c, Path(d))
            if isinstance(mech, str):
                mech = load_mechanism(mech)
            t0 = time.perf_counter()
            g = form_graph(mech)
            dt = time.perf_counter() - t0

            def q(*qs: str, g=g) -> int:  # type: ignore[no-untyped-def]
                return graph_cost(g, [e.code for e in g.elements if e.quantity in qs]).total

            n = mech.n
            print(f"| {Path(c).name} | {n} | {dt:.2f} | {q('P'):,} | {q('P') / generic(n):.2f} | "
                  f"{q('H'):,} | {q('G'):,} | {q('H', 'G'):,} | {q('C'):,} | "
                  f"{graph_cost(g).total:,} |", flush=True)


if __name__ == "__main__":
    main()
