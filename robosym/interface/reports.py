"""What the CLI prints: the form summary, the step and reduce tables, eval's arrays (text and
JSON), the status report and the run report.

Formatting only: every value comes from a :mod:`robosym.app.results` object or an array the
library returned; :mod:`robosym.interface.cli` calls these after the one Model method of a command.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import IO, Any

import click
import numpy as np

from robosym.app.results import (
    BaseResult,
    FormResult,
    ModelSummary,
    RunResult,
    Status,
    StepResult,
)
from robosym.core import quantities as qty
from robosym.interface.terminal import (
    ARRAY_SUFFIXES,
    Progress,
    open_output,
    write_arrays,
    write_states_json,
)


def print_form(r: FormResult, out: Progress) -> None:
    what = (f"{len(r.joints)} velocity coordinates (the base twist's 6 and {len(r.joints) - 6} "
            "joints)" if r.floating else f"{len(r.joints)} joints")
    out.echo(f"formed the model of {r.name}: {what} ({', '.join(r.joints)})")
    out.echo("  base: floating (Pinocchio's free-flyer: q = position, quaternion x y z w, "
             "joints)" if r.floating else
             "  base: fixed to the world (--floating for a free-flying base)")
    line = friction_line(r)
    if line:
        out.echo(f"  {line}")
    out.echo(f"  {r.variables} graph variables, {r.addends} addends, {r.factors} factors "
             f"in {r.seconds:.2f} s")
    c = r.cost
    out.echo(f"  operations: {c.mul} mul, {c.add} add, {c.fn} fn = {c.total}")


def friction_line(r: FormResult) -> str | None:
    """One line on the file's joint friction and whether the model has it (None when the
    file gives no friction)."""
    k = r.friction_joints
    if not k:
        return None
    carry = f"{k} of {r.file_joints} joints carr{'ies' if k == 1 else 'y'} friction from the file"
    return (f"friction: {carry} (--no-friction leaves it out)" if r.friction else
            f"friction: left out (--no-friction); {carry}")


def print_warnings(r: FormResult, out: Progress) -> None:
    for w in r.warnings:
        out.echo(f"warning: {w}", err=True)


def print_step(r: StepResult, out: Progress) -> None:
    b, a = r.before, r.after
    out.echo(f"{r.method}: {r.phase_from} -> {r.phase_to} in {r.seconds:.2f} s")
    out.echo(f"  operations {b.total} -> {a.total} (mul {b.mul}->{a.mul}, add {b.add}->{a.add},"
             f" fn {b.fn}->{a.fn})" + (f"; {r.note}" if r.note else ""))


def reduce_table(results: list[StepResult], first_label: str, quantities: list[str],
                  out: Progress) -> None:
    if not results:
        return
    out.echo(f"operations of {', '.join(quantities)} (mul, add, sin/cos calls):")
    out.echo(f"{'step':40} {'mul':>7} {'add':>7} {'fn':>4} {'total':>7}")
    b = results[0].before
    out.echo(f"{first_label:40} {b.mul:7d} {b.add:7d} {b.fn:4d} {b.total:7d}")
    for r in results:
        a = r.after
        out.echo(f"{r.method:40} {a.mul:7d} {a.add:7d} {a.fn:4d} {a.total:7d}")


# What a quantity skips after each kind of skip (the steps that did not run for it).
_SKIPS = (("not expanded", "exp_form, trig, dedupe, divide and extract"),
          ("dropped in trig", "dedupe, divide and extract"),
          ("second round", "its second round"))


def skipped_lines(results: list[StepResult], out: Progress) -> None:
    """Per quantity, the steps skipped because they could not pay, and why (from the steps'
    ``skipped``; the pass log holds the same in its notes)."""
    lines = []
    for r in results:
        for q, why in r.skipped:
            steps = next((s for key, s in _SKIPS if why.startswith(key)), r.method)
            lines.append(f"  {q}: {steps} skipped ({why})")
    if lines:
        out.echo("skipped, cannot pay (the quantity keeps its recursive form):")
        for line in lines:
            out.echo(line)


def quantity_line(st: Status) -> str:
    """Each quantity's operation count alone, one line (a shared variable counts in each)."""
    counts = ", ".join(f"{q} {c['total']}" for q, c in st.operations_by_quantity.items())
    solved = [q for q in st.operations_by_quantity if q in qty.FD_FAMILY]
    tail = (f" ({', '.join(solved)}: the right-hand sides; the solve is counted when printed)"
            if solved else "")
    return ("operations by quantity (each alone; a variable they share counts in each): "
            f"{counts}{tail}")


