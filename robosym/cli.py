"""The command-line interface: a thin click layer over :mod:`robosym.api`.

Each command opens the database through one library function and formats its answer.  Every
:class:`~robosym.errors.RobosymError` becomes one line on stderr and exit status 2.
"""

from __future__ import annotations

import contextlib
import functools
import json
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import click
import numpy as np

from robosym import api
from robosym.errors import InputError, RobosymError

DB_HELP = "model database: a path (SQLite) or a SQLAlchemy URL [default: $ROBOSYM_DB or model.db]"


@contextlib.contextmanager
def progress(label: str, quiet: bool) -> Iterator[None]:
    """After about two seconds, show on a terminal that ``label`` is still running (elapsed
    seconds on stderr, rewritten in place); nothing when stderr is not a terminal or quiet."""
    if quiet or not sys.stderr.isatty():
        yield
        return
    done = threading.Event()
    t0 = time.monotonic()

    def tick() -> None:
        shown = False
        while not done.wait(0.5):
            if time.monotonic() - t0 >= 2.0:
                sys.stderr.write(f"\r{label} … {time.monotonic() - t0:5.1f} s")
                sys.stderr.flush()
                shown = True
        if shown:
            sys.stderr.write("\r" + " " * (len(label) + 12) + "\r")

    th = threading.Thread(target=tick, daemon=True)
    th.start()
    try:
        yield
    finally:
        done.set()
        th.join()


def db_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--db", envvar="ROBOSYM_DB", default="model.db", show_envvar=True,
                        help=DB_HELP)(f)


def quiet_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--quiet", "-q", is_flag=True, help="print nothing but errors")(f)


def reports_errors(f: Callable[..., Any]) -> Callable[..., Any]:
    """Turn a RobosymError into one line on stderr and exit status 2."""

    @functools.wraps(f)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return f(*args, **kwargs)
        except RobosymError as exc:
            click.echo(f"robosym: error: {exc}", err=True)
            sys.exit(2)
        except KeyboardInterrupt:
            click.echo("robosym: interrupted; nothing of the interrupted step was written — "
                       "run the same command again to resume", err=True)
            sys.exit(130)

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="robosym")
def cli() -> None:
    """robosym: symbolic dynamic models of robotic mechanisms in a database.

    P = H(q)q̈ + q̇ᵀC(q)q̇ + hG(q) + B(q)σ is formed by Newton–Euler into the calculating
    graph (model.db), reduced step by step, evaluated and printed."""


@cli.command()
@db_option
@reports_errors
def init(db: str) -> None:
    """Create an empty model database at the current schema revision."""
    rev = api.init(db)
    click.echo(f"created {db} at schema revision {rev}")


@cli.command()
@db_option
@reports_errors
def upgrade(db: str) -> None:
    """Migrate an older model database to this robosym's schema revision."""
    before, after = api.upgrade(db)
    click.echo(f"{db}: schema revision {before} -> {after}")


def _print_form(r: api.FormResult) -> None:
    for w in r.warnings:
        click.echo(f"warning: {w}", err=True)
    click.echo(f"formed the model of {r.name}: {len(r.joints)} joints "
               f"({', '.join(r.joints)})")
    click.echo(f"  {r.variables} graph variables, {r.addends} addends, {r.factors} factors "
               f"in {r.seconds:.2f} s")
    c = r.cost
    click.echo(f"  operations: {c.mul} mul, {c.add} add, {c.fn} fn = {c.total}")


@cli.command()
@click.argument("mechanism", type=click.Path(dir_okay=False))
@db_option
@click.option("--replace", is_flag=True, help="overwrite the model the database holds")
@click.option("--numeric", is_flag=True, help="substitute nominal values for named parameters")
@click.option("--symbolic-inertia", is_flag=True,
              help="make every link's m, MX.., XX.. symbolic (model linear in them)")
