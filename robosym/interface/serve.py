"""``robosym serve``: the model database in a browser, read-only, through Datasette.

Datasette (the optional extra ``serve``) opens ``model.db`` with ``?mode=ro`` (SQLite refuses
every write on that connection, and a model being reduced by another process is shown as it
stands).  What this module adds, all built from robosym's own schema (:mod:`robosym.db.schema`):

* metadata: a title naming the model, a description, and each table's description from the
  docstring of its class in :mod:`robosym.db.schema`;
* canned queries a reader of the paper wants (:func:`canned_queries`): the variables by type
  and level (the status report's own query, :func:`robosym.app.status.variables_by_type_level`),
  the model's elements, the expression of one element (``H[1,2]``: quantity, i, j, k, 1-based)
  down to its addends and factors, the definition of any variable by name, the pass log with
  operation counts, and the analytic expressions while they exist;
* one page, ``/-/robosym`` (a Datasette route registered by a plugin object, no network
  assets): inline SVG drawn here of the operation count after each pass and of the number of
  computed variables per level.

Only loopback addresses are served.  Datasette serves SQLite files only.
"""

from __future__ import annotations

import html
import importlib.util
import ipaddress
import re
import socket
import types
from pathlib import Path
from typing import Any

from sqlalchemy import (
    ColumnElement,
    Select,
    String,
    and_,
    case,
    cast,
    create_engine,
    func,
    inspect,
    literal_column,
    or_,
    select,
)
from sqlalchemy.dialects import sqlite
from sqlalchemy.orm import Session

from robosym.app.status import variables_by_type_level
from robosym.core import quantities as qty
from robosym.core.graph import VariableType
from robosym.db import schema as t
from robosym.db import store
from robosym.errors import InputError
from robosym.interface.charts import chart_page

MISSING = ("robosym serve needs the optional package datasette: "
           "pip install 'robosym[serve]' (or pip install datasette)")
CHART_PATH = "/-/robosym"

# -- SQL from the schema ---------------------------------------------------------------------


def to_sql(stmt: Select[Any]) -> str:
    """A Core statement as SQLite text with Datasette's ``:name`` parameters (written with
    :func:`param`) and constants inline."""
    return str(stmt.compile(dialect=sqlite.dialect(), compile_kwargs={"literal_binds": True}))


def _select(*columns: Any) -> Select[Any]:
    """``select(*columns)`` with its row type left open: ``Select[Any]`` on SQLAlchemy 2.0 and
    2.1 alike (2.1 types ``select(a, b)`` by its columns as ``Select[A, B]``, which its
    ``Select[Any]``, one column, does not accept; ``select`` of a list is open on both)."""
    return select(*list(columns))


def param(name: str) -> ColumnElement[Any]:
    """A canned query's parameter ``:name`` (Datasette shows a form field for it; an empty
    field is the empty string)."""
    return literal_column(f":{name}")


def _tables() -> tuple[Any, ...]:
    return (t.GraphVariable.__table__, t.GraphAddend.__table__, t.GraphFactor.__table__,
            t.ModelElement.__table__)


def _graph() -> ColumnElement[int]:
    """The model's graph (a database holds one model: the first graph, as store.model_info)."""
    cg = t.CalculatingGraph.__table__
    return select(func.min(cg.c.id)).scalar_subquery()


def _element_label(e: Any) -> ColumnElement[str]:
    """The 1-based name people write (:func:`robosym.core.quantities.element_name`): G[1], H[1,2],
    C[1][2][3], T:link[1,4]."""
    i, j, k = (_text(e.c.i + 1), _text(e.c.j + 1), _text(e.c.k + 1))
    one = [s for s, sp in qty.SPECS.items() if sp.ndim == 1 and not sp.per_frame]
    return case(
        (e.c.quantity == "C", "C[" + i + "][" + j + "][" + k + "]"),
        (e.c.quantity.in_(one), e.c.quantity + "[" + i + "]"),
        else_=e.c.quantity + "[" + i + "," + j + "]",
    )


def _text(x: Any) -> ColumnElement[str]:
    """A number as text (so that ``+`` is SQL's ``||``)."""
    return cast(x, String)


