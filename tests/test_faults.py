"""Faults around the database: SIGKILL at random moments of every step and a rerun,
Ctrl-C, a full disk, a read-only database, a second writer, and damaged / foreign / newer
database files.

Every command is run as a separate process (``python -m robosym`` with this checkout on
PYTHONPATH), the way a person runs it.  After each fault the database must pass
``PRAGMA integrity_check`` and ``foreign_key_check``, hold a valid phase and either be unchanged
or (after a rerun) be identical to the database of an uninterrupted run.

Set ``ROBOSYM_KILL_POINTS=N`` for N kill points per step (default 1) and
``ROBOSYM_KILL_SEED`` to replay a run; ``pytest -s`` prints the table of kill points.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import json
import os
import random
import resource
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from robosym.app import steps
from robosym.app.model import Model
from robosym.core import phases as ph
from tests.conftest import EXAMPLES, ROBOTS, ROOT, copy_db

ENV = {k: v for k, v in os.environ.items() if k not in ("ROBOSYM_DB", "ROBOSYM_BUSY_TIMEOUT")}
ENV.update({"PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
CMD = [sys.executable, "-m", "robosym"]
TORSO = str(EXAMPLES / "torso_two_arms.yaml")
ARM7 = str(EXAMPLES / "arm7.urdf")
Z1 = ROBOTS / "z1_description" / "urdf" / "z1.urdf"
PASSES = [st.command for st in steps.STEPS]  # redundant choose expand trig dedupe divide extract
# Columns that differ between two runs by their nature (clock times).
VOLATILE = {"created_at", "updated_at", "started_at", "finished_at", "seconds"}


# -- helpers ---------------------------------------------------------------------------------


def rs(*args: str, env: dict[str, str] | None = None, timeout: float = 120,
       preexec_fn: Callable[[], None] | None = None, cwd: str | None = None
       ) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CMD, *args], env={**ENV, **(env or {})}, capture_output=True,
                          text=True, timeout=timeout, preexec_fn=preexec_fn, cwd=cwd)


def assert_clean_error(p: subprocess.CompletedProcess[str], *words: str) -> str:
    """Exit 2, exactly one line on stderr starting 'robosym: error:', no traceback."""
    err = p.stderr.strip()
    assert p.returncode == 2, (p.returncode, p.stdout[-500:], err[-2000:])
    assert "Traceback" not in p.stderr, err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("robosym: error: "), err
    for w in words:
        assert w.lower() in err.lower(), (w, err)
    return err


def checked(db: str | Path) -> sqlite3.Connection:
    con = sqlite3.connect(str(db))
    assert con.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
    assert con.execute("PRAGMA foreign_key_check").fetchall() == []
    return con


def fingerprint(db: str | Path) -> dict[str, str]:
    """Integrity + FK check, then one SHA-256 per table over all rows (volatile clock columns
    left out), ordered by every column: equal fingerprints = equal model and pass log."""
    con = checked(db)
    try:
        out = {}
        tables = [r[0] for r in con.execute(
            "SELECT name FROM sqlite_master WHERE type='table' AND name NOT LIKE 'sqlite_%' "
            "ORDER BY name")]
        for tbl in tables:
            cols = [r[1] for r in con.execute(f'PRAGMA table_info("{tbl}")')
                    if r[1] not in VOLATILE]
            sel = ", ".join(f'"{c}"' for c in cols)
            h = hashlib.sha256()
            for row in con.execute(f'SELECT {sel} FROM "{tbl}" ORDER BY {sel}'):
                h.update(repr(row).encode())
            out[tbl] = h.hexdigest()
        return out
    finally:
        con.close()


def phases_of(db: str | Path) -> tuple[int, int]:
    con = sqlite3.connect(str(db))
    try:
        g = con.execute("SELECT phase FROM calculating_graph").fetchone()
        e = con.execute("SELECT phase FROM analytic_expressions").fetchone()
    finally:
        con.close()
    return (g[0] if g else ph.NO_GRAPH, e[0] if e else ph.NO_EXPRESSIONS)


def assert_valid_phase(db: str | Path) -> tuple[int, int]:
    g, e = phases_of(db)
    assert g in ph.GRAPH_PHASE_NAMES and e in ph.EXPRESSION_PHASE_NAMES, (g, e)
    return g, e


def writer_active(db: str | Path) -> bool:
    """True when another connection holds the write lock (a write transaction is open)."""
    con = sqlite3.connect(str(db), timeout=0, isolation_level=None)
    try:
        con.execute("BEGIN IMMEDIATE")
        con.execute("ROLLBACK")
        return False
    except sqlite3.OperationalError as exc:
        if "locked" in str(exc) or "busy" in str(exc):
            return True
        raise
    finally:
        con.close()


def wait_for_writer(proc: subprocess.Popen[Any], db: str, timeout: float = 60) -> bool:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end and proc.poll() is None:
        if writer_active(db):
            return True
        time.sleep(0.002)
    return False


def graph_values(db: str, seed: int) -> dict[str, np.ndarray]:
    """H, C, G (, P) of the stored graph at random states (robosym.evaluation.evaluate.Plan)."""
    from robosym.db import store
    from robosym.db.database import open_engine, transaction
    from robosym.evaluation.evaluate import Plan
    from robosym.evaluation.states import make_state

    engine = open_engine(db, write=False)
    try:
        with transaction(engine) as s:
            info = store.require_model(s)
            g = store.load_graph(s, info.graph_id)
    finally:
        engine.dispose()
    rng = np.random.default_rng(seed)
    n, k = info.n, info.n_constraints
    state = make_state(n, k, rng.uniform(-np.pi, np.pi, (3, n)), rng.normal(size=(3, n)),
                       rng.normal(size=(3, n)), rng.normal(size=(3, k)) if k else None)
    return Plan(g).evaluate(n, k, state, dict(info.options["parameters"]))


def assert_same_values(db: str, ref: str, seed: int = 7) -> None:
    a, b = graph_values(db, seed), graph_values(ref, seed)
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key]), key


def batched_commands() -> set[str]:
    """Passes written in checkpointed batches (several transactions), if any."""
    return {st.command for st in steps.STEPS if st.batched is not None}


@pytest.fixture(scope="module")
def torso_src(tmp_path_factory: pytest.TempPathFactory) -> str:
    """torso_two_arms formed once (phase Starting graph); tests work on copies."""
    db = str(tmp_path_factory.mktemp("torso") / "torso.db")
    with Model(db) as m:
        m.form(TORSO)
    return db


@pytest.fixture
def torso_db(torso_src: str, tmp_path: Path) -> str:
    return copy_db(torso_src, tmp_path / "torso.db")


# -- SIGKILL at random moments of every step, then the rerun -------------------------------


@dataclass
class Step:
    name: str
    args: list[str]  # without --db
    before: str = ""  # snapshot of the database before the step
    after: str = ""  # ... and after an uninterrupted run of it
    seconds: float = 0.0  # wall time of the uninterrupted run (process start to exit)


@dataclass
class KillPoint:
    step: str
    delay: float
    hit: bool = False  # the process was still running when SIGKILL was sent
    in_transaction: bool = False  # ... and held the write lock
    left: str = ""  # state left by the kill: 'unchanged', 'checkpointed' or 'output partial'
    rerun_seconds: float = 0.0


def _steps(tmp: Path, mechanism: str = ARM7) -> list[Step]:
    out_c = str(tmp / "model.c")
    return ([Step("form", ["form", mechanism, "-q"])]
            + [Step(c, [c, "-q"]) for c in PASSES]
            + [Step("print", ["print", "--lang", "c", "-o", out_c])])


def _reference(tmp: Path, mechanism: str) -> tuple[list[Step], bytes, Path]:
    """The uninterrupted run of ``mechanism``, one step per process, with a snapshot of the
    database before and after every step and the wall time of each."""
    db = str(tmp / "ref.db")
    assert rs("init", "--db", db).returncode == 0
    steps = _steps(tmp, mechanism)
    for k, st in enumerate(steps):
        st.before = copy_db(db, tmp / f"s{k}_before.db")
        t0 = time.monotonic()
        p = rs(*st.args, "--db", db, timeout=600)
        st.seconds = time.monotonic() - t0
        assert p.returncode == 0, (st.name, p.stderr)
        st.after = copy_db(db, tmp / f"s{k}_after.db")
    return steps, (tmp / "model.c").read_bytes(), tmp


@pytest.fixture(scope="module")
def arm7_reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[Step], bytes, Path]:
    """:func:`_reference` of arm7.urdf."""
    return _reference(tmp_path_factory.mktemp("arm7ref"), ARM7)


@pytest.fixture(scope="module")
def z1_reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[Step], bytes, Path]:
    """:func:`_reference` of example-robot-data's z1, whose reduce holds its write lock for
    seconds at a time (its trig pass about 1.4 s), where arm7's whole reduce takes about 1 s."""
    if not Z1.exists():
        pytest.skip("example-robot-data's z1.urdf is missing")
    return _reference(tmp_path_factory.mktemp("z1ref"), str(Z1))


