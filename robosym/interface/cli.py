"""The command-line interface: a thin click layer over :class:`robosym.app.model.Model`.

Each command opens the model database, calls one Model method and formats its answer.  The
reduction commands are derived from the step registry (:data:`robosym.app.steps.STEPS`).  Every
:class:`~robosym.errors.RobosymError` becomes one line on stderr and exit status 2; Ctrl-C
ends with one true line and exit status 130.
"""

from __future__ import annotations

import functools
import json
import logging
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from robosym import printing
from robosym.app import steps
from robosym.app.model import Model
from robosym.core.options import FORM, RUN, RUN_MANY, FormOptions, option_fields
from robosym.errors import InputError, RobosymError, RobosymWarning
from robosym.interface import reports
from robosym.interface.terminal import (
    ARRAY_SUFFIXES,
    Progress,
    load_json_arg,
    load_state_args,
    parse_complete,
    parse_params,
    read_states,
    write_output,
)
from robosym.printing import LANGUAGES, split_selection

DB_HELP = "model database: a path (SQLite) or a SQLAlchemy URL [default: $ROBOSYM_DB or model.db]"
LANGS = list(LANGUAGES)
LANG_HELP = ("the printed language: text (the assignments), python (a NumPy module), c (one "
             "C99 function), sympy (a SymPy module), matlab (a MATLAB/Octave function), cpp "
             "(a C++/Eigen header)")

# The model the running command works on, so that Ctrl-C can say where it left it.
_ACTIVE: list[Model] = []


def open_model(db: str, model: str | None = None) -> Model:
    m = Model(db, model=model)
    _ACTIVE.append(m)
    return m


# -- shared options and the error handler ----------------------------------------------------


def db_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--db", envvar="ROBOSYM_DB", default="model.db", show_envvar=True,
                        help=DB_HELP)(f)


MODEL_HELP = ("the model to work on (default: the mechanism's name for form and run; "
              "otherwise the database's only model)")


def model_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--model", envvar="ROBOSYM_MODEL", default=None, show_envvar=True,
                        help=MODEL_HELP)(f)


def quiet_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--quiet", "-q", is_flag=True, help="print nothing but errors")(f)


def name_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--name", help="name of the printed function (default: the "
                        "model's name)")(f)


def batch_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--batch", is_flag=True, help="C only: also print NAME_batch(int N, "
                        "...) over N states (arrays with a leading axis of N; gcc -O3 "
                        "-march=native vectorises it, add -ffast-math for sin/cos)")(f)


