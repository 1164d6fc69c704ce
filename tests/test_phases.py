"""The state machine of Fig. 3: every out-of-order command is refused before any write,
with exit status 2 and a message naming the current phase and the next command."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from robosym.app import steps
from robosym.core import phases as ph
from robosym.core.graph import Addend, CalculatingGraph, Element, Variable
from robosym.core.mechanism import Body, Lin, Mechanism
from robosym.db import store
from robosym.db.database import open_engine, transaction
from robosym.interface.cli import cli

PASS_COMMANDS = [st.command for st in steps.STEPS]


def _tiny_model(db: str, graph_phase: int, expr_phase: int) -> None:
    zero = Lin(0.0)
    body = Body("l1", "j1", "revolute", -1, np.eye(3), (zero, zero, zero), np.array([0, 0, 1.0]),
                Lin(1.0), (Lin(0.5), zero, zero),
                ((Lin(0.1), zero, zero), (zero, Lin(0.1), zero), (zero, zero, Lin(0.1))))
    mech = Mechanism("tiny", [body], source_text="name: tiny")
    g = CalculatingGraph(
        [Variable(1, "C1", 2, 0, None, "cos", 0), Variable(2, "G[1]", 3, 1)],
        [Addend(2, 4.905, (1,))],
        [Element("G", 0, 0, 0, 2)],
    )
    engine = open_engine(db, write=True)
    with transaction(engine) as s:
        gid = store.save_model(s, mech, g, graph_phase, {})
        if expr_phase:
            from robosym.core.analytic import AnalyticExpressions

            store.save_expressions(s, gid, AnalyticExpressions(), expr_phase)
    engine.dispose()


def _snapshot(db: str) -> list[tuple]:
    from sqlalchemy import text

    engine = open_engine(db, write=False)
    rows = []
    with engine.connect() as con:
        for table in ("calculating_graph", "graph_variable", "graph_addend", "graph_factor",
                      "analytic_expressions", "pass_log"):
            rows.append(tuple(tuple(r) for r in con.execute(
                text(f"select * from {table} order by 1, 2"))))
    engine.dispose()
    return rows


STATES = [(g, e) for g in (ph.STARTING_GRAPH, ph.REDUCED_GRAPH, ph.MARKED_GRAPH,
                           ph.RECONNECTED_GRAPH, ph.CONNECTED_GRAPH)
          for e in range(5)
          if (g, e) in {st.transition.source for st in steps.STEPS}
          or (g, e) in {st.transition.target for st in steps.STEPS}]


# every (state, command) pair but those where the command is the step the state allows
OUT_OF_ORDER = [(s, c) for c in PASS_COMMANDS for s in STATES
                if steps.get(c).transition.source != s]


@pytest.mark.parametrize(("state", "command"), OUT_OF_ORDER)
def test_guard_refuses_out_of_order(any_db: str, state: tuple[int, int], command: str) -> None:
    db = any_db
    _tiny_model(db, *state)
    before = _snapshot(db)
    res = CliRunner().invoke(cli, [command, "--db", db], catch_exceptions=False)
    assert res.exit_code == 2
    msg = res.stderr if hasattr(res, "stderr") else res.output
    assert ph.describe(*state) in msg
    assert steps.next_command(*state) in msg
    assert msg[-1] == "\n" and msg.count("\n") == 1
    assert _snapshot(db) == before


def test_form_refuses_existing_model_without_replace(db: str) -> None:
    _tiny_model(db, ph.STARTING_GRAPH, 0)
    before = _snapshot(db)
    from tests.conftest import EXAMPLES

    res = CliRunner().invoke(cli, ["form", str(EXAMPLES / "puma560.yaml"), "--db", db,
                                   "--model", "tiny"])
    assert res.exit_code == 2
    assert "--replace" in res.output
    assert _snapshot(db) == before


def test_commands_need_a_model(db: str) -> None:
    for command in [*PASS_COMMANDS, "destroy"]:
        res = CliRunner().invoke(cli, [command, "--db", db])
        assert res.exit_code == 2, command
        assert "robosym form" in res.output


def test_missing_database(tmp_path) -> None:  # type: ignore[no-untyped-def]
    res = CliRunner().invoke(cli, ["status", "--db", str(tmp_path / "none.db")])
    assert res.exit_code == 2
    assert "robosym init" in res.output


def test_transitions_cover_fig3() -> None:
    # The chain of transitions ends where it may start again: Reduced graph.
    seq = [st.transition for st in steps.STEPS]
    for a, b in zip(seq, seq[1:]):
        assert a.target == b.source
    assert seq[-1].target == (ph.REDUCED_GRAPH, ph.NO_EXPRESSIONS)
    assert steps.remaining(ph.REDUCED_GRAPH, 0)[0].command == "choose"
    assert len(steps.remaining(ph.STARTING_GRAPH, 0)) == len(steps.STEPS)
