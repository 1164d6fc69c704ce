"""robosym serve: the canned queries against real model databases (sqlite3, compared with
what robosym.Model reports and with Pinocchio), the one-line refusals, and a real browser
(headless Chromium) on the served pages."""

from __future__ import annotations

import hashlib
import math
import os
import re
import shutil
import socket
import sqlite3
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from robosym import Model
from robosym.interface import serve
from robosym.interface.charts import chart_page
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from tests.conftest import EXAMPLES, ROOT

PARAMS = {"quantity": "", "i": "", "j": "", "k": "", "name": ""}


def _rows(db: str, query: str, **params: str) -> list[dict[str, object]]:
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    con.row_factory = sqlite3.Row
    try:
        sql = serve.canned_queries()[query]["sql"]
        return [dict(r) for r in con.execute(sql, {**PARAMS, **params})]
    finally:
        con.close()


@pytest.fixture(scope="module")
def expanded(tmp_path_factory: pytest.TempPathFactory) -> str:
    """planar 2R, formed and developed into analytic expressions (redundant, choose, expand)."""
    db = str(tmp_path_factory.mktemp("serve") / "p2r.db")
    with Model(db) as m:
        m.form(str(EXAMPLES / "planar_2r.yaml"))
        m.redundant()
        m.choose()
        m.expand()
    return db


@pytest.fixture(scope="module")
def reduced(tmp_path_factory: pytest.TempPathFactory) -> str:
    """SCARA, formed and reduced by every step."""
    db = str(tmp_path_factory.mktemp("serve") / "scara.db")
    with Model(db) as m:
        m.form(str(EXAMPLES / "scara.yaml"))
        m.reduce()
    return db


def test_levels_elements_and_pass_log_are_what_the_model_reports(reduced: str) -> None:
    with Model(reduced) as m:
        st = m.status()
        graph = m.graph()
    levels = _rows(reduced, "variables_by_level")
    got: dict[str, dict[str, int]] = {}
    for r in levels:
        got.setdefault(str(r["type"]), {})[str(r["level"])] = int(r["variables"])  # type: ignore[call-overload]
    assert got == st.variables_by_type_level
    assert sum(int(r["variables"]) for r in levels) == len(graph.variables)  # type: ignore[call-overload]
    assert {r["type_name"] for r in levels if r["type"] == 3} == {"computed"}
    elements = _rows(reduced, "elements")
    assert len(elements) == sum(e["stored"] for e in st.elements.values()) == len(graph.elements)
    assert len(_rows(reduced, "elements", quantity="G")) == st.elements["G"]["stored"]
    log = _rows(reduced, "pass_log")
    assert [r["pass_name"] for r in log] == [r["pass"] for r in st.pass_log]
    assert [r["ops_after"] for r in log] == [r["after"]["total"] for r in st.pass_log]
    assert [r["ops_before"] for r in log] == [r["before"]["total"] for r in st.pass_log]
    assert log[-1]["ops_after"] == st.operations["total"]
    assert _rows(reduced, "analytic_expressions") == []  # destroyed by extract


