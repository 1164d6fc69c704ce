"""The CLI: every command has help and a place in the README; errors are one line, exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from robosym.interface.cli import cli
from tests.conftest import EXAMPLES, ROOT

README = (ROOT / "README.md").read_text()


@pytest.mark.parametrize("name", sorted(cli.commands))
def test_every_command_has_help_and_a_readme_entry(name: str) -> None:
    res = CliRunner().invoke(cli, [name, "--help"], catch_exceptions=False)
    assert res.exit_code == 0
    assert "--db" in res.output
    assert f"`robosym {name}" in README


COMMON = ("db", "model", "quiet", "help")  # described once, above the README's table


def _table_rows(name: str) -> str:
    """The first cells of README's CLI table rows of ``robosym NAME``."""
    import re

    return " ".join(line.split(" | ")[0] for line in README.splitlines()
                    if re.match(rf"\| `robosym {re.escape(name)}( |`)", line))


@pytest.mark.parametrize("name", sorted(cli.commands))
def test_every_option_has_help_and_a_place_in_the_readme_table(name: str) -> None:
    """Each option of each command says what it does in --help, and its row of the
    README's table names it (--db, --model, -q are described once above the table)."""
    import re

    import click

    cmd = cli.commands[name]
    row = _table_rows(name)
    assert row, name
    for p in cmd.params:
        if not isinstance(p, click.Option):
            continue
        assert p.help and p.help.strip(), (name, p.opts)
        if p.name in COMMON:
            continue
        assert any(re.search(rf"(?<![\w-]){re.escape(o)}(?![\w-])", row) for o in p.opts), \
            (name, p.opts, "not in README's table")
    shown = CliRunner().invoke(cli, [name, "--help"], catch_exceptions=False).output
    for p in cmd.params:
        given = isinstance(p.default, str | int | float)  # (unset: click's sentinel)
        if isinstance(p, click.Option) and given and not p.is_flag and p.name not in COMMON:
            assert "default" in p.help or p.show_default, (name, p.opts, "default not shown")
    assert "Show this message and exit." in shown


