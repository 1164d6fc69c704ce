"""The schema: models and migrations agree; connection settings; bad databases."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from robosym.db.database import head_revision, init_database, open_engine
from robosym.db.schema import Base
from robosym.errors import DatabaseError


def test_migrations_agree_with_models(db: str) -> None:
    engine = open_engine(db, write=False)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    engine.dispose()
    assert diff == []


def test_every_class_of_the_paper_has_a_table(db: str) -> None:
    con = sqlite3.connect(db)
    names = {r[0] for r in con.execute("select name from sqlite_master where type='table'")}
    con.close()
    for table in ("calculating_graph", "graph_variable", "graph_addend", "graph_factor",
                  "analytic_expressions", "analytic_variable", "analytic_addend", "factor",
                  "mechanism", "pass_log", "model_element"):
        assert table in names


def test_connection_settings(db: str) -> None:
    engine = open_engine(db, write=True)
    with engine.connect() as conn:
        assert conn.exec_driver_sql("PRAGMA foreign_keys").scalar() == 1
        assert conn.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
        assert conn.exec_driver_sql("PRAGMA busy_timeout").scalar() >= 1000
    engine.dispose()


def test_check_constraints_refuse_bad_rows(db: str) -> None:
    con = sqlite3.connect(db)
    con.execute("PRAGMA foreign_keys=ON")
    con.execute("insert into mechanism values (1,'m','yaml','','[]','[]',0,0,'{}','2026-01-01')")
    con.execute("insert into calculating_graph values (1,1,1,'2026-01-01','m')")
    with pytest.raises(sqlite3.IntegrityError):
        con.execute("insert into graph_variable values (1,1,'x',4,0,null,null,null,0)")
    with pytest.raises(sqlite3.IntegrityError):
        con.execute("insert into graph_variable values (1,2,'x',3,0,null,null,null,0)")
    with pytest.raises(sqlite3.IntegrityError):  # addend of a variable that does not exist
        con.execute("insert into graph_addend values (1,1,99,1.0)")
    con.close()


def test_init_refuses_existing_file(db: str) -> None:
    with pytest.raises(DatabaseError, match="already exists"):
        init_database(db)


def test_not_a_database(tmp_path: Path) -> None:
    p = tmp_path / "x.db"
    p.write_text("hello, this is not sqlite at all")
    with pytest.raises(DatabaseError, match="not an SQLite database"):
        open_engine(str(p), write=False)


def test_sqlite_but_not_robosym(tmp_path: Path) -> None:
    p = tmp_path / "other.db"
    con = sqlite3.connect(p)
    con.execute("create table t (x)")
    con.commit()
    con.close()
    with pytest.raises(DatabaseError, match="not a robosym database"):
        open_engine(str(p), write=False)


def test_newer_revision_refused(db: str) -> None:
    con = sqlite3.connect(db)
    con.execute("update alembic_version set version_num='9999'")
    con.commit()
    con.close()
    with pytest.raises(DatabaseError, match="newer"):
        open_engine(db, write=False)


def test_older_revision_names_upgrade(db: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import robosym.db.database as database

    monkeypatch.setattr(database, "head_revision", lambda: "9999")
    with pytest.raises(DatabaseError, match="robosym upgrade"):
        database.open_engine(db, write=False)


def test_head_revision() -> None:
    assert head_revision() == "0007"


def test_migrations_agree_with_models_on_every_backend(any_db: str) -> None:
    engine = open_engine(any_db, write=False)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    engine.dispose()
    assert diff == []


def test_init_refuses_a_database_that_holds_a_model(any_db: str) -> None:
    with pytest.raises(DatabaseError, match="already"):
        init_database(any_db)


def test_bulk_insert_writes_exactly_the_rows_given(any_db: str) -> None:
    """bulk_insert (multi-row INSERTs; COPY on PostgreSQL) stores every row as given, past
    one statement's parameter limit, text with quotes, tabs, backslashes and non-ASCII
    intact, floats to the bit and an int in a Float column as that float (as SQLAlchemy's
    own INSERT would); a missing defaulted column is refused, and a driver error is
    SQLAlchemy's, so the transaction maps it to a DatabaseError and rolls back whole."""
    from sqlalchemy import insert, select

    from robosym.db import schema as t
    from robosym.db.bulk import bulk_insert
    from robosym.db.database import transaction
    from robosym.db.store import insert_id, now

    gv = t.GraphVariable.__table__
    cols = ("graph_id", "code", "name", "type", "level", "value", "input_kind",
            "input_index", "marked")
    n = 10_000  # over 32700 // 9 rows: three statements on SQLite
    engine = open_engine(any_db, write=True)
    try:
        with transaction(engine) as s:
            mid = insert_id(s, insert(t.Mechanism).values(
                name="m", source_format="yaml", source_document="", joint_names="[]",
                joint_kinds="[]", n_joints=0, options="{}", created_at=now()))
            gid = insert_id(s, insert(t.CalculatingGraph).values(
                name="m", mechanism_id=mid, phase=0, updated_at=now()))
            rows = [(gid, c, f"x{c} 'q'\t\\n é", 0 if c % 3 else 3, 0 if c % 3 else 2,
                     None if c % 7 == 0 else (c if c % 2 else 0.1 * c + 1e-300),
                     "q" if c % 5 == 0 else None, c % 5 if c % 5 == 0 else None, c % 2)
                    for c in range(n)]
            bulk_insert(s, gv, cols, rows)
            with pytest.raises(ValueError, match="marked"):
                bulk_insert(s, gv, cols[:-1], [r[:-1] for r in rows[:1]])
        with transaction(engine) as s:
            back = [tuple(r) for r in s.execute(
                select(*(gv.c[c] for c in cols)).order_by(gv.c.code))]
        assert back == [(*r[:5], None if r[5] is None else float(r[5]), *r[6:])
                        for r in rows]
        assert all(type(r[5]) is float for r in back if r[5] is not None)
        with pytest.raises(DatabaseError, match=r"(?i)foreign key"), transaction(engine) as s:
            bulk_insert(s, gv, cols, [(gid, n, "y", 0, 0, None, None, None, 0),
                                      (gid + 1, 0, "z", 0, 0, None, None, None, 0)])
        with transaction(engine) as s:  # nothing of the failed transaction was kept
            assert s.execute(select(gv.c.code).where(gv.c.code == n)).first() is None
    finally:
        engine.dispose()