def fmt_matrix(a: np.ndarray) -> str:
    return "\n".join("  " + " ".join(f"{x:13.6g}" for x in row) for row in np.atleast_2d(a))


KEYS = ("H", "C", "G", "B", "V", "P", "Cm", "FD", "FDsigma", "gamma")  # then T:, J:<link>


def output_keys(out: dict[str, np.ndarray]) -> list[str]:
    return [*KEYS, *(k for k in out if k not in KEYS)]


def jsonable(joints: list[str], out: dict[str, np.ndarray], idx: int | None) -> dict[str, Any]:
    d: dict[str, Any] = {"joints": joints}
    for key in output_keys(out):
        if key in out:
            d[key] = (out[key] if idx is None else out[key][idx]).tolist()
    return d


TITLES = {"H": "H (inertia matrix)", "G": "G (gravity vector hG)",
          "B": "B (chain closure)", "V": "V (velocity torques q̇ᵀCq̇)",
          "P": "P (joint torques/forces)", "Cm": "Cm (Coriolis matrix, Cm q̇ = q̇ᵀCq̇)"}


def print_tables(joints: list[str], out: dict[str, np.ndarray],
                  echo: Callable[[str], None] = click.echo) -> None:
    echo("joints: " + " ".join(f"{k + 1}:{n}" for k, n in enumerate(joints)))
    for key in ("H", "G", "C", "B", "V", "P", "Cm"):
        if key == "C" and "C" in out:
            C = out["C"]
            for k in range(C.shape[0]):
                echo(f"C[{k + 1}] (Coriolis/centrifugal, joint {k + 1}):\n" + fmt_matrix(C[k]))
        elif key in out:
            echo(f"{TITLES[key]}:\n" + fmt_matrix(out[key]))
    for key in output_keys(out):
        if key in ("H", "G", "C", "B", "V", "P", "Cm") or key not in out:
            continue
        what = qty.spec(key).what if qty.is_quantity(key) else key
        echo(f"{key} ({what}):\n" + fmt_matrix(out[key]))


def write_state_tables(fh: IO[str], joints: list[str],
                       pieces: Iterable[dict[str, np.ndarray]]) -> None:
    """The text tables of many states, each headed "# state K" (1-based), to ``fh``."""
    shown = 0
    for piece in pieces:
        for i in range(len(next(iter(piece.values())))):
            shown += 1
            fh.write(f"# state {shown}\n")
            print_tables(joints, {k: v[i] for k, v in piece.items()},
                         lambda line: print(line, file=fh))


def print_status(st: Status) -> None:
    from robosym.printing import format_constant

    if st.model is None:
        click.echo(f"{st.database}: no model; next: {st.next}")
        return
    ph = st.phase
    of = f" (of {st.mechanism})" if st.mechanism != st.model else ""
    click.echo(f"model {st.model}{of}: {len(st.joints)} joints "
               f"({', '.join(st.joints)}), {st.n_constraints} closure constraints")
    click.echo(f"phase: {ph['graph']} / {ph['expressions']}; next: {st.next}")
    ops = st.operations
    click.echo(f"operations: {ops['mul']} mul, {ops['add']} add, {ops['fn']} fn = {ops['total']}")
    if st.operations_by_quantity:
        click.echo(quantity_line(st))
    for q, e in st.elements.items():
        form = st.forms.get(q, "")
        if "zero_right_hand_sides" in e:  # the FD family: the solve's right-hand sides
            what = (f"{e['stored']} of {e['distinct']} right-hand-side elements stored, "
                    f"{e['zero_right_hand_sides']} zero; its value is the solve after the graph")
        else:
            what = (f"{e['stored']} of {e['distinct']} distinct elements stored, "
                    f"{e['structurally_zero']} structurally zero")
        click.echo(f"  {q}: {what}" + (f" ({form})" if form else ""))
    if st.parameters:
        click.echo("parameters (nominal): " + ", ".join(
            f"{k} = {format_constant(v)}" for k, v in st.parameters.items()))
    if st.identification is not None:
        print_identification(st.identification)
    click.echo("variables by type and level:")
    for typ, levels in sorted(st.variables_by_type_level.items()):
        items = ", ".join(f"L{lv}:{c}" for lv, c in sorted(levels.items(), key=lambda x: int(x[0])))
        click.echo(f"  type {typ}: {items}")
    click.echo("tables: " + ", ".join(f"{k} {v}" for k, v in st.tables.items()))
    if st.pass_log:
        click.echo("pass log:")
        for r in st.pass_log:
            click.echo(f"  {r['started']} {r['pass']:38} {r['seconds']:8.3f} s  "
                       f"ops {r['before']['total']} -> {r['after']['total']}  {r['note']}")