def test_readme_opens_with_the_two_commands() -> None:
    blocks = README.split("```sh")[1:3]
    assert "robosym run examples/puma560.yaml" in blocks[0]
    command_2 = "pip install -e '.[test]' -c requirements/ci.txt && python -m pytest"
    assert command_2 in blocks[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert command_2 in ci


def _run(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    return res.exit_code, res.output


def test_form_status_eval_roundtrip(backend_url: str) -> None:
    db = backend_url
    code, out = _run("form", str(EXAMPLES / "puma560.yaml"), "--db", db)
    assert code == 0, out
    code, out = _run("status", "--db", db, "--json")
    st = json.loads(out)
    assert st["phase"]["graph"] == "Starting graph"
    assert st["joints"] == [f"q{i}" for i in range(1, 7)] or len(st["joints"]) == 6
    assert st["operations"]["total"] > 0
    assert set(st["variables_by_type_level"]) >= {"2", "3"}
    assert st["elements"]["H"]["structurally_zero"] >= 1  # H[1,6] of a PUMA is zero
    code, out = _run("eval", "--db", db, "--q", "[0,0,0,0,0,0]", "--json")
    assert code == 0
    res = json.loads(out)
    # docs/DESIGN.md test vector (Pinocchio): hG(0) = (0, 37.4837, 0.248929, 0, 0, 0)
    assert np.allclose(res["G"], [0, 37.4837, 0.248929, 0, 0, 0], atol=1e-4)
    # num_values wrote the values into the database
    from sqlalchemy import text

    from robosym.db.database import open_engine

    engine = open_engine(db, write=False)
    with engine.connect() as con:
        vals = con.execute(text(
            "select v.value from model_element e join graph_variable v on v.graph_id=e.graph_id "
            "and v.code=e.variable_code where e.quantity='G' and e.i=1")).fetchall()
    engine.dispose()
    assert abs(vals[0][0] - 37.4837) < 1e-4


def test_eval_states_batch_equals_single(tmp_path: Path, backend_url: str) -> None:
    db = backend_url
    assert _run("form", str(EXAMPLES / "puma560.yaml"), "--db", db)[0] == 0
    rng = np.random.default_rng(3)
    states = [{"q": rng.uniform(-3, 3, 6).tolist(), "qd": rng.normal(size=6).tolist(),
               "qdd": rng.normal(size=6).tolist()} for _ in range(3)]
    f = tmp_path / "states.json"
    f.write_text(json.dumps(states))
    code, out = _run("eval", "--db", db, "--states", str(f), "--json")
    assert code == 0, out
    batch = json.loads(out)["samples"]
    for s, b in zip(states, batch):
        code, out = _run("eval", "--db", db, "--q", json.dumps(s["q"]), "--qd",
                         json.dumps(s["qd"]), "--qdd", json.dumps(s["qdd"]), "--json")
        one = json.loads(out)
        for key in ("H", "C", "G", "P"):
            assert np.allclose(one[key], b[key], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("args,needle", [
    (["eval", "--q", "[1,2]"], "6 entries"),
    (["eval", "--q", "not json"], "not valid JSON"),
    (["eval", "--q", "[0,0,0,0,0,0]", "--param", "nope=1"], "unknown parameter"),
    (["eval", "--q", "[0,0,0,0,0,0]", "--qdd", "[0,0,0,0,0,0]"], "qdd needs qd"),
    (["eval", "--q", "[0,0,0,0,0,0]", "--sigma", "[0]"], "no closure"),
    (["eval", "--q", "[[0,0,0,0,0,0]]"], "one list"),
    (["eval"], "--q"),
    (["choose", "--quantity", "X"], "unknown quantity"),
])
def test_bad_input_is_one_line_exit_2(backend_url: str, args: list[str], needle: str) -> None:
    db = backend_url
    assert _run("form", str(EXAMPLES / "puma560.yaml"), "--db", db)[0] == 0
    if args[0] == "choose":
        _run("redundant", "--db", db)
    res = CliRunner().invoke(cli, [*args, "--db", db])
    assert res.exit_code == 2, res.output
    assert needle in res.output
    assert res.output.strip().count("\n") == 0
    assert "Traceback" not in res.output


def test_form_bad_file_writes_nothing(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nlinks: 3\n")
    code, out = _run("form", str(bad), "--db", db)
    assert code == 2
    assert not Path(db).exists()


def test_destroy(backend_url: str) -> None:
    db = backend_url
    assert _run("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db)[0] == 0
    assert _run("destroy", "--db", db)[0] == 0
    st = json.loads(_run("status", "--db", db, "--json")[1])
    assert st["tables"]["graph_variable"] == 0
    assert st["phase"]["graph"] == "no graph"


def test_module_entry_point() -> None:
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "robosym", "--help"], capture_output=True,
                         text=True, check=True, cwd=ROOT)
    assert "graph_form" in out.stdout


def test_run_is_the_main_job(tmp_path: Path) -> None:
    """form → reduce → print in one command: the report, a C file that compiles, a PNG."""
    import shutil
    import subprocess

    pytest.importorskip("matplotlib")
    db, c_file, png = (str(tmp_path / n) for n in ("m.db", "m.c", "ops.png"))
    code, out = _run("run", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-o", c_file,
                     "--plot", png)
    assert code == 0, out
    for step in ("graph_form", "redundant_operations", "exp_form", "extraction_of_monomes"):
        assert step in out
    assert Path(png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    st = json.loads(_run("status", "--db", db, "--json")[1])
    assert st["phase"]["graph"] == "Reduced graph"
    assert f"operations: mul {st['operations']['mul']}" in Path(c_file).read_text()
    if shutil.which("gcc") is None:
        pytest.skip("gcc not on PATH (.ci/run installs it): the printed C is not compiled")
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                    "-c", c_file, "-o", str(tmp_path / "m.o")], check=True)


def test_readme_library_example_runs(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The README's library example, run as written (in a directory with examples/), and
    its H checked against Pinocchio's crba."""
    import numpy as np
    import pinocchio as pin

    from robosym.loaders import load_mechanism
    from tests.pinref import model_from_mechanism

    block = README.split("## Library use")[1].split("```python")[1].split("```")[0]
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    env: dict[str, object] = {}
    exec(compile(block, "README.md", "exec"), env)
    model = model_from_mechanism(load_mechanism(str(ROOT / "examples" / "puma560.yaml")))
    ref = pin.crba(model, model.createData(), np.array([0, 0.5, 0, 0, 0, 0.0]))
    ref = np.triu(ref) + np.triu(ref, 1).T
    assert np.allclose(env["H"], ref, atol=1e-9)
    assert env["many"]["H"].shape == (2, 6, 6)
    assert "void puma_dynamics" in env["code"]