def formation_options(command: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The formation choices ``command`` offers, one click option per field of
    :class:`~robosym.core.options.FormOptions` (its metadata: flag, help, choices); each makes
    another model when it differs.  The command receives them as keywords named as the
    fields (:meth:`FormOptions.of` takes them)."""

    def decorate(f: Callable[..., Any]) -> Callable[..., Any]:
        for fld in reversed(option_fields(command)):
            meta = fld.metadata
            if "choices" in meta:
                opt = click.option(meta["flag"], fld.name, type=click.Choice(meta["choices"]),
                                   default=fld.default, show_default=True, help=meta["help"])
            elif meta.get("multiple"):
                opt = click.option(meta["flag"], fld.name, multiple=True, help=meta["help"])
            elif fld.default is True:  # a switch that leaves something out: --no-X
                opt = click.option(meta["flag"], fld.name, flag_value=False, default=True,
                                   help=meta["help"])
            else:
                opt = click.option(meta["flag"], fld.name, is_flag=True, default=fld.default,
                                   help=meta["help"])
            f = opt(f)
        return f

    return decorate


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    click.echo(f"warning: {message}", err=True)


def reports_errors(f: Callable[..., Any]) -> Callable[..., Any]:
    """Turn a RobosymError into one line on stderr and exit status 2, Ctrl-C into one true
    line and exit status 130."""

    @functools.wraps(f)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            with warnings.catch_warnings():  # a RobosymWarning: one line on stderr
                warnings.simplefilter("always", RobosymWarning)
                warnings.showwarning = _show_warning
                return f(*args, **kwargs)
        except RobosymError as exc:
            click.echo(f"robosym: error: {exc}", err=True)
            sys.exit(2)
        except KeyboardInterrupt:
            msg = _ACTIVE[-1].describe_interruption() if _ACTIVE else "robosym: interrupted"
            click.echo(msg, err=True)
            sys.exit(130)
        finally:
            while _ACTIVE:
                _ACTIVE.pop().close()

    return wrapper


# -- the commands ----------------------------------------------------------------------------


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
    rev = open_model(db).init()
    click.echo(f"created {db} at schema revision {rev}")


@cli.command()
@db_option
@reports_errors
def upgrade(db: str) -> None:
    """Migrate an older model database to this robosym's schema revision."""
    before, after = open_model(db).upgrade()
    click.echo(f"{db}: schema revision {before} -> {after}")


@cli.command()
@click.argument("mechanism")
@db_option
@model_option
@click.option("--replace", is_flag=True, help="overwrite the model of that name")
@formation_options(FORM)
@quiet_option
@reports_errors
def form(mechanism: str, db: str, model: str | None, replace: bool, quiet: bool,
         **choices: Any) -> None:
    """graph_form: form the Newton–Euler model of MECHANISM (YAML, JSON, URDF or MJCF)."""
    with Progress(quiet) as out:
        out.set("graph_form")
        r = open_model(db, model).form(mechanism, replace=replace, **choices)
        if not quiet:
            reports.print_warnings(r, out)
            reports.print_form(r, out)


def _step_command(st: steps.Step) -> None:
    """One click command per registered step, its options from the registry."""

    def _cmd(db: str, model: str | None, quiet: bool, **opts: Any) -> None:
        values: dict[str, Any] = {o.key: split_selection(opts[o.key]) for o in st.options}
        with Progress(quiet) as out:
            out.set(st.method)
            r = open_model(db, model).step(st.command, **values)
            if not quiet:
                reports.print_step(r, out)

    _cmd.__doc__ = f"{st.method}: {st.help}"
    cmd: Callable[..., Any] = reports_errors(_cmd)
    for o in st.options:
        cmd = click.option(f"--{o.flag}", o.key, multiple=True, help=o.help)(cmd)
    cmd = quiet_option(cmd)
    cmd = model_option(cmd)
    cmd = db_option(cmd)
    cli.command(name=st.command, help=_cmd.__doc__)(cmd)


for _st in steps.STEPS:
    _step_command(_st)


@cli.command()
@db_option
@model_option
@click.option("--quantity", multiple=True, help="quantities to mark (default: all)")
@click.option("--element", multiple=True, help="single elements to mark, e.g. 'H[1,2]'")
@quiet_option
@reports_errors
def reduce(db: str, model: str | None, quantity: tuple[str, ...], element: tuple[str, ...],
           quiet: bool) -> None:
    """Run every reduction step from the current phase (redundant ... extract)."""
    m = open_model(db, model)
    with Progress(quiet) as out:
        quantities = m.quantities()
        results = m.reduce(split_selection(quantity), split_selection(element),
                           progress=None if quiet else lambda r: reports.print_step(r, out),
                           before_step=out.set)
        if not quiet:
            reports.reduce_table(results, "(before)", quantities, out)
            out.echo(reports.quantity_line(m.status()))


# -- eval ------------------------------------------------------------------------------------


@cli.command(name="eval")
@db_option
@model_option
@click.option("--q", "q", help="joint positions, JSON list (rad / m); a floating base: base "
              "position, quaternion x y z w, then the joints")
@click.option("--qd", help="joint velocities, JSON list (adds V = q̇ᵀCq̇ and Cm)")
@click.option("--qdd", help="joint accelerations, JSON list (with --qd: P)")
@click.option("--sigma", help="closure reactions, JSON list (closed chains)")
@click.option("--tau", help="joint torques/forces, JSON list (FD = q̈ of the forward "
              "dynamics; the model formed with --forward-dynamics)")
@click.option("--param", multiple=True, help="NAME=VALUE for a symbolic parameter, for this "
              "evaluation only")
@click.option("--states", type=click.Path(dir_okay=False),
              help="JSON file: a list of {q, qd, qdd, sigma, tau} objects (batch path)")
@click.option("--quantity", "quantity", multiple=True, help="only these outputs (H, C, G, B, "
              "P, V, Cm, 'T:LINK', 'J:LINK', F, Y, Yb, FD; repeatable or comma-separated; "
              "default: all)")
@click.option("-o", "--output", help="with --states: file to write, FILE.npz (one array per "
              "quantity), FILE.npy (one quantity) or, with --json, JSON; written as the "
              "states are evaluated")
@click.option("--complete", "complete", help="closed chains: complete q from the independent "
              "joints given as JSON {\"q\": [...], \"independent\": [1-based joint numbers]}")
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@reports_errors
def eval_(db: str, model: str | None, q: str | None, qd: str | None, qdd: str | None,
          sigma: str | None, tau: str | None, param: tuple[str, ...], states: str | None,
          quantity: tuple[str, ...], output: str | None, complete: str | None,
          as_json: bool) -> None:
    """num_values: evaluate H, C, hG (and B, V, P) at one state or many."""
    params = parse_params(param)
    chosen = split_selection(quantity)
    binary = output is not None and Path(output).suffix.lower() in ARRAY_SUFFIXES
    if output is not None and states is None:
        raise InputError("-o writes the outputs of --states FILE; give --states")
    if binary and as_json:
        raise InputError(f"-o {output} writes NumPy arrays; --json is for JSON output "
                         "(give one of them)")
    m = open_model(db, model)
    if complete is not None:
        if chosen:
            raise InputError("--complete gives q; --quantity is for evaluations")
        done = m.complete(*parse_complete(complete), params)
        click.echo(json.dumps(done) if as_json else
                   f"q = {done['q']}\nloop residual = {done['residual']}")
        return
    joints = m.info().joint_names
    if states is not None:
        if q is not None:
            raise InputError("give either --q or --states, not both")
        count, cols = read_states(states)
        pieces = ({k: p[k] for k in reports.output_keys(p) if k in p}
                  for p in m.evaluate_batches(cols["q"], cols["qd"], cols["qdd"],
                                              cols["sigma"], params, chosen, tau=cols["tau"]))
        del cols
        said = reports.write_evaluations(output, as_json, joints, count, pieces)
        if said:
            click.echo(said)
        return
    if q is None:
        raise InputError("give --q (or --states FILE)")
    one = m.evaluate(*load_state_args(q, qd, qdd, sigma), params, batch=False,
                     quantities=chosen, tau=None if tau is None else load_json_arg(tau, "--tau"))
    if as_json:
        click.echo(json.dumps(reports.jsonable(joints, one, None)))
    else:
        reports.print_tables(joints, one)


# -- print, status, destroy ------------------------------------------------------------------


@cli.command(name="print", short_help="model_print: the model as text, Python, C, C++/Eigen, "
             "MATLAB/Octave or SymPy code.")
@db_option
@model_option
@click.option("--lang", type=click.Choice(LANGS), default="text", show_default=True,
              help=LANG_HELP)
@click.option("--quantity", multiple=True, help="quantities or single elements to print "
              "(H, C, G, B, P, V = qd'C qd the velocity torques, Cm, F, 'T:LINK', 'J:LINK', "
              "Y, Yb, FD, 'H[1,2]'; repeatable or comma-separated) [default: H, C, G, P and a "
              "closed chain's B]")
@click.option("--element", multiple=True, help="one element to print, e.g. 'H[1,2]' "
              "(repeatable)")
@name_option
@batch_option
@click.option("-o", "--output", help="file to write ('-': standard output)")
@reports_errors
def print_(db: str, model: str | None, lang: str, quantity: tuple[str, ...],
           element: tuple[str, ...],
           name: str | None, batch: bool, output: str | None) -> None:
    """model_print: the model as text, Python (NumPy), C, C++/Eigen, MATLAB/Octave or
    SymPy."""
    code = open_model(db, model).print(lang, split_selection(quantity) + list(element),
                                       name=name, batch=batch)
    if output and output != "-":
        click.echo(f"wrote {write_output(output, code)}")
    else:
        click.echo(code, nl=False)


@cli.command()
@db_option
@model_option
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@reports_errors
def status(db: str, model: str | None, as_json: bool) -> None:
    """Phase, counts per table, levels, operation counts and the pass log."""
    st = open_model(db, model).status()
    if as_json:
        click.echo(json.dumps(st.as_dict(), indent=2))
        return
    reports.print_status(st)


@cli.command()
@db_option
@model_option
@click.option("--states", type=int, default=None,
              help="random states stacked (default 40)")
@click.option("--seed", type=int, default=0, show_default=True,
              help="seed of the random states")
@click.option("--json", "as_json", is_flag=True, help="the result as JSON")
@reports_errors
def base(db: str, model: str | None, states: int | None, seed: int, as_json: bool) -> None:
    """Base parameters: QR with column pivoting of Y stacked over random states; stores
    beta = pi_b + K pi_d (tables base_parameter, base_relation) and the base regressor Yb."""
    r = open_model(db, model).base(states=states, seed=seed)
    if as_json:
        click.echo(json.dumps(r.as_dict(), indent=2))
        return
    reports.print_base(r)


@cli.command()
@click.argument("database", required=False)
@db_option
@click.option("--port", type=int, default=8001, show_default=True,
              help="the TCP port to serve on")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="a loopback address (127.0.0.1, ::1, localhost)")
