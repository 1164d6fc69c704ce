"""The evidence for the stall in trigonometric_ident's sum-angle rounds (cost_gate.StallWatch):
per case and per round, each quantity's main-expression count against its recursive form
and what the best next sum-angle step offers it (the sum over its expressions of the
largest saving one candidate offers each, as a share of its count), with the stall
switched off (STALL_GAIN = 0, so every round is seen), and whether the quantity then ended
below its count after redundant_operations at the end of `run`.

    PYTHONPATH=$PWD python benchmarks/bench_stall.py OUT.jsonl CASE ...
    # CASE as benchmarks/bench_run_time.py: r:N, t:N, a name of bench_run_time.ROBOTS
    # (panda: fingers fixed) or a path

One line of JSON per case (appended to OUT.jsonl) and a Markdown row per quantity on
stdout: the offers of the rounds in which the quantity was over its stop factor.
"""
from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import robosym
from robosym.core.opcount import graph_cost
from robosym.passes import cost_gate
from robosym.passes.redundant_operations import reduce_graph

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_run_time import case_mechanism

out_path, cases = Path(sys.argv[1]), sys.argv[2:]
cost_gate.STALL_GAIN = 0.0  # see every round
log: list[dict[str, tuple[int, int, int]]] = []
orig_call = cost_gate.StallWatch.__call__


def watched(self, costs, gains):  # type: ignore[no-untyped-def]
    row = {}
    for q, codes in self.mains.items():
        live = [c for c in codes if c in costs]
        if live:
            row[q] = (sum(costs[c] for c in live), self.recursive[q],
                      sum(gains.get(c, 0) for c in live))
    log.append(row)
    return orig_call(self, costs, gains)


cost_gate.StallWatch.__call__ = watched  # type: ignore[method-assign]

print("| case | q | recursive | rounds over the factor: count (× rec) offered % "
      "| end (after redundant_operations) | pays |")
print("|---|---|---:|---|---:|---|")
for case in cases:
    log.clear()
    with tempfile.TemporaryDirectory() as d:
        mech = case_mechanism(case, Path(d))
        with robosym.Model(str(Path(d) / "m.db")) as m:
            m.form(mech, replace=True)
            g0 = m.graph()
            formed = {q: graph_cost(g0, [e.code for e in g0.elements if e.quantity == q]).total
                      for q in sorted({e.quantity for e in g0.elements})}
            g1 = reduce_graph(g0)  # the recursive form a quantity keeps when nothing pays
            base = {q: graph_cost(g1, [e.code for e in g1.elements if e.quantity == q]).total
                    for q in formed}
            m.reduce()
            g = m.graph()
    end = {q: graph_cost(g, [e.code for e in g.elements if e.quantity == q]).total
           for q in formed}
    rounds = [dict(r) for r in log]
    with out_path.open("a") as f:
        f.write(json.dumps({"case": case, "formed": formed, "after_redundant": base, "end": end,
                            "rounds": rounds}) + "\n")
    for q in formed:
        seen = [r[q] for r in rounds if q in r
                and r[q][0] > cost_gate.stop_factor(q) * r[q][1]]
        if not seen:
            continue
        cells = ", ".join(f"{x:,} ({x / rec:.1f}) {100 * gain / x:.1f}" for x, rec, gain in seen)
        pays = "**yes**" if end[q] < base[q] else "no"
        print(f"| {Path(case).name} | {q} | {seen[0][1]:,} | {cells} | {end[q]:,} "
              f"({base[q]:,}) | {pays} |", flush=True)
