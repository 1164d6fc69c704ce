"""Opening model.db: engines, connection settings, transactions and schema revisions.

Every SQLite connection gets ``PRAGMA foreign_keys=ON`` (in the connect hook: the pragma is
ignored inside a transaction) and a busy timeout; the driver's own BEGINs are switched off
(``isolation_level=None``) and a write transaction begins with ``BEGIN IMMEDIATE``, so that a
second writer waits for the busy timeout instead of failing half-way, and a failed command
rolls back whole.  WAL is a property of the file and is set once, by :func:`init_database`.

``--db`` takes a path (SQLite) or a SQLAlchemy URL.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Engine, create_engine, event, inspect, text
from sqlalchemy.engine import Connection
from sqlalchemy.exc import DatabaseError as SADatabaseError
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import Session

from robosym.errors import DatabaseError

_PACKAGE = Path(__file__).resolve().parents[1]  # robosym/
MIGRATIONS = _PACKAGE / "migrations"
if not (MIGRATIONS / "env.py").exists():  # running from a source checkout
    MIGRATIONS = _PACKAGE.parent / "migrations"

DEFAULT_DB = "model.db"


def busy_timeout_seconds() -> float:
    return float(os.environ.get("ROBOSYM_BUSY_TIMEOUT", "10"))


def database_url(db: str) -> str:
    """A SQLAlchemy URL for ``db`` (a path, or already a URL)."""
    if "://" in db:
        return db
    return f"sqlite:///{Path(db)}"


def is_sqlite(url: str) -> bool:
    return url.startswith("sqlite")


def make_engine(db: str, *, write: bool) -> Engine:
    """An engine for ``db``; ``write`` makes every transaction BEGIN IMMEDIATE (SQLite)."""
    url = database_url(db)
    if not is_sqlite(url):
        return _server_engine(url, write=write)
    engine = create_engine(url, connect_args={"timeout": busy_timeout_seconds()})

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_conn: sqlite3.Connection, _record: object) -> None:
        dbapi_conn.isolation_level = None
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA foreign_keys=ON")
        cur.execute(f"PRAGMA busy_timeout={int(busy_timeout_seconds() * 1000)}")
        cur.close()

    @event.listens_for(engine, "begin")
    def _on_begin(conn: Connection) -> None:
        conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

    return engine


# Writers on a server lock one model, not the database: a transaction-scoped advisory lock
# (WRITER_LOCK, hashtext(model name)), taken by lock_model as a write transaction's first
# statement.  Writers of one model queue (up to the busy timeout, then "busy"); writers of
# different models run at the same time; readers take no lock.  On SQLite BEGIN IMMEDIATE
# serialises all writers of the file, as before.
WRITER_LOCK = 0x726F626F  # "robo"


def _server_engine(url: str, *, write: bool) -> Engine:
    try:
        engine = create_engine(url)
    except Exception as exc:  # unknown dialect, missing driver
        raise DatabaseError(f"cannot use database URL {url!r}: {exc}") from exc
    if write and engine.dialect.name == "postgresql":

        @event.listens_for(engine, "begin")
        def _on_begin(conn: Connection) -> None:
            ms = int(busy_timeout_seconds() * 1000)
            conn.exec_driver_sql(f"SET LOCAL lock_timeout = {ms}")

    return engine


def lock_model(session: Session, name: str) -> None:
    """Lock the model ``name`` for the rest of the write transaction (PostgreSQL: an
    advisory lock keyed by the name, so that it also covers forming a model that does not
    exist yet; SQLite: nothing more, BEGIN IMMEDIATE has locked the file)."""
    if session.get_bind().dialect.name == "postgresql":
        session.execute(text("SELECT pg_advisory_xact_lock(:k, hashtext(:n))"),
                        {"k": WRITER_LOCK, "n": name})


def alembic_config(connection: Connection | None = None) -> Config:
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    if connection is not None:
        cfg.attributes["connection"] = connection
    return cfg


def head_revision() -> str:
    head = ScriptDirectory.from_config(alembic_config()).get_current_head()
    if head is None:
        raise RuntimeError("the installed migrations have no head revision")
    return head


def _current_revision(conn: Connection) -> str | None:
    return MigrationContext.configure(conn).get_current_revision()


def _sqlite_path(db: str) -> Path | None:
    url = database_url(db)
    if not is_sqlite(url):
        return None
    return Path(url.removeprefix("sqlite:///"))


def _sqlite_has_tables(path: Path) -> bool:  # a missing or empty file has none
    raw = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return bool(raw.execute("SELECT count(*) FROM sqlite_master").fetchone()[0])
    except sqlite3.DatabaseError:
        return True  # not SQLite, or damaged: certainly not ours to overwrite
    finally:
        raw.close()


def is_uninitialised(db: str) -> bool:
    """True if ``db`` holds no tables at all: a missing or empty SQLite file, a table-less
    one (nothing to lose), or a new server database."""
    path = _sqlite_path(db)
    if path is None:
        return server_is_empty(db)
    return not path.exists() or path.stat().st_size == 0 or not _sqlite_has_tables(path)


def ensure_database(db: str) -> None:
    """Create the database at head if it holds nothing yet (form and run do this)."""
    if is_uninitialised(db):
        init_database(db)


def init_database(db: str) -> str:
    """Create model.db at the head revision (WAL on).  Refuses a database that holds tables.

    A SQLite file is built under a temporary name and renamed into place, so a kill at any
    moment leaves either no file or a complete empty model database; an existing file with
    no tables at all (nothing to lose) is replaced."""
    path = _sqlite_path(db)
    if path is not None and not path.parent.exists():
        raise DatabaseError(f"directory {path.parent} does not exist")
    if not is_uninitialised(db):
        if path is not None:
            raise DatabaseError(f"{path} already exists; use it, or remove it to start afresh")
        raise DatabaseError(f"{db} already holds tables; use it, or drop them to start afresh")
    target = db
    if path is not None:
        tmp = path.with_name(f".{path.name}.init-{os.getpid()}")
        for leftover in (tmp, Path(f"{tmp}-wal"), Path(f"{tmp}-shm")):
            leftover.unlink(missing_ok=True)
        target = str(tmp)
    engine = make_engine(target, write=True)
    try:
        if path is not None:
            raw = sqlite3.connect(target, isolation_level=None)
            try:
                raw.execute("PRAGMA journal_mode=WAL")
            finally:
                raw.close()
        with engine.begin() as conn:
            command.upgrade(alembic_config(conn), "head")
    except (OperationalError, OSError, sqlite3.Error) as exc:
        if path is not None:
            Path(target).unlink(missing_ok=True)
        raise DatabaseError(f"cannot create {db}: {getattr(exc, 'orig', exc)}") from exc
    finally:
        engine.dispose()
    if path is not None:
        _checkpoint_or_discard(db, target)
        os.replace(target, path)
    return head_revision()


def _checkpoint_or_discard(db: str, target: str) -> None:
    """Move the new file's WAL into it (TRUNCATE checkpoint) before it is renamed into place
    without its -wal and -shm files; a checkpoint that fails (a full disk) or leaves frames
    behind would lose the schema: the temporary files are removed and DatabaseError says why."""
    wal = Path(f"{target}-wal")
    try:
        raw = sqlite3.connect(target, isolation_level=None)
        try:
            busy, _log, _done = raw.execute("PRAGMA wal_checkpoint(TRUNCATE)").fetchone()
            ok = raw.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        finally:
            raw.close()
        if busy or not ok or (wal.exists() and wal.stat().st_size):
            raise sqlite3.OperationalError("the new schema could not be written into the file "
                                           "(is the disk full?)")
    except (OSError, sqlite3.Error) as exc:
        for leftover in (Path(target), wal, Path(f"{target}-shm")):
            leftover.unlink(missing_ok=True)
        raise DatabaseError(f"cannot create {db}: {exc}") from exc
    for side in (wal, Path(f"{target}-shm")):
        side.unlink(missing_ok=True)


def server_is_empty(db: str) -> bool:
    """True if the server database ``db`` has no tables at all (a new database)."""
    engine = make_engine(db, write=False)
    try:
        with engine.connect() as conn:
            return not inspect(conn).get_table_names()
    except SADatabaseError as exc:
        raise DatabaseError(f"cannot connect to {engine.url.render_as_string()}: "
                            f"{str(exc.orig).strip().splitlines()[0]}") from exc
    finally:
        engine.dispose()


def upgrade_database(db: str) -> tuple[str | None, str]:
    """Migrate an older model.db to the head revision; returns (from, to)."""
    engine = _open_engine(db, write=True)
    try:
        with engine.begin() as conn:
            before = _current_revision(conn)
            _refuse_unknown(db, before)
            command.upgrade(alembic_config(conn), "head")
        return before, head_revision()
    finally:
        engine.dispose()


def _refuse_unknown(db: str, rev: str | None) -> None:
    if rev is None:
        raise DatabaseError(f"{db} is not a robosym database (no schema revision)")
    script = ScriptDirectory.from_config(alembic_config())
    try:
        script.get_revision(rev)
    except Exception as exc:  # alembic raises several kinds for an unknown revision
        raise DatabaseError(
            f"{db} is at schema revision {rev}, which this robosym does not know "
            "(made by a newer version?); upgrade robosym"
        ) from exc


def _open_engine(db: str, *, write: bool) -> Engine:
    path = _sqlite_path(db)
    if path is not None and not path.exists():
        raise DatabaseError(f"no model database at {path}; run 'robosym init' or 'robosym form'")
    header = b""
    if path is not None:
        try:
            with open(path, "rb") as fh:
                header = fh.read(16)
        except OSError as exc:
            raise DatabaseError(f"cannot read {path}: {exc.strerror or exc}") from exc
        if header and header != b"SQLite format 3\x00":
            raise DatabaseError(f"{path} is not an SQLite database")
        if write and not _writable(path):
            raise DatabaseError(
                f"{path} is read-only (the file or its directory cannot be written); "
                "this command writes the database, so nothing was done"
            )
    engine = make_engine(db, write=write)
    if path is not None and header:
        _check_structure(engine, db)
    return engine


def _writable(path: Path) -> bool:
    """Whether SQLite can write ``path``: the file, and its directory for -wal/-shm (unless
    both exist and are writable)."""
    if not os.access(path, os.W_OK):
        return False
    side = [Path(f"{path}-wal"), Path(f"{path}-shm")]
    if all(p.exists() and os.access(p, os.W_OK) for p in side):
        return True
    return os.access(path.parent, os.W_OK | os.X_OK)


def _check_structure(engine: Engine, db: str) -> None:
    """``PRAGMA quick_check`` (milliseconds for tens of MB): a damaged file is refused before a
    command reads half of it or writes into it.  Driver-level, so no transaction is begun."""
    try:
        with engine.connect() as conn:
            raw = conn.connection.driver_connection
            if raw is None:
                raise RuntimeError("the SQLite connection has no driver connection")
            rows = raw.execute("PRAGMA quick_check(1)").fetchall()
    except SADatabaseError as exc:
        engine.dispose()
        raise map_error(exc, db) from exc
    except sqlite3.Error as exc:
        engine.dispose()
        raise map_error(exc, db) from exc
    if rows and rows[0][0] != "ok":
        engine.dispose()
        raise DatabaseError(_damaged(db, str(rows[0][0])))


def _damaged(db: str, detail: str) -> str:
    return (f"{db} is damaged ({' '.join(detail.split())}); it was left as it is: restore a "
            "copy, or form the model again into a new database")


def map_error(exc: BaseException, db: str | None = None) -> DatabaseError:
    """One readable line for an error of the database driver (SQLAlchemy's or sqlite3's)."""
    orig = getattr(exc, "orig", None) or exc
    msg = " ".join(str(orig).split()) or type(orig).__name__
    name = db or "the database"
    if "locked" in msg or "busy" in msg or "lock timeout" in msg:
        return DatabaseError(
            f"the database is busy (another robosym is writing); waited "
            f"{busy_timeout_seconds():g} s, try again when it has finished"
        )
    if "readonly" in msg or "read-only" in msg:
        return DatabaseError(f"{name} is read-only ({msg}); nothing was written")
    if "full" in msg:
        return DatabaseError(f"cannot write {name}: {msg}; nothing was written")
    if "malformed" in msg or "not a database" in msg or "corrupt" in msg:
        return DatabaseError(_damaged(name, msg))
    if "disk I/O" in msg or "unable to open" in msg:
        return DatabaseError(f"cannot access {name}: {msg} (disk full, read-only or removed?)")
    return DatabaseError(f"database error: {msg}")


def open_engine(db: str, *, write: bool) -> Engine:
    """An engine on an existing robosym database at the head revision, or DatabaseError."""
    engine = _open_engine(db, write=write)
    try:
        with engine.connect() as conn:
            names = set(inspect(conn).get_table_names())
            if "alembic_version" not in names:
                raise DatabaseError(f"{db} is not a robosym database")
            rev = _current_revision(conn)
    except SADatabaseError as exc:
        engine.dispose()
        raise map_error(exc, db) from exc
    except DatabaseError:
        engine.dispose()
        raise
    try:
        _refuse_unknown(db, rev)
    except DatabaseError:
        engine.dispose()
        raise
    if rev != head_revision():
        engine.dispose()
        raise DatabaseError(
            f"{db} is at schema revision {rev}, older than this robosym's {head_revision()}; "
            "run 'robosym upgrade'"
        )
    return engine


# A Model's transaction factory (robosym.app.model.Model.session): open_session(write=False) is
# one transaction; the library functions that take one open and close their own.
OpenSession = Callable[..., AbstractContextManager[Session]]


@contextmanager
def transaction(engine: Engine) -> Iterator[Session]:
    """A session whose transaction commits on success and rolls back on any error.

    Library functions take the session and never commit; callers own the transaction."""
    try:
        with Session(engine) as session, session.begin():
            yield session
    except SADatabaseError as exc:  # OperationalError and the others ("malformed", ...)
        raise map_error(exc) from exc
