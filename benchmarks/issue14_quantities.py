"""Issue 14, early stop: per quantity, the cost of its expressions after exp_form and after
trigonometric_ident against its recursive (formed) form, and its cost at the end of `run`
(form + the whole reduce + its P round), with the early stop switched off (``--no-stop``,
the default: the end figures are those the gate would see) or on (``--stop``).

    PYTHONPATH=$PWD python benchmarks/issue14_quantities.py OUT.jsonl CASE ...
    # CASE: r:N random serial (random_mechanism(1, N), as bench_issue14.py), t:N random
    # tree, a name of bench_issue14.ROBOTS (panda: fingers fixed) or a path

One line of JSON per case (appended to OUT.jsonl): for each round (the whole model, then P)
{quantity: {"rec", "exp", "trig", "end", "kept"}} with "exp"/"trig" the summed operation
count of the quantity's main expressions (robosym.core.opcount.expression_cost, the opaque graph
part left out, as cost_gate.cannot_pay counts them) and "rec" its recursive count.  The
expression costs are recorded by wrapping the pure passes the steps call; nothing stored
changes.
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_issue14 import case_mechanism

STOP = "--stop" in sys.argv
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


def apply_trig(a, g):
    t0 = time.process_time()
    r = orig_trig(a, g)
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

for case in cases:
    rounds.clear()
    with tempfile.TemporaryDirectory() as d:
        mech = case_mechanism(case, Path(d))
        t0 = time.process_time()
        with robosym.Model(str(Path(d) / "m.db")) as m:
            m.form(mech, replace=True)
            g0 = m.graph()
            formed = {q: graph_cost(g0, [e.code for e in g0.elements if e.quantity == q]).total
                      for q in sorted({e.quantity for e in g0.elements})}
            res = m.reduce()
            g = m.graph()
        cpu = time.process_time() - t0
    end = {q: graph_cost(g, [e.code for e in g.elements if e.quantity == q]).total
           for q in formed}
    steps = [(r.method, round(r.seconds, 2), r.note) for r in res]
    row = {"case": case, "stop": STOP, "cpu": round(cpu, 1), "formed": formed, "end": end,
           "total_formed": graph_cost(g0).total, "total_end": graph_cost(g).total,
           "rounds": rounds[:], "steps": steps,
           "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    with out_path.open("a") as f:
        f.write(json.dumps(row) + "\n")
    print(case, row["cpu"], formed, end, flush=True)
