"""Every benchmark of BENCHMARKS.md, section by section, as Markdown.

    python benchmarks/run_all.py --quick                       # small sizes, ~15 minutes
    python benchmarks/run_all.py --quick --section reduction   # one section
    python benchmarks/run_all.py --quick --write BENCHMARKS.md # and put the tables there
    python benchmarks/run_all.py --list                        # the sections and commands

Each section runs benchmark scripts of this directory, each in its own process (from the
repository root, with the repository first on PYTHONPATH), and prints their Markdown under
the section's heading with the date, the machine and the one command that regenerates it.
``--write FILE`` replaces, in FILE, the block of each section run (between its
``<!-- run_all: NAME -->`` markers) and the header's machine line, and leaves the rest of the
file as it is; a FILE without the markers is written whole (header, every section, "Tried and
dropped").  Without ``--quick`` the scripts run at their full sizes (hours on two cores).

The PostgreSQL rows need a server: ``export ROBOSYM_TEST_PG=$(bash .ci/postgres.sh)``.  The
C/C++ drivers' Pinocchio builds (minutes each) are cached in ``$TMPDIR/robosym-bench-cpp``.

To add a section: one entry in SECTIONS (a title, a few lines of text, and its steps: a
script of benchmarks/ with its quick and full arguments).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import os
import platform
import re
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ERD = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"


@dataclasses.dataclass
class Step:
    script: str  # a file of benchmarks/
    quick: list[str]
    full: list[str] | None = None  # None: the same as quick
    timeout: float = 1800.0  # quick; the full run has none
    note: str = ""  # a line printed before the step's output


@dataclasses.dataclass
class Section:
    title: str
    text: str
    steps: list[Step]


ARMS_QUICK = ["ur5", "puma560", "z1", "arm7", "xarm7", "talos_reduced"]
ARMS = ["ur5", "puma560", "z1", "kinova", "arm7", "panda", "talos_left_arm", "xarm7"]
GATE_QUICK = ["examples/scara.yaml", "examples/puma560.yaml", "examples/stanford_arm.yaml",
              "r:4", "ur5", "z1", "arm7"]
GATE = ["examples/scara.yaml", "examples/puma560.yaml", "examples/stanford_arm.yaml",
        "examples/torso_two_arms.yaml", "r:3", "r:4", "ur5", "arm7", "z1", "kinova", "r:5",
        "panda", "talos_left_arm", "xarm7", "r:6", "r:7", "r:8"]
CASADI_QUICK = ["examples/puma560.yaml", "examples/arm7.urdf",
                "{ERD}/ur_description/urdf/ur5_robot.urdf"]
CASADI = [*CASADI_QUICK, "{ERD}/z1_description/urdf/z1.urdf",
          "{ERD}/talos_data/robots/talos_left_arm.urdf", "{PANDA7}"]
CORPUS_QUICK = "ur5_robot,panda.urdf,solo12,anymal_c,go1,iris.urdf,talos_reduced.urdf"

SECTIONS: dict[str, Section] = {
    "formation": Section(
        "Formation: graph_form time and size",
        "`robosym form`: the Newton–Euler model (H by the composite-rigid-body recursion, P by "
        "the recursive Newton–Euler in customised frames, G from the composite first moments) "
        "stored as the calculating graph.  First table: each case in a fresh process (peak "
        "MB = its `ru_maxrss`), rows = graph variables + addends + factors + elements; one "
        "PUMA state by level-ordered queries and a batch of states by the NumPy plan.  Second "
        "table: operations of each quantity's reachable subgraph after form (docs/DESIGN.md "
        "§5; the reduction never leaves a quantity above these); r:N / t:N are random serial "
        "robots / trees with general axes (`random_mechanism(1, N)`), generic = the textbook "
        "recursive Newton–Euler count 231n − 124.",
        [Step("bench_form_eval.py", ["--states", "10000"], []),
         Step("bench_formed_counts.py", ["r:4", "r:8", "r:12", "t:8", "puma560", "ur5", "arm7",
                                         "xarm7"], [])]),
    "reduction": Section(
        "Reduction: operations per step and after run",
        "`robosym reduce` / `robosym run` (numeric models).  The SymPy baseline "
        "(benchmarks/sympy_baseline.py) forms the same Newton–Euler model in SymPy, expanded "
        "or recursive, then one `sympy.cse`; the published PUMA 560 figures are those the "
        "tests assert (tests/test_cost_gate.py).  Then `robosym run` (form + reduce + print "
        "C) on arms and on random serial robots with general axes, CPU s of one process.  On "
        "general axes nothing of the reduction pays (ops after run = formed), and the early "
        "stop keeps the time down.",
        [Step("bench_reduce.py", ["planar_2r.yaml", "scara.yaml", "puma560.yaml",
                                  "stanford_arm.yaml", "torso_two_arms.yaml"], [],
              note="(arm7.urdf is in the full run: its SymPy baseline takes over 180 s.)"),
         Step("bench_run_time.py", ["robots", *ARMS_QUICK, "--cap", "400"],
              ["robots", *ARMS, "r:7", "r:9", "r:12", "talos_reduced", "--cap", "900"]),
         Step("bench_run_time.py", ["sweep", "--n", "3,4,5,6,7,8", "--cap", "300"],
              ["sweep", "--n", ",".join(map(str, range(3, 17))), "--cap", "900"],
              note="![run time and counts of the sweep](benchmarks/scaling.png)")]),
    "cost-gate": Section(
        "The early stops of the reduction: their evidence",
        "Per quantity, the count of its expressions after exp_form and after trig against its "
        "recursive form, with the early stops off, and whether the reduced form came out "
        "below its recursive form (after redundant_operations); this is what `cost_gate.STOP_FACTORS` (C 11; H, G, P 5) rest "
        "on: no quantity whose ratio after trig is above its factor was seen to pay.  Second "
        "table: in each sum-angle round of trig in which a quantity was over its factor, what "
        "the best next step offered it (% of its count), with the stall off; "
        "`cost_gate.STALL_GAIN` = 14 % rests on it.",
        [Step("bench_quantity_costs.py", ["{WORK}/costs.jsonl", *GATE_QUICK],
              ["{WORK}/costs.jsonl", *GATE]),
         Step("bench_stall.py", ["{WORK}/stall.jsonl", *GATE_QUICK],
              ["{WORK}/stall.jsonl", *GATE])]),
    "printed": Section(
        "Printed code against CasADi, SymPy and Pinocchio",
        "The printed C (`robosym print --lang c`, after `reduce`) against Pinocchio's C++ "
        "(`crba`, `nonLinearEffects`, `rnea`; header-only, compiled with the same flags) and "
        "against CasADi's SX code of the textbook RNEA and CRBA (`casadi.cse`, C by its "
        "CodeGenerator), ns per call on the same random states in one program; the printed "
        "Python module and the NumPy plan against Pinocchio's Python API.  The SymPy "
        "baseline's operation counts are in the reduction section.",
        [Step("bench_eval_speed.py", ["--states", "2000", "--repeats", "10", "--rounds", "2",
                                      "--py-repeats", "3"], []),
         Step("casadi_baseline.py", [*CASADI_QUICK, "--repeats", "5", "--rounds", "2"],
              CASADI),
         Step("bench_hvg.py", ["--states", "2000", "--repeats", "10"], [])]),
    "identification": Section(
        "Identification: the regressor Y and the base parameters",
        "`form --identification` (all ten inertial parameters and Ia, Fv, Fc, Fo of every "
        "joint symbolic, P = Y π) and `robosym base` (β = π_b + K π_d, P = Yb β).  b is "
        "compared with the rank of Pinocchio's `computeJointTorqueRegressor` stacked over 40 "
        "states; the printed C Yb with Pinocchio's C++ regressor (n × 10n) in one program.  "
        "The reduction keeps Y and Yb in their recursive form (their expansions are larger).",
        [Step("bench_identification.py", ["puma560", "stanford_arm", "ur5", "arm7", "--cpp",
                                           "--no-reduce"],
              ["puma560", "stanford_arm", "ur5", "--cpp"])]),
    "dynamics": Section(
        "Forward dynamics, Coriolis matrix, frames",
        "`form --forward-dynamics --coriolis-matrix --frame LINK` then `reduce`: FD printed as "
        "H and the right-hand side followed by the unrolled sparse LTDL solve, Cm by its own "
        "recursion, J of the last link (Pinocchio's LOCAL_WORLD_ALIGNED), each against "
        "Pinocchio's C++ in one program.  Second table: Cm's operations after form.",
        [Step("bench_fd.py", ["--states", "2000", "--repeats", "10"], []),
         Step("bench_cm_ops.py", [])]),
    "corpus": Section(
        "The example-robot-data corpus, fixed and floating base",
        "Every URDF of example-robot-data (`--quick`: a few of them), in a fresh process: "
        "`Model.form` (form s), then reduce and print C (run s) when the formed model has at "
        "most 10,000 operations and the whole fits in 60 s; floating rows: `form --floating` "
        "(a free-flyer root: 6 more coordinates).  That the models equal Pinocchio's is "
        "tests/test_corpus.py's part (relative 1e-9).",
        [Step("bench_corpus.py", ["--only", CORPUS_QUICK, "--floating", "--timeout", "60",
                                  "--max-ops", "10000"],
              ["--floating", "--timeout", "60", "--max-ops", "10000"])]),
    "many": Section(
        "Many models: run-many, SQLite and PostgreSQL",
        "`robosym run-many` of a sweep of numeric planar_2r variants into one new database, "
        "1 and 2 workers, on SQLite and PostgreSQL interleaved; then the PUMA 560 form + "
        "reduce on each backend (best of the runs).  On two shared cores a second worker brings "
        "little: the figures show that workers on one database do not block each other.",
        [Step("bench_many.py", ["4"], ["12"]),
         Step("bench_backends.py", ["1"], ["3"])]),
    "eval": Section(
        "Eval batches: eval --states against a Pinocchio loop",
        "`robosym eval --states FILE` of random PUMA 560 states (the model of `robosym run`) "
        "against a Python loop calling Pinocchio once per state for the same outputs (the "
        "tensor C from `computeCoriolisMatrix` at q̇ = e_k), reading the same JSON and "
        "writing the same JSON or .npz; each a fresh process, wall s and peak MB from "
        "`os.wait4`.  Then the printed C over a batch of states (`NAME_batch`, blocks of 8 "
        "states, the printed layout; blocks of 4 and 16 and one loop over the states beside "
        "it) against a loop of one-state calls, each its own translation unit, one program.",
        [Step("bench_eval_states.py", ["--states", "100000"], []),
         Step("bench_batch.py", ["--n", "100000", "--repeat", "7", "--no-fast-math"],
              ["--repeat", "7"])]),
    "derivatives": Section(
        "Derivatives of the dynamics",
        "`form --derivatives` (with `--forward-dynamics`): the printed C of dP_dq + dP_dqd "
        "against Pinocchio's `computeRNEADerivatives` and of FD + dFD_dq + dFD_dqd + dFD_dtau "
        "against `computeABADerivatives` (one C++ program, the same states, -O3), their "
        "operations against CasADi's `jacobian` of its SX RNEA and of its SX ABA (and of its "
        "symbolic solve for FD), and `run --derivatives` against `run` on arm7; then with a "
        "floating base (free-flyer, joint friction removed) against the same two, for both "
        "formations of dP (the analytical recursion and forward mode).",
        [Step("bench_derivatives.py", ["--states", "2000", "--repeats", "10"], []),
         Step("bench_floating_derivatives.py", ["--states", "2000", "--repeats", "10"], [])]),
    "floating": Section(
        "Floating base: forward dynamics, foot Jacobians, centroidal map",
        "`--floating` (Pinocchio's free-flyer): the printed C of FD, of the four feet's "
        "Jacobians and of Ag against `aba`, `computeJointJacobians` + `getFrameJacobian` and "
        "`computeCentroidalMap` (one C++ program, the same states, -O3), and the whole "
        "`run --floating --forward-dynamics --coriolis-matrix --centroidal --frame FOOT...`.",
        [Step("bench_floating.py", ["--states", "2000", "--repeats", "10", "solo12"],
              ["--states", "200", "--repeats", "300", "solo12", "anymal_c",
               "talos_reduced"])]),
    "mjcf": Section(
        "The MJCF corpus: gymnasium and dm_control",
        "Every model of gymnasium's `envs/mujoco/assets` and dm_control's `suite` read by "
        "MuJoCo's compiler: form and run times (each a fresh process and database) and the "
        "operations after form and after run (reduce is skipped over 60,000 operations).",
        [Step("bench_mjcf.py", ["--timeout", "300", "--max-ops", "60000"], [])]),
}

TRIED_AND_DROPPED = """\
## Tried and dropped

