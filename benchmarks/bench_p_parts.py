"""Where the operations of the printed P go: the reduced recursive Newton–Euler P of a robot,
its operation count split by the part of the recursion each graph variable belongs to (read
off the variable's name, docs/DESIGN.md §4), beside the generic count and CasADi's.

    python benchmarks/bench_p_parts.py [CASE ...]   # default: puma560 ur5 arm7 r:7 r:12

A CASE is a name of bench_run_time.ROBOTS or r:N (a random serial robot with general axes,
samples.random_mechanism(1, N)).  Each case is formed and reduced as ``robosym run`` does
(``Model.run``, in a temporary database); the parts are

* sin/cos: the joint functions;
* ω, ω̇: the angular velocity and acceleration carried across a joint (``wp``, ``wq``, ``w``,
  ``ws``; ``wdp``, ``wd``, ``wds``), the rotations by the joint's and the link's constant
  turn included;
* ωω, U, D: the products ωₐω_b, Khalil's U = [ω̇]× + [ω]×[ω]× and the differences of squares
  the inertia terms use;
* v̇: the linear acceleration (``X`` = v̇ₚ + Uₚr, its rotation ``Xp``, ``vd``);
* f: the link forces and the child's force turned into the parent (``f``, ``Qf``);
* n, τ: the moments, the child's moment turned into the parent, and τ (``n``, ``Qn``, ``P``);
* other: anything else (a shared constant factor, a product a pass introduced).

Prints Markdown: operations per part, per joint, and against the generic recursive
Newton–Euler count 130n − 68 mul + 101n − 56 add (CasADi's counts of the same robots:
benchmarks/casadi_baseline.py).
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_run_time import ROBOTS, case_mechanism

from robosym import Model
from robosym.core.graph import COMPUTED, reachable
from robosym.core.opcount import addend_cost

PARTS = ("sin/cos", "ω", "ω̇", "ωω, U, D", "v̇", "f", "n, τ", "other")
_PREFIX = [("ω̇", r"(wdp|wds|wd)\d"), ("ω", r"(wp|wq|ws|w)\d"), ("ωω, U, D", r"(ww|U|D)\d"),
           ("v̇", r"(Xp|X|vd)\d"), ("f", r"(Qf|f)\d"), ("n, τ", r"(Qn|n|P)\d")]


def part(name: str) -> str:
    for key, pattern in _PREFIX:
        if re.match(pattern, name):
            return key
    return "other"


def parts_of_p(case: str, work: Path) -> tuple[int, dict[str, int]]:
    db = work / f"{case.replace(':', '_')}.db"
    db.unlink(missing_ok=True)
    with Model(str(db)) as m:
        m.run(case_mechanism(case, work))  # type: ignore[arg-type]
        g = m.graph()
        n = len(m.info().joint_names)
    by = g.by_code()
    uses: dict[int, list[int]] = {}
    own: dict[int, list[int]] = {}  # code -> [multiplications, addends]
    for a in g.addends:
        uses.setdefault(a.code, []).extend(a.factors)
        o = own.setdefault(a.code, [0, 0])
        o[0] += addend_cost(a.value, len(a.factors))
        o[1] += 1
    roots = [e.code for e in g.elements if e.quantity == "P"]
    out = dict.fromkeys(PARTS, 0)
    for c in reachable(uses, roots):
        v = by[c]
        if v.type != COMPUTED:
            if v.input_kind in ("sin", "cos"):
                out["sin/cos"] += 1
            continue
        mul, adds = own.get(c, [0, 0])
        out[part(v.name)] += mul + max(adds - 1, 0)
    return n, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*", default=["puma560", "ur5", "arm7", "r:7", "r:12"])
    args = ap.parse_args()
    for c in args.cases:
        if c not in ROBOTS and not c.startswith("r:"):
            ap.error(f"unknown case {c!r}: a name of {sorted(ROBOTS)} or r:N")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases:
            n, out = parts_of_p(case, Path(tmp))
            rows.append((case, n, out))
            print(f"{case}: done", file=sys.stderr, flush=True)
    print("| robot (n) | " + " | ".join(PARTS) + " | P | per joint | P / generic |")
    print("|---|" + "---:|" * (len(PARTS) + 3))
    for case, n, out in rows:
        total = sum(out.values())
        generic = (130 * n - 68) + (101 * n - 56)
        print(f"| {case} ({n}) | " + " | ".join(str(out[p]) for p in PARTS)
              + f" | {total} | {total / n:.0f} | {total / generic:.2f} |")


if __name__ == "__main__":
    main()