def _type_name(col: Any) -> ColumnElement[str]:
    return case(*((col == int(v), v.name.lower()) for v in VariableType), else_="?")


def _factor_list(addend_id: Any, gf: Any, gv: Any, what: Any, sep: str
                 ) -> ColumnElement[str]:
    """The factors of one graph addend as one text (their product; a repeated factor is
    listed twice)."""
    fv = gv.alias("fv")
    return (select(func.group_concat(what(fv), sep))
            .select_from(gf.join(fv, and_(fv.c.graph_id == gf.c.graph_id,
                                          fv.c.code == gf.c.variable_code)))
            .where(gf.c.addend_id == addend_id).scalar_subquery())


def _definition(where: ColumnElement[bool], with_element: bool) -> Select[Any]:
    """One row per addend of the chosen variables: coefficient, factors (names, levels,
    types), and the term as text."""
    gv, ga, gf, me = _tables()
    factors = _factor_list(ga.c.id, gf, gv, lambda v: v.c.name, " * ")
    coef = case((ga.c.value == 1, ""), (ga.c.value == -1, "-"),
                else_=_text(ga.c.value) + " * ")
    cols: list[Any] = []
    src: Any = gv
    if with_element:
        src = me.join(gv, and_(gv.c.graph_id == me.c.graph_id, gv.c.code == me.c.variable_code))
        cols += [_element_label(me).label("element"), me.c.form]
    src = src.outerjoin(ga, and_(ga.c.graph_id == gv.c.graph_id, ga.c.code == gv.c.code))
    cols += [
        gv.c.name.label("variable"), gv.c.code, _type_name(gv.c.type).label("type"),
        gv.c.level, gv.c.value, ga.c.id.label("addend"), ga.c.value.label("coefficient"),
        factors.label("factors"),
        _factor_list(ga.c.id, gf, gv, lambda v: v.c.level, ", ").label("factor_levels"),
        case((factors.is_(None), _text(ga.c.value)), else_=coef + factors).label("term"),
    ]
    return select(*cols).select_from(src).where(where).order_by(gv.c.code, ga.c.id)


def _element_where(me: Any) -> ColumnElement[bool]:
    """Element (:i, :j, :k) (1-based; an empty :j or :k matches any) of :quantity, in either
    order of a symmetric pair (H[2,1] is H[1,2]; C[i][k][j] is C[i][j][k])."""
    i, j, k = param("i"), param("j"), param("k")
    blank_j, blank_k = j == "", k == ""
    direct = and_(me.c.i == i - 1, or_(blank_j, me.c.j == j - 1), or_(blank_k, me.c.k == k - 1))
    swapped = []
    for kind, sp in qty.SPECS.items():
        if sp.symmetric == "ij":
            swapped.append(and_(me.c.quantity == kind, me.c.i == j - 1, me.c.j == i - 1))
        elif sp.symmetric == "jk":
            swapped.append(and_(me.c.quantity == kind, me.c.i == i - 1, me.c.j == k - 1,
                                me.c.k == j - 1))
    return and_(me.c.graph_id == _graph(), me.c.quantity == param("quantity"),
                or_(direct, *swapped))


def pass_log_query() -> Select[Any]:
    """The model's pass log with operation counts after each pass (and before it)."""
    pl = t.PassLog.__table__
    return (select(
        pl.c.id, pl.c.pass_name, pl.c.started_at, pl.c.seconds, pl.c.phase_from, pl.c.phase_to,
        pl.c.rows_before, pl.c.rows_after,
        (pl.c.mul_before + pl.c.add_before + pl.c.fn_before).label("ops_before"),
        pl.c.mul_after, pl.c.add_after, pl.c.fn_after,
        (pl.c.mul_after + pl.c.add_after + pl.c.fn_after).label("ops_after"), pl.c.note)
        .where(pl.c.graph_id == _graph()).order_by(pl.c.id))


def levels_query() -> Select[Any]:
    """Variables by type and level, with the type's name (the status report's query)."""
    sub = variables_by_type_level(_graph()).subquery()
    return _select(sub.c.type, _type_name(sub.c.type).label("type_name"), sub.c.level,
                   sub.c.variables).order_by(sub.c.type, sub.c.level)