def test_element_expression_is_the_graph_definition(reduced: str) -> None:
    with Model(reduced) as m:
        graph = m.graph()
    by_code = graph.by_code()
    for (qty, i, j, k) in (("H", 1, 2, ""), ("H", 2, 1, ""), ("C", 1, 1, 2), ("C", 1, 2, 1),
                           ("G", 3, "", "")):
        rows = _rows(reduced, "element_expression", quantity=qty, i=str(i), j=str(j), k=str(k))
        ii, jj, kk = int(i) - 1, (int(j) - 1 if j != "" else 0), (int(k) - 1 if k != "" else 0)
        if qty == "H":
            ii, jj = min(ii, jj), max(ii, jj)
        if qty == "C":
            jj, kk = min(jj, kk), max(jj, kk)
        (el,) = [e for e in graph.elements if (e.quantity, e.i, e.j, e.k) == (qty, ii, jj, kk)]
        addends = [a for a in graph.addends if a.code == el.code]
        assert {r["element"] for r in rows} == {
            f"C[{ii + 1}][{jj + 1}][{kk + 1}]" if qty == "C" else
            f"H[{ii + 1},{jj + 1}]" if qty == "H" else f"G[{ii + 1}]"}
        assert {r["variable"] for r in rows} == {by_code[el.code].name}
        assert sorted((r["coefficient"], sorted(str(r["factors"] or "").split(" * ")))
                      for r in rows if r["addend"] is not None) == sorted(
            (a.value, sorted(by_code[f].name for f in a.factors) or [""]) for a in addends)
    # drilling down: the definition of every computed factor met, by its name
    names = [v.name for v in graph.variables]
    met = {f for e in graph.elements for r in _rows(
        reduced, "element_expression", quantity=e.quantity, i=str(e.i + 1), j=str(e.j + 1),
        k=str(e.k + 1)) for f in str(r["factors"] or "").split(" * ") if f}
    computed = [v for v in graph.variables if v.name in met and v.type == 3
                and names.count(v.name) == 1]
    assert computed
    for v in computed:
        sub = _rows(reduced, "variable_definition", name=v.name)
        assert sorted(r["coefficient"] for r in sub) == sorted(
            a.value for a in graph.addends if a.code == v.code)


def test_analytic_expressions_equal_pinocchio(expanded: str) -> None:
    """The written-out analytic expressions of H and G, evaluated as text, are Pinocchio's."""
    import pinocchio as pin

    from tests.pinref import model_from_mechanism

    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    model = model_from_mechanism(mech)
    data = model.createData()
    rows = _rows(expanded, "analytic_expressions")
    exprs = {r["element"]: str(r["expression"]) for r in rows if r["element"]}
    assert {"H[1,1]", "H[1,2]", "H[2,2]", "G[1]", "G[2]"} <= set(exprs)
    rng = np.random.default_rng(16)
    for _ in range(3):
        q = rng.uniform(-math.pi, math.pi, 2)
        env = {**mech.parameters, "S1": math.sin(q[0]), "C1": math.cos(q[0]),
               "S2": math.sin(q[1]), "C2": math.cos(q[1])}
        H = pin.crba(model, data, q)
        G = pin.computeGeneralizedGravity(model, data, q)

        def value(text: str, env: dict[str, float] = env) -> float:
            return float(eval(text.replace("^", "**"), {}, env))

        for (a, b) in ((0, 0), (0, 1), (1, 1)):
            assert value(exprs[f"H[{a + 1},{b + 1}]"]) == pytest.approx(H[a, b], abs=1e-9)
        for a in range(2):
            assert value(exprs[f"G[{a + 1}]"]) == pytest.approx(G[a], abs=1e-9)


def test_metadata_names_the_model_and_describes_every_table(reduced: str) -> None:
    path = Path(reduced)
    meta = serve.metadata(path, serve.check_database(path), path.stem)
    assert meta["title"] == "robosym: scara"
    tables = meta["databases"]["scara"]["tables"]
    with sqlite3.connect(reduced) as con:
        have = {r[0] for r in con.execute("select name from sqlite_master where type='table'")}
    assert set(tables) == have - {"alembic_version"}
    assert "Graph variable" in tables["graph_variable"]["description"]
    assert set(meta["databases"]["scara"]["queries"]) == {
        "variables_by_level", "elements", "element_expression", "variable_definition",
        "pass_log", "analytic_expressions"}


def test_charts_draw_one_bar_per_pass_and_level(reduced: str) -> None:
    log = _rows(reduced, "pass_log")
    levels = _rows(reduced, "variables_by_level")
    page = chart_page("t", "scara", log, levels)
    for r in log:
        assert f'<title>mul {r["mul_after"]}</title>' in page
    computed = [r for r in levels if r["type"] == 3]
    for r in computed:
        assert f'<title>level {r["level"]}: {r["variables"]} variables</title>' in page
    assert "http" not in page.replace('xmlns="http://www.w3.org/2000/svg"', "")


def _run(*args: str) -> tuple[int, str]:
    r = CliRunner().invoke(cli, list(args))
    return r.exit_code, r.output


