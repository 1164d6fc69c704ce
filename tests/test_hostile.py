"""Hostile input: every mechanism file either loads or is refused with one
robosym.errors.InputError line — through the CLI exit 2, no traceback, no database written.

The corpus is tests/hostile/ (billion laughs, external entities, DTDs, YAML python tags, alias
and merge-key bombs, 1e300 masses, deep nesting, SQL in names, bad encodings); the rest is
generated here: random bytes and random mutations of the example files (hypothesis), and a
chain of 10^6 links.
"""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robosym.errors import InputError
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests.conftest import EXAMPLES, ROOT

HOSTILE = Path(__file__).resolve().parent / "hostile"
ENV = {k: v for k, v in os.environ.items() if k != "ROBOSYM_DB"}
ENV["PYTHONPATH"] = str(ROOT)
CMD = [sys.executable, "-m", "robosym"]

# file -> a word of the expected one-line error, or None: the file loads and forms.
CORPUS: dict[str, str | None] = {
    "billion_laughs.urdf": "DTD",
    "external_entity_passwd.urdf": "DTD",
    "external_parameter_entity.urdf": "DTD",
    "dtd_only.urdf": "DTD",
    "xinclude_passwd.urdf": None,  # ElementTree does not process XInclude: just ignored
    "deep_nesting.urdf": "",
    "utf16.urdf": "UTF-8",
    "masses_1e300.urdf": "exceeds the limit",
    "sql_names.urdf": None,
    "python_object_apply.yaml": "could not determine a constructor",
    "python_new_subprocess.yaml": "could not determine a constructor",
    "python_name.yaml": "could not determine a constructor",
    "alias_bomb.yaml": "more than",
    "merge_key_bomb.yaml": "more than",
    "masses_1e300.yaml": "exceeds the limit",
    "masses_1e300.json": "exceeds the limit",
    "mass_overflow.yaml": "not a finite number",
    "big_integer.yaml": "",
    "odd_tags.yaml": "not of type",
    "nul_bytes.yaml": "YAML",
    "deep_nesting_flow.yaml": "",
    "deep_nesting.json": "nested too deeply",
    "lone_surrogate.json": "",
    "sql_names.yaml": None,
}
KNOWN_HANGS = {"recursive_alias.yaml"}  # see test_recursive_alias_is_refused_fast


def test_the_corpus_is_listed() -> None:
    assert {p.name for p in HOSTILE.iterdir()} == set(CORPUS) | KNOWN_HANGS


