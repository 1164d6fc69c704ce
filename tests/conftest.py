"""Shared fixtures: small databases in tmp_path, on SQLite and, when a server is given in
``ROBOSYM_TEST_PG`` (a SQLAlchemy URL of a maintenance database, as `.ci/postgres.sh`
prints), on PostgreSQL too."""

from __future__ import annotations

import itertools
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
PG_URL = os.environ.get("ROBOSYM_TEST_PG")

BACKENDS = ["sqlite", pytest.param("postgresql", marks=pytest.mark.skipif(
    not PG_URL, reason="no PostgreSQL server: set ROBOSYM_TEST_PG (see .ci/postgres.sh)"))]

_counter = itertools.count()


def _pg_admin():  # type: ignore[no-untyped-def]
    import sqlalchemy as sa

    assert PG_URL
    return sa.create_engine(PG_URL, isolation_level="AUTOCOMMIT")


def new_database_url(backend: str, tmp_path: Path) -> Iterator[str]:
    """A URL (or path) of a new, empty database; PostgreSQL databases are dropped after."""
    if backend == "sqlite":
        yield str(tmp_path / f"model{next(_counter)}.db")
        return
    import sqlalchemy as sa

    name = f"robosym_test_{uuid.uuid4().hex[:12]}"
    admin = _pg_admin()
    with admin.connect() as c:
        c.exec_driver_sql(f'CREATE DATABASE "{name}"')
    url = sa.engine.make_url(PG_URL).set(database=name).render_as_string(hide_password=False)
    try:
        yield url
    finally:
        with admin.connect() as c:
            c.exec_driver_sql(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
        admin.dispose()


@pytest.fixture
def db(tmp_path: Path) -> str:
    """Path of a fresh, initialised SQLite model.db."""
    from robosym.database import init_database

    path = str(tmp_path / "model.db")
    init_database(path)
    return path


@pytest.fixture(params=BACKENDS)
def backend_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """A new, *uninitialised* database on each backend (SQLite path / PostgreSQL URL)."""
    yield from new_database_url(request.param, tmp_path)


@pytest.fixture
def any_db(backend_url: str) -> str:
    """A fresh, initialised database on each backend."""
    from robosym.database import init_database

    init_database(backend_url)
    return backend_url