- **A WITHOUT ROWID factor table.**  It deleted talos_reduced's 4.9 M factor rows 2.9×
  faster in a synthetic test, but a whole reduce took 50.4 s against 49.5 s: not kept.
- **A sampled estimate of C after trig.**  Expanding and reducing a sample of C's elements
  (every 4th, or size-stratified) and scaling by the full expansion was off by 40–70 %
  (talos_left_arm 26.0× against 15.4×; z1 3.6× against 7.6×), against a margin of 1.24
  between the C that paid (z1, 8.9×) and those that did not (kinova, 14.3×), and the trig
  of a quarter of xArm7's C took 1.2–3.4 s of the full 10.7 s.  After Pythagoras alone C
  does not separate either (z1 16.9× pays, arm7 16.9× does not).
- **A stop within trig (largest expressions first).**  arm7's C needs 74 % of its cost after
  trig to reach 11×; the stall in the sum-angle rounds was kept instead.
- **Cm as Σₖ Cᵢⱼₖ q̇ₖ over the reduced C.**  PUMA 810 against 1,002, but arm7 7,828 against
  1,793: Cm has its own recursion.
- **The second round over P after a costly first round.**  Only a P of 0.5× its recursive
  form ever paid; above a whole ratio of 3 the round is skipped (arm7: 5.6 s for nothing).
