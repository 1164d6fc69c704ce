"""The reduction pipeline through the database: every pass preserves the model's values,
reports operation counts, and an interrupted `reduce` resumed by running it again finishes
with exactly the model of an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robosym.app import steps
from robosym.app.model import Model
from robosym.core import phases as ph
from robosym.evaluation.evaluate import Plan
from robosym.evaluation.states import make_state
from robosym.interface.cli import cli
from tests.conftest import EXAMPLES, PG_URL, ROOT, copy_db, new_database_url

MECHANISMS = ["puma560.yaml", "torso_two_arms.yaml", "fourbar.yaml", "planar_2r.yaml"]


def _graph(db: str):  # type: ignore[no-untyped-def]
    with Model(db) as m:
        return m.info(), m.graph()


def _snapshots(db: str, name: str) -> list[tuple[str, object]]:
    with Model(db) as m:
        m.form(str(EXAMPLES / name))
        snaps = [("graph_form", _graph(db))]
        for step in steps.STEPS:
            r = m.step(step.command)
            assert r.phase_to == ph.describe(*step.transition.target)
            # the count a step reports is the count of what it stored
            assert r.after.as_dict() == m.status().operations, step.method
            snaps.append((step.method, _graph(db)))
    return snaps


PARAMS = [pytest.param((m, b), id=f"{m}-{b}", marks=(
    [pytest.mark.skipif(not PG_URL, reason="no PostgreSQL server")] if b == "postgresql" else []))
    for m in MECHANISMS for b in ("sqlite", "postgresql")]


@pytest.fixture(scope="module", params=PARAMS)
def pipeline(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    name, backend = request.param
    gen = new_database_url(backend, tmp_path_factory.mktemp("pipe"))
    db = next(gen)
    try:
        yield name, _snapshots(db, name)
    finally:
        gen.close()


def _eval(info, g, seed: int):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    n, k = info.n, info.n_constraints
    state = make_state(n, k, rng.uniform(-np.pi, np.pi, (4, n)), rng.normal(size=(4, n)),
                       rng.normal(size=(4, n)), rng.normal(size=(4, k)) if k else None)
    params = {p: v * (1 + 0.1 * rng.normal()) for p, v in info.options["parameters"].items()}
    return Plan(g).evaluate(n, k, state, params)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**31))
def test_every_pass_preserves_values(pipeline, seed: int) -> None:  # type: ignore[no-untyped-def]
    name, snaps = pipeline
    ref = _eval(*snaps[0][1], seed)
    for method, (info, g) in snaps[1:]:
        out = _eval(info, g, seed)
        for key, val in ref.items():
            scale = max(1.0, float(np.abs(val).max()))
            err = float(np.abs(out[key] - val).max()) / scale
            assert err <= 1e-9, f"{name}: {method} changed {key} by {err:.2e}"


def test_reduce_lowers_the_operation_count(pipeline) -> None:  # type: ignore[no-untyped-def]
    from robosym.core.opcount import graph_cost

    name, snaps = pipeline
    first = graph_cost(snaps[0][1][1]).total
    last = graph_cost(snaps[-1][1][1]).total
    assert last <= first, name


def test_reduce_again_after_marking_a_subgraph(backend_url: str) -> None:
    db = backend_url
    with Model(db) as m:
        m.form(str(EXAMPLES / "puma560.yaml"))
        info0, g0 = _graph(db)
        m.reduce(quantities=["G"])
        assert m.status().phase["graph"] == "Reduced graph"
        results = m.reduce(quantities=["H"])
        assert results[0].command == "choose"
        info, g = _graph(db)
        ref, out = _eval(info0, g0, 1), _eval(info, g, 1)
        for key in ref:
            assert np.allclose(out[key], ref[key], rtol=1e-9, atol=1e-9)
        log = m.status().pass_log
    assert [r["pass"] for r in log].count("graph_choice") == 2


def _fingerprint(db: str) -> tuple:
    con = sqlite3.connect(db)
    rows = (
        tuple(con.execute("select code, name, type, level from graph_variable order by code")),
        tuple(con.execute("select a.code, a.value, group_concat(f.variable_code) from graph_addend a "
                          "left join graph_factor f on f.addend_id = a.id group by a.id "
                          "order by a.code, a.value, 3")),
        tuple(con.execute("select quantity, i, j, k, variable_code from model_element order by 1,2,3,4")),
        tuple(con.execute("select phase from calculating_graph")),
    )
    assert con.execute("pragma integrity_check").fetchone()[0] == "ok"
    assert con.execute("pragma foreign_key_check").fetchall() == []
    con.close()
    return rows


@pytest.fixture(scope="module")
def puma(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, str]:
    """puma560.yaml formed, and formed and reduced (the uninterrupted run), on SQLite, once
    for the module: the tests copy the formed file instead of forming it again."""
    tmp = tmp_path_factory.mktemp("puma")
    formed, reduced = str(tmp / "formed.db"), str(tmp / "reduced.db")
    with Model(formed) as m:
        m.form(str(EXAMPLES / "puma560.yaml"))
    with Model(copy_db(formed, reduced)) as m:
        m.reduce()
    return formed, reduced


def _cli(*args: str) -> str:
    res = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return res.stdout


@pytest.mark.slow
def test_sigkill_during_reduce_then_rerun_gives_the_same_model(
        puma: tuple[str, str], tmp_path: Path) -> None:
    """`reduce` (a real process) SIGKILLed at four moments; the database is consistent, in a
    valid phase, and `reduce` run again gives exactly the uninterrupted run's model."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "robosym"]
    formed, ref_db = puma
    reference = _fingerprint(ref_db)
    kills = 0
    for delay in (0.6, 1.2, 1.8, 2.4):
        db = copy_db(formed, tmp_path / f"k{delay}.db")
        proc = subprocess.Popen([*cmd, "reduce", "--db", db, "-q"], env=env)
        time.sleep(delay)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait()
        con = sqlite3.connect(db)
        assert con.execute("pragma integrity_check").fetchone()[0] == "ok"
        phase = con.execute("select phase from calculating_graph").fetchone()[0]
        con.close()
        assert phase in ph.GRAPH_PHASE_NAMES
        st_json = json.loads(_cli("status", "--db", db, "--json"))
        if not st_json["next"].startswith("the model is reduced"):  # as a person would
            _cli("reduce", "--db", db, "-q")
        assert _fingerprint(db) == reference
    assert kills >= 1


