"""THE way many rows are written (:func:`bulk_insert`), for :mod:`robosym.db.store` and the
writers of :mod:`robosym.db.edits` and :mod:`robosym.db.records`: tuples, multi-row INSERTs through
the driver, one COPY on PostgreSQL (psycopg); no ORM object and no SQLAlchemy per-row work."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import lru_cache
from itertools import chain
from typing import Any, cast

from sqlalchemy import Connection, Table
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session


def bulk_insert(session: Session, table: Any, columns: Sequence[str],
                rows: Sequence[Sequence[Any]]) -> None:
    """THE way many rows are written: ``rows``, tuples of the values of ``columns`` (every
    column with a Python-side default among them), into ``table``; the values as SQLAlchemy
    would send them (through the column types' bind processors), without its per-row work:
    one COPY on PostgreSQL (psycopg), else INSERTs of as many rows as the parameter limit lets."""
    tab: Table = table
    conn, cols = session.connection(), [tab.c[c] for c in columns]
    dialect, w = conn.dialect, len(cols)
    if missing := [c.name for c in tab.c if c.default is not None and c.name not in columns]:
        raise ValueError(f"bulk_insert into {tab.name} needs the columns {missing}")
    if not rows:
        return
    procs = [c.type.dialect_impl(dialect).bind_processor(dialect) for c in cols]
    q = dialect.identifier_preparer
    head = f"{q.format_table(tab)} ({', '.join(q.quote(c.name) for c in cols)})"
    if dialect.name == "postgresql" and dialect.driver == "psycopg":
        _copy(conn, f"COPY {head} FROM STDIN", rows if not any(procs) else (
            [v if p is None else p(v) for p, v in zip(procs, r, strict=True)] for r in rows))
        return
    per = max(1, dialect.insertmanyvalues_max_parameters // w)
    for i in range(0, len(rows), per):
        chunk = rows[i:i + per]
        if set(map(len, chunk)) != {w}:
            raise ValueError(f"bulk_insert into {tab.name}: a row has not {w} values")
        flat = list(chain.from_iterable(chunk))
        for k, p in enumerate(procs):
            if p is not None:
                flat[k::w] = list(map(p, flat[k::w]))
        conn.exec_driver_sql(_insert_sql(head, dialect.paramstyle, w, len(chunk)), tuple(flat))


@lru_cache(maxsize=64)
def _insert_sql(head: str, paramstyle: str, width: int, n: int) -> str:
    mark = {"qmark": "?", "format": "%s", "pyformat": "%s"}[paramstyle]  # positional styles
    return f"INSERT INTO {head} VALUES " + ", ".join(["(" + ", ".join([mark] * width) + ")"] * n)


def _copy(conn: Connection, sql: str, rows: Iterable[Sequence[Any]]) -> None:
    """COPY ``rows`` in; a driver error is raised as SQLAlchemy's, like any statement's."""
    error, raw = conn.dialect.loaded_dbapi.Error, conn.connection.driver_connection
    try:
        with cast(Any, raw).cursor() as cur, cur.copy(sql) as copy:
            for r in rows:
                copy.write_row(r)
    except error as exc:
        raise DBAPIError.instance(sql, None, exc, error) from exc