def elements_query() -> Select[Any]:
    gv, ga, _gf, me = _tables()
    return (_select(_element_label(me).label("element"), me.c.quantity, me.c.form,
                    gv.c.name.label("variable"), gv.c.code, gv.c.level,
                    select(func.count()).where(ga.c.graph_id == gv.c.graph_id,
                                               ga.c.code == gv.c.code)
                    .scalar_subquery().label("addends"))
            .select_from(me.join(gv, and_(gv.c.graph_id == me.c.graph_id,
                                          gv.c.code == me.c.variable_code)))
            .where(me.c.graph_id == _graph(),
                   or_(param("quantity") == "", me.c.quantity == param("quantity")))
            .order_by(me.c.quantity, me.c.i, me.c.j, me.c.k))


def analytic_query() -> Select[Any]:
    """Each main analytic variable (the model's elements among them named) with its
    expression written out: coefficient * factor^degree * ... + ..."""
    ae, av, aa, fa = (t.AnalyticExpressions.__table__, t.AnalyticVariable.__table__,
                      t.AnalyticAddend.__table__, t.Factor.__table__)
    me = t.ModelElement.__table__
    ev = av.alias("ev")
    power = ev.c.name + case((fa.c.degree > 1, "^" + _text(fa.c.degree)), else_="")
    factors = (select(func.group_concat(power, "*"))
               .select_from(fa.join(ev, and_(ev.c.expressions_id == fa.c.expressions_id,
                                             ev.c.code == fa.c.variable_code)))
               .where(fa.c.addend_id == aa.c.id).scalar_subquery())
    term = case((factors.is_(None), _text(aa.c.value)),
                (aa.c.value == 1, factors), (aa.c.value == -1, "-" + factors),
                else_=_text(aa.c.value) + "*" + factors)
    expression = (select(func.group_concat(term, " + "))
                  .where(aa.c.expressions_id == av.c.expressions_id, aa.c.code == av.c.code)
                  .scalar_subquery())
    n_addends = (select(func.count()).where(aa.c.expressions_id == av.c.expressions_id,
                                            aa.c.code == av.c.code).scalar_subquery())
    expr_id = select(func.min(ae.c.id)).where(ae.c.graph_id == _graph()).scalar_subquery()
    return (_select(_element_label(me).label("element"), av.c.name.label("variable"),
                    av.c.graph_code, n_addends.label("addends"), expression.label("expression"))
            .select_from(av.outerjoin(me, and_(me.c.graph_id == _graph(),
                                               me.c.variable_code == av.c.graph_code)))
            .where(av.c.expressions_id == expr_id, av.c.kind == "main")
            .order_by(me.c.quantity, me.c.i, me.c.j, me.c.k, av.c.code))


def canned_queries() -> dict[str, dict[str, Any]]:
    """Datasette's canned queries: name -> {title, description, sql, hide_sql}."""
    gv = t.GraphVariable.__table__
    me = t.ModelElement.__table__
    queries: dict[str, dict[str, Any]] = {
        "variables_by_level": {
            "title": "Variables by type and level",
            "description": "How many graph variables of each type (0 constant, 1 parameter, "
                           "2 coordinate quantity, 3 computed) stand at each level (0 for "
                           "inputs, else 1 + the highest level of the factors).",
            "sql": to_sql(levels_query())},
        "elements": {
            "title": "The model's elements",
            "description": "Which graph variable is H[i,j], C[i][j][k], G[i], P[i], ... "
                           "(1-based; H stored for i <= j, C for j <= k) and how many addends "
                           "it has. Leave quantity empty for all.",
            "sql": to_sql(elements_query())},
        "element_expression": {
            "title": "The expression of one element",
            "description": "One row per addend of an element's graph variable: coefficient, "
                           "factors and their levels. Quantity H, C, G, B, P, Cm, T:LINK, "
                           "J:LINK; i, j, k 1-based (H[1,2]: quantity H, i 1, j 2, k empty). "
                           "Follow a factor down with variable_definition.",
            "sql": to_sql(_definition(_element_where(me), with_element=True))},
        "variable_definition": {
            "title": "The definition of a graph variable",
            "description": "One row per addend of the graph variable(s) of that name (as "
                           "printed in the code's comments and in the factors column).",
            "sql": to_sql(_definition(and_(gv.c.graph_id == _graph(),
                                           gv.c.name == param("name")), with_element=False))},
        "pass_log": {
            "title": "Pass log with operation counts",
            "description": "Each step run on the model: phases, seconds, rows and operations "
                           "(mul + add + sin/cos calls, the count of docs/DESIGN.md §5) before "
                           "and after.",
            "sql": to_sql(pass_log_query())},
        "analytic_expressions": {
            "title": "Analytic expressions",
            "description": "The fully developed expressions of the marked subgraph (they exist "
                           "from 'expand' until 'extract'; empty otherwise), written out.",
            "sql": to_sql(analytic_query())},
    }
    for q in queries.values():  # the rows first; "show" displays the SQL
        q["hide_sql"] = True
    return queries


