"""Issue 14 targets 2 and 3: operation counts of the formed model per quantity (no
reduction; docs/DESIGN.md §5 counts of each quantity's reachable subgraph).  Formation
takes milliseconds, so the counts of many robots come in seconds; the reduction's cost gate
never leaves a quantity costlier than formed, so these bound the counts after `run`.

    PYTHONPATH=$PWD python benchmarks/issue14_formed.py r:4 r:6 puma ur5 z1 arm7 panda ...
    # r:N random serial (random_mechanism(1, N)), t:N random tree, a name below, or a path;
    # panda = /tmp/perf/panda7.urdf by default: write it with
    # `python benchmarks/bench_issue14.py panda-urdf FILE` and pass FILE instead.
"""
import sys
import sysconfig
from pathlib import Path

from robosym.core.opcount import graph_cost
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from robosym.samples import random_mechanism

ERD = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
R = {"ur5": ERD/"ur_description/urdf/ur5_robot.urdf", "z1": ERD/"z1_description/urdf/z1.urdf",
     "kinova": ERD/"kinova_description/robots/kinova.urdf", "arm7": "examples/arm7.urdf",
     "panda": "/tmp/perf/panda7.urdf", "talos_left_arm": ERD/"talos_data/robots/talos_left_arm.urdf",
     "xarm7": ERD/"xarm_description/urdf/xarm7.urdf", "puma": "examples/puma560.yaml"}
def gen(n): return 231*n-124
for c in sys.argv[1:]:
    if c.startswith("r:"):
        mech = random_mechanism(1, int(c[2:]), tree=False)
    elif c.startswith("t:"):
        mech = random_mechanism(1, int(c[2:]), tree=True)
    else:
        mech = load_mechanism(str(R.get(c, c)))
    g = form_graph(mech)

    def q(*qs: str, g=g) -> int:
        return graph_cost(g, [e.code for e in g.elements if e.quantity in qs]).total

    n = mech.n
    print(f"{c:16s} n={n:2d} P={q('P'):6d} H={q('H'):6d} G={q('G'):5d} HG={q('H','G'):6d} C={q('C'):6d} all={graph_cost(g).total:7d} P/gen={q('P')/gen(n):.2f}", flush=True)