def _one_line_exit_2(res, db: Path) -> str:  # type: ignore[no-untyped-def]
    assert isinstance(res.exception, SystemExit), (res.exception, res.stderr)
    assert res.exit_code == 2, (res.stdout, res.stderr)
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and err.startswith("robosym: error: "), err
    assert "Traceback" not in err
    assert not db.exists(), "a refused mechanism must not create the database"
    return err


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_hostile_file_through_the_cli(name: str, tmp_path: Path,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # a python tag that ran would leave its marker here
    db = tmp_path / "m.db"
    t0 = time.monotonic()
    res = CliRunner().invoke(cli, ["form", str(HOSTILE / name), "--db", str(db), "-q"])
    seconds = time.monotonic() - t0
    want = CORPUS[name]
    if want is None:
        assert res.exit_code == 0, (res.stderr, res.exception)
        assert db.exists()
    else:
        err = _one_line_exit_2(res, db)
        assert want.lower() in err.lower(), err
        assert name in err
        assert "root:" not in err  # nothing of /etc/passwd is echoed
    assert not (tmp_path / "robosym_pwned_marker").exists()
    assert seconds < 30, seconds


@pytest.mark.parametrize("name", ["billion_laughs.urdf", "external_entity_passwd.urdf",
                                  "python_object_apply.yaml", "alias_bomb.yaml"])
def test_hostile_file_through_a_process(name: str, tmp_path: Path) -> None:
    db = tmp_path / "m.db"
    p = subprocess.run([*CMD, "form", str(HOSTILE / name), "--db", str(db)], env=ENV,
                       cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert not db.exists()
    assert not (tmp_path / "robosym_pwned_marker").exists()


def test_xinclude_does_not_read_the_included_file(tmp_path: Path) -> None:
    m = load_mechanism(HOSTILE / "xinclude_passwd.urdf")
    assert m.name == "r" and m.joint_names == ["j1"]
    assert "/bin/" not in m.source_text


# -- SQL in names ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["sql_names.yaml", "sql_names.urdf"])
def test_sql_in_names_is_just_text(name: str, tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    for args in (["form", str(HOSTILE / name)], ["redundant"], ["status", "--json"]):
        p = subprocess.run([*CMD, *args, "--db", db, "-q"] if args[0] != "status" else
                           [*CMD, *args, "--db", db], env=ENV, capture_output=True, text=True,
                           timeout=120)
        assert p.returncode == 0, (args, p.stderr)
    mech = load_mechanism(HOSTILE / name)
    con = sqlite3.connect(db)
    tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"graph_variable", "graph_addend", "mechanism"} <= tables
    assert con.execute("SELECT count(*) FROM graph_variable").fetchone()[0] > 0
    stored_name, joints = con.execute("SELECT name, joint_names FROM mechanism").fetchone()
    assert stored_name == mech.name and "DROP TABLE" in stored_name
    assert json.loads(joints) == mech.joint_names
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    con.close()


# -- fuzzing ---------------------------------------------------------------------------------

EXAMPLE_FILES = sorted(p for p in EXAMPLES.iterdir() if p.suffix in (".yaml", ".json", ".urdf"))
EXAMPLE_TEXT = {p.name: p.read_bytes() for p in EXAMPLE_FILES}
TOKENS = [b"&a ", b"*a", b"<<: *a", b"!!python/object/apply:os.system [ls]", b"<!DOCTYPE r>",
          b"&lol;", b"1e400", b"-1", b"nan", b".inf", b"]]]]", b"{{{{", b"\x00", b"\xff\xfe",
          b"'; DROP TABLE graph_variable; --", b"<link/>", b"</robot>", b"\t", b"\n- ",
          b": :", b"%", b"1e300", b"0x10", b"~", b"!!binary", b"\"\\ud800\"", b"<![CDATA[",
          b"10000000000000000000000000000000000000000"]
FUZZ = settings(max_examples=int(os.environ.get("ROBOSYM_FUZZ_EXAMPLES", "150")),
                deadline=None, suppress_health_check=[HealthCheck.too_slow])
_tmp = Path(tempfile.mkdtemp(prefix="robosym_fuzz_"))


def _load_or_input_error(data: bytes, suffix: str) -> bool:
    """True if it loads, False if InputError; anything else fails the test."""
    path = _tmp / f"fuzz{suffix}"
    path.write_bytes(data)
    try:
        load_mechanism(path)
    except InputError as e:
        msg = str(e)
        assert "\n" not in msg and msg.startswith(path.name), msg
        return False
    return True


@FUZZ
@given(data=st.binary(max_size=2000), suffix=st.sampled_from([".yaml", ".json", ".urdf"]))
def test_random_bytes_load_or_raise_input_error(data: bytes, suffix: str) -> None:
    _load_or_input_error(data, suffix)


@st.composite
def mutated_example(draw):  # type: ignore[no-untyped-def]
    name = draw(st.sampled_from(sorted(EXAMPLE_TEXT)))
    data = bytearray(EXAMPLE_TEXT[name])
    for _ in range(draw(st.integers(1, 4))):
        n = len(data)
        i = draw(st.integers(0, max(0, n - 1)))
        op = draw(st.sampled_from(["flip", "delete", "duplicate", "insert", "token"]))
        if op == "flip" and n:
            data[i] ^= 1 << draw(st.integers(0, 7))
        elif op == "delete":
            del data[i:i + draw(st.integers(1, 64))]
        elif op == "duplicate":
            j = min(n, i + draw(st.integers(1, 200)))
            data[i:i] = data[i:j] * draw(st.integers(1, 5))
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=8))
        else:
            data[i:i] = draw(st.sampled_from(TOKENS))
    return name, bytes(data)


@FUZZ
@given(case=mutated_example())
def test_mutated_examples_load_or_raise_input_error(case: tuple[str, bytes]) -> None:
    name, data = case
    if _load_or_input_error(data, Path(name).suffix):
        # What loads must also form (or be refused in one line): no other exception.
        from robosym.formation.newton_euler import form_graph

        mech = load_mechanism(_tmp / f"fuzz{Path(name).suffix}")
        if len(mech.bodies) <= 4:
            with contextlib.suppress(InputError):
                form_graph(mech)


