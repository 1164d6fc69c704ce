"""Issue 9, the defects a new user met at the command line: each test failed before its fix.

Numbers are checked against Pinocchio (tests/pinref.py) or a physical identity."""

from __future__ import annotations

import os
import pty
import select
import sqlite3
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from robosym import samples
from robosym.app.model import Model
from robosym.interface.cli import cli
from tests.conftest import EXAMPLES, ROBOTS, ROOT

ENV = {k: v for k, v in os.environ.items() if k not in ("ROBOSYM_DB",)}
ENV.update({"PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"})
CMD = [sys.executable, "-m", "robosym"]
P2R = str(EXAMPLES / "planar_2r.yaml")
SCARA = str(EXAMPLES / "scara.yaml")
PUMA = str(EXAMPLES / "puma560.yaml")


def invoke(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    return res.exit_code, res.stdout, res.stderr


def one_line_error(code: int, err: str) -> str:
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("robosym: error: "), err
    assert "Traceback" not in err
    return lines[0]


def db_rows(db: str) -> tuple:
    con = sqlite3.connect(db)
    try:
        return tuple(tuple(con.execute(f"select * from {t} order by 1")) for t in
                     ("mechanism", "graph_variable", "graph_addend", "model_element"))
    finally:
        con.close()


# -- 9.2 / 9.21: run refuses another model of the same name, resumes its own -------------


def test_run_refuses_to_replace_another_model(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    code, _, err = invoke("run", P2R, "--db", db, "-o", str(tmp_path / "a.c"), "-q")
    assert code == 0, err
    before = db_rows(db)
    code, _, err = invoke("run", SCARA, "--db", db, "--model", "planar_2r",
                          "-o", str(tmp_path / "b.c"))
    line = one_line_error(code, err)
    assert "already holds the model of 'planar_2r'" in line and "--replace" in line
    assert db_rows(db) == before
    assert not (tmp_path / "b.c").exists()
    code, out, err = invoke("run", SCARA, "--db", db, "--model", "planar_2r",
                            "-o", str(tmp_path / "b.c"), "--replace")
    assert code == 0, err
    with Model(db) as m:
        assert m.info().name == "scara" and m.info().model == "planar_2r"


def test_run_of_another_mechanism_adds_a_model(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    assert invoke("run", P2R, "--db", db, "-o", str(tmp_path / "a.c"), "-q")[0] == 0
    code, _, err = invoke("run", SCARA, "--db", db, "-o", str(tmp_path / "b.c"), "-q")
    assert code == 0, err
    with Model(db, model="planar_2r") as m:
        assert m.info().n == 2 and m.status().reduced
    with Model(db, model="scara") as m:
        assert m.info().name == "scara" and m.status().reduced
    code, _, err = invoke("status", "--db", db)
    line = one_line_error(code, err)
    assert "2 models (planar_2r, scara)" in line and "--model" in line


def test_run_resumes_a_model_of_the_same_mechanism(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    with Model(db) as m:
        m.form(PUMA)
        m.redundant()
        m.choose()
    code, out, err = invoke("run", PUMA, "--db", db, "-o", str(tmp_path / "p.c"))
    assert code == 0, err
    assert "resumed the model already in the database" in out
    assert "Marked graph" in out
    with Model(db) as m:
        st_ = m.status()
        forms = [r["pass"] for r in st_.pass_log]
    assert forms.count("graph_form") == 1  # not formed again
    assert forms.count("redundant_operations") == 1
    assert st_.reduced and st_.phase["graph"] == "Reduced graph"
    # Run again: the model is reduced, it is only printed, and identically.
    first = (tmp_path / "p.c").read_text()
    code, out, err = invoke("run", PUMA, "--db", db, "-o", str(tmp_path / "p2.c"))
    assert code == 0, err
    assert "already reduced" in out
    assert (tmp_path / "p2.c").read_text() == first


# -- 9.3: a reduction never raises the operation count ------------------------------------


def _total(db: str) -> int:
    with Model(db) as m:
        return int(m.status().operations["total"])


def test_second_reduce_of_torso_does_not_raise_the_count(tmp_path: Path) -> None:
    db = str(tmp_path / "t.db")
    with Model(db) as m:
        m.form(str(EXAMPLES / "torso_two_arms.yaml"))
        first = m.reduce()
        assert first[-1].after.total <= first[0].before.total
        again = m.reduce()
        assert again[-1].after.total <= again[0].before.total
        assert again[-1].after.total == m.status().operations["total"]


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(2, 3), tree=st.booleans(),
       quantity=st.sampled_from([(), ("P",), ("H", "G"), ("C",)]))
def test_reduce_never_raises_the_count(tmp_path_factory: pytest.TempPathFactory, seed: int,
                                       n: int, tree: bool, quantity: tuple[str, ...]) -> None:
    """Property: on random serial and tree robots, a first reduce, a second reduce and a
    reduce of one quantity never leave the model costlier than they found it."""
    db = str(tmp_path_factory.mktemp("never") / "m.db")
    mech = samples.random_mechanism(seed, n, tree=tree)
    with Model(db) as m:
        m.form(mech)
        formed = _total(db)
        m.reduce()
        once = _total(db)
        assert once <= formed
        nonzero = {e.quantity for e in m.graph().elements}
        assume(not quantity or set(quantity) & nonzero)  # C of a 2-branch tree is zero
        m.reduce(quantities=quantity)
        twice = _total(db)
        assert twice <= once


# -- 9.5: -o writes regular files atomically, anything else as it is -----------------------


def test_output_dash_is_stdout_and_new_files_get_the_umask_mode(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    invoke("run", P2R, "--db", db, "-o", str(tmp_path / "a.c"), "-q")
    code, out, err = invoke("print", "--db", db, "--lang", "c", "-o", "-")
    assert code == 0 and "void planar_2r" in out
    assert not Path("-").exists()
    old = os.umask(0o022)
    try:
        target = tmp_path / "new.c"
        code, out, err = invoke("print", "--db", db, "--lang", "c", "-o", str(target))
        assert code == 0, err
    finally:
        os.umask(old)
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    target.chmod(0o600)
    invoke("print", "--db", db, "--lang", "c", "-o", str(target))
    assert stat.S_IMODE(target.stat().st_mode) == 0o600  # an existing file keeps its mode


def test_output_to_a_fifo_or_device_writes_into_it(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    invoke("run", P2R, "--db", db, "-o", str(tmp_path / "a.c"), "-q")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = subprocess.Popen(["cat", str(fifo)], stdout=subprocess.PIPE, text=True)
    code, out, err = invoke("print", "--db", db, "--lang", "c", "-o", str(fifo))
    assert code == 0, err
    got = reader.communicate(timeout=30)[0]
    assert "void planar_2r" in got
    assert stat.S_ISFIFO(fifo.stat().st_mode)  # still a FIFO, not replaced by a file
    code, out, err = invoke("print", "--db", db, "--lang", "c", "-o", "/dev/null")
    assert code == 0, err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


# -- 9.6: --complete with malformed requests -------------------------------------------------


@pytest.mark.parametrize("request_json, words", [
    ('{"q":[0.1,0.2],"independent":[1]}', "q must be a list of 3 numbers"),
    ('{"q":[0.1,0.2,0.3],"independent":1}', "independent must be a list"),
    ('{"q":[0.1,0.2,0.3],"independent":[7]}', "numbers 1..3"),
    ('{"q":"abc","independent":[1]}', "q must be a list"),
    ('[1, 2]', "--complete wants"),
])
def test_complete_with_malformed_requests(tmp_path: Path, request_json: str,
                                          words: str) -> None:
    db = str(tmp_path / "f.db")
    invoke("form", str(EXAMPLES / "fourbar.yaml"), "--db", db, "-q")
    code, _, err = invoke("eval", "--db", db, "--complete", request_json)
    assert words in one_line_error(code, err)


# -- 9.7: two reductions at once ---------------------------------------------------------------


def test_a_step_that_finds_the_model_moved_says_another_process_works_on_it(
        tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    with Model(db) as m:
        m.form(P2R)
        seen = (1, 0)  # what this process saw before it waited for the lock
        m.redundant()  # ... meanwhile "another process" ran redundant
        with pytest.raises(Exception) as exc:
            m.step("redundant", expect=seen)
    msg = str(exc.value)
    assert "another robosym process is working on this model" in msg
    assert "redundant_operations" in msg and "'Reduced graph'" in msg


def _steps_logged(db: str) -> int:
    """Rows of the pass log (graph_form and the steps finished so far), read without a lock."""
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=0.1) as c:
            return int(c.execute("SELECT count(*) FROM pass_log").fetchone()[0])
    except sqlite3.Error:
        return 0


Z1 = ROBOTS / "z1_description" / "urdf" / "z1.urdf"


@pytest.mark.skipif(not Z1.exists(), reason="example-robot-data's z1.urdf is missing")
def test_two_reduce_commands_at_once(tmp_path: Path) -> None:
    """The loser either waits in vain for the lock (busy) or finds the phase moved; both
    messages say another process works on the model and name its last finished step.  The
    second reduce starts once the first has finished a step of its own, so the two overlap
    (z1's reduce takes about 4 s after that, against a second process's start-up of about
    1 s: arm7's now ends in about 1 s; if the first one still finishes before the second has
    started, the pair is run again from a fresh model, up to five times)."""
    env = {**ENV, "ROBOSYM_BUSY_TIMEOUT": "2"}
    for attempt in range(5):
        db = str(tmp_path / f"m{attempt}.db")
        with Model(db) as m:
            m.form(str(Z1))
        a = subprocess.Popen([*CMD, "reduce", "--db", db, "-q"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while _steps_logged(db) < 2 and a.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        b = subprocess.Popen([*CMD, "reduce", "--db", db, "-q"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        ra, rb = a.communicate(timeout=300), b.communicate(timeout=300)
        if sorted([a.returncode, b.returncode]) != [0, 0]:
            break
    assert sorted([a.returncode, b.returncode]) == [0, 2], (ra, rb)
    loser = ra[1] if a.returncode else rb[1]
    assert "another robosym process is working on this model" in loser, loser
    assert "last finished step is" in loser, loser
    with Model(db) as m:
        assert m.status().reduced


# -- 9.8 / 9.9: status after a reduction, history per model ----------------------------------


def test_status_after_reduce_says_the_model_is_reduced(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    invoke("run", P2R, "--db", db, "-o", str(tmp_path / "a.c"), "-q")
    code, out, _ = invoke("status", "--db", db)
    assert "next: the model is reduced" in out and "robosym choose --quantity" in out
    invoke("form", P2R, "--db", db, "--replace", "-q")
    invoke("redundant", "--db", db, "-q")
    code, out, _ = invoke("status", "--db", db)
    assert "next: robosym choose" in out and "reduced" not in out.split("next:")[1].split("\n")[0]


def test_pass_log_is_kept_per_model(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    invoke("run", P2R, "--db", db, "-o", str(tmp_path / "a.c"), "-q")
    invoke("form", SCARA, "--db", db, "--model", "planar_2r", "--replace", "-q")
    with Model(db) as m:
        log = m.status().pass_log
    assert [r["pass"] for r in log] == ["graph_form"]
    invoke("destroy", "--db", db)
    invoke("form", P2R, "--db", db, "-q")
    with Model(db) as m:
        assert [r["pass"] for r in m.status().pass_log] == ["graph_form"]


# -- 9.10: input at the command line -----------------------------------------------------------


def test_a_directory_as_mechanism_is_one_line(tmp_path: Path) -> None:
    for command in ("form", "run"):
        code, _, err = invoke(command, str(tmp_path), "--db", str(tmp_path / "m.db"))
        assert "is a directory, not a mechanism file" in one_line_error(code, err)


def test_eval_with_qd_only_gives_the_velocity_torques(tmp_path: Path) -> None:
    import json

    import pinocchio as pin

    from tests.pinref import model_from_mechanism

    db = str(tmp_path / "m.db")
    invoke("run", PUMA, "--db", db, "-o", str(tmp_path / "a.c"), "-q")
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-2, 2, 6), rng.normal(size=6)
    code, out, err = invoke("eval", "--db", db, "--q", json.dumps(q.tolist()),
                            "--qd", json.dumps(qd.tolist()), "--json")
    assert code == 0, err
    res = json.loads(out)
    assert "P" not in res
    from robosym.loaders import load_mechanism

    model = model_from_mechanism(load_mechanism(PUMA))
    data = model.createData()
    v = pin.rnea(model, data, q, qd, np.zeros(6)) - pin.computeGeneralizedGravity(model, data, q)
    assert np.allclose(res["V"], v, atol=1e-9)


# -- 9.15 / 9.16: the run report ---------------------------------------------------------------


def test_run_report_names_its_quantities_and_shows_the_warnings(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    code, out, err = invoke("run", PUMA, "--db", db, "-o", str(tmp_path / "p.c"))
    assert code == 0, err
    assert "warning:" in err  # the PUMA's published parameters are not physically consistent
    with Model(db) as m:
        warnings = m.status().pass_log[0]["note"]
    assert warnings and warnings.split(";")[0].strip() in err
    assert "operations of C, G, H, P" in out
    with Model(db) as m:
        total = m.status().operations["total"]
    last = [ln for ln in out.splitlines() if ln.startswith("extraction_of_monomes")][-1]
    assert int(last.split()[-1]) == total


# -- 9.20 / 9.22: on a terminal -----------------------------------------------------------------


def _on_a_terminal(args: list[str], cwd: Path, timeout: float = 120) -> str:
    """Run robosym with stdin, stdout and stderr on a pseudo-terminal; return the screen."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([*CMD, *args], env=ENV, cwd=cwd, stdin=slave, stdout=slave,
                            stderr=slave, close_fds=True)
    os.close(slave)
    chunks = []
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        r, _, _ = select.select([master], [], [], 0.2)
        if r:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
        elif proc.poll() is not None:
            break
    proc.wait(timeout=10)
    os.close(master)
    assert proc.returncode == 0, b"".join(chunks).decode(errors="replace")
    return b"".join(chunks).decode(errors="replace")


def test_run_on_a_terminal_shows_progress_and_writes_the_code_to_a_file(tmp_path: Path) -> None:
    screen = _on_a_terminal(["run", PUMA, "--db", "p.db"], tmp_path)
    assert (tmp_path / "puma560.c").exists()
    assert "wrote the c code to puma560.c" in screen
    assert "void puma560" not in screen  # the code went to the file, not the terminal
    assert "…" in screen  # the progress line was shown
    # Every line that is printed starts clean: the progress line was cleared before it.
    for line in screen.replace("\r\n", "\n").split("\n"):
        visible = line.split("\r")[-1]
        assert "…" not in visible, repr(line)
    quiet = _on_a_terminal(["run", PUMA, "--db", "q.db", "-q"], tmp_path)
    assert "…" not in quiet and quiet.strip() == ""


def test_run_into_a_pipe_writes_the_code_to_a_file_and_no_progress(tmp_path: Path) -> None:
    """In a pipe as on a terminal, the code goes to MODEL.c; stdout carries the report."""
    p = subprocess.run([*CMD, "run", P2R, "--db", str(tmp_path / "m.db")], env=ENV,
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "void planar_2r" in (tmp_path / "planar_2r.c").read_text()
    assert "void planar_2r" not in p.stdout and "wrote the c code to planar_2r.c" in p.stdout
    assert "\r" not in p.stderr and "…" not in p.stderr