@quiet_option
@reports_errors
def form(mechanism: str, db: str, replace: bool, numeric: bool, symbolic_inertia: bool,
         quiet: bool) -> None:
    """graph_form: form the Newton–Euler model of MECHANISM (YAML, JSON or URDF)."""
    with progress("graph_form", quiet):
        r = api.form(db, mechanism, replace=replace, numeric=numeric,
                     symbolic_inertia=symbolic_inertia)
    if not quiet:
        _print_form(r)


def _print_pass(r: api.PassResult) -> None:
    b, a = r.before, r.after
    click.echo(f"{r.method}: {r.phase_from} -> {r.phase_to} in {r.seconds:.2f} s")
    click.echo(f"  operations {b.total} -> {a.total} (mul {b.mul}->{a.mul}, add {b.add}->{a.add},"
               f" fn {b.fn}->{a.fn})" + (f"; {r.note}" if r.note else ""))


def _pass_command(name: str, method: str, doc: str) -> None:
    @cli.command(name=name, help=f"{method}: {doc}")
    @db_option
    @quiet_option
    @reports_errors
    def _cmd(db: str, quiet: bool) -> None:
        with progress(method, quiet):
            r = api.run_pass(db, name)
        if not quiet:
            _print_pass(r)


_pass_command("redundant", "redundant_operations",
              "remove ×0, ×1 and +0, fold constants, collapse aliases, drop unneeded variables.")
_pass_command("expand", "exp_form",
              "fully developed analytic expressions of the marked quantities.")
_pass_command("trig", "trigonometric_ident",
              "C²=1−S² and sum-angle variables in the analytic expressions.")
_pass_command("dedupe", "neglect_ident + reconnect_ident",
              "keep identical expressions once and reconnect the graph.")
_pass_command("divide", "divide_prod + connect_prod",
              "divide expressions into products and connect them in the graph.")
_pass_command("extract", "extraction_of_monomes + exp_destruct",
              "extract common monomials into a new calculating graph.")


def _split(values: tuple[str, ...]) -> list[str]:
    return [p.strip() for v in values for p in v.split(",") if p.strip()]


@cli.command()
@db_option
@click.option("--quantity", multiple=True, help="H, C, G, B, P (comma-separated or repeated)")
@click.option("--element", multiple=True, help="one element, e.g. 'H[1,2]' or 'C[1][2][3]'")
@quiet_option
@reports_errors
def choose(db: str, quantity: tuple[str, ...], element: tuple[str, ...], quiet: bool) -> None:
    """graph_choice: mark the whole model or chosen quantities / elements for reduction."""
    with progress("graph_choice", quiet):
        r = api.run_pass(db, "choose",
                         {"quantities": _split(quantity), "elements": list(element)})
    if not quiet:
        _print_pass(r)


def _print_reduce_table(results: list[api.PassResult]) -> None:
    if not results:
        return
    click.echo(f"{'pass':40} {'mul':>7} {'add':>7} {'fn':>4} {'total':>7}")
    b = results[0].before
    click.echo(f"{'(before)':40} {b.mul:7d} {b.add:7d} {b.fn:4d} {b.total:7d}")
    for r in results:
        a = r.after
        click.echo(f"{r.method:40} {a.mul:7d} {a.add:7d} {a.fn:4d} {a.total:7d}")


@cli.command()
@db_option
@click.option("--quantity", multiple=True, help="quantities to mark (default: all)")
@click.option("--element", multiple=True, help="single elements to mark")
@quiet_option
@reports_errors
def reduce(db: str, quantity: tuple[str, ...], element: tuple[str, ...], quiet: bool) -> None:
    """Run every reduction step from the current phase (redundant ... extract)."""
    with progress("reduce", quiet):
        results = api.reduce(db, {"quantities": _split(quantity), "elements": list(element)},
                             progress=None if quiet else _print_pass)
    if not quiet:
        _print_reduce_table(results)


def _fmt_matrix(a: np.ndarray) -> str:
    return "\n".join("  " + " ".join(f"{x:13.6g}" for x in row) for row in np.atleast_2d(a))