def _kill_and_rerun(st: Step, kp: KillPoint, work: Path, ref_c: bytes,
                    batched: set[str]) -> KillPoint:
    db = copy_db(st.before, work / "k.db")
    args = [a if not a.endswith("model.c") else str(work / "model.c") for a in st.args]
    before_fp = fingerprint(db)
    before_phase = phases_of(db)
    proc = subprocess.Popen([*CMD, *args, "--db", db], env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    time.sleep(kp.delay)
    if proc.poll() is None:
        kp.hit = True
        kp.in_transaction = writer_active(db)
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc.stderr.close()  # type: ignore[union-attr]
    # What the kill left: a consistent database in a valid phase.
    assert_valid_phase(db)
    left = fingerprint(db)
    if kp.hit:
        if st.name == "print":
            out = work / "model.c"
            kp.left = ("no output" if not out.exists() else
                       "output complete" if out.read_bytes() == ref_c else "output partial")
            if out.exists():
                assert ref_c.startswith(out.read_bytes())  # a prefix, never garbage
            assert left == before_fp
        elif left == before_fp:
            kp.left = "unchanged"
        elif left == fingerprint(st.after):
            kp.left = "committed"  # killed after its commit, while exiting
        else:
            # Only a pass written in checkpointed batches may leave committed progress, and
            # never a phase move: the step is still to be run.
            assert st.name in batched, f"SIGKILL during {st.name} left a partial step"
            assert phases_of(db) == before_phase
            kp.left = "checkpointed"
    # The rerun finishes the step; the result is the uninterrupted run's.
    t0 = time.monotonic()
    p = subprocess.run([*CMD, *args, "--db", db], env=ENV, capture_output=True, text=True,
                       timeout=600)
    kp.rerun_seconds = time.monotonic() - t0
    if not kp.hit or kp.left == "committed":
        # It had finished: rerunning a finished step is refused by its phase (exit 2, one
        # line) or, for print, done again identically.
        assert p.returncode in (0, 2), p.stderr
        if p.returncode == 2:
            assert_clean_error(p)
    else:
        assert p.returncode == 0, p.stderr
    assert fingerprint(db) == fingerprint(st.after), st.name
    if st.name == "print":
        assert (work / "model.c").read_bytes() == ref_c
    if st.name in ("form", "extract"):
        assert_same_values(db, st.after)
    return kp


@pytest.mark.slow
def test_sigkill_at_random_moments_of_every_step_then_rerun(
        arm7_reference: tuple[list[Step], bytes, Path]) -> None:
    steps, ref_c, tmp = arm7_reference
    seed = int(os.environ.get("ROBOSYM_KILL_SEED", random.randrange(2**32)))
    per_step = int(os.environ.get("ROBOSYM_KILL_POINTS", "1"))
    rng = random.Random(seed)
    batched = batched_commands()
    jobs: list[tuple[Step, KillPoint, Path]] = []
    for st in steps:
        for i in range(per_step):  # stratified over the step's measured duration
            u = (i + rng.uniform(0.1, 0.9)) / per_step
            work = tmp / f"kill_{st.name}_{i}"
            work.mkdir(exist_ok=True)
            jobs.append((st, KillPoint(st.name, round(u * st.seconds, 3)), work))
    with ThreadPoolExecutor(max_workers=2) as pool:
        done = list(pool.map(lambda j: _kill_and_rerun(j[0], j[1], j[2], ref_c, batched),
                             jobs))
    print(f"\nkill points (seed {seed}):")
    print(f"{'step':10} {'step s':>7} {'kill at':>8} {'hit':>4} {'in txn':>6} "
          f"{'left':>16} {'rerun s':>8}")
    for st in steps:
        for kp in (k for k in done if k.step == st.name):
            print(f"{kp.step:10} {st.seconds:7.2f} {kp.delay:8.2f} {kp.hit!s:>4} "
                  f"{kp.in_transaction!s:>6} {kp.left:>16} {kp.rerun_seconds:8.2f}")
    hits = sum(k.hit for k in done)
    print(f"{hits} of {len(done)} kill points hit a running process, "
          f"{sum(k.in_transaction for k in done)} inside its write transaction")
    assert hits >= len(done) // 2


def test_sigkill_during_form_into_a_new_file_then_rerun(tmp_path: Path) -> None:
    """`form` creates the database when there is none.  A kill at any moment leaves no file,
    or a file the rerun of `form` completes to the uninterrupted model (init_database builds
    the file under a temporary name and renames it into place)."""
    ref = str(tmp_path / "ref.db")
    assert rs("form", TORSO, "--db", ref, "-q").returncode == 0
    t0 = time.monotonic()
    assert rs("form", TORSO, "--db", str(tmp_path / "t.db"), "-q").returncode == 0
    seconds = time.monotonic() - t0
    rng = random.Random(int(os.environ.get("ROBOSYM_KILL_SEED", "11")))
    outcomes = []
    for i in range(2):
        db = str(tmp_path / f"k{i}.db")
        proc = subprocess.Popen([*CMD, "form", TORSO, "--db", db, "-q"], env=ENV)
        time.sleep(rng.uniform(0.2, 0.9) * seconds)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if Path(db).exists():
            checked(db).close()
        p = rs("form", TORSO, "--db", db, "-q")
        if p.returncode == 2 and "already holds" in p.stderr:
            outcomes.append("had finished")
        else:
            assert p.returncode == 0, p.stderr
            outcomes.append("rerun completed")
        assert fingerprint(db).keys() == fingerprint(ref).keys()
        assert_same_values(db, ref)
    print("\nform into a new file, kill outcomes:", outcomes)


def test_form_after_a_kill_inside_init_database(tmp_path: Path) -> None:
    """A file with no tables (what an interrupted init of an older robosym left) holds
    nothing to lose: form initialises it."""
    db = tmp_path / "m.db"
    con = sqlite3.connect(db, isolation_level=None)  # what init_database has done by then
    con.execute("PRAGMA journal_mode=WAL")
    con.close()
    p = rs("form", TORSO, "--db", str(db), "-q")
    assert p.returncode == 0, p.stderr


def test_a_file_without_tables_gets_a_clear_error(tmp_path: Path) -> None:
    db = tmp_path / "m.db"
    con = sqlite3.connect(db, isolation_level=None)
    con.execute("PRAGMA journal_mode=WAL")
    con.close()
    before = db.read_bytes()
    assert_clean_error(rs("status", "--db", str(db)), "not a robosym database")
    assert db.read_bytes() == before


# -- Ctrl-C ---------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["redundant", "reduce"])
def test_ctrl_c_during_a_pass_ends_it_cleanly(torso_db: str, tmp_path: Path,
                                              command: str) -> None:
    """Ctrl-C while a step holds the write lock: one line, exit 130, and the line is true
    whenever the signal lands — either the interrupted step wrote nothing (the database is
    as before that step) or the line says that the step had completed, naming the phase the
    database is really in.  Running the same command again finishes the job."""
    pristine = copy_db(torso_db, tmp_path / "pristine.db")
    before = fingerprint(pristine)
    for _attempt in range(3):
        copy_db(pristine, torso_db)
        proc = subprocess.Popen([*CMD, command, "--db", torso_db], env=ENV,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        caught = wait_for_writer(proc, torso_db)
        if caught:
            proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
        if caught and proc.returncode == 130:
            break
    else:
        pytest.skip("the command always finished before its write lock was seen")
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert "interrupted" in line and "again" in line, line
    graph_phase, expr_phase = phases_of(torso_db)
    assert f"phase '{ph.describe(graph_phase, expr_phase)}'" in line, line
    if "nothing of it was written" in line:
        step = line.split("during '")[1].split("'")[0]
        assert steps.get(step).transition.source == (graph_phase, expr_phase), line
        if command == "redundant":
            assert fingerprint(torso_db) == before
    else:
        assert "had completed" in line or "between steps" in line, line
    assert rs(command, "--db", torso_db, "-q").returncode == 0
    assert phases_of(torso_db)[0] == ph.REDUCED_GRAPH


def test_the_mappers_are_configured_before_any_transaction() -> None:
    """SQLAlchemy configures mappers lazily, on the first ORM query: in robosym that query
    runs inside a write transaction, and a Ctrl-C landing in the configuration leaves a
    property half-built ("AttributeError: strategy" on every later query), so the
    interrupted command could not read where the model stands.  Importing the schema
    configures every mapper, before any transaction (checked in a fresh interpreter)."""
    probe = ("import robosym.db.schema as s; "
             "print(all(m.configured for m in s.Base.registry.mappers), "
             "len(s.Base.registry.mappers))")
    out = subprocess.run([sys.executable, "-c", probe], env=ENV, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out[0] == "True" and int(out[1]) > 10, out


def test_ctrl_c_at_start_up_prints_one_line(tmp_path: Path) -> None:
    """A SIGINT that arrives while robosym is still importing its libraries.

    A signal that lands before the interpreter has reached robosym's entry point (Python's
    own start-up: site, .pth files) is Python's to report, not robosym's: such a try is
    recognised by a traceback without a frame in the robosym package and made again later,
    so the test does not depend on how loaded the machine is."""
    landed = 0
    delay = 0.05
    for _ in range(12):
        proc = subprocess.Popen([*CMD, "status", "--db", str(tmp_path / "none.db")], env=ENV,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
        if "Traceback" in err and "/robosym/" not in err:
            delay *= 1.5  # before robosym started: try later
            continue
        assert "Traceback" not in err, err
        assert len(err.strip().splitlines()) <= 1, err
        assert proc.returncode in (130, 2), (proc.returncode, err)
        landed += 1
        if landed == 2:
            break
        delay *= 2
    assert landed >= 1, "every SIGINT landed before robosym's entry point"


# -- a full disk -----------------------------------------------------------------------------


def _mount_tmpfs(where: Path, size: str) -> bool:
    where.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                       capture_output=True)
    return p.returncode == 0


def _umount(where: Path) -> None:
    subprocess.run(["umount", "-l", str(where)], capture_output=True)


@contextlib.contextmanager
def small_space(tmp_path: Path, how: str, size_kb: int) -> Iterator[tuple[Path, Any]]:
    """A directory with little room: a tmpfs of ``size_kb`` (root, mount allowed) or, with
    ``rlimit``, a preexec_fn that caps the size of any file the child writes (SIGXFSZ
    ignored so that writes fail with EFBIG)."""
    where = tmp_path / "small"
    if how == "tmpfs":
        if not _mount_tmpfs(where, f"{size_kb}k"):
            pytest.skip("cannot mount a tmpfs here (not root, or not permitted)")
        try:
            yield where, None
        finally:
            _umount(where)
    else:
        where.mkdir()
        limit = size_kb * 1024

        def cap() -> None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

        yield where, cap


def _fill(where: Path, leave: int = 0) -> Path:
    """Fill the filesystem of ``where``; then free ``leave`` bytes."""
    filler = where / "filler"
    chunk = b"\0" * 4096
    with open(filler, "wb", buffering=0) as fh:
        try:
            while True:
                fh.write(chunk)
        except OSError as exc:
            assert exc.errno in (errno.ENOSPC, errno.EDQUOT)
    if leave:
        os.truncate(filler, max(0, filler.stat().st_size - leave))
    return filler


@pytest.mark.parametrize("how", ["tmpfs", "rlimit"])
def test_form_on_a_full_disk(tmp_path: Path, how: str) -> None:
    # room for the empty schema (init, ~140 KB and its WAL) but not for the formed torso
    with small_space(tmp_path, how, 345 if how == "tmpfs" else 128) as (where, cap):
        db = str(where / "m.db")
        assert rs("init", "--db", db).returncode == 0
        before = fingerprint(db)
        p = rs("form", TORSO, "--db", db, preexec_fn=cap)
        assert_clean_error(p)
        assert any(w in p.stderr for w in ("full", "disk", "too large")), p.stderr
        assert fingerprint(db) == before
        assert_valid_phase(db)


def test_init_on_a_full_disk_leaves_nothing(tmp_path: Path) -> None:
    """The schema fits in the file but its WAL cannot be checkpointed into it: init said
    'created' and left a malformed file; it must refuse in one line and leave no file."""
    with small_space(tmp_path, "tmpfs", 250) as (where, _cap):
        p = rs("init", "--db", str(where / "m.db"))
        assert_clean_error(p)
        assert "full" in p.stderr, p.stderr
        assert sorted(x.name for x in where.iterdir()) == []


@pytest.mark.parametrize("how,leave", [("tmpfs", 0), ("tmpfs", 64 * 1024), ("rlimit", 0)])
def test_reduce_on_a_full_disk(torso_src: str, tmp_path: Path, how: str, leave: int) -> None:
    with small_space(tmp_path, how, 4096 if how == "tmpfs" else 8) as (where, cap):
        db = copy_db(torso_src, where / "m.db")
        before = fingerprint(db)
        if how == "tmpfs":
            _fill(where, leave)
        for command in ("reduce",):
            p = rs(command, "--db", db, preexec_fn=cap)
            assert_clean_error(p)
            assert any(w in p.stderr for w in ("full", "disk", "I/O")), p.stderr
        if how == "tmpfs":
            (where / "filler").unlink()
        assert fingerprint(db) == before
        # With room again the same command works.
        assert rs("redundant", "--db", db, "-q").returncode == 0




# -- a read-only database --------------------------------------------------------------------


def _drop_dac_override() -> None:
    """preexec_fn for root: drop CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH and CAP_FOWNER from
    the bounding set, so that the permission bits bind as for any user after exec."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2, 3):
        if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            os._exit(97)


@pytest.mark.parametrize("how", ["chmod", "ro-mount"])
def test_read_only_database(torso_src: str, tmp_path: Path, how: str) -> None:
    src = torso_src
    pre = None
    if how == "chmod":
        d = tmp_path / "ro"
        d.mkdir()
        db = copy_db(src, d / "m.db")
        os.chmod(db, 0o444)
        os.chmod(d, 0o555)
        if os.geteuid() == 0:
            pre = _drop_dac_override
            if rs("--version", preexec_fn=pre).returncode == 97:
                pytest.skip("cannot drop CAP_DAC_OVERRIDE here")
    else:
        d = tmp_path / "rofs"
        if not _mount_tmpfs(d, "4m"):
            pytest.skip("cannot mount a tmpfs here")
        db = copy_db(src, d / "m.db")
        if subprocess.run(["mount", "-o", "remount,ro", str(d)]).returncode != 0:
            _umount(d)
            pytest.skip("cannot remount read-only")
    try:
        before = Path(db).read_bytes()
        for args in (["form", TORSO, "--replace"], ["reduce"]):
            assert_clean_error(rs(*args, "--db", db, preexec_fn=pre), "read-only")
        # A reader either works or says in one line why it cannot.
        p = rs("status", "--db", db, preexec_fn=pre)
        if p.returncode != 0:
            assert_clean_error(p)
        assert Path(db).read_bytes() == before
        assert not Path(db + "-wal").exists() or Path(db + "-wal").stat().st_size == 0
    finally:
        if how == "chmod":
            os.chmod(d, 0o755)
            os.chmod(db, 0o644)
        else:
            _umount(d)


# -- concurrency -----------------------------------------------------------------------------


@contextlib.contextmanager
def held_write_lock(db: str) -> Iterator[sqlite3.Connection]:
    """Another writer: BEGIN IMMEDIATE and an uncommitted change, rolled back at the end."""
    con = sqlite3.connect(db, isolation_level=None)
    con.execute("BEGIN IMMEDIATE")
    con.execute("UPDATE calculating_graph SET phase = phase")
    con.execute("DELETE FROM model_element")
    try:
        yield con
    finally:
        con.execute("ROLLBACK")
        con.close()


def _states_file(tmp_path: Path, n: int) -> str:
    rng = np.random.default_rng(3)
    f = tmp_path / "states.json"
    f.write_text(json.dumps([{"q": rng.uniform(-3, 3, n).tolist()} for _ in range(3)]))
    return str(f)


def test_second_writer_waits_for_the_busy_timeout_then_says_busy(torso_db: str,
                                                                tmp_path: Path) -> None:
    before = fingerprint(torso_db)
    states = _states_file(tmp_path, 7)
    with held_write_lock(torso_db):
        for args in (["redundant"], ["form", TORSO, "--replace"]):
            t0 = time.monotonic()
            p = rs(*args, "--db", torso_db, env={"ROBOSYM_BUSY_TIMEOUT": "1"})
            waited = time.monotonic() - t0
            assert_clean_error(p, "busy")
            assert waited >= 1.0, waited
        # Readers are not blocked by the writer and see the last committed model.
        st = rs("status", "--db", torso_db, "--json")
        assert st.returncode == 0, st.stderr
        assert json.loads(st.stdout)["phase"]["graph"] == "Starting graph"
        assert rs("eval", "--db", torso_db, "--states", states, "--json").returncode == 0
        pr = rs("print", "--db", torso_db, "--lang", "c")
        assert pr.returncode == 0 and "H" in pr.stdout, pr.stderr
    assert fingerprint(torso_db) == before
    assert rs("redundant", "--db", torso_db, "-q").returncode == 0


@pytest.mark.slow
def test_readers_work_while_reduce_writes(z1_reference: tuple[list[Step], bytes, Path],
                                          tmp_path: Path) -> None:
    """`reduce` of the formed z1 (write transactions of up to about 1.4 s); status, eval and
    print run meanwhile; then the writer is SIGKILLed, which must leave one of the states of
    the uninterrupted run."""
    steps, _ref_c, _tmp = z1_reference
    by_name = {st.name: st for st in steps}
    states = _states_file(tmp_path, 7)
    overlapped = {"status": 0, "eval": 0, "print": 0}
    readers = (("status", ["status", "--json"]),
               ("eval", ["eval", "--states", states, "--json"]),
               ("print", ["print", "--lang", "text"]))
    # A reader's start-up is about a second: a writer that finishes before every reader has
    # overlapped it is started again from the same copy, up to twelve times, and only the
    # readers that have not overlapped it yet run again.
    for attempt in range(12):
        db = copy_db(by_name["redundant"].before, tmp_path / f"m{attempt}.db")
        writer = subprocess.Popen([*CMD, "reduce", "--db", db, "-q"], env=ENV,
                                  stderr=subprocess.PIPE, text=True)
        assert wait_for_writer(writer, db), "reduce never held the write lock"
        try:
            while writer.poll() is None and min(overlapped.values()) < 1:
                for name, args in readers:
                    if overlapped[name]:
                        continue
                    locked_at_start = writer_active(db)
                    p = rs(*args, "--db", db, env={"ROBOSYM_BUSY_TIMEOUT": "1"})
                    if name == "print" and p.returncode == 2:
                        # Mid-reduction the committed phase is not printable: a phase error.
                        assert_clean_error(p, "phase")
                    else:
                        assert p.returncode == 0, (name, p.stderr)
                    if locked_at_start and writer_active(db):
                        overlapped[name] += 1
        finally:
            writer.send_signal(signal.SIGKILL)
            writer.communicate(timeout=60)
        if min(overlapped.values()) >= 1:
            break
    assert min(overlapped.values()) >= 1, overlapped
    # What the kill left: a state of the step-by-step run, or one of reduce's second round
    # (P alone), which the step-by-step run does not have; either way a valid phase from
    # which `reduce` resumes to the model an uninterrupted `reduce` gives.
    states_of_the_run = [fingerprint(st.after) for st in steps[1:8]]
    if fingerprint(db) not in [fingerprint(by_name["redundant"].before), *states_of_the_run]:
        assert_valid_phase(db)
        ref = copy_db(by_name["redundant"].before, tmp_path / "uninterrupted.db")
        assert rs("reduce", "--db", ref, "-q").returncode == 0
        assert rs("reduce", "--db", db, "-q").returncode == 0
        printed = [rs("print", "--lang", "c", "--db", d).stdout for d in (db, ref)]
        assert printed[0] == printed[1]


def test_eval_of_one_state_is_a_writer(torso_db: str) -> None:
    """`eval --q` writes the values of one state into the database (num_values), so while
    another writer holds the lock it is a second writer: busy, one line, after the timeout."""
    with held_write_lock(torso_db):
        p = rs("eval", "--db", torso_db, "--q", json.dumps([0.1] * 7),
               env={"ROBOSYM_BUSY_TIMEOUT": "1"})
    assert_clean_error(p, "busy")


# -- damaged, foreign and newer databases ----------------------------------------------------


def _damage(kind: str, src: str, dst: Path) -> None:
    data = bytearray(Path(src).read_bytes())
    mid = len(data) // 2
    if kind == "text file":
        data = bytearray(b"this is not a database\n" * 200)
    elif kind == "empty sqlite":
        data = bytearray()
        con = sqlite3.connect(dst)
        con.execute("CREATE TABLE notes(x)")
        con.execute("INSERT INTO notes VALUES ('hello')")
        con.commit()
        con.close()
        return
    elif kind == "truncated":
        data = data[:mid]
    elif kind == "overwritten middle":
        data[mid:mid + 8192] = random.Random(5).randbytes(8192)
    elif kind == "zeroed pages":
        data[4096:4096 * 4] = bytes(3 * 4096)
    elif kind == "bad header":
        data[16:24] = b"\xff" * 8
    dst.write_bytes(bytes(data))
    if kind == "newer revision":
        con = sqlite3.connect(dst)
        con.execute("UPDATE alembic_version SET version_num = 'ffff_from_the_future'")
        con.commit()
        con.close()


DAMAGE = ["text file", "empty sqlite", "truncated", "overwritten middle", "zeroed pages",
          "bad header", "newer revision"]
EXPECT = {"text file": "not an SQLite database", "empty sqlite": "not a robosym database",
          "truncated": "damaged", "overwritten middle": "damaged", "zeroed pages": "damaged",
          "bad header": "", "newer revision": "newer"}


@pytest.mark.parametrize("kind", DAMAGE)
def test_damaged_foreign_or_newer_database(torso_src: str, tmp_path: Path, kind: str) -> None:
    """In-process through the CLI (fast): every command one line, exit 2, file unchanged."""
    from click.testing import CliRunner

    from robosym.interface.cli import cli

    db = tmp_path / "m.db"
    _damage(kind, torso_src, db)
    before = db.read_bytes()
    states = _states_file(tmp_path, 7)
    runner = CliRunner()
    for args in (["status"], ["reduce"], ["redundant"], ["form", TORSO, "--replace"],
                 ["eval", "--states", states], ["print"], ["destroy"], ["upgrade"]):
        res = runner.invoke(cli, [*args, "--db", str(db)])
        assert isinstance(res.exception, SystemExit), (args, res.exception, res.stderr)
        assert res.exit_code == 2, (args, res.stdout, res.stderr)
        err = res.stderr.strip()
        assert len(err.splitlines()) == 1 and err.startswith("robosym: error:"), (args, err)
        assert EXPECT[kind].lower() in err.lower(), (args, err)
        assert db.read_bytes() == before, args


@pytest.mark.parametrize("kind", ["overwritten middle", "newer revision", "text file"])
def test_damaged_database_through_a_process(torso_src: str, tmp_path: Path,
                                            kind: str) -> None:
    db = tmp_path / "m.db"
    _damage(kind, torso_src, db)
    before = db.read_bytes()
    assert_clean_error(rs("reduce", "--db", str(db)), EXPECT[kind])
    assert db.read_bytes() == before
