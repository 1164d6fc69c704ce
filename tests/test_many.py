"""Many models in one database: names and selection, destroy of one, list,
migration 0006 of a one-model database, per-model writer locks on PostgreSQL, and
``run-many`` with worker processes (a killed worker, a rerun), on SQLite and PostgreSQL.
Results are checked against Pinocchio."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import sqlalchemy as sa
from click.testing import CliRunner

from robosym.app import steps
from robosym.app.model import Model
from robosym.core import phases as ph
from robosym.db.database import alembic_config, make_engine, open_engine, upgrade_database
from robosym.db.schema import Base
from robosym.errors import DatabaseError, InputError, PhaseError
from robosym.interface import batch
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism, load_mechanism_text
from tests.conftest import EXAMPLES, ROOT
from tests.pinref import model_from_mechanism

P2R = str(EXAMPLES / "planar_2r.yaml")
SCARA = str(EXAMPLES / "scara.yaml")
METHODS = ["graph_form", *(st.method for st in steps.remaining(ph.STARTING_GRAPH, 0))]
# A whole-model reduce ends with a second round over P alone (Model.reduce): its steps once
ROUND2 = [st.method for st in steps.remaining(ph.REDUCED_GRAPH, 0)]


def assert_each_step_once(passes: list[str], what: str = "") -> None:
    """The pass log of a model formed and reduced once: graph_form, each step of the first
    round once, then the second round over P at most once (a batch killed between the two
    rounds leaves the model reduced, and a rerun only prints it)."""
    assert passes[:len(METHODS)] == METHODS, (what, passes)
    assert passes[len(METHODS):] in ([], ROUND2), (what, passes)


def invoke(*args: str, env: dict[str, str] | None = None) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, list(args), env=env, catch_exceptions=False)
    return res.exit_code, res.stdout, res.stderr


def rows_of(db: str, graph_id: int) -> dict[str, list[tuple[Any, ...]]]:
    """Every row of one graph in the graph tables, sorted (to see it untouched)."""
    engine = open_engine(db, write=False)
    out = {}
    with engine.connect() as c:
        for name in ("graph_variable", "graph_addend", "graph_factor", "model_element",
                     "pass_log", "pass_checkpoint"):
            table = Base.metadata.tables[name]
            out[name] = sorted(map(tuple, c.execute(
                sa.select(table).where(table.c.graph_id == graph_id))), key=repr)
    engine.dispose()
    return out


def pin_check(m: Model, mech: Any, seed: int = 0) -> None:
    """H, hG and P of the stored model against Pinocchio at random states."""
    model = model_from_mechanism(mech.numeric() if mech.parameters else mech)
    data = model.createData()
    rng = np.random.default_rng(seed)
    n = model.nv
    for _ in range(2):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, n) for _ in range(3))
        out = m.evaluate(q, qd, qdd)
        M = pin.crba(model, data, q).copy()
        np.testing.assert_allclose(out["H"], np.triu(M) + np.triu(M, 1).T, atol=1e-9)
        np.testing.assert_allclose(out["G"], pin.computeGeneralizedGravity(model, data, q),
                                   atol=1e-9)
        np.testing.assert_allclose(out["P"], pin.rnea(model, data, q, qd, qdd), atol=1e-9)


# -- names, selection, destroy, list -----------------------------------------------------------


def test_two_models_side_by_side(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    assert invoke("form", P2R, "--db", db, "-q")[0] == 0
    assert invoke("form", SCARA, "--db", db, "-q")[0] == 0       # a second model, by name
    assert invoke("reduce", "--db", db, "--model", "scara", "-q")[0] == 0
    code, _, err = invoke("reduce", "--db", db, "-q")
    assert code == 2 and "2 models (planar_2r, scara)" in err and "--model" in err
    code, out, _ = invoke("list", "--db", db, "--json")
    listed = {r["name"]: r for r in json.loads(out)}
    assert set(listed) == {"planar_2r", "scara"}
    assert listed["planar_2r"]["phase"] == "Starting graph"
    assert listed["planar_2r"]["last_step"] == "graph_form"
    assert listed["scara"]["last_step"] == METHODS[-1] and listed["scara"]["joints"] == 4
    with Model(db, model="scara") as m:
        assert listed["scara"]["operations"] == m.status().operations["total"]
        pin_check(m, load_mechanism(SCARA))
    # ROBOSYM_MODEL selects as --model does
    code, out, _ = invoke("status", "--db", db, "--json", env={"ROBOSYM_MODEL": "planar_2r"})
    assert code == 0 and json.loads(out)["model"] == "planar_2r"
    assert json.loads(out)["tables"]["calculating_graph"] == 1
    # form of a name that exists refuses; --replace replaces that model only
    with Model(db, model="planar_2r") as m:
        p2r = rows_of(db, m.info().graph_id)
    with Model(db, model="scara") as m:
        scara = rows_of(db, m.info().graph_id)
    code, _, err = invoke("form", SCARA, "--db", db)
    assert code == 2 and "already holds the model of 'scara'" in err
    with Model(db, model="scara") as m:
        assert rows_of(db, m.info().graph_id) == scara        # refused: nothing changed
    assert invoke("form", SCARA, "--db", db, "--replace", "-q")[0] == 0
    with Model(db, model="planar_2r") as m:
        assert rows_of(db, m.info().graph_id) == p2r
    # destroy removes one model and nothing else
    code, out, _ = invoke("destroy", "--db", db, "--model", "scara")
    assert code == 0 and "scara" in out
    with Model(db) as m:                        # the only model again: no --model needed
        assert m.info().model == "planar_2r"
        assert rows_of(db, m.info().graph_id) == p2r
        pin_check(m, load_mechanism(P2R))
    engine = open_engine(db, write=False)
    with engine.connect() as c:
        for table in ("graph_variable", "graph_addend", "graph_factor", "model_element",
                      "analytic_expressions", "mechanism"):
            assert c.execute(sa.text(f"SELECT count(*) FROM {table} WHERE "
                                     + ("id" if table == "mechanism" else "graph_id")
                                     + " NOT IN (SELECT "
                                     + ("mechanism_id" if table == "mechanism" else "id")
                                     + " FROM calculating_graph)")).scalar() == 0
    engine.dispose()
    code, _, err = invoke("status", "--db", db, "--model", "nope")
    assert code == 0   # status of an absent model says so
    code, _, err = invoke("reduce", "--db", db, "--model", "nope")
    assert code == 2 and "no model named 'nope'" in err and "planar_2r" in err


def test_library_model_names(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    with Model(db) as m:
        m.form(P2R)
        m.form(SCARA)      # Model(db) works on the model it formed last
        assert m.info().model == "scara"
        m.reduce()
    with Model(db, model="short") as m:
        m.form(P2R)
        assert m.info().model == "short" and m.info().name == "planar_2r"
    with Model(db) as m:
        assert [r.name for r in m.models()] == ["planar_2r", "scara", "short"]
        with pytest.raises(InputError, match="3 models"):
            m.info()
    with Model(db, model="planar_2r") as m, pytest.raises(PhaseError, match="already holds"):
        m.form(P2R)


# -- migration 0006 ------------------------------------------------------------------------


def test_a_one_model_database_at_0003_upgrades_in_place(tmp_path: Path,
                                                        backend_url: str) -> None:
    """A database made at revision 0003 holding a half-reduced model: after the upgrade the
    model is there, named after its mechanism, every row as it was, and it reduces on."""
    src = str(tmp_path / "src.db")
    with Model(src) as m:
        m.form(P2R)
        m.redundant()
        m.choose()
        m.expand()
        gid = m.info().graph_id
    before = rows_of(src, gid)
    engine = make_engine(backend_url, write=True)
    with engine.begin() as conn:
        from alembic import command

        command.upgrade(alembic_config(conn), "0003")
    old = sa.MetaData()
    old.reflect(engine)
    source = make_engine(src, write=False)
    with source.connect() as s, engine.begin() as d:
        for table in Base.metadata.sorted_tables:
            if table.name in old.tables:
                cols = [c.name for c in old.tables[table.name].columns]
                rows = [dict(r._mapping) for r in s.execute(
                    sa.select(*(table.c[c] for c in cols)))]
                if rows:
                    d.execute(old.tables[table.name].insert(), rows)
        if d.dialect.name == "postgresql":  # as robosym before 0006 left them: the ids of
            for name in ("mechanism", "calculating_graph", "analytic_expressions",
                         "pass_log"):  # these drawn from their sequences, the addends' not
                d.execute(sa.text(f"SELECT setval(pg_get_serial_sequence('{name}', 'id'), "
                                  f"(SELECT max(id) FROM {name}))"))
    source.dispose()
    engine.dispose()
    assert "name" not in {c.name for c in old.tables["calculating_graph"].columns}
    with pytest.raises(DatabaseError, match="robosym upgrade"):
        Model(backend_url).info()
    frm, to = upgrade_database(backend_url)
    assert frm == "0003" and to == "0007"
    with Model(backend_url) as m:
        info = m.info()
        assert info.model == "planar_2r" and info.graph_id == gid
        assert (info.graph_phase, info.expr_phase) == (ph.MARKED_GRAPH, 1)
        assert rows_of(backend_url, gid) == before
        m.reduce()        # new addend ids (a server sequence) do not collide with old ones
        pin_check(m, load_mechanism(P2R))
        assert_each_step_once([r["pass"] for r in m.status().pass_log])


# -- per-model locks ---------------------------------------------------------------------


@pytest.mark.skipif(not os.environ.get("ROBOSYM_TEST_PG"), reason="PostgreSQL only")
def test_writers_of_different_models_do_not_wait_on_postgresql(
        any_db: str, monkeypatch: pytest.MonkeyPatch) -> None:
    if not any_db.startswith("postgresql"):
        pytest.skip("SQLite serialises its writers (BEGIN IMMEDIATE)")
    with Model(any_db) as m:
        m.form(P2R)
        m.form(SCARA)
    monkeypatch.setenv("ROBOSYM_BUSY_TIMEOUT", "1")
    holder = Model(any_db, model="planar_2r")
    with holder.session(write=True):           # a writer of planar_2r holds its lock
        t0 = time.monotonic()
        with Model(any_db, model="scara") as other:
            other.reduce()                         # another model: does not wait
            pin_check(other, load_mechanism(SCARA))
        assert time.monotonic() - t0 < 60
        with Model(any_db, model="planar_2r") as same:
            assert same.status().phase["graph"] == "Starting graph"    # readers go on
            with pytest.raises(DatabaseError, match="busy"):
                same.redundant()                   # the same model: waits, then busy
    holder.close()
    with Model(any_db, model="planar_2r") as same:
        same.redundant()


# -- run-many ------------------------------------------------------------------------------


def sweep_file(tmp_path: Path, n: int) -> Path:
    """A sweep of ``n`` planar_2r variants (a grid of l1 and m2)."""
    l1 = [round(0.4 + 0.1 * k, 2) for k in range(n // 2)]
    m2 = [1.0, 2.5]
    path = tmp_path / "sweep.yaml"
    path.write_text(f"sweep:\n  mechanism: {P2R}\n  grid:\n    l1: {l1}\n    m2: {m2}\n")
    assert len(l1) * len(m2) == n
    return path


def check_batch(db: str, tasks: list[batch.Task], sample: int = 2) -> None:
    """Every model complete, formed and reduced once each; a sample right (Pinocchio)."""
    with Model(db) as m:
        listed = {r.name: r for r in m.models()}
    assert sorted(listed) == sorted(t.name for t in tasks)
    for r in listed.values():
        assert r.phase == "Reduced graph" and r.last_step == METHODS[-1]
    for k, task in enumerate(tasks):
        with Model(db, model=task.name) as m:
            assert_each_step_once([e["pass"] for e in m.status().pass_log], task.name)
            if k < sample:
                mech = load_mechanism_text(task.text, task.fmt, task.source) \
                    if task.text else load_mechanism(task.path or "")
                pin_check(m, mech, seed=k)


def test_sweep_file_and_bad_inputs(tmp_path: Path) -> None:
    tasks = batch.expand_inputs([str(sweep_file(tmp_path, 4)), str(EXAMPLES / "scara.yaml")])
    assert [t.name for t in tasks] == ["planar_2r-1", "planar_2r-2", "planar_2r-3",
                                       "planar_2r-4", "scara"]
    mech = load_mechanism_text(tasks[3].text or "", "yaml", "x")
    assert mech.parameters["l1"] == 0.5 and mech.parameters["m2"] == 2.5
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"sweep:\n  mechanism: {P2R}\n  variants:\n    - parameters: {{l9: 1}}\n")
    with pytest.raises(InputError, match="no parameter 'l9'"):
        batch.expand_inputs([str(bad)])
    with pytest.raises(InputError, match="no file matches"):
        batch.expand_inputs([str(tmp_path / "*.urdf")])
    twice = batch.expand_inputs([SCARA, SCARA])
    assert twice[0].error is None and "already taken" in (twice[1].error or "")


def test_run_many_cli_a_failing_model_and_a_rerun(tmp_path: Path) -> None:
    db, out = str(tmp_path / "m.db"), tmp_path / "code"
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: broken\nlinks: 3\n")
    args = ["run-many", str(broken), P2R, "--db", db, "-j", "2", "-o", str(out),
            "--lang", "python", "--json"]
    code, stdout, err = invoke(*args)
    assert code == 1 and "1 of 2 models failed" in err
    res = {r["name"]: r for r in json.loads(stdout)["models"]}
    assert res["broken"]["status"] == "failed" and "broken.yaml" in res["broken"]["error"]
    assert res["planar_2r"]["status"] == "formed"
    assert res["planar_2r"]["ops_reduced"] < res["planar_2r"]["ops_formed"]
    assert sorted(p.name for p in out.iterdir()) == ["planar_2r.py"]
    code, stdout, _ = invoke("run-many", P2R, "--db", db)
    assert code == 0 and " complete " in stdout
    ns: dict[str, Any] = {}
    exec(compile((out / "planar_2r.py").read_text(), "planar_2r.py", "exec"), ns)
    with Model(db) as m:
        pin_check(m, load_mechanism(P2R))
    q = np.array([0.3, -0.7])
    model = model_from_mechanism(load_mechanism(P2R).numeric())
    got = ns["planar_2r"](q, np.zeros(2), np.zeros(2))["P"]
    assert np.allclose(got, pin.computeGeneralizedGravity(model, model.createData(), q))


def kill_one_worker(tmp_path: Path, db: str, n: int, workers: int) -> None:
    """A batch of ``n`` planar_2r variants in which one worker is killed with SIGKILL while
    it runs a model; the rerun finishes the rest: every model complete, none twice."""
    tasks = batch.expand_inputs([str(sweep_file(tmp_path, n))])
    killed: list[int] = []

    def event(kind: str, what: Any, pid: int) -> None:
        if kind == "start" and not killed and tasks.index(what) == workers + 1:
            killed.append(pid)
            threading.Timer(0.1, os.kill, (pid, signal.SIGKILL)).start()

    first = batch.run_batch(db, tasks, workers=workers, on_event=event)
    assert killed
    failed = first.failed
    assert len(failed) <= 1
    for r in failed:
        assert "killed by signal 9" in r.error and r.worker == killed[0]
    assert sum(r.status == "formed" for r in first.models) == n - len(failed)
    again = batch.run_batch(db, tasks, workers=workers)
    assert not again.failed
    # the rerun redoes only what was killed (a kill that lands after its model's last
    # commit leaves that model complete: the rerun then has nothing to do for it)
    assert {r.name for r in again.models if r.status != "complete"} <= \
        {r.name for r in failed}
    check_batch(db, tasks)


def test_run_many_a_killed_worker_and_a_rerun(tmp_path: Path, any_db: str) -> None:
    kill_one_worker(tmp_path, any_db, n=4, workers=2)


@pytest.mark.slow
@pytest.mark.full_run("about a minute per case (the four-model case above runs in CI)")
@pytest.mark.parametrize("workers", [2, 4])
def test_run_many_twenty_models_a_killed_worker(tmp_path: Path, any_db: str,
                                                workers: int) -> None:
    kill_one_worker(tmp_path, any_db, n=20, workers=workers)


@pytest.mark.slow
def test_run_many_the_whole_batch_killed_and_rerun(tmp_path: Path) -> None:
    """The batch's parent and workers killed at once (SIGKILL to the process group), then
    the same command again: it finishes only what was left."""
    db = str(tmp_path / "m.db")
    sweep = str(sweep_file(tmp_path, 8))
    cmd = [sys.executable, "-m", "robosym", "run-many", sweep, "--db", db, "-j", "2",
           "--json"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        time.sleep(0.5)
        try:
            with Model(db) as m:
                done = sum(r.last_step == METHODS[-1] and not r.second_round
                           for r in m.models())
        except Exception:
            continue
        if done >= 3:
            break
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert res["counts"].get("complete", 0) >= 3 and "failed" not in res["counts"]
    check_batch(db, batch.expand_inputs([sweep]))


def test_run_many_takes_the_formation_options(tmp_path: Path) -> None:
    """run-many forms every model with the formation flags it is given (the same flags as
    run, from FormOptions): here the forward dynamics, which then equals Pinocchio's aba."""
    db = str(tmp_path / "m.db")
    code, out, err = invoke("run-many", P2R, str(EXAMPLES / "scara.yaml"), "--db", db,
                            "--forward-dynamics", "-q")
    assert code == 0, (out, err)
    for path in (P2R, str(EXAMPLES / "scara.yaml")):
        mech = load_mechanism(path)
        with Model(db, model=mech.name) as m:
            assert m.info().options.get("forward_dynamics") is True
            model = model_from_mechanism(mech)
            data = model.createData()
            rng = np.random.default_rng(5)
            q, qd, tau = (rng.uniform(-1, 1, model.nv) for _ in range(3))
            got = m.evaluate(q, qd, tau=tau, quantities=["FD"])["FD"]
        ref = pin.aba(model, data, q, qd, tau)
        assert np.max(np.abs(got - ref)) <= 1e-9 * max(1.0, np.max(np.abs(ref)))
