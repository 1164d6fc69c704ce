"""The evidence for the early stop after trigonometric_ident (cost_gate.STOP_FACTORS): per
quantity, the cost of its expressions after exp_form and after trigonometric_ident against
its recursive (formed) form, and its cost at the end of `run` (form + the whole reduce +
its P round), with the early stop switched off (the default: the end figures are those the
gate would see) or on (``--stop``).  ``--own-round``: the model is formed with the
derivatives, the forward dynamics, the Coriolis matrix and the centroidal quantities too, and
after the whole reduce the quantities it leaves to a second round or leaves out (FD, Cm,
com, Jcom, Ag, dP_dq, dP_dqd, dFD_dq, dFD_dqd) are reduced in a round of their own, as
``robosym reduce --quantity FD,Cm,...`` does.

    PYTHONPATH=$PWD python benchmarks/bench_quantity_costs.py OUT.jsonl CASE ... [--own-round]
    # CASE as benchmarks/bench_run_time.py: r:N random serial (random_mechanism(1, N)), t:N
    # random tree, a name of bench_run_time.ROBOTS (panda: fingers fixed) or a path

Prints a Markdown row per case and quantity (the round in which the quantity was expanded:
the whole model, or the second round over P), and appends one line of JSON per case to
OUT.jsonl: for each round {"exp", "trig", "rec"}: {quantity: count}, with "exp"/"trig" the
summed operation count of the quantity's main expressions (robosym.core.opcount.
expression_cost, the opaque graph part left out, as cost_gate.trig_costs counts them) and
"rec" its recursive count.  The expression costs are recorded by wrapping the pure passes
the steps call; nothing stored changes.
"""
from __future__ import annotations

import json
import resource
import sys
import tempfile
import time
from pathlib import Path

import robosym
from robosym.core.analytic import MAIN
from robosym.core.opcount import expression_cost, graph_cost
from robosym.passes import cost_gate, trigonometric_ident
from robosym.passes.redundant_operations import reduce_graph

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_run_time import case_mechanism

STOP = "--stop" in sys.argv
OWN_ROUND = "--own-round" in sys.argv
OWN = ["FD", "Cm", "com", "Jcom", "Ag", *cost_gate.SECOND_ROUND_LEFT_OUT]
args = [a for a in sys.argv[1:] if not a.startswith("--")]
out_path, cases = Path(args[0]), args[1:]

rounds: list[dict[str, dict[str, object]]] = []


def per_quantity(g, a) -> dict[str, int]:
    main_of = {v.graph_code: c for c, v in a.variables.items()
               if v.kind == MAIN and v.graph_code is not None and c in a.expressions}
    res: dict[str, int] = {}
    for e in g.elements:
        c = main_of.get(e.code)
        if c is not None:
            res[e.quantity] = res.get(e.quantity, 0) + expression_cost(a.expressions[c]).total
    return res


orig_trig = trigonometric_ident.apply_trig
orig_costs = cost_gate.trig_costs
orig_factor = cost_gate.stop_factor


def apply_trig(a, g, **kw):  # type: ignore[no-untyped-def]
    t0 = time.process_time()
    r = orig_trig(a, g, **kw)
    rounds.append({"exp": per_quantity(g, a), "trig": per_quantity(g, r[0]),
                   "trig_cpu": time.process_time() - t0})
    return r


def trig_costs(g, a, recursive_of):
    out = orig_costs(g, a, recursive_of)
    rounds[-1]["rec"] = {q: r for q, (_, r) in out.items()}
    return out


trigonometric_ident.apply_trig = apply_trig
cost_gate.trig_costs = trig_costs
if not STOP:
    cost_gate.stop_factor = lambda q: float("inf")
    cost_gate.SECOND_ROUND_SKIP_RATIO = float("inf")
    cost_gate.STALL_GAIN = 0.0  # the stall in trig's sum-angle rounds off too
    cost_gate.expand_factor = lambda quantity, sum_angles: None  # and the budget before exp_form

print("| case | CPU s | q | recursive | after exp_form (× rec) | after trig (× rec) "
      "| end of run (after redundant_operations) | kept |")
print("|---|---:|---|---:|---:|---:|---:|---|")
for case in cases:
    rounds.clear()
    with tempfile.TemporaryDirectory() as d:
        mech = case_mechanism(case, Path(d))
        t0 = time.process_time()
        with robosym.Model(str(Path(d) / "m.db")) as m:
            m.form(mech, replace=True, derivatives=OWN_ROUND, forward_dynamics=OWN_ROUND,
                   coriolis_matrix=OWN_ROUND, centroidal=OWN_ROUND)
            g0 = m.graph()
            formed = {q: graph_cost(g0, [e.code for e in g0.elements if e.quantity == q]).total
                      for q in sorted({e.quantity for e in g0.elements})}
            g1 = reduce_graph(g0)  # the recursive form a quantity keeps when nothing pays
            base = {q: graph_cost(g1, [e.code for e in g1.elements if e.quantity == q]).total
                    for q in formed}
            res = m.reduce()
            if OWN_ROUND:
                res += m.reduce(OWN)
            g = m.graph()
        cpu = time.process_time() - t0
    end = {q: graph_cost(g, [e.code for e in g.elements if e.quantity == q]).total
           for q in formed}
    steps = [(r.method, round(r.seconds, 2), r.note) for r in res]
    row = {"case": case, "stop": STOP, "cpu": round(cpu, 1), "formed": formed,
           "after_redundant": base, "end": end,
           "total_formed": graph_cost(g0).total, "total_end": graph_cost(g).total,
           "rounds": rounds[:], "steps": steps,
           "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    with out_path.open("a") as f:
        f.write(json.dumps(row) + "\n")
    for q in formed:
        seen = [r for r in rounds if q in r.get("exp", {}) and r.get("rec", {}).get(q)]
        if not seen:
            continue
        r = seen[-1]
        rec, x, t = r["rec"][q], r["exp"][q], r["trig"].get(q, 0)
        kept = "**reduced, pays**" if end[q] < base[q] else "recursive"
        print(f"| {Path(case).name} | {row['cpu']} | {q} | {rec:,} | {x:,} ({x / rec:.1f}) | "
              f"{t:,} ({t / rec:.1f}) | {end[q]:,} ({base[q]:,}) | {kept} |", flush=True)