"""


def cpu_model() -> str:
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return "?"


def machine() -> str:
    cpu = cpu_model()
    import sqlite3

    return (f"{os.cpu_count()} cores (`nproc`), {cpu}, {platform.machine()}, Linux "
            f"{platform.release().split('-')[0]}; Python {platform.python_version()}, "
            f"SQLite {sqlite3.sqlite_version}")


def versions() -> str:
    out = []
    for mod in ("numpy", "sqlalchemy", "pinocchio", "casadi", "sympy"):
        try:
            out.append(f"{mod} {__import__(mod).__version__}")
        except ImportError:  # a missing optional package is reported as such
            out.append(f"{mod} missing")
    gcc = subprocess.run(["gcc", "-dumpfullversion"], capture_output=True, text=True)
    out.append(f"gcc {gcc.stdout.strip() or '?'}")
    return ", ".join(out)


def header(quick: bool) -> str:
    return f"""\
# Benchmarks

What robosym's figures are on one machine, and how to measure them again.  Every table
below was produced by one command, `python benchmarks/run_all.py --quick` (a quarter
to half an hour on two shared cores; `--section NAME` for one section, without `--quick` the full sizes, hours), from
the repository root after `pip install -e '.[bench]'`; the PostgreSQL rows need
`export ROBOSYM_TEST_PG=$(bash .ci/postgres.sh)`.