def test_refusals_are_one_line(tmp_path: Path, reduced: str, monkeypatch: pytest.MonkeyPatch
                               ) -> None:
    junk = tmp_path / "junk.db"
    junk.write_text("not a database at all, just text " * 10)
    empty = tmp_path / "empty.db"
    sqlite3.connect(empty).execute("create table x (a)").connection.close()
    for args, says in (
        ([str(junk)], "is not a robosym model database"),
        ([str(empty)], "is not a robosym model database (it has no table"),
        ([str(tmp_path / "none.db")], "no such file"),
        (["postgresql://localhost/x"], "SQLite model databases only"),
        ([reduced, "--host", "0.0.0.0"], "not a loopback address"),
        ([reduced, "--host", "example.org"], "loopback addresses only"),
        ([reduced, "--port", "0"], "is not a port number"),
    ):
        code, out = _run("serve", *args)
        assert code == 2, (args, out)
        assert out.count("\n") == 1 and says in out, (args, out)
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "datasette" else real(name, *a))
    code, out = _run("serve", reduced)
    assert code == 2 and out.count("\n") == 1 and "pip install 'robosym[serve]'" in out


# -- a real browser ---------------------------------------------------------------------------

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _chromium(*args: str) -> str:
    assert CHROMIUM
    r = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                        "--disable-dev-shm-usage", "--no-first-run", *args],
                       capture_output=True, text=True, timeout=90)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (Debian: apt-get "
                    "install chromium; .ci/run installs it)")
def test_served_pages_in_headless_chromium(reduced: str, tmp_path: Path) -> None:
    port = _free_port()
    digest = hashlib.sha256(Path(reduced).read_bytes()).hexdigest()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    log = tmp_path / "serve.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "robosym", "serve", reduced, "--port",
                                 str(port)], env=env, stdout=fh, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(f"{base}/-/robosym", timeout=5) as resp:
                    assert resp.status == 200
                break
            except OSError as exc:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise AssertionError(f"robosym serve did not start: {log.read_text()}"
                                         ) from exc
                time.sleep(0.3)
        with Model(reduced) as m:
            st = m.status()
        # a canned query, rendered by the browser: every pass with its operation count
        dom = _chromium("--dump-dom", f"{base}/scara/pass_log")
        cells = [re.sub(r"<[^>]+>|\s+", " ", c).strip()
                 for c in re.findall(r'<td class="col-(?:pass_name|ops_after)[^"]*"[^>]*>(.*?)</td>',
                                     dom, re.S)]
        assert cells == [x for r in st.pass_log for x in (r["pass"], str(r["after"]["total"]))]
        dom = _chromium("--dump-dom",
                        f"{base}/scara/element_expression?quantity=H&i=2&j=1&k=")
        with Model(reduced) as m:
            h12 = next(e for e in m.graph().elements if (e.quantity, e.i, e.j) == ("H", 0, 1))
            n_addends = sum(1 for a in m.graph().addends if a.code == h12.code)
        assert dom.count('<td class="col-element">H[1,2]</td>') == max(n_addends, 1)
        # the chart page: drawn, screenshot kept
        dom = _chromium("--dump-dom", f"{base}/-/robosym")
        assert dom.count("<title>mul ") == len(st.pass_log)
        assert f'{st.operations["total"]}</text>' in dom
        shot = tmp_path / "robosym-serve-charts.png"
        _chromium(f"--screenshot={shot}", "--window-size=1100,900", f"{base}/-/robosym")
        assert shot.stat().st_size > 10_000
        shot2 = tmp_path / "robosym-serve-pass-log.png"
        _chromium(f"--screenshot={shot2}", "--window-size=1400,900", f"{base}/scara/pass_log")
        if os.environ.get("ROBOSYM_ARTEFACTS"):
            dest = Path(os.environ["ROBOSYM_ARTEFACTS"])
            dest.mkdir(parents=True, exist_ok=True)
            shutil.copy(shot, dest / shot.name)
            shutil.copy(shot2, dest / shot2.name)
    finally:
        proc.kill()
        proc.wait(timeout=30)
    assert hashlib.sha256(Path(reduced).read_bytes()).hexdigest() == digest  # read-only
