"""The printed C over a batch of states: NAME_batch(N, ...) against a loop that calls the
one-state NAME(...) once per state, per state, side by side in one program.

    python benchmarks/bench_batch.py [--n 1000,100000] [--repeat 7] [--no-fast-math] [--work DIR]

For the PUMA 560 (P; H and G) and arm7.urdf (P), reduced by ``robosym run``, it prints the
C with ``--batch`` in three layouts of NAME_batch (``block``, the printed one, with blocks of
8 and of 4 states; ``state``, one loop over the states on the caller's arrays), compiles each
printed file as its own translation unit (so the one-state function is not inlined into the
loop that calls it) and one driver that times, for N random states, the loop of one-state
calls and every batch function, interleaved, the best of ``--repeat`` runs, in ns per
state; with gcc -O3 -march=native, and again with -ffast-math (which lets gcc call glibc's
vector sin/cos, libmvec).  The driver also checks that every batch function gives the
one-state values (max relative difference).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from robosym.app.model import Model  # noqa: E402
from robosym.core import quantities as qty  # noqa: E402
from robosym.printing import CPrinter, PrintHeader  # noqa: E402

CASES = [("puma560", "examples/puma560.yaml", ["P"]),
         ("puma560", "examples/puma560.yaml", ["H", "G"]),
         ("arm7", "examples/arm7.urdf", ["P"])]
FLAGS = {"-O3 -march=native": ["-O3", "-march=native"],
         "-O3 -march=native -ffast-math": ["-O3", "-march=native", "-ffast-math"]}


class Block4(CPrinter):
    batch_width = 4


class Block16(CPrinter):
    batch_width = 16


class PerState(CPrinter):
    batch_layout = "state"


LAYOUTS = {"block8": CPrinter, "block4": Block4, "block16": Block16, "state": PerState}


def driver(n: int, nq: int, outputs: list[tuple[str, int]], names: list[str],
           repeat: int) -> str:
    """A C program: argv[1] = N; prints one line per function: name, ns per state, max rel
    difference against the one-state function."""
    outs = ", ".join(f"double *{q}" for q, _ in outputs)
    decl = [f"void one(const double *, const double *, const double *, const double *, "
            f"const double *, {outs});"]
    decl += [f"void {f}_batch(int, const double *, const double *, const double *, "
             f"const double *, const double *, {outs});" for f in names]
    total = sum(size for _, size in outputs)
    lines = ["#include <math.h>", "#include <stdio.h>", "#include <stdlib.h>",
             "#include <time.h>", *decl, "",
             "static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);"
             " return t.tv_sec + 1e-9 * t.tv_nsec; }", "",
             "int main(int argc, char **argv) {",
             "    int N = atoi(argv[1]);",
             f"    double *q = malloc(sizeof(double) * N * {nq});",
             f"    double *qd = malloc(sizeof(double) * N * {n});",
             f"    double *qdd = malloc(sizeof(double) * N * {n});",
             "    srand(1);",
             f"    for (long i = 0; i < (long)N * {nq}; ++i) q[i] = 6.283 * rand() / RAND_MAX "
             "- 3.14;",
             f"    for (long i = 0; i < (long)N * {n}; ++i) {{ qd[i] = 2.0 * rand() / RAND_MAX "
             "- 1; qdd[i] = 2.0 * rand() / RAND_MAX - 1; }",
             f"    double *ref = malloc(sizeof(double) * N * {total});",
             f"    double *got = malloc(sizeof(double) * N * {total});"]
    offs, o = {}, 0
    for q, size in outputs:
        offs[q] = o
        o += size
    got_args = ", ".join(f"got + (long)N * {offs[q]}" for q, _ in outputs)
    one_args = ", ".join(f"ref + (long)N * {offs[q]} + (long)s * {size}" for q, size in outputs)
    k = len(names)
    lines += [f"    double best[{k + 1}], err[{k + 1}];",
              f"    for (int f = 0; f <= {k}; ++f) {{ best[f] = 1e30; err[f] = 0; }}",
              f"    for (int r = 0; r < {repeat}; ++r) {{",
              "        double t0 = now();",
              f"        for (int s = 0; s < N; ++s) one(q + (long)s * {nq}, qd + (long)s * {n}"
              f", qdd + (long)s * {n}, NULL, NULL, {one_args});",
              "        double t = now() - t0; if (t < best[0]) best[0] = t;"]
    for f_i, f in enumerate(names, 1):
        lines += ["        t0 = now();",
                  f"        {f}_batch(N, q, qd, qdd, NULL, NULL, {got_args});",
                  f"        t = now() - t0; if (t < best[{f_i}]) best[{f_i}] = t;",
                  f"        for (long i = 0; i < (long)N * {total}; ++i) {{ double d = "
                  "fabs(got[i] - ref[i]) / (1.0 + fabs(ref[i]));"
                  f" if (d > err[{f_i}]) err[{f_i}] = d; }}"]
    lines += ["    }",
              '    printf("one %.2f 0\\n", 1e9 * best[0] / N);']
    for f_i, f in enumerate(names, 1):
        lines.append(f'    printf("{f} %.2f %.1e\\n", 1e9 * best[{f_i}] / N, err[{f_i}]);')
    lines += ["    return 0;", "}", ""]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", default="1000,100000", help="numbers of states, comma-separated")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--no-fast-math", action="store_true",
                    help="only -O3 -march=native (not again with -ffast-math)")
    ap.add_argument("--work", help="folder for the databases and code (default: a temporary "
                    "one)")
    a = ap.parse_args()
    gcc = shutil.which("gcc")
    if gcc is None:
        sys.exit("gcc not on PATH")
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="bench_batch_"))
    work.mkdir(parents=True, exist_ok=True)
    counts = [int(x) for x in a.n.split(",")]
    print(f"#### The printed C over a batch of states (`print --lang c --batch`): ns per state, "
          f"best of {a.repeat}; in brackets the speed-up against the loop of one-state calls")
    print("| model, quantity | flags | N | loop of one-state calls | "
          + " | ".join(f"`NAME_batch` {lay}" for lay in LAYOUTS) + " | max rel diff |")
    print("|---|---|---:|---:|" + "---:|" * len(LAYOUTS) + "---:|")
    for model, path, quantities in CASES:
        db = work / f"{model}.db"
        fresh = not db.exists()
        with Model(str(db)) as m:
            if fresh:
                m.run(str(ROOT / path), lang="c")
            info = m.info()
            graph = m.graph()
        header = PrintHeader.from_info(info)
        stem = f"{model}_{''.join(quantities)}"
        srcs = []
        one = CPrinter(graph, header, quantities, "one").print()
        (work / f"{stem}_one.c").write_text(one)
        srcs.append(work / f"{stem}_one.c")
        for lay, cls in LAYOUTS.items():
            code = cls(graph, header, quantities, f"f_{lay}", batch=True).print()
            (work / f"{stem}_{lay}.c").write_text(code)
            srcs.append(work / f"{stem}_{lay}.c")
        n = info.n
        outputs = [(q, qty.size(q, n, info.n_constraints)) for q in quantities]
        (work / f"{stem}_main.c").write_text(driver(n, info.nq or n, outputs,
                                                    [f"f_{lay}" for lay in LAYOUTS], a.repeat))
        for label, flags in FLAGS.items():
            if a.no_fast_math and "-ffast-math" in flags:
                continue
            exe = work / f"{stem}_{len(flags)}"
            objs = []
            for src in [*srcs, work / f"{stem}_main.c"]:
                obj = src.with_suffix(f".{len(flags)}.o")
                subprocess.run([gcc, *flags, "-c", str(src), "-o", str(obj)], check=True)
                objs.append(str(obj))
            subprocess.run([gcc, *flags, *objs, "-o", str(exe), "-lm"], check=True)
            for count in counts:
                res = subprocess.run([str(exe), str(count)], capture_output=True, text=True,
                                     check=True).stdout.split("\n")
                rows = dict((r.split()[0], r.split()[1:]) for r in res if r)
                base = float(rows["one"][0])
                cells = []
                for lay in LAYOUTS:
                    t, _ = rows[f"f_{lay}"]
                    cells.append(f"{float(t):.1f} ({base / float(t):.1f}×)")
                err = max(float(rows[f"f_{lay}"][1]) for lay in LAYOUTS)
                print(f"| {model}, {','.join(quantities)} | {label} | {count:,} | {base:.1f} | "
                      + " | ".join(cells) + f" | {err:.1e} |", flush=True)


if __name__ == "__main__":
    main()
