"""run-many throughput: models per minute with 1 and 2 worker processes, on SQLite
and on PostgreSQL, same run, same models: a sweep of N numeric planar_2r variants.

    ROBOSYM_TEST_PG=$(bash .ci/postgres.sh) python benchmarks/bench_many.py [N]

ROBOSYM_TEST_PG is the URL of a maintenance database on the server; a scratch database is
created and dropped for each run.  Each configuration forms, reduces and prints the N
models into a new database; prints a Markdown table.
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import sqlalchemy as sa

from robosym.interface import batch

ROOT = Path(__file__).resolve().parent.parent
P2R = ROOT / "examples" / "planar_2r.yaml"


def sweep(tmp: Path, n: int) -> Path:
    path = tmp / "sweep.yaml"
    l1 = [round(0.3 + 0.05 * k, 3) for k in range(n)]
    path.write_text(f"sweep:\n  mechanism: {P2R}\n  grid:\n    l1: {l1}\n")
    return path


@contextmanager
def pg_database(pg: str) -> Iterator[str]:
    admin = sa.create_engine(pg, isolation_level="AUTOCOMMIT")
    name = f"robosym_bench_many_{uuid.uuid4().hex[:8]}"
    with admin.connect() as c:
        c.exec_driver_sql(f'CREATE DATABASE "{name}"')
    try:
        yield sa.engine.make_url(pg).set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as c:
            c.exec_driver_sql(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
        admin.dispose()


def once(db: str, tasks: list[batch.Task], workers: int) -> batch.BatchResult:
    r = batch.run_batch(db, tasks, workers=workers)
    if r.failed:
        raise SystemExit(f"{len(r.failed)} models failed: {r.failed[0].error}")
    return r


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 12
    pg = os.environ.get("ROBOSYM_TEST_PG")
    tmp = Path(tempfile.mkdtemp())
    tasks = batch.expand_inputs([str(sweep(tmp, n))])
    rows = []
    for workers in (1, 2):  # interleaved, so that both backends see the same load
        rows.append(("SQLite (file, WAL)", workers,
                     once(str(tmp / f"m{workers}.db"), tasks, workers)))
        if pg:
            with pg_database(pg) as url:
                rows.append(("PostgreSQL (localhost)", workers, once(url, tasks, workers)))
    print(f"date: {time.strftime('%Y-%m-%d')}; machine: {platform.node()} "
          f"{platform.machine()}, {os.cpu_count()} cores; {n} planar_2r variants")
    print("| database | workers | wall (s) | models per minute | mean seconds per model |")
    print("|---|---|---|---|---|")
    for name, workers, r in rows:
        mean = sum(m.seconds for m in r.models) / len(r.models)
        print(f"| {name} | {workers} | {r.seconds:.1f} | {r.per_minute():.1f} | {mean:.2f} |")


if __name__ == "__main__":
    main()