<!-- run_all: machine -->
Measured {datetime.date.today().isoformat()}{' (--quick sizes)' if quick else ''} on a shared
virtual machine: {machine()}; {versions()}.  The two cores were shared with other jobs:
times move by tens of percent between runs, so compare the ratios within one table (each
measured side by side in one run), not absolute times across tables; a section run alone since names its CPU.
<!-- /run_all: machine -->

Operation counts (docs/DESIGN.md §5) are exact and do not depend on the machine.  Sections:
{', '.join(f'[{s.title}](#{anchor(s.title)})' for s in SECTIONS.values())}, and
[Tried and dropped](#tried-and-dropped).
"""


def anchor(title: str) -> str:
    a = re.sub(r"[^\w\- ]", "", title.lower()).strip()
    return a.replace(" ", "-")


def command_of(name: str, quick: bool) -> str:
    return f"python benchmarks/run_all.py{' --quick' if quick else ''} --section {name}"


def substitute(args: list[str], work: Path) -> list[str]:
    panda7 = work / "panda7.urdf"
    if any("{PANDA7}" in a for a in args) and not panda7.exists():
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from bench_run_time import ROBOTS, fixed_fingers

        fixed_fingers(ROBOTS["panda"], panda7)
    return [a.replace("{ERD}", str(ERD)).replace("{WORK}", str(work))
            .replace("{PANDA7}", str(panda7)) for a in args]


def shown(args: list[str]) -> str:
    s = " ".join(args).replace(str(ERD), "$ERD")
    return re.sub(r"/\S*/(costs|stall)\.jsonl", r"OUT.jsonl", s)


def demote(md: str) -> str:
    """The script's headings below the section's (####), and a blank line before a table."""
    out: list[str] = []
    for line in re.sub(r"^#{1,6} ", "#### ", md, flags=re.M).strip().splitlines():
        if line.startswith("|") and out and out[-1] and not out[-1].startswith("|"):
            out.append("")
        out.append(line)
    return "\n".join(out)


def run_step(step: Step, quick: bool, work: Path) -> tuple[str, str, float]:
    args = step.quick if quick or step.full is None else step.full
    args = substitute(args, work)
    cmd = [sys.executable, str(ROOT / "benchmarks" / step.script), *args]
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t0 = time.perf_counter()
    print(f"  $ python benchmarks/{step.script} {shown(args)}", file=sys.stderr, flush=True)
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env,
                           timeout=step.timeout if quick else None)
        out = r.stdout
        if r.returncode != 0:
            last = (r.stderr.strip().splitlines() or ["?"])[-1]
            out += f"\n\n(failed, exit status {r.returncode}: {last})"
    except subprocess.TimeoutExpired as e:
        out = (e.stdout.decode() if isinstance(e.stdout, bytes) else e.stdout or "")
        out += f"\n\n(stopped after {step.timeout:.0f} s)"
    dt = time.perf_counter() - t0
    print(f"    {dt:.0f} s", file=sys.stderr, flush=True)
    return f"python benchmarks/{step.script} {shown(args)}".strip(), demote(out), dt


def run_section(name: str, quick: bool, work: Path) -> str:
    sec = SECTIONS[name]
    print(f"section {name} ...", file=sys.stderr, flush=True)
    parts, cmds = [], []
    total = 0.0
    load = os.getloadavg()[0]
    for step in sec.steps:
        cmd, md, dt = run_step(step, quick, work)
        total += dt
        cmds.append(f"`{cmd}`")
        parts.append((f"{step.note}\n\n" if step.note else "") + md)
    pg = "" if os.environ.get("ROBOSYM_TEST_PG") or name != "many" else (
        "  (ROBOSYM_TEST_PG was not set: no PostgreSQL rows.)")
    head = [f"## {sec.title}", "", f"<!-- run_all: {name} -->",
            f"Regenerate: `{command_of(name, quick)}` ({total:.0f} s on "
            f"{datetime.date.today().isoformat()}, {cpu_model()}, load average {load:.1f} at "
            "the start), "
            "which runs " + ", ".join(cmds) + "." + pg,
            "", sec.text, ""]
    return "\n".join(head) + "\n" + "\n\n".join(parts) + f"\n<!-- /run_all: {name} -->\n"


def write(path: Path, blocks: dict[str, str], quick: bool) -> None:
    hdr = header(quick)
    if path.exists() and "<!-- run_all: machine -->" in path.read_text():
        text = path.read_text()
        m = re.search(r"<!-- run_all: machine -->.*?<!-- /run_all: machine -->", hdr, re.S)
        assert m is not None
        if set(blocks) == set(SECTIONS):  # the machine of a whole run; a section names its CPU
            text = re.sub(r"<!-- run_all: machine -->.*?<!-- /run_all: machine -->",
                          lambda _: m.group(0), text, flags=re.S)
        for name, block in blocks.items():
            pat = re.compile(rf"## [^\n]*\n\n<!-- run_all: {re.escape(name)} -->.*?"
                             rf"<!-- /run_all: {re.escape(name)} -->\n", re.S)
            if pat.search(text):
                text = pat.sub(lambda _, b=block: b, text)
            else:  # a new section: before "Tried and dropped"
                text = text.replace("## Tried and dropped", block + "\n## Tried and dropped")
        path.write_text(text)
        return
    body = [hdr] + [blocks.get(n, f"## {s.title}\n\n<!-- run_all: {n} -->\n(not run)\n"
                                  f"<!-- /run_all: {n} -->\n") for n, s in SECTIONS.items()]
    path.write_text("\n".join(body) + "\n" + TRIED_AND_DROPPED)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (~15 minutes in all)")
    ap.add_argument("--section", action="append", choices=list(SECTIONS),
                    help="run this section only (repeatable)")
    ap.add_argument("--write", metavar="FILE", help="put the sections into FILE "
                    "(BENCHMARKS.md): their blocks are replaced, the rest kept")
    ap.add_argument("--list", action="store_true", help="the sections and their commands")
    args = ap.parse_args()
    if args.list:
        for name, sec in SECTIONS.items():
            print(f"{name}: {sec.title}")
            for st in sec.steps:
                a = st.quick if args.quick or st.full is None else st.full
                print(f"    python benchmarks/{st.script} {shown(a)}")
        return
    names = args.section or list(SECTIONS)
    t0 = time.perf_counter()
    blocks = {}
    tmp = Path(os.environ.get("TMPDIR", tempfile.gettempdir()))
    with tempfile.TemporaryDirectory(prefix="robosym-run-all-", dir=tmp) as d:
        for name in names:
            blocks[name] = run_section(name, args.quick, Path(d))
            if not args.write:
                print(blocks[name], flush=True)
    if args.write:
        write(Path(args.write), blocks, args.quick)
    print(f"run_all: {len(names)} sections in {time.perf_counter() - t0:.0f} s",
          file=sys.stderr)


if __name__ == "__main__":
    main()