def print_identification(ident: dict[str, Any]) -> None:
    from robosym.formation.base_parameters import relation_text

    names = ident["standard_parameters"]
    click.echo(f"identification: {len(names)} standard parameters, the columns of Y in "
               "this order: " + " ".join(names))
    if ident["b"] is None:
        click.echo("base parameters: not computed; next: robosym base")
        return
    click.echo(f"base parameters: b = {ident['b']} (the columns of Yb), beta = pi_b + K pi_d:")
    for bp in ident["base_parameters"]:
        terms = [(t["parameter"], t["coefficient"]) for t in bp["terms"]]
        click.echo(f"  {bp['name']} = {relation_text(terms)}")


def print_run(r: RunResult, lang: str, out: Progress) -> None:
    if r.form is not None:
        f = r.form
        out.echo(f"{f.name}: {len(f.joints)} joints ({', '.join(f.joints)})")
        line = friction_line(f)
        if line:
            out.echo(line)
    elif r.resumed_from:
        out.echo(f"resumed the model already in the database (it was in phase "
                 f"'{r.resumed_from}')")
    if r.steps:
        reduce_table(r.steps, "graph_form" if r.form else "(resumed)", r.quantities, out)
        skipped_lines(r.steps, out)
    elif r.resumed_from:
        out.echo("the model was already reduced; nothing to do but print it")


def print_models(db: str, rows: list[ModelSummary]) -> None:
    """``robosym list``: one line a model (name, mechanism, joints, phase, operations, last
    step), or what to do next for a database without a model."""
    if not rows:
        click.echo(f"{db}: no model; next: robosym form MECHANISM")
        return
    w = max(len("model"), *(len(r.name) for r in rows))
    wm = max(len("mechanism"), *(len(r.mechanism) for r in rows))
    phase = {r.name: r.phase + (f" (second round over {', '.join(r.second_round)} to run)"
                                if r.second_round else "") for r in rows}
    wp = max(len("phase"), *(len(p) for p in phase.values()))
    click.echo(f"{'model':{w}}  {'mechanism':{wm}}  joints  {'phase':{wp}}  {'ops':>7}  "
               "last step")
    for r in rows:
        ops = "" if r.operations is None else str(r.operations)
        last = f"{r.last_step} at {r.last_finished} UTC" if r.last_step else ""
        click.echo(f"{r.name:{w}}  {r.mechanism:{wm}}  {r.joints:6d}  {phase[r.name]:{wp}}  "
                   f"{ops:>7}  {last}".rstrip())


def print_base(r: BaseResult) -> None:
    """``robosym base``: b of the standard parameters and β = π_b + K π_d, a line each."""
    click.echo(f"base parameters: b = {r.b} of {len(r.standard)} standard parameters "
               f"({r.states} random states, {r.seconds:.2f} s); beta = pi_b + K pi_d:")
    for line in r.lines():
        click.echo(f"  {line}")


def write_evaluations(output: str | None, as_json: bool, joints: list[str], count: int,
                      pieces: Iterable[dict[str, np.ndarray]]) -> str | None:
    """Write the evaluated states as they come: FILE.npz / FILE.npy (NumPy arrays), else
    JSON (``as_json``) or text tables to ``output`` (None or '-': standard output).  Returns
    the line that says what was written to a file (None for standard output)."""
    if output is not None and Path(output).suffix.lower() in ARRAY_SUFFIXES:
        keys = write_arrays(output, joints, count, pieces)
        return f"wrote {count} states ({', '.join(keys)}) to {output}"
    if as_json:
        sys.stdout.flush()
        with open_output(output or "-", binary=True) as bf:
            write_states_json(bf, joints, pieces)
    else:
        with open_output(output or "-") as fh:
            write_state_tables(fh, joints, pieces)
    return None if output in (None, "-") else f"wrote {count} states to {output}"