@reports_errors
def serve(database: str | None, db: str, port: int, host: str) -> None:
    """The model database (DATABASE, else --db) in a browser, read-only: Datasette with
    canned queries and a chart page (optional extra: robosym[serve])."""
    from robosym.interface.serve import serve as run_server

    run_server(database or db, host=host, port=port, announce=click.echo)


@cli.command()
@db_option
@model_option
@reports_errors
def destroy(db: str, model: str | None) -> None:
    """graph_destruct: remove the model from the database (and nothing else)."""
    name = open_model(db, model).destroy()
    click.echo(f"destroyed the model {name}")


@cli.command(name="list")
@db_option
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@reports_errors
def list_(db: str, as_json: bool) -> None:
    """The models of the database: name, mechanism, joints, phase, operations, last step."""
    rows = open_model(db).models()
    if as_json:
        click.echo(json.dumps([r.as_dict() for r in rows], indent=2))
        return
    reports.print_models(db, rows)


# -- the main job ----------------------------------------------------------------------------


@cli.command()
@click.argument("mechanism")
@db_option
@model_option
@click.option("--lang", type=click.Choice(LANGS), default="c", show_default=True,
              help=LANG_HELP + "; the suffix of the file")
@click.option("-o", "--output", help="file for the code; '-' is standard output (the report "
              "then goes to stderr) [default: MODEL.c, .py, .hpp, .m or .txt by --lang, in "
              "the current directory]")