def _jsonable(info: Any, out: dict[str, np.ndarray], idx: int) -> dict[str, Any]:
    d: dict[str, Any] = {"joints": info.joint_names}
    for key in ("H", "C", "G", "B", "P"):
        if key in out:
            d[key] = out[key][idx].tolist()
    return d


@cli.command(name="eval")
@db_option
@click.option("--q", "q", help="joint positions, JSON list (rad / m)")
@click.option("--qd", help="joint velocities, JSON list")
@click.option("--qdd", help="joint accelerations, JSON list")
@click.option("--sigma", help="closure reactions, JSON list")
@click.option("--param", multiple=True, help="NAME=VALUE for a symbolic parameter")
@click.option("--states", type=click.Path(exists=True, dir_okay=False),
              help="JSON file: a list of {q, qd, qdd, sigma} objects (batch path)")
@click.option("--complete", "complete", help="closed chains: complete q from the independent "
              "joints given as JSON {\"q\": [...], \"independent\": [1-based joint numbers]}")
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@reports_errors
def eval_(db: str, q: str | None, qd: str | None, qdd: str | None, sigma: str | None,
          param: tuple[str, ...], states: str | None, complete: str | None,
          as_json: bool) -> None:
    """num_values: evaluate H, C, hG (and B, P) at one state or many."""
    from robosym.evaluate import make_state

    params = api.parse_params(param)
    info = api.model(db)
    if complete is not None:
        res = api.complete(db, api.load_json_arg(complete, "--complete"), params)
        click.echo(json.dumps(res) if as_json else
                   f"q = {res['q']}\nloop residual = {res['residual']}")
        return
    if states is not None:
        if q is not None:
            raise InputError("give either --q or --states, not both")
        try:
            with open(states) as fh:
                data = json.load(fh)
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"cannot read {states}: {exc}") from exc
        if not isinstance(data, list) or not data or not all(isinstance(x, dict) for x in data):
            raise InputError(f"{states} must hold a non-empty list of {{q, qd, qdd}} objects")

        def col(key: str) -> Any:
            have = [key in x for x in data]
            if not any(have):
                return None
            if not all(have):
                raise InputError(f"{states}: '{key}' is given for some states but not all")
            return [x[key] for x in data]

        st = make_state(info.n, info.n_constraints, col("q"), col("qd"), col("qdd"),
                        col("sigma"))
        _, out = api.evaluate(db, st, params, batch=True)
        if as_json:
            click.echo(json.dumps({"samples": [_jsonable(info, out, i) for i in range(st.count)]}))
        else:
            for i in range(st.count):
                click.echo(f"# state {i + 1}")
                _print_tables(info, out, i)
        return
    if q is None:
        raise InputError("give --q (or --states FILE)")
    st = make_state(
        info.n, info.n_constraints, api.load_json_arg(q, "--q"),
        None if qd is None else api.load_json_arg(qd, "--qd"),
        None if qdd is None else api.load_json_arg(qdd, "--qdd"),
        None if sigma is None else api.load_json_arg(sigma, "--sigma"),
    )
    if (st.qd is None) != (st.qdd is None):
        raise InputError("P needs both --qd and --qdd")
    if st.sigma is None and info.n_constraints and st.qd is not None:
        st.sigma = np.zeros((1, info.n_constraints))
    _, out = api.evaluate(db, st, params, batch=False)
    if as_json:
        click.echo(json.dumps(_jsonable(info, out, 0)))
    else:
        _print_tables(info, out, 0)


def _print_tables(info: Any, out: dict[str, np.ndarray], i: int) -> None:
    click.echo("joints: " + " ".join(f"{k + 1}:{n}" for k, n in enumerate(info.joint_names)))
    click.echo("H (inertia matrix):\n" + _fmt_matrix(out["H"][i]))
    click.echo("G (gravity vector hG):\n" + _fmt_matrix(out["G"][i]))
    C = out["C"][i]
    for k in range(C.shape[0]):
        click.echo(f"C[{k + 1}] (Coriolis/centrifugal, joint {k + 1}):\n" + _fmt_matrix(C[k]))
    if "B" in out:
        click.echo("B (chain closure):\n" + _fmt_matrix(out["B"][i]))
    if "P" in out:
        click.echo("P (joint torques/forces):\n" + _fmt_matrix(out["P"][i]))


