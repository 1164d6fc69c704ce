"""Closed chains: the derivatives of the constrained forward dynamics against FD alone,
side by side in one run.

    python benchmarks/bench_closed_derivatives.py [--repeats R] [--only NAME ...]

For the bundled closed chains (examples/fourbar.yaml, examples/fivebar.yaml):

* ``robosym run --forward-dynamics`` and ``robosym run --forward-dynamics --derivatives`` as
  subprocesses, each into a fresh database, alternated R times: CPU seconds of the child
  (user + sys) and wall seconds, the best of R;
* operations of the printed C (the header's count: the graph part plus the unrolled
  constrained solve, a division counted as a multiplication) of ``print --quantity FD``
  and ``print --quantity FD,dFD_dq,dFD_dqd,dFD_dtau`` of the reduced model formed with the
  derivatives (and of ``FD`` of the model formed without them).

Prints Markdown.
"""

from __future__ import annotations

import argparse
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("fourbar.yaml", "fivebar.yaml")
DFD = "FD,dFD_dq,dFD_dqd,dFD_dtau"


def robosym(*args: str) -> str:
    res = subprocess.run([sys.executable, "-m", "robosym", *args], check=True, cwd=ROOT,
                         capture_output=True, text=True)
    return res.stdout


def run(path: Path, db: Path, derivatives: bool) -> tuple[float, float]:
    """(CPU s of the child, wall s) of ``robosym run --forward-dynamics`` into ``db``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    robosym("run", str(path), "--db", f"sqlite:///{db}", "-o", str(db.with_suffix(".c")), "-q",
            "--forward-dynamics", *(["--derivatives"] if derivatives else []))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall


def ops(db: Path, quantity: str) -> str:
    """The operations line of the printed C of ``quantity``."""
    code = robosym("print", "--db", f"sqlite:///{db}", "--lang", "c", "--quantity", quantity)
    m = re.search(r"operations: (mul \d+, add \d+, fn \d+, total (\d+))", code)
    assert m is not None
    return m.group(1)


def total(line: str) -> int:
    return int(line.rsplit(" ", 1)[1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=list(NAMES))
    args = ap.parse_args(argv)
    print("| model | run --forward-dynamics CPU / wall s | with --derivatives CPU / wall s "
          "| CPU ratio | printed FD ops (without / with the derivatives formed) "
          "| printed FD + dFD ops | ratio |")
    print("|---|---:|---:|---:|---|---|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for name in args.only:
            path = ROOT / "examples" / name
            times: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
            for r in range(args.repeats):
                for d in (False, True):
                    times[d].append(run(path, work / f"{path.stem}_{int(d)}_{r}.db", d))
            best = {d: (min(t[0] for t in times[d]), min(t[1] for t in times[d]))
                    for d in times}
            fd0 = ops(work / f"{path.stem}_0_0.db", "FD")
            fd1 = ops(work / f"{path.stem}_1_0.db", "FD")
            dfd = ops(work / f"{path.stem}_1_0.db", DFD)
            print(f"| {path.stem} | {best[False][0]:.1f} / {best[False][1]:.1f} "
                  f"| {best[True][0]:.1f} / {best[True][1]:.1f} "
                  f"| {best[True][0] / best[False][0]:.2f} | {fd0} / {fd1} | {dfd} "
                  f"| {total(dfd) / total(fd1):.1f} |")


if __name__ == "__main__":
    main()