@click.option("--replace", is_flag=True, help="overwrite a model of that name of another "
              "mechanism (or other options)")
@name_option
@batch_option
@click.option("--plot", type=click.Path(dir_okay=False), help="PNG of operations per pass")
@formation_options(RUN)
@quiet_option
@reports_errors
def run(mechanism: str, db: str, model: str | None, lang: str, output: str | None, replace: bool,
        name: str | None, batch: bool, plot: str | None, quiet: bool, **choices: Any) -> None:
    """The main job: form, reduce and print the model of MECHANISM.

    The code goes to MODEL.c (.py, .hpp, .m, .txt by --lang) in the current directory, or to
    -o FILE, whether stdout is a terminal or not; -o - writes it to stdout and the report to
    stderr.  A model of the same name and MECHANISM already in --db is resumed where it
    stopped; a model of that name of another mechanism is refused unless --replace."""
    if plot:  # fail before the long work if matplotlib is missing
        import importlib.util

        from robosym.interface.plot import MISSING

        if importlib.util.find_spec("matplotlib") is None:
            raise InputError(MISSING)
    m = open_model(db, model)
    # stdout carries the product only: with -o - the code, and the report goes to stderr
    with Progress(quiet, stdout_is_product=output == "-") as out:
        r = m.run(mechanism, lang=lang, replace=replace, name=name, batch=batch,
                  before_step=out.set, **choices)
        out.set("")
        if not quiet:
            if r.form is not None:
                reports.print_warnings(r.form, out)
            reports.print_run(r, lang, out)
            out.echo(reports.quantity_line(m.status()))
        if output == "-":
            out.clear()
            click.echo(r.code, nl=False)
        else:
            if output is None:  # MODEL.c in the current directory, on a terminal or not
                output = default_output(m.info().model, lang)
            where = write_output(output, r.code)
            if not quiet:
                out.echo(f"wrote the {lang} code to {where}")
        if plot:
            from robosym.interface.plot import plot_passes

            drawn = plot_passes([r.form or r.start_cost, *r.steps], plot,
                                title=m.info().name)
            if not quiet:
                out.echo(f"wrote the operations per pass to {drawn}")
        if not quiet and output != "-":
            sel = f" --model {m.selected}" if m.selected else ""
            out.echo(f"model database: {db} (inspect with 'robosym status --db {db}{sel}' or "
                     "sqlite3)")


