"""Benchmark of the reduction pipeline against the SymPy baseline (docs/DESIGN.md section 5).

    python benchmarks/bench_reduce.py > /tmp/bench_reduce.md
    python benchmarks/bench_reduce.py puma560.yaml      # only some of examples/

For each mechanism, in a fresh temporary database with ``numeric=True``: robosym form and
reduce times, the operation counts (mul / add / fn / total, docs/DESIGN.md section 5) of hG, H,
H + C + hG and P in the recursive graph after form and in the graph after reduce; the SymPy
baseline (benchmarks/sympy_baseline.py) measured in the same run, each of its two variants
in a child process limited to 180 s (*expanded*: every NE quantity expanded, coefficients
split by monomial, one cse; *recursive*: unexpanded NE, coefficients by differentiation, one
cse, close to the published 2,777 operations); the ratios of generation times (SymPy NE +
extraction + cse of H + hG + C over robosym form + reduce); and the PUMA 560 against the published figures.
Prints Markdown.
"""

from __future__ import annotations

import datetime
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import sympy_baseline as sb  # noqa: E402

import robosym  # noqa: E402
from robosym.core.opcount import OpCount, graph_cost  # noqa: E402

MECHANISMS = ["planar_2r.yaml", "scara.yaml", "puma560.yaml", "stanford_arm.yaml",
              "arm7.urdf", "torso_two_arms.yaml"]
QUANTITIES = {"hG": "G", "H": "H", "H+C+hG": "HCG", "P": "P"}
SYMPY_TIMEOUT = 180.0


def costs(m: robosym.Model) -> dict[str, OpCount]:
    g = m.graph()
    return {k: graph_cost(g, [x.code for x in g.elements if x.quantity in qs])
            for k, qs in QUANTITIES.items()}


def run_robosym(path: Path) -> dict:
    with tempfile.TemporaryDirectory() as d:
        db = os.path.join(d, "model.db")
        with robosym.Model(db) as model:
            t0 = time.perf_counter()
            fr = model.form(str(path), numeric=True)
            t_form = time.perf_counter() - t0
            formed = costs(model)
            t1 = time.perf_counter()
            passes = model.reduce()
            t_reduce = time.perf_counter() - t1
            reduced = costs(model)
    return {"name": fr.name, "n": len(fr.joints), "form_s": t_form, "reduce_s": t_reduce,
            "formed": formed, "reduced": reduced, "passes": passes}


def fmt(c) -> str:
    return f"{c.mul}/{c.add}/{c.fn} ({c.total})"


