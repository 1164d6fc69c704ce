"""Alembic environment for model.db.

Configuration is built in code (robosym.db.database.alembic_config); a live connection is handed
in through ``config.attributes["connection"]``, so no alembic.ini is needed at run time.
``render_as_batch`` makes SQLite ALTERs safe.
"""

from __future__ import annotations

from alembic import context

from robosym.db.schema import Base

config = context.config
target_metadata = Base.metadata


def run_migrations_online() -> None:
    connection = config.attributes.get("connection")
    if connection is None:  # used by `alembic` from the command line during development
        from robosym.db.database import make_engine

        engine = make_engine(config.get_main_option("sqlalchemy.url") or "model.db", write=True)
        with engine.begin() as conn:
            _run(conn)
        return
    _run(connection)


def _run(connection) -> None:  # type: ignore[no-untyped-def]
    context.configure(
        connection=connection,
        target_metadata=target_metadata,
        render_as_batch=True,
        compare_type=True,
    )
    with context.begin_transaction():
        context.run_migrations()


run_migrations_online()
