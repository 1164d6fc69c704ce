"""Operation counts of the Coriolis matrix Cm alone after ``form --coriolis-matrix``
: ``graph_cost`` over the Cm elements (the printed headers' definition).

    PYTHONPATH=$PWD python benchmarks/bench_cm_ops.py

Run it with PYTHONPATH at another checkout (``git archive COMMIT | tar -x -C DIR``) to count
that commit's formation of Cm on the same mechanisms.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def main() -> None:
    import robosym
    from robosym import samples
    from robosym.core.opcount import graph_cost
    from robosym.formation.newton_euler import form_graph
    from robosym.loaders import load_mechanism

    print(f"robosym from {Path(robosym.__file__).parent}", file=sys.stderr)
    mechs = {
        "puma560": lambda: load_mechanism(str(EXAMPLES / "puma560.yaml")),
        "arm7": lambda: load_mechanism(str(EXAMPLES / "arm7.urdf")),
        "torso_two_arms": lambda: load_mechanism(str(EXAMPLES / "torso_two_arms.yaml")),
        "stanford_arm": lambda: load_mechanism(str(EXAMPLES / "stanford_arm.yaml")),
        "random tree, 8 joints": lambda: samples.random_mechanism(6, 8, tree=True),
    }
    print("| robot | Cm after form (mul, add, fn, total) |\n|---|---:|")
    for name, make in mechs.items():
        g = form_graph(make(), coriolis_matrix=True)
        c = graph_cost(g, [e.code for e in g.elements if e.quantity == "Cm"])
        print(f"| {name} | {c.mul}, {c.add}, {c.fn}, {c.total:,} |")


if __name__ == "__main__":
    main()
