"""Shared fixtures: small databases in tmp_path, on SQLite and, when a server is given in
``ROBOSYM_TEST_PG`` (a SQLAlchemy URL of a maintenance database, as `.ci/postgres.sh`
prints), on PostgreSQL too.

``@pytest.mark.full_run("why")`` marks a test that runs only with ``ROBOSYM_SLOW=1`` (the
whole corpus, the long batch cases); the default run (CI) skips it and says why.  The
``slow`` marker is only a label (``-m "not slow"`` for a quick local run): CI runs those."""

from __future__ import annotations

import itertools
import os
import shutil
import sysconfig
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
# example-robot-data's robots (the pip package installs them under site-packages/cmeel.prefix)
ROBOTS = (Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data"
          / "robots")
PG_URL = os.environ.get("ROBOSYM_TEST_PG")
SLOW = bool(os.environ.get("ROBOSYM_SLOW"))

BACKENDS = ["sqlite", pytest.param("postgresql", marks=pytest.mark.skipif(
    not PG_URL, reason="no PostgreSQL server: set ROBOSYM_TEST_PG (see .ci/postgres.sh)"))]

_counter = itertools.count()


def _pg_admin():  # type: ignore[no-untyped-def]
    import sqlalchemy as sa

    assert PG_URL
    return sa.create_engine(PG_URL, isolation_level="AUTOCOMMIT")


def copy_db(src: str | Path, dst: str | Path) -> str:
    """A consistent copy of SQLite file ``src`` (WAL checkpointed first); no -wal / -shm left
    beside ``dst``.  Tests copy a formed or reduced model instead of forming it again."""
    import sqlite3

    con = sqlite3.connect(str(src))
    con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    con.close()
    for suffix in ("", "-wal", "-shm"):
        Path(f"{dst}{suffix}").unlink(missing_ok=True)
    shutil.copyfile(src, dst)
    return str(dst)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Without ROBOSYM_SLOW=1, the tests marked ``full_run`` are skipped, with their reason."""
    if SLOW:
        return
    for item in items:
        mark = item.get_closest_marker("full_run")
        if mark is not None:
            why = mark.args[0] if mark.args else "a long case"
            item.add_marker(pytest.mark.skip(reason=f"{why}: set ROBOSYM_SLOW=1"))


def new_database_url(backend: str, tmp_path: Path, template: str | None = None
                     ) -> Iterator[str]:
    """A URL (or path) of a new database; PostgreSQL databases are dropped after.  Empty, or
    a copy of ``template`` (a SQLite file / a PostgreSQL database name)."""
    if backend == "sqlite":
        path = tmp_path / f"model{next(_counter)}.db"
        if template is not None:
            shutil.copyfile(template, path)
        yield str(path)
        return
    import sqlalchemy as sa

    name = f"robosym_test_{uuid.uuid4().hex[:12]}"
    admin = _pg_admin()
    with admin.connect() as c:
        c.exec_driver_sql(f'CREATE DATABASE "{name}"'
                          + (f' TEMPLATE "{template}"' if template else ""))
    url = sa.engine.make_url(PG_URL).set(database=name).render_as_string(hide_password=False)
    try:
        yield url
    finally:
        with admin.connect() as c:
            c.exec_driver_sql(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
        admin.dispose()


@pytest.fixture
def db(tmp_path: Path, initialised_sqlite: str) -> str:
    """Path of a fresh, initialised SQLite model.db."""
    path = tmp_path / "model.db"
    shutil.copyfile(initialised_sqlite, path)
    return str(path)


@pytest.fixture(params=BACKENDS)
def backend(request: pytest.FixtureRequest) -> str:
    """Each backend in turn: "sqlite", "postgresql" (skipped without ROBOSYM_TEST_PG)."""
    return str(request.param)


@pytest.fixture
def backend_url(backend: str, tmp_path: Path) -> Iterator[str]:
    """A new, *uninitialised* database on each backend (SQLite path / PostgreSQL URL)."""
    yield from new_database_url(backend, tmp_path)


@pytest.fixture
def any_db(backend: str, tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[str]:
    """A fresh, initialised database on each backend: a copy of the one that
    ``init_database`` made for this session (a file copy / ``CREATE DATABASE … TEMPLATE``),
    which is what a new ``init_database`` would make, without running the migrations again."""
    template = request.getfixturevalue(f"initialised_{backend}")
    yield from new_database_url(backend, tmp_path, template)


@pytest.fixture(scope="session")
def initialised_sqlite(tmp_path_factory: pytest.TempPathFactory) -> str:
    """One SQLite file made by ``init_database`` (its WAL checkpointed into it, no -wal)."""
    from robosym.db.database import init_database

    path = str(tmp_path_factory.mktemp("initialised") / "model.db")
    init_database(path)
    return path


@pytest.fixture(scope="session")
def initialised_postgresql() -> Iterator[str]:
    """The name of one PostgreSQL database made by ``init_database``: the template of the
    tests' initialised databases (no connection to it stays open)."""
    from robosym.db.database import init_database

    gen = new_database_url("postgresql", Path())
    url = next(gen)
    init_database(url)
    import sqlalchemy as sa

    yield str(sa.engine.make_url(url).database)
    gen.close()