@cli.command(name="print")
@db_option
@click.option("--lang", type=click.Choice(["text", "python", "c"]), default="text")
@click.option("--quantity", multiple=True,
              help="quantities or elements to print, e.g. 'G,H[1,2]' (default: all)")
@click.option("--element", multiple=True, help="one element, e.g. 'H[1,2]' or 'C[1][2][3]'")
@click.option("--name", help="name of the printed function (default: the model's name)")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="file to write")
@reports_errors
def print_(db: str, lang: str, quantity: tuple[str, ...], element: tuple[str, ...],
           name: str | None, output: str | None) -> None:
    """model_print: the model as expressions, Python or C."""
    from robosym.printing import split_selection

    code = api.print_model(db, lang, split_selection(quantity) + list(element), name)
    if output:
        api.write_file(output, code)
        click.echo(f"wrote {output}")
    else:
        click.echo(code, nl=False)


@cli.command()
@db_option
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@reports_errors
def status(db: str, as_json: bool) -> None:
    """Phase, counts per table, levels, operation counts and the pass log."""
    st = api.status(db)
    if as_json:
        click.echo(json.dumps(st, indent=2))
        return
    _print_status(st)


def _print_status(st: dict[str, Any]) -> None:
    ph = st["phase"]
    if "model" not in st:
        click.echo(f"{st['database']}: no model; next: {st['next']}")
        return
    click.echo(f"model {st['model']}: {len(st['joints'])} joints "
               f"({', '.join(st['joints'])}), {st['n_constraints']} closure constraints")
    click.echo(f"phase: {ph['graph']} / {ph['expressions']}; next: {st['next']}")
    ops = st["operations"]
    click.echo(f"operations: {ops['mul']} mul, {ops['add']} add, {ops['fn']} fn = {ops['total']}")
    for q, e in st["elements"].items():
        form = st["forms"].get(q, "")
        click.echo(f"  {q}: {e['stored']} of {e['distinct']} distinct elements stored, "
                   f"{e['structurally_zero']} structurally zero" + (f" ({form})" if form else ""))
    click.echo("variables by type and level:")
    for typ, levels in sorted(st["variables_by_type_level"].items()):
        items = ", ".join(f"L{lv}:{c}" for lv, c in sorted(levels.items(), key=lambda x: int(x[0])))
        click.echo(f"  type {typ}: {items}")
    click.echo("tables: " + ", ".join(f"{k} {v}" for k, v in st["tables"].items()))
    if st["pass_log"]:
        click.echo("pass log:")
        for r in st["pass_log"]:
            click.echo(f"  {r['started']} {r['pass']:38} {r['seconds']:8.3f} s  "
                       f"ops {r['before']['total']} -> {r['after']['total']}  {r['note']}")


@cli.command()
@db_option
@reports_errors
def destroy(db: str) -> None:
    """graph_destruct: remove the model from the database."""
    name = api.destroy(db)
    click.echo(f"destroyed the model of {name}")


@cli.command()
@click.argument("mechanism", type=click.Path(dir_okay=False))
@db_option
@click.option("--lang", type=click.Choice(["text", "python", "c"]), default="c")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="file for the code")
@click.option("--plot", type=click.Path(dir_okay=False), help="PNG of operations per pass")
@reports_errors
def run(mechanism: str, db: str, lang: str, output: str | None, plot: str | None) -> None:
    """The main job: form, reduce and print the model of MECHANISM."""
    report = api.run(db, mechanism, lang=lang, output=output, plot=plot)
    for line in report:
        click.echo(line)


def main() -> None:
    cli(prog_name="robosym")


if __name__ == "__main__":
    main()
