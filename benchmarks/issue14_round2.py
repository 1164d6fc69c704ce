"""Issue 14 target 6: per-quantity counts after a whole reduce, after a further P round,
and of P reduced alone on a fresh model.

    python benchmarks/issue14_round2.py CASE ...   # CASE: a file or r:N / t:N
"""
import os
import sys
import time

import robosym
from robosym.core.opcount import graph_cost
from robosym.samples import random_mechanism


def per(m):
    g = m.graph()
    return {q: graph_cost(g, [e.code for e in g.elements if e.quantity == q]).total for q in sorted({e.quantity for e in g.elements})}
for c in sys.argv[1:]:
    mech = random_mechanism(1, int(c[2:]), tree=c[0] == "t") if c[:2] in ("r:", "t:") else c
    db = "/tmp/r2.db"
    for f in (db,):
        if os.path.exists(f): os.remove(f)
    with robosym.Model(db) as m:
        m.init(); m.form(mech)
        t0 = time.process_time(); m.reduce(); t1 = time.process_time()
        a = (m.status().operations["total"], per(m))
        m.reduce(quantities=["P"]); t2 = time.process_time()
        b = (m.status().operations["total"], per(m))
    os.remove(db)
    with robosym.Model(db) as m:
        m.init(); m.form(mech); t3 = time.process_time(); m.reduce(quantities=["P"]); t4 = time.process_time()
        alone = per(m)["P"]
    os.remove(db)
    print(c, "full", a, f"{t1-t0:.1f}s", "| +P round", b, f"{t2-t1:.1f}s", "| P alone", alone, f"{t4-t3:.1f}s", flush=True)