@settings(max_examples=int(os.environ.get("ROBOSYM_CLI_FUZZ_EXAMPLES", "15")), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(case=mutated_example())
def test_mutated_examples_through_the_cli(case: tuple[str, bytes], tmp_path: Path) -> None:
    name, data = case
    if name == "arm7.urdf":  # forming it takes seconds; the loader is fuzzed above
        return
    path = tmp_path / f"m{Path(name).suffix}"
    path.write_bytes(data)
    db = tmp_path / "fuzz.db"
    db.unlink(missing_ok=True)
    res = CliRunner().invoke(cli, ["form", str(path), "--db", str(db), "-q"])
    if res.exit_code == 0:
        assert db.exists()
    else:
        _one_line_exit_2(res, db)


# -- size limits -----------------------------------------------------------------------------


# VmHWM (peak RSS of this process image; unlike ru_maxrss it is not inherited over exec).
RSS_PROBE = ("import atexit, sys\n"
             "out = sys.argv.pop(1)\n"
             "def hwm():\n"
             "    for line in open('/proc/self/status'):\n"
             "        if line.startswith('VmHWM:'):\n"
             "            open(out, 'w').write(line.split()[1])\n"
             "atexit.register(hwm)\n"
             "from robosym.interface.cli import cli\n"
             "cli(sys.argv[1:], prog_name='robosym')\n")


def _run_measured(path: Path, tmp_path: Path) -> tuple[int, str, float, int]:
    """(exit status, stderr, seconds, max RSS of the robosym process in MB) of
    `robosym form path` (RSS measured inside the process, after exec)."""
    rss_file = tmp_path / "rss.txt"
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-c", RSS_PROBE, str(rss_file), "form", str(path),
                        "--db", str(tmp_path / "big.db")], env=ENV, capture_output=True,
                       text=True, timeout=120)
    return p.returncode, p.stderr, time.monotonic() - t0, int(rss_file.read_text()) // 1024


def _chain(fmt: str, n: int) -> str:
    if fmt == "urdf":
        parts = ['<robot name="chain"><link name="l0"/>']
        for i in range(1, n + 1):
            parts.append(f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="1" '
                         f'iyy="1" izz="1"/></inertial></link><joint name="j{i}" '
                         f'type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                         '<axis xyz="0 0 1"/></joint>')
        return "".join(parts) + "</robot>"
    links = [{"name": f"l{i}", "type": "revolute", "a": 0.1, "alpha": 0, "d": 0, "mass": 1}
             for i in range(n)]
    doc = {"name": "chain", "geometry": "dh", "links": links}
    if fmt == "json":
        return json.dumps(doc)
    return "name: chain\ngeometry: dh\nlinks:\n" + "".join(
        f"  - {{name: l{i}, type: revolute, a: 0.1, alpha: 0, d: 0, mass: 1}}\n"
        for i in range(n))


@pytest.mark.parametrize("fmt", ["yaml", "json", "urdf"])
def test_a_million_link_chain_is_refused_fast(fmt: str, tmp_path: Path) -> None:
    path = tmp_path / f"chain.{fmt}"
    text = _chain(fmt, 10**6)
    path.write_text(text)
    del text
    code, err, seconds, rss = _run_measured(path, tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "limit" in err, err
    assert seconds < 60 and rss < 400, (seconds, rss)  # a bound on runaway, not a speed test
    print(f"\n10^6-link {fmt} chain ({path.stat().st_size} bytes): {seconds:.1f} s, {rss} MB")
    assert not (tmp_path / "big.db").exists()


@pytest.mark.parametrize("fmt,text,word", [
    ("json", '{"name": "c", "geometry": "dh", "links": [' + ",".join(["{}"] * 10**6) + "]}",
     "values"),
    ("urdf", '<robot name="c">' + "<link/>" * 10**6 + "</robot>", "too many links"),
], ids=["json", "urdf"])
def test_a_million_links_under_the_byte_limit_are_refused(fmt: str, text: str, word: str,
                                                          tmp_path: Path) -> None:
    path = tmp_path / f"compact.{fmt}"
    path.write_text(text)
    code, err, seconds, rss = _run_measured(path, tmp_path)
    assert code == 2 and word in err and len(err.strip().splitlines()) == 1, err
    assert seconds < 100 and rss < 1500, (seconds, rss)  # a bound on runaway
    print(f"\n10^6 compact {fmt} links: refused in {seconds:.1f} s, max RSS {rss} MB")


def test_many_yaml_links_under_the_byte_limit_are_refused_fast(tmp_path: Path) -> None:
    path = tmp_path / "compact.yaml"
    path.write_text("name: c\ngeometry: dh\nlinks: [" + ",".join(["{}"] * 10**5) + "]\n")
    t0 = time.monotonic()
    with pytest.raises(InputError):
        load_mechanism(path)
    assert time.monotonic() - t0 < 10.0  # linear: ~0.1 s; a bound on runaway on a loaded machine


def test_recursive_alias_is_refused_fast(tmp_path: Path) -> None:
    try:
        p = subprocess.run([*CMD, "form", str(HOSTILE / "recursive_alias.yaml"), "--db",
                            str(tmp_path / "m.db")], env=ENV, capture_output=True, text=True,
                           timeout=60)  # an alias loop that is followed never ends
    except subprocess.TimeoutExpired:
        pytest.fail("no answer in 60 s")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