def table_descriptions() -> dict[str, str]:
    """Each table's description: the first paragraph of its class docstring in schema.py."""
    out: dict[str, str] = {}
    for mapper in t.Base.registry.mappers:
        if mapper.inherits is not None or not mapper.class_.__doc__:
            continue
        first = mapper.class_.__doc__.strip().split("\n\n")[0]
        out[str(mapper.class_.__tablename__)] = re.sub(r"\s+", " ", first).replace("``", "")
    return dict(sorted(out.items()))


# -- the database ----------------------------------------------------------------------------


def sqlite_path(db: str) -> Path:
    """The file of a model database given as a path or a ``sqlite:///`` URL."""
    if "://" in db:
        if not db.startswith("sqlite:///"):
            raise InputError(f"robosym serve opens SQLite model databases only, not {db!r}")
        db = db[len("sqlite:///"):]
    return Path(db)


def read_only_engine(path: Path) -> Any:
    return create_engine(f"sqlite:///file:{path.resolve()}?mode=ro&uri=true")


def check_database(path: Path) -> dict[str, Any]:
    """What the page shows of the model (its name, joints, phase), or InputError if
    ``path`` is no robosym model database.  Opened read-only."""
    from sqlalchemy.exc import DBAPIError

    from robosym.core import phases as ph

    if not path.is_file():
        raise InputError(f"{path}: no such file (form a model first: robosym form MECHANISM "
                         f"--db {path})")
    engine = read_only_engine(path)
    try:
        with engine.connect() as conn:
            have = set(inspect(conn).get_table_names())
            missing = sorted(set(t.Base.metadata.tables) - have)
            if missing:
                raise InputError(f"{path} is not a robosym model database (it has no table "
                                 f"{missing[0]})")
            with Session(conn) as s:
                names = store.model_names(s)
                info = store.model_info(s) if len(names) <= 1 else None
    except DBAPIError as exc:
        raise InputError(f"{path} is not a robosym model database "
                         f"({str(exc.orig).splitlines()[0]})") from exc
    finally:
        engine.dispose()
    if info is None and len(names) > 1:  # many models (robosym list): the database itself
        return {"name": f"{len(names)} models ({', '.join(names[:5])}"
                        f"{', …' if len(names) > 5 else ''})", "joints": [], "phase": "several"}
    if info is None:
        return {"name": None, "joints": [], "phase": "no model"}
    return {"name": info.name, "joints": info.joint_names,
            "phase": ph.describe(info.graph_phase, info.expr_phase)}


def metadata(path: Path, model: dict[str, Any], db_name: str) -> dict[str, Any]:
    """Datasette's metadata: title, description (with a link to the charts), the tables'
    descriptions and the canned queries."""
    name = model["name"]
    what = (f"the symbolic dynamic model of {name} ({len(model['joints'])} joints: "
            f"{', '.join(model['joints'])}), phase '{model['phase']}'") if name else \
        "a robosym database that holds no model yet"
    desc = (f"{html.escape(path.name)}: {html.escape(what)}. The calculating graph of "
            "P = H(q)q̈ + q̇ᵀC(q)q̇ + hG(q) + B(q)σ, read-only. "
            f'<a href="{CHART_PATH}">Operations per pass and variables per level</a>.')
    return {
        "title": f"robosym: {name}" if name else "robosym",
        "description_html": desc,
        "databases": {db_name: {
            "description": f"The model database {path.name}",
            "tables": {tbl: {"description": d} for tbl, d in table_descriptions().items()},
            "queries": canned_queries(),
        }},
    }