def test_reduce_interrupted_between_its_two_rounds_says_so_and_resumes_the_second(
        puma: tuple[str, str], tmp_path: Path) -> None:
    """A whole-model reduce stopped after its first round (phase Reduced graph): status says
    the second round over P is still to run, `reduce` runs just that round and `run` does
    not take the model for finished; the model is then the uninterrupted run's."""
    formed, ref_db = puma
    reference = _fingerprint(ref_db)

    def stop_at_second_choice(seen: list[str]) -> Callable[[str], None]:
        def before_step(method: str) -> None:
            seen.append(method)
            if seen.count("graph_choice") == 2:
                raise KeyboardInterrupt
        return before_step

    for how in ("reduce", "run"):
        db = copy_db(formed, tmp_path / f"{how}.db")
        with Model(db) as m:
            with pytest.raises(KeyboardInterrupt):
                m.reduce(before_step=stop_at_second_choice([]))
            st = m.status()
            assert st.phase["graph"] == "Reduced graph" and st.reduced
            assert st.next.startswith("robosym reduce: its second round, over P, is still")
            assert st.options["pending_round"] == ["P"]
            assert m.models()[0].second_round == ["P"]  # robosym list says it too
            results = (m.reduce() if how == "reduce"
                       else m.run(str(EXAMPLES / "puma560.yaml")).steps)
            assert results[0].command == "choose"
            assert len(results) == 6  # one round: choose ... extract
            assert m.info().options["chosen"]["quantities"] == ["P"]
            st = m.status()
            assert "pending_round" not in st.options
            assert st.next.startswith("the model is reduced")
            assert m.models()[0].second_round == []
        assert _fingerprint(db) == reference


def test_expand_interrupted_between_batches_resumes_where_it_stopped(
        backend_url: str, puma: tuple[str, str], monkeypatch: pytest.MonkeyPatch) -> None:
    """exp_form writes checkpointed batches: interrupted after two batches, the rerun does
    only the remaining ones and the model equals an uninterrupted run's."""
    ref_db = puma[1]
    db = backend_url
    m = Model(db)
    m.form(str(EXAMPLES / "puma560.yaml"))
    m.redundant()
    m.choose()
    real_step = steps.ExpandInBatches.step
    calls: list[int] = []

    def flaky(self, s, info, ctx, b):  # type: ignore[no-untyped-def]
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(b)
        real_step(self, s, info, ctx, b)

    monkeypatch.setattr(steps.ExpandInBatches, "step", flaky)
    with pytest.raises(KeyboardInterrupt):
        m.expand()
    st = m.status()
    assert st.phase["graph"] == "Marked graph" and st.next == "robosym expand"
    monkeypatch.setattr(steps.ExpandInBatches, "step", real_step)
    resumed: list[int] = []
    monkeypatch.setattr(steps.ExpandInBatches, "step",
                        lambda self, s, i, c, b: (resumed.append(b), real_step(self, s, i, c, b)))
    m.expand()
    assert resumed and resumed[0] == 2  # the two finished batches were not redone
    m.reduce()
    m.close()
    info_a, g_a = _graph(ref_db)
    info_b, g_b = _graph(db)
    key = lambda g: (sorted((v.code, v.name, v.type, v.level) for v in g.variables),  # noqa: E731
                     sorted((a.code, a.value, a.factors) for a in g.addends),
                     sorted((e.quantity, e.i, e.j, e.k, e.code) for e in g.elements))
    assert key(g_a) == key(g_b)