def main(argv: list[str] | None = None) -> None:
    names = list(sys.argv[1:] if argv is None else argv) or MECHANISMS
    rows = []
    for m in names:
        path = ROOT / "examples" / m
        print(f"  {m}: robosym ...", file=sys.stderr, flush=True)
        r = run_robosym(path)
        print(f"  {m}: SymPy ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        b = sb.run_isolated(str(path), SYMPY_TIMEOUT)
        print(f"  {m}: SymPy done in {time.perf_counter() - t0:.1f} s", file=sys.stderr,
              flush=True)
        rows.append((m, r, b))

    out = []
    p = out.append
    p("## Reduction benchmark: robosym vs. the SymPy baseline")
    p("")
    p(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), Python {platform.python_version()}, "
      f"SymPy {sb.sp.__version__}.  Command: `python benchmarks/bench_reduce.py"
      f"{''.join(' ' + m for m in names) if names != MECHANISMS else ''}`.  "
      "All models numeric (`form --numeric`).  Counts are mul/add/fn (total), docs/DESIGN.md §5.")
    p("")
    p("### robosym after reduce")
    p("")
    p("| mechanism | n | form s | reduce s | hG | H | H+C+hG | P |")
    p("|---|---:|---:|---:|---|---|---|---|")
    for m, r, _ in rows:
        c = r["reduced"]
        p(f"| {m} | {r['n']} | {r['form_s']:.2f} | {r['reduce_s']:.2f} | {fmt(c['hG'])} | "
          f"{fmt(c['H'])} | {fmt(c['H+C+hG'])} | {fmt(c['P'])} |")
    p("")
    p("### robosym after form (recursive graph)")
    p("")
    p("| mechanism | hG | H | H+C+hG | P |")
    p("|---|---|---|---|---|")
    for m, r, _ in rows:
        c = r["formed"]
        p(f"| {m} | {fmt(c['hG'])} | {fmt(c['H'])} | {fmt(c['H+C+hG'])} | {fmt(c['P'])} |")
    p("")
    p("### SymPy baseline (same mechanisms, this run)")
    p("")
    p("Expanded NE coefficients + one `sympy.cse`; 'pyth' rows add C²=1−S² (or S²=1−C², "
      "whichever leaves fewer terms) before cse; P is the recursive, unexpanded NE + cse.")
    p("")
    p("| mechanism | hG | H | hG pyth | H pyth | H+C+hG | H+Cq̇q̇+hG | P | generation s |")
    p("|---|---|---|---|---|---|---|---|---:|")
    for m, _, b in rows:
        c = b.counts
        g = lambda k, c=c: fmt(c[k]) if k in c else "—"  # noqa: E731
        gen = f"{b.seconds['generation']:.2f}" if "generation" in b.seconds else "—"
        p(f"| {m} | {g('hG')} | {g('H')} | {g('hG pyth')} | {g('H pyth')} | {g('H+C+hG')} | "
          f"{g('H+Cqq+hG')} | {g('P')} | {gen} |")
    p("")
    p("Recursive variant (closer to the published 2,777 operations): the unexpanded recursive NE τ, coefficients "
      "by differentiation (H_ij = ∂τ_i/∂q̈_j, hG_i = τ_i at q̇ = q̈ = 0, "
      "C_ijk = ½ ∂²τ_i/∂q̇_j∂q̇_k), then ONE `sympy.cse` over all of H, hG, C; no C²=1−S².")
    p("")
    p("| mechanism | hG rec | H rec | H+C+hG rec | generation rec s |")
    p("|---|---|---|---|---:|")
    for m, _, b in rows:
        c = b.counts
        g = lambda k, c=c: fmt(c[k]) if k in c else "—"  # noqa: E731
        gen = f"{b.seconds['generation rec']:.2f}" if "generation rec" in b.seconds else "—"
        p(f"| {m} | {g('hG rec')} | {g('H rec')} | {g('H+C+hG rec')} | {gen} |")
    notes = [(m, b.skipped) for m, _, b in rows if b.skipped]
    if notes:
        p("")
        for m, note in notes:
            p(f"- {m}: {note}")
    p("")
    p("### Side by side (total operations; time ratio = SymPy generation of H + hG + C / "
      "robosym form + full reduce of H, C, hG and P)")
    p("")
    p("| mechanism | H+C+hG robosym | H+C+hG SymPy expanded | H+C+hG SymPy recursive | "
      "P robosym | P SymPy | robosym s | SymPy expanded s | ratio | SymPy recursive s | "
      "ratio |")
    p("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for m, r, b in rows:
        c, s = r["reduced"], b.counts
        t_r = r["form_s"] + r["reduce_s"]
        hcg = str(s["H+C+hG"].total) if "H+C+hG" in s else "skipped"
        rec = str(s["H+C+hG rec"].total) if "H+C+hG rec" in s else "skipped"
        ps = str(s["P"].total) if "P" in s else "—"
        cells = []
        for key in ("generation", "generation rec"):
            if key in b.seconds:
                cells += [f"{b.seconds[key]:.2f}", f"{b.seconds[key] / t_r:.2f}×"]
            else:
                cells += [f"> {SYMPY_TIMEOUT:.0f}", f"> {SYMPY_TIMEOUT / t_r:.1f}×"]
        p(f"| {m} | {c['H+C+hG'].total} | {hcg} | {rec} | {c['P'].total} | {ps} | {t_r:.2f} | "
          + " | ".join(cells) + " |")
    p("")
    puma = next((r for m, r, _ in rows if m == "puma560.yaml"), None)
    if puma is None:
        print("\n".join(out))
        return
    c = puma["reduced"]
    t_red = puma["reduce_s"]
    ok = lambda b: "met" if b else "missed"  # noqa: E731
    p("### PUMA 560 against the published figures")
    p("")
    p("| published figure | robosym | result |")
    p("|---|---|---|")
    p(f"| hG ≤ 35 mul / 13 add | {c['hG'].mul} mul / {c['hG'].add} add | "
      f"{ok(c['hG'].mul <= 35 and c['hG'].add <= 13)} |")
    p(f"| H ≤ 246 mul / 147 add | {c['H'].mul} mul / {c['H'].add} add | "
      f"{ok(c['H'].mul <= 246 and c['H'].add <= 147)} |")
    hcg = c["H+C+hG"]
    p(f"| H+C+hG ≤ 2,777 ops | {hcg.total} ops ({hcg.mul} mul, {hcg.add} add, {hcg.fn} fn) | "
      f"{ok(hcg.total <= 2777)} |")
    p(f"| H+C+hG aim ≤ 1,165 ops | {hcg.total} ops | {ok(hcg.total <= 1165)} |")
    p(f"| P ≤ 607 mul / 411 add | {c['P'].mul} mul / {c['P'].add} add | "
      f"{ok(c['P'].mul <= 607 and c['P'].add <= 411)} |")
    p(f"| P aim ≤ 450 mul / 386 add | {c['P'].mul} mul / {c['P'].add} add | "
      f"{ok(c['P'].mul <= 450 and c['P'].add <= 386)} |")
    p(f"| full reduce ≤ 10 s | {t_red:.2f} s (form {puma['form_s']:.2f} s) | "
      f"{ok(t_red <= 10)} |")
    b = next(b for m, _, b in rows if m == "puma560.yaml")
    t_r = puma["form_s"] + puma["reduce_s"]
    for key, what in (("generation rec", "recursive"), ("generation", "expanded")):
        if key in b.seconds:
            ratio = b.seconds[key] / t_r
            p(f"| ≥ 10× faster than SymPy ({what} variant) for H, hG, C | "
              f"{ratio:.1f}× ({b.seconds[key]:.2f} s vs {t_r:.2f} s) | {ok(ratio >= 10)} |")
        else:
            p(f"| ≥ 10× faster than SymPy ({what} variant) for H, hG, C | SymPy > "
              f"{SYMPY_TIMEOUT:.0f} s | {ok(SYMPY_TIMEOUT / t_r >= 10)} |")
    p("")
    p("### robosym passes (PUMA 560): total ops after each pass")
    p("")
    p("| pass | mul | add | fn | total | s |")
    p("|---|---:|---:|---:|---:|---:|")
    for pr in puma["passes"]:
        a = pr.after
        p(f"| {pr.method} | {a.mul} | {a.add} | {a.fn} | {a.total} | {pr.seconds:.2f} |")
    p("")
    p("Pass totals are the whole model (H, C, hG and P, shared nodes once), so they differ "
      "from the per-quantity columns above.")
    print("\n".join(out))


if __name__ == "__main__":
    main()