def plugin(title: str, name: str) -> Any:
    """The Datasette plugin (a module object with hook implementations): the chart page at
    ``/-/robosym`` from database ``name``."""
    from datasette import hookimpl
    from datasette.utils.asgi import Response

    async def chart(datasette: Any) -> Any:
        db = datasette.get_database(name)
        passes = [dict(r) for r in (await db.execute(to_sql(pass_log_query()))).rows]
        levels = [dict(r) for r in (await db.execute(to_sql(levels_query()))).rows]
        return Response.html(chart_page(title, name, passes, levels))

    def register_routes() -> list[tuple[str, Any]]:
        return [(rf"^{re.escape(CHART_PATH)}$", chart)]

    # Datasette lists plugins by their module's __name__: the plugin is a module object.
    mod = types.ModuleType("robosym_serve")
    mod.register_routes = hookimpl(register_routes)  # type: ignore[attr-defined]
    return mod


# -- serving ---------------------------------------------------------------------------------


def check_host(host: str) -> str:
    try:
        addr = ipaddress.ip_address("127.0.0.1" if host == "localhost" else host)
    except ValueError as exc:
        raise InputError(f"--host {host!r} is not an IP address; robosym serve listens on "
                         "loopback addresses only (127.0.0.1, ::1)") from exc
    if not addr.is_loopback:
        raise InputError(f"--host {host} is not a loopback address; robosym serve listens on "
                         "loopback addresses only (127.0.0.1, ::1)")
    return host


def check_port(host: str, port: int) -> None:
    if not 0 < port < 65536:
        raise InputError(f"--port {port} is not a port number (1-65535)")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        try:
            sock.bind((host, port))
        except OSError as exc:
            raise InputError(f"cannot listen on {host}:{port}: {exc.strerror}") from exc


def make_app(db: str) -> tuple[Any, Path, str]:
    """The Datasette instance (not started) of model database ``db``, its file and its name
    in the URLs (the file's stem: /model/pass_log for model.db): read-only, with the
    metadata, canned queries and chart page.  InputError if datasette is missing or ``db`` is
    no robosym database."""
    if importlib.util.find_spec("datasette") is None:
        raise InputError(MISSING)
    path = sqlite_path(db).resolve()
    model = check_database(path)
    from datasette.app import Datasette
    from datasette.plugins import pm

    name = path.stem
    meta = metadata(path, model, name)
    if pm.has_plugin("robosym-serve"):
        pm.unregister(name="robosym-serve")
    pm.register(plugin(meta["title"], name), name="robosym-serve")
    # files= (not immutables=) opens the file with ?mode=ro: SQLite refuses every write, and
    # a model another process is reducing is shown as it stands.
    ds = Datasette(files=[str(path)], metadata=meta, settings={"sql_time_limit_ms": 5000})
    if name not in ds.databases:
        raise InputError(f"{path}: Datasette names it {sorted(ds.databases)}; rename the file")
    return ds, path, name


def serve(db: str, host: str = "127.0.0.1", port: int = 8001,
          announce: Any = print) -> None:
    """Serve model database ``db`` on ``host:port`` (a loopback address) until interrupted."""
    import asyncio

    check_host(host)
    ds, path, name = make_app(db)
    check_port(host, port)
    import uvicorn

    asyncio.run(ds.invoke_startup())
    shown = f"[{host}]" if ":" in host else host
    announce(f"serving {path} read-only at http://{shown}:{port}/{name} (charts: "
             f"http://{shown}:{port}{CHART_PATH}); Ctrl-C stops")
    uvicorn.run(ds.app(), host=host, port=port, log_level="warning", lifespan="on")
