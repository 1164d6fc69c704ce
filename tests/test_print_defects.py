"""Printing and eval defects, and printing in memory: each defect at the level where the
user meets it (the CLI), plus printing and evaluating a graph formed in memory, no database."""

from __future__ import annotations

import inspect
import json
import math
import re
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as hs

from robosym import samples
from robosym.db.database import init_database
from robosym.errors import InputError
from robosym.evaluation.evaluate import Plan, evaluate_graph
from robosym.evaluation.states import State, resolve_parameters
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, format_constant, print_graph, split_selection
from tests.conftest import EXAMPLES
from tests.pinref import model_from_mechanism, pin_configuration
from tests.test_printing import (
    GCC,
    PY_SIGNATURE,
    TOL,
    _load,
    _save,
    c_signature,
    compile_c,
    needs_gcc,
    python_function,
    rel_err,
    run_c,
)


def _cli(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(cli, list(args))
    return res.exit_code, res.output


def _ok(*args: str) -> str:
    code, out = _cli(*args)
    assert code == 0, out
    return out


@pytest.fixture(scope="module")
def p2r(tmp_path_factory: pytest.TempPathFactory) -> str:
    """planar_2r formed, reduced and printed by ``robosym run``."""
    tmp = tmp_path_factory.mktemp("p2r")
    db = str(tmp / "r.db")
    _ok("run", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-o", str(tmp / "r.c"))
    return db


# -- 9.1: a --param acts on that evaluation only -------------------------------------------


def test_param_does_not_change_the_stored_nominal(p2r: str, tmp_path: Path) -> None:
    db = p2r
    states = tmp_path / "s.json"
    states.write_text(json.dumps([{"q": [0.3, 0.5]}]))
    before = json.loads(_ok("eval", "--db", db, "--states", str(states), "--json"))
    one = json.loads(_ok("eval", "--db", db, "--q", "[0.3,0.5]", "--json"))
    assert rel_err(one["H"], before["samples"][0]["H"]) <= 1e-12
    with_param = json.loads(_ok("eval", "--db", db, "--q", "[0.3,0.5]", "--param", "l1=0.7",
                                "--json"))
    assert abs(with_param["H"][0][0] - one["H"][0][0]) > 1e-3  # the --param was used
    batch_param = json.loads(_ok("eval", "--db", db, "--states", str(states), "--param",
                                 "l1=0.7", "--json"))
    assert rel_err(batch_param["samples"][0]["H"], with_param["H"]) <= 1e-12
    after = json.loads(_ok("eval", "--db", db, "--states", str(states), "--json"))
    assert after == before
    again = json.loads(_ok("eval", "--db", db, "--q", "[0.3,0.5]", "--json"))
    assert again == one
    for lang, pattern in (("python", r"'l1': (\S+),"), ("c", r"= l1 \(nominal ([^;)\s]+)"),
                          ("text", r"l1 = ([^,\s]+)")):
        m = re.search(pattern, _ok("print", "--db", db, "--lang", lang))
        assert m is not None and float(m.group(1)) == 1.0, lang
    assert json.loads(_ok("status", "--db", db, "--json"))["parameters"]["l1"] == 1.0


def test_unknown_parameter_refused_by_both_paths(p2r: str, tmp_path: Path) -> None:
    states = tmp_path / "s.json"
    states.write_text(json.dumps([{"q": [0.3, 0.5]}]))
    for args in (["--q", "[0.3,0.5]"], ["--states", str(states)]):
        code, out = _cli("eval", "--db", p2r, *args, "--param", "nope=1")
        assert code == 2, out
        lines = out.strip().splitlines()
        assert len(lines) == 1 and "nope" in lines[0] and "l1" in lines[0], out


def test_missing_parameter_refused_by_both_paths(tmp_path: Path) -> None:
    db = str(tmp_path / "m.db")
    _ok("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-q")
    con = sqlite3.connect(db)
    con.execute("UPDATE graph_variable SET value = NULL WHERE type = 1 AND name = 'l1'")
    (opts,) = con.execute("SELECT options FROM mechanism").fetchone()
    o = json.loads(opts)
    o["parameters"].pop("l1")
    con.execute("UPDATE mechanism SET options = ?", (json.dumps(o),))
    con.commit()
    con.close()
    states = tmp_path / "s.json"
    states.write_text(json.dumps([{"q": [0.3, 0.5]}]))
    for args in (["--q", "[0.3,0.5]"], ["--states", str(states)]):
        code, out = _cli("eval", "--db", db, *args)
        assert code == 2, out
        lines = out.strip().splitlines()
        assert len(lines) == 1 and "'l1' has no value" in lines[0] and "m2" in lines[0], out
        # given, it is used
        _ok("eval", "--db", db, *args, "--param", "l1=1.0")


def test_resolve_parameters() -> None:
    rows = [(1, "a", 1.0), (2, "b", None)]
    assert resolve_parameters(rows, {"b": 2.0}) == {1: 1.0, 2: 2.0}
    assert resolve_parameters(rows, None, {"b": 3.0}) == {1: 1.0, 2: 3.0}
    with pytest.raises(InputError, match=r"'b' has no value.*a, b"):
        resolve_parameters(rows, None)
    with pytest.raises(InputError, match=r"unknown parameter 'c'.*a, b"):
        resolve_parameters(rows, {"c": 1.0, "b": 1.0})


# -- 9.11: one signature per language ------------------------------------------------------


@pytest.fixture(scope="module")
def prismatic(tmp_path_factory: pytest.TempPathFactory) -> str:
    db = str(tmp_path_factory.mktemp("pri") / "p.db")
    init_database(db)
    mech = samples.random_mechanism(3, 3, tree=False, prismatic_fraction=1.0)
    assert {b.joint_kind for b in mech.bodies} == {"prismatic"}
    _save(db, mech)
    return db


def test_all_prismatic_signature_is_the_fixed_one(prismatic: str, tmp_path: Path) -> None:
    info, graph = _load(prismatic)
    rng = np.random.default_rng(11)
    q, qd = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
    ref = Plan(graph).evaluate(3, 0, State(q, qd, np.zeros((2, 3))))
    py = _ok("print", "--db", prismatic, "--lang", "python")
    fn = python_function(py)
    assert list(inspect.signature(fn).parameters) == PY_SIGNATURE
    assert "qd=qd, qdd=qdd" in inspect.getdoc(fn)  # type: ignore[operator]
    got = fn(q, qd)  # positional: qd is qd, qdd defaults to zero
    for key in "HCGP":
        assert rel_err(got[key], ref[key]) <= TOL, key
    c = _ok("print", "--db", prismatic, "--lang", "c")
    _name, args = c_signature(c)
    assert args == ["q", "qd", "qdd", "sigma", "param", "H", "C", "G", "P"]
    assert "(void)sigma;" in c and "(void)param;" in c
    assert re.search(r"not read by this model \(may be NULL\): .*sigma, param", c)
    if GCC is not None:
        out = run_c(c, compile_c(c, tmp_path, "pri"), 3, 0, State(q, qd, np.zeros((2, 3))))
        for key in "HCGP":
            assert rel_err(out[key], ref[key]) <= TOL, key


@needs_gcc
def test_g_only_reads_q_and_param_only(p2r: str, tmp_path: Path) -> None:
    c = _ok("print", "--db", p2r, "--lang", "c", "--quantity", "G")
    for a in ("qd", "qdd", "sigma"):
        assert f"(void){a};" in c
    assert "(void)param;" not in c and "(void)q;" not in c
    compile_c(c, tmp_path, "g")


# -- 9.12: --name ---------------------------------------------------------------------------


@needs_gcc
def test_two_named_functions_in_one_program(p2r: str, prismatic: str, tmp_path: Path) -> None:
    a = _ok("print", "--db", p2r, "--lang", "c", "--name", "arm_a", "--quantity", "H")
    b = _ok("print", "--db", p2r, "--lang", "c", "--name", "arm_b", "--quantity", "G")
    assert c_signature(a)[0] == "arm_a" and c_signature(b)[0] == "arm_b"
    compile_c(a + "\n" + b.replace("#include <math.h>\n", ""), tmp_path, "two")
    py = _ok("print", "--db", prismatic, "--lang", "python", "--name", "slider")
    assert re.search(r"^def slider\(q, qd=None", py, re.M)


@pytest.mark.parametrize("bad", ["int", "1x", "a-b", "t1", "sin", "_x", "é", "a b", "def",
                                 "main", "q", "x" * 61])
def test_bad_function_name_refused(p2r: str, bad: str) -> None:
    code, out = _cli("print", "--db", p2r, "--lang", "c", "--name", bad)
    assert code == 2, out
    assert len(out.strip().splitlines()) == 1 and "function name" in out


# -- 9.13: constants -------------------------------------------------------------------------


def test_format_constant_examples() -> None:
    assert format_constant(0.18000000000000002) == "0.18"
    assert format_constant(9.99999999999999e-05) == "0.0001"
    # 9.999999999997511e-05 is 2.5e-13 relative off 1e-4: more than the 1e-14 allowed
    assert format_constant(9.999999999997511e-05) == "9.9999999999975e-05"
    assert format_constant(309.4895833333334) == "309.489583333333"
    assert format_constant(4e-05) == "4e-05"
    assert format_constant(-0.5) == "-0.5"
    assert format_constant(2.0) == "2.0" and format_constant(0.0) == "0.0"
    assert format_constant(1e22) == "1e+22"
    with pytest.raises(InputError):
        format_constant(float("nan"))


@given(hs.floats(allow_nan=False, allow_infinity=False))
def test_format_constant_property(x: float) -> None:
    s = format_constant(x)
    assert abs(float(s) - x) <= 1e-14 * abs(x)
    assert len(s) <= len(repr(x))
    assert re.fullmatch(r"-?\d+(\.\d*)?(e[+-]\d+)?", s) and ("." in s or "e" in s)


def test_printed_constants_have_no_round_off_noise(p2r: str, tmp_path: Path) -> None:
    puma = str(tmp_path / "puma.db")  # formed only: 4.000000000000001e-05, 0.0028799999999999997
    _ok("form", str(EXAMPLES / "puma560.yaml"), "--db", puma, "-q")
    for db in (p2r, puma):
        for lang in ("text", "python", "c"):
            code = _ok("print", "--db", db, "--lang", lang)
            # the C sin/cos kernel's constants are fdlibm's literals, not the model's
            code = re.sub(r"#if !defined\(__ASSOCIATIVE_MATH__\).*?#endif", "", code,
                          flags=re.S)
            lits = re.findall(r"(?<![\w.])\d+\.\d+(?:e[+-]?\d+)?", code)
            assert lits
            for lit in lits:
                assert format_constant(float(lit)) == lit, (lang, lit)
                assert not re.search(r"0000000000|9999999999", lit), (lang, lit)


# -- 9.14: database names on the printed lines ---------------------------------------------


def test_each_computed_line_names_its_database_variable(p2r: str) -> None:
    _info, graph = _load(p2r)
    by_code = graph.by_code()
    for lang, pat in (("python", r"^\s+(.+?) = .*  # (\S+) \(code (\d+)\)$"),
                      ("c", r"^\s+(?:const double )?(.+?) = .*;  /\* (\S+) \(code (\d+)\) \*/$"),
                      ("text", r"^(\S+) = .*  # (\S+) \(code (\d+)\)$")):
        code = _ok("print", "--db", p2r, "--lang", lang)
        notes = re.findall(pat, code, re.M)
        assert notes, lang
        for _target, name, c in notes:
            assert by_code[int(c)].name == name
        assert {int(c) for *_, c in notes} >= {e.code for e in graph.elements
                                              if by_code[e.code].type == 3}


# -- 9.10: single elements ------------------------------------------------------------------


def test_split_selection_keeps_brackets() -> None:
    assert split_selection(("G,H[1,2]", "C[1,2,1]", "P")) == ["G", "H[1,2]", "C[1,2,1]", "P"]


def test_print_single_elements(p2r: str, tmp_path: Path) -> None:
    _info, graph = _load(p2r)
    rng = np.random.default_rng(5)
    st = State(rng.normal(size=(3, 2)), rng.normal(size=(3, 2)), rng.normal(size=(3, 2)))
    ref = Plan(graph).evaluate(2, 0, st)
    for args in (["--quantity", "H[1,1]"], ["--element", "H[2,1]", "--quantity", "G"],
                 ["--quantity", "G,H[1,2]"]):
        for lang in ("python", "c", "text"):
            code = _ok("print", "--db", p2r, "--lang", lang, *args)
            if lang == "python":
                out = python_function(code)(st.q, st.qd, st.qdd)
            elif lang == "c":
                if GCC is None:
                    continue
                out = run_c(code, compile_c(code, tmp_path, "el"), 2, 0, st)
            else:
                assert "H[1,1] = " in code if "H[1,1]" in args else "H[1,2] = " in code
                continue
            picked = {"H[1,1]": [(0, 0)], "H[2,1]": [(0, 1), (1, 0)],
                      "G,H[1,2]": [(0, 1), (1, 0)]}[args[1]]
            for i, j in picked:
                assert rel_err(out["H"][:, i, j], ref["H"][:, i, j]) <= TOL
            assert "C" not in out and "P" not in out
            if "G" in args or "G,H[1,2]" in args:
                assert rel_err(out["G"], ref["G"]) <= TOL
            else:
                assert "G" not in out
    for bad in ("H[1,3]", "H[1]", "X[1]", "B[1,1]"):
        code, out = _cli("print", "--db", p2r, "--quantity", bad)
        assert code == 2 and len(out.strip().splitlines()) == 1, (bad, out)


# -- in memory, no database -------------------------------------------------------------


def _no_database(monkeypatch: pytest.MonkeyPatch) -> None:
    import sqlalchemy

    def refuse(*_a: Any, **_k: Any) -> Any:
        raise AssertionError("a database was opened")

    monkeypatch.setattr(sqlalchemy, "create_engine", refuse)
    monkeypatch.setattr("robosym.db.database.open_engine", refuse)


def test_in_memory_graph_printed_and_evaluated_against_pinocchio(
        monkeypatch: pytest.MonkeyPatch) -> None:
    _no_database(monkeypatch)
    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    graph = form_graph(mech)
    header = PrintHeader.from_mechanism(mech)
    code = print_graph(graph, header, "python", [], name="p2r_mem")
    ns: dict[str, Any] = {}
    exec(compile(code, "<printed>", "exec"), ns)
    fn = ns["p2r_mem"]
    model = model_from_mechanism(mech)
    data = model.createData()
    rng = np.random.default_rng(8)
    q = rng.uniform(-math.pi, math.pi, (4, 2))
    out = fn(q)
    ev = evaluate_graph(graph, mech.n, mech.n_constraints, q)
    for s in range(len(q)):
        qp = pin_configuration(model, q[s])
        M = pin.crba(model, data, qp).copy()
        H = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, qp).copy()
        for got in (out, ev):
            assert rel_err(got["H"][s], H) <= TOL
            assert rel_err(got["G"][s], g) <= TOL
    assert c_signature(print_graph(graph, header, "c", ["G"]))[0] == "planar_2r"
