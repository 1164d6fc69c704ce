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
  derivatives (and of ``FD`` of the model formed without them);
* the time of those two printed C functions (gcc -O3 -march=native, one program, the two
  interleaved in each of R passes over N random states, q uniform in [−π, π], q̇, τ
  standard normal: the best pass's ns per state).

Prints Markdown.
"""

from __future__ import annotations

import argparse
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from robosym.loaders import load_mechanism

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


MAIN = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
void fd_only(const double *q, const double *qd, const double *tau, const double *param,
             double *FD, double *FDsigma);
void fd_dfd(const double *q, const double *qd, const double *tau, const double *param,
            double *FD, double *FDsigma, double *a, double *b, double *c);
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
                          return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(int argc, char **argv) {
    int n = atoi(argv[1]), N = atoi(argv[2]), R = atoi(argv[3]);
    if (argc != 4 || n > 16) return 2;
    double *x = malloc(sizeof(double) * 3 * n * N), out[64], sig[64], a[256], b[256], c[256];
    double best[2] = {1e30, 1e30}, sink = 0.0;
    srand(0);
    for (int i = 0; i < 3 * n * N; i++) {
        double u = (rand() + 1.0) / (RAND_MAX + 2.0), v = (rand() + 1.0) / (RAND_MAX + 2.0);
        x[i] = (i % (3 * n) < n) ? 3.141592653589793 * (2.0 * u - 1.0)
                                 : __builtin_sqrt(-2.0 * __builtin_log(u)) * __builtin_cos(6.283185307179586 * v);
    }
    for (int r = 0; r < R; r++)
        for (int w = 0; w < 2; w++) {
            double t0 = now();
            for (int s = 0; s < N; s++) {
                const double *q = x + 3 * n * s;
                if (w == 0) fd_only(q, q + n, q + 2 * n, NULL, out, sig);
                else fd_dfd(q, q + n, q + 2 * n, NULL, out, sig, a, b, c);
                sink += out[0] + (w ? a[0] : 0.0);
            }
            double t = (now() - t0) / N * 1e9;
            if (t < best[w]) best[w] = t;
        }
    printf("%.1f %.1f %g\n", best[0], best[1], sink);
    return 0;
}
"""


def c_times(db: Path, n: int, work: Path, states: int, repeats: int
            ) -> tuple[float, float] | None:
    """ns per state of the printed C of FD and of FD + dFD (None without gcc)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return None
    src = []
    for name, quantity in (("fd_only", "FD"), ("fd_dfd", DFD)):
        path = work / f"{db.stem}_{name}.c"
        path.write_text(robosym("print", "--db", f"sqlite:///{db}", "--lang", "c",
                                "--quantity", quantity, "--name", name))
        src.append(str(path))
    (work / "main.c").write_text(MAIN)
    exe = work / f"{db.stem}_bench"
    subprocess.run([gcc, "-O3", "-march=native", str(work / "main.c"), *src, "-o", str(exe),
                    "-lm"], check=True)
    out = subprocess.run([str(exe), str(n), str(states), str(repeats)], check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[0]), float(out[1])


def total(line: str) -> int:
    return int(line.rsplit(" ", 1)[1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=list(NAMES))
    ap.add_argument("--states", type=int, default=20000)
    ap.add_argument("--passes", type=int, default=20)
    args = ap.parse_args(argv)
    print("| model | run --forward-dynamics CPU / wall s | with --derivatives CPU / wall s "
          "| CPU ratio | printed FD ops (without / with the derivatives formed) "
          "| printed FD + dFD ops | ratio | printed C FD / FD + dFD ns per state | ratio |")
    print("|---|---:|---:|---:|---|---|---:|---:|---:|")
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
            n = load_mechanism(path).n
            t = c_times(work / f"{path.stem}_1_0.db", n, work, args.states, args.passes)
            times_c = "n/a | n/a" if t is None else f"{t[0]:.0f} / {t[1]:.0f} | {t[1] / t[0]:.1f}"
            print(f"| {path.stem} | {best[False][0]:.1f} / {best[False][1]:.1f} "
                  f"| {best[True][0]:.1f} / {best[True][1]:.1f} "
                  f"| {best[True][0] / best[False][0]:.2f} | {fd0} / {fd1} | {dfd} "
                  f"| {total(dfd) / total(fd1):.1f} | {times_c} |")


if __name__ == "__main__":
    main()
