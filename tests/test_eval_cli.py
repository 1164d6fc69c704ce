"""eval on closed chains: --complete closes the loop from the independent joints; the
completed state is consistent (loop residual ~ 0) and B comes out in the JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from robosym.interface.cli import cli
from tests.conftest import EXAMPLES


def _run(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    return res.exit_code, res.output


def test_complete_closes_the_fourbar(backend_url: str) -> None:
    from robosym.formation.loop_closure import loop_residual
    from robosym.loaders import load_mechanism

    db = backend_url
    assert _run("form", str(EXAMPLES / "fourbar.yaml"), "--db", db, "-q")[0] == 0
    mech = load_mechanism(EXAMPLES / "fourbar.yaml")
    # A rough guess for the dependent joints; joint 1 (the crank) is independent.
    req = {"q": [0.7, 1.0, 1.5][: mech.n], "independent": [1]}
    code, out = _run("eval", "--db", db, "--complete", json.dumps(req), "--json")
    assert code == 0, out
    res = json.loads(out)
    assert abs(res["q"][0] - 0.7) < 1e-15
    assert np.max(np.abs(loop_residual(mech, np.array(res["q"])))) < 1e-9
    code, out = _run("eval", "--db", db, "--q", json.dumps(res["q"]), "--json")
    full = json.loads(out)
    assert np.array(full["B"]).shape == (mech.n, mech.n_constraints)


def test_complete_refused_on_open_chain(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    assert _run("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-q")[0] == 0
    res = CliRunner().invoke(cli, ["eval", "--db", db, "--complete", '{"q": [0, 0], "independent": [1]}'])
    assert res.exit_code == 2
    assert "closed chains" in res.output


def test_second_writer_waits_then_reports_busy(backend_url: str, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """While another connection holds the writer lock, a pass waits for the busy timeout and
    exits 2 with one line; the model is untouched and the pass can run afterwards."""
    import sqlite3

    import sqlalchemy as sa

    from robosym.db.database import WRITER_LOCK

    db = backend_url
    assert _run("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-q")[0] == 0
    monkeypatch.setenv("ROBOSYM_BUSY_TIMEOUT", "1")
    if db.startswith("postgresql"):
        holder_engine = sa.create_engine(db)
        holder = holder_engine.connect()
        # the lock of the model planar_2r (robosym.db.database.lock_model)
        holder.exec_driver_sql(f"SELECT pg_advisory_lock({WRITER_LOCK}, hashtext('planar_2r'))")
    else:
        raw = sqlite3.connect(db, isolation_level=None)
        raw.execute("BEGIN IMMEDIATE")
    t0 = __import__("time").monotonic()
    res = CliRunner().invoke(cli, ["redundant", "--db", db])
    waited = __import__("time").monotonic() - t0
    if db.startswith("postgresql"):
        holder.close()
        holder_engine.dispose()  # the session-level lock goes with the connection
    else:
        raw.rollback()
        raw.close()
    assert res.exit_code == 2, res.output
    assert "busy" in res.output and res.output.strip().count("\n") == 0
    assert waited >= 0.9
    assert CliRunner().invoke(cli, ["redundant", "--db", db, "-q"]).exit_code == 0
