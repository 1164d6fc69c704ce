"""The schema: models and migrations agree; connection settings; bad databases."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from robosym.database import head_revision, init_database, open_engine
from robosym.errors import DatabaseError
from robosym.schema import Base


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
    import robosym.database as database

    monkeypatch.setattr(database, "head_revision", lambda: "9999")
    with pytest.raises(DatabaseError, match="robosym upgrade"):
        database.open_engine(db, write=False)


def test_head_revision() -> None:
    assert head_revision() == "0006"


def test_migrations_agree_with_models_on_every_backend(any_db: str) -> None:
    engine = open_engine(any_db, write=False)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    engine.dispose()
    assert diff == []


def test_init_refuses_a_database_that_holds_a_model(any_db: str) -> None:
    with pytest.raises(DatabaseError, match="already"):
        init_database(any_db)
