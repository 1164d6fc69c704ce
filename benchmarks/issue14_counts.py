"""Issue 14 regression check: operation counts after form and after a whole-model reduce,
per quantity, one fresh database per case.

    python benchmarks/issue14_counts.py OUT.json [CASE ...]   # CASE: a file, r:N (random
                                                             # serial), t:N (random tree)
    H_FORM=newton_euler python benchmarks/issue14_counts.py ...   # H from the NE columns
"""
import json
import os
import sys
import time

import robosym

if os.environ.get("H_FORM"):
    import functools

    import robosym.formation.newton_euler as ne
    ne.form_graph = functools.partial(ne.form_graph, h_form=os.environ["H_FORM"])
from robosym.samples import random_mechanism

out = sys.argv[1]
cases = sys.argv[2:] or ["examples/puma560.yaml", "examples/stanford_arm.yaml", "examples/scara.yaml",
         "examples/arm7.urdf", "examples/torso_two_arms.yaml", "r:3", "r:4", "t:8"]
res = {}
for c in cases:
    db = f"/tmp/cnt_{os.getpid()}.db"
    if os.path.exists(db): os.remove(db)
    with robosym.Model(db) as m:
        m.init()
        mech = random_mechanism(1, int(c[2:]), tree=c[0] == "t") if c[:2] in ("r:", "t:") else c
        t0 = time.process_time()
        f = m.form(mech)
        m.reduce()
        dt = time.process_time() - t0
        st = m.status()
        per = {}
        g = m.graph()
        from robosym.core.opcount import graph_cost
        for q in sorted({e.quantity for e in g.elements}):
            per[q] = graph_cost(g, [e.code for e in g.elements if e.quantity == q]).total
        res[c] = {"formed": f.cost.total, "reduced": st.operations["total"], "per": per, "cpu": round(dt, 1)}
        print(c, res[c], flush=True)
    os.remove(db)
json.dump(res, open(out, "w"), indent=1)
