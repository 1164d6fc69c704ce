"""PUMA 560 form + reduce on SQLite beside PostgreSQL same run.

    ROBOSYM_TEST_PG=$(bash .ci/postgres.sh) python benchmarks/bench_backends.py [RUNS]

ROBOSYM_TEST_PG is the URL of a maintenance database on the server; a scratch database is
created and dropped.  Prints a Markdown table (best of RUNS runs each, default 3).
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
import uuid
from pathlib import Path

import sqlalchemy as sa

import robosym

ROOT = Path(__file__).resolve().parent.parent
PUMA = str(ROOT / "examples" / "puma560.yaml")


def once(db: str) -> tuple[float, float, int]:
    with robosym.Model(db) as m:
        t0 = time.perf_counter()
        m.form(PUMA, replace=True)
        t1 = time.perf_counter()
        res = m.reduce()
        t2 = time.perf_counter()
    return t1 - t0, t2 - t1, res[-1].after.total


def main() -> None:
    pg = os.environ.get("ROBOSYM_TEST_PG")
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    rows = []
    tmp = Path(tempfile.mkdtemp())
    best = min((once(str(tmp / f"puma{i}.db")) for i in range(runs)), key=lambda r: r[0] + r[1])
    rows.append(("SQLite (file, WAL)", best))
    if pg:
        admin = sa.create_engine(pg, isolation_level="AUTOCOMMIT")
        name = f"robosym_bench_{uuid.uuid4().hex[:8]}"
        with admin.connect() as c:
            c.exec_driver_sql(f'CREATE DATABASE "{name}"')
        url = sa.engine.make_url(pg).set(database=name).render_as_string(hide_password=False)
        try:
            best = min((once(url) for _ in range(runs)), key=lambda r: r[0] + r[1])
            rows.append(("PostgreSQL (localhost)", best))
        finally:
            with admin.connect() as c:
                c.exec_driver_sql(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    print(f"date: {time.strftime('%Y-%m-%d')}; machine: {platform.node()} {platform.machine()}, "
          f"{os.cpu_count()} cores")
    print("| database | form (s) | reduce (s) | total (s) | ops after reduce |")
    print("|---|---|---|---|---|")
    for name, (f, r, ops) in rows:
        print(f"| {name} | {f:.2f} | {r:.2f} | {f + r:.2f} | {ops} |")


if __name__ == "__main__":
    main()