def default_output(model: str, lang: str) -> str:
    """The file ``run`` writes without -o: the model's name (a path separator in it made
    ``_``) and the language's suffix, in the current directory."""
    return model.replace(os.sep, "_").replace("/", "_") + printing.suffix(lang)


@cli.command(name="run-many")
@click.argument("mechanisms", nargs=-1, required=True)
@db_option
@click.option("--workers", "-j", type=int, default=1, show_default=True,
              help="worker processes (each with its own engine)")
@click.option("--lang", type=click.Choice(LANGS), default="c", show_default=True,
              help=LANG_HELP + "; the suffix of each file")
@click.option("-o", "--output", "out_dir", type=click.Path(file_okay=False),
              help="folder for the printed code, one file per model (MODEL.c / .py / ...)")
@click.option("--json", "as_json", is_flag=True, help="print the summary as JSON")
@formation_options(RUN_MANY)
@quiet_option
@reports_errors
def run_many(mechanisms: tuple[str, ...], db: str, workers: int, lang: str,
             out_dir: str | None, as_json: bool, quiet: bool, **choices: Any) -> None:
    """Form, reduce and print many models into one database with N worker processes.

    MECHANISMS are files, globs or sweep files (a YAML naming one mechanism and its
    parameter variants; see robosym.interface.batch).  Each model is named after its mechanism (a
    sweep's variants: NAME or MECHANISM-K).  Run again, a batch finishes only what was
    left; a model that fails is reported and the others go on (exit status 1)."""
    from robosym.interface import batch

    options = FormOptions.of(**choices)
    tasks = batch.expand_inputs(mechanisms, options.accept_invalid_inertia)

    def event(kind: str, what: Any, pid: int) -> None:
        if not quiet and not as_json and kind == "done":
            click.echo(f"{what.name}: {what.status}" + (f" ({what.error})" if what.error
                                                        else ""), err=True)

    result = batch.run_batch(db, tasks, workers=workers, lang=lang, out_dir=out_dir,
                             on_event=event, options=options)
    click.echo(batch.to_json(result) if as_json else batch.format_table(result))
    if result.failed:
        click.echo(f"robosym: {len(result.failed)} of {len(result.models)} models failed "
                   "(see the table); run the same command again to retry them", err=True)
        sys.exit(1)


def main() -> None:
    # SQLAlchemy logs an exception raised while it closes a connection (a Ctrl-C there) with
    # a traceback; the handler above says what happened in one line instead.
    logging.getLogger("sqlalchemy.pool").addHandler(logging.NullHandler())
    logging.getLogger("sqlalchemy.pool").propagate = False
    cli(prog_name="robosym")


if __name__ == "__main__":
    main()
