"""model_print: the printed text, Python and C compute the model the graph computes, their
headers state the operation count of robosym.core.opcount (which is the count of their operators),
and no name from a mechanism file can break or inject code."""

from __future__ import annotations

import ast
import ctypes
import inspect
import itertools
import re
import shutil
import subprocess
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym import samples
from robosym.app.model import Model
from robosym.core import phases as ph
from robosym.core.graph import CalculatingGraph
from robosym.core.mechanism import Body, Lin, Mechanism, lin_vector
from robosym.core.model_info import ModelInfo
from robosym.core.opcount import OpCount, graph_cost
from robosym.db import store
from robosym.db.database import init_database, open_engine, transaction
from robosym.errors import InputError
from robosym.evaluation.evaluate import Plan
from robosym.evaluation.states import State
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import Namer, comment_safe, print_graph
from robosym.printing.c_languages import fma_lines
from tests.conftest import EXAMPLES
from tests.pinref import model_from_mechanism, pin_configuration

TOL = 1e-9
GCC = shutil.which("gcc")
STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"]
ORDER = ["q", "qd", "qdd", "sigma", "param", "H", "C", "G", "B", "P"]
PY_SIGNATURE = ["q", "qd", "qdd", "sigma", "params"]
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc not on PATH (.ci/run installs it)")


def require_gcc() -> None:
    """Skip the rest of the test, visibly, where there is no C compiler."""
    if GCC is None:
        pytest.skip("gcc not on PATH (.ci/run installs it): the printed C is not compiled")


def print_db(db: str, lang: str, quantities, name=None) -> str:  # type: ignore[no-untyped-def]
    with Model(db) as m:
        return m.print(lang, quantities, name=name)


def form_db(db: str, path: str):  # type: ignore[no-untyped-def]
    with Model(db) as m:
        return m.form(path)


def status_db(db: str):  # type: ignore[no-untyped-def]
    with Model(db) as m:
        return m.status()


def step_db(db: str, command: str):  # type: ignore[no-untyped-def]
    with Model(db) as m:
        return m.step(command)


def rel_err(a: Any, b: Any) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(1.0, np.linalg.norm(b)))


# -- building models -----------------------------------------------------------------------


def _save(db: str, mech: Mechanism) -> None:
    engine = open_engine(db, write=True)
    try:
        with transaction(engine) as s:
            store.save_model(s, mech, form_graph(mech), ph.STARTING_GRAPH, {})
    finally:
        engine.dispose()


def _load(db: str) -> tuple[ModelInfo, CalculatingGraph]:
    engine = open_engine(db, write=False)
    try:
        with transaction(engine) as s:
            info = store.require_model(s)
            return info, store.load_graph(s, info.graph_id)
    finally:
        engine.dispose()


MODELS = ["puma560", "planar_2r", "torso_two_arms", "fourbar", "random_tree"]


def _form(tmp: Path, which: str) -> str:
    db = str(tmp / f"{which}.db")
    init_database(db)
    if which == "random_tree":
        _save(db, samples.random_mechanism(11, 5, tree=True, prismatic_fraction=0.4))
    else:
        form_db(db, str(EXAMPLES / f"{which}.yaml"))
    return db


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    tmp = tmp_path_factory.mktemp("models")
    return {m: _form(tmp, m) for m in MODELS}


# -- running the printed code --------------------------------------------------------------


def _states(n: int, k: int, count: int, seed: int) -> State:
    rng = np.random.default_rng(seed)
    return State(rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
                 rng.normal(size=(count, n)), rng.normal(size=(count, k)) if k else None)


def python_function(code: str) -> Callable[..., dict[str, np.ndarray]]:
    ns: dict[str, Any] = {}
    exec(compile(code, "<printed>", "exec"), ns)
    name = re.search(r"^def (\w+)\(", code, re.M)
    assert name is not None
    return ns[name.group(1)]


def run_python(code: str, st: State, params: dict[str, float] | None = None
               ) -> dict[str, np.ndarray]:
    fn = python_function(code)
    given = {"qd": st.qd, "qdd": st.qdd, "sigma": st.sigma, "params": params}
    args = {a: given[a] for a in inspect.signature(fn).parameters if a != "q"}
    return fn(st.q, **args)


def c_signature(code: str) -> tuple[str, list[str]]:
    m = re.search(r"^void (\w+)\(([^)]*)\)$", code, re.M)
    assert m is not None
    return m.group(1), [a.split("*")[-1].strip() for a in m.group(2).split(",")]


def c_parameters(code: str) -> list[tuple[str, float]]:
    return [(m.group(2), float(m.group(3))) for m in
            re.finditer(r"param\[(\d+)\] = (\w+) \(nominal ([^;)\s]+)", code)]


_LIBRARIES = itertools.count()


def compile_c(code: str, tmp: Path, stem: str) -> ctypes.CDLL:
    """Compile with the strict flags (object file), then as a shared library under a name
    never used before (dlopen would hand back a library already loaded from that path)."""
    assert GCC is not None
    stem = f"{stem}_{next(_LIBRARIES)}"
    src = tmp / f"{stem}.c"
    src.write_text(code)
    strict = subprocess.run([GCC, *STRICT, "-c", str(src), "-o", str(tmp / f"{stem}.o")],
                            capture_output=True, text=True)
    assert strict.returncode == 0, strict.stderr
    lib = tmp / f"{stem}.so"
    res = subprocess.run([GCC, *STRICT, "-shared", "-fPIC", str(src), "-o", str(lib), "-lm"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return ctypes.CDLL(str(lib))


def run_c(code: str, lib: ctypes.CDLL, n: int, k: int, st: State,
          params: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    name, args = c_signature(code)
    assert args == [a for a in ORDER if a in args]
    fn = getattr(lib, name)
    fn.restype = None
    param = np.array([(params or {}).get(p, v) for p, v in c_parameters(code)])
    shapes = {"H": (n, n), "C": (n, n, n), "G": (n,), "B": (n, k), "P": (n,)}
    outs: dict[str, list[np.ndarray]] = {a: [] for a in args if a in shapes}
    for s in range(st.count):
        inputs = {"q": st.q[s], "qd": st.qd[s] if st.qd is not None else None,
                  "qdd": st.qdd[s] if st.qdd is not None else None,
                  "sigma": st.sigma[s] if st.sigma is not None else None, "param": param}
        arrays: list[np.ndarray | None] = []
        for a in args:
            if a in shapes:
                arr = np.full(shapes[a], np.nan)  # every entry must be written
                outs[a].append(arr)
            elif inputs[a] is None or inputs[a].size == 0:
                arr = None  # an input the model does not read may be NULL
            else:
                arr = np.ascontiguousarray(inputs[a], dtype=float)
            arrays.append(arr)
        fn(*[None if arr is None else arr.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
             for arr in arrays])
    return {a: np.array(v) for a, v in outs.items()}


def run_text(code: str, n: int, st: State, params: dict[str, float] | None = None
             ) -> dict[str, np.ndarray]:
    """Execute the text form itself (it reads as Python with 1-based subscripts)."""
    k = st.sigma.shape[1] if st.sigma is not None else 0
    out: dict[str, list[np.ndarray]] = {q: [] for q in "HCGBP"}
    params_line = re.search(r"^# parameters: (.*)$", code, re.M)
    nominal = dict(re.findall(r"(\w+) = (\S+?)(?:,|$)", params_line.group(1))) \
        if params_line else {}
    for s in range(st.count):
        ns: dict[str, Any] = {"sin": np.sin, "cos": np.cos}
        ns.update({p: float((params or {}).get(p, v)) for p, v in nominal.items()})
        for i in range(n):
            ns[f"q{i + 1}"] = st.q[s, i]
            ns[f"qd{i + 1}"] = st.qd[s, i] if st.qd is not None else 0.0
            ns[f"qdd{i + 1}"] = st.qdd[s, i] if st.qdd is not None else 0.0
        for i in range(k):
            ns[f"sigma{i + 1}"] = st.sigma[s, i]  # type: ignore[index]
        d: dict[str, Any] = {"H": {}, "G": {}, "B": {}, "P": {},
                             "C": defaultdict(lambda: defaultdict(dict))}
        ns.update(d)
        exec(code, ns)
        H = np.zeros((n, n))
        for (i, j), v in d["H"].items():
            H[i - 1, j - 1] = H[j - 1, i - 1] = v
        C = np.zeros((n, n, n))
        for i, row in d["C"].items():
            for j, col in row.items():
                for kk, v in col.items():
                    C[i - 1, j - 1, kk - 1] = C[i - 1, kk - 1, j - 1] = v
        G = np.zeros(n)
        P = np.zeros(n)
        B = np.zeros((n, k))
        for i, v in d["G"].items():
            G[i - 1] = v
        for i, v in d["P"].items():
            P[i - 1] = v
        for (i, j), v in d["B"].items():
            B[i - 1, j - 1] = v
        for key, arr in zip("HCGBP", (H, C, G, B, P), strict=False):
            out[key].append(arr)
    return {key: np.array(v) for key, v in out.items()}


# -- counting the printed operators --------------------------------------------------------

_TOKEN = re.compile(r"\d+\.\d*(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+|\d+|[A-Za-z_]\w*|\.\.\.|\S")


def count_operators(code: str) -> OpCount:
    """``*``, binary ``+``/``-`` and sin/cos calls between the computation markers; a fused
    ROBOSYM_FMA(a, b, c) = a*b + c is one of each."""
    lines = code.splitlines()
    start = next(i for i, line in enumerate(lines) if "begin computation" in line)
    end = next(i for i, line in enumerate(lines) if "end computation" in line)
    mul = add = fn = 0
    for line in lines[start + 1 : end]:
        line = re.sub(r"/\*.*?\*/", "", line).split("#")[0]  # the database-name notes
        toks = _TOKEN.findall(line)
        for pos, tok in enumerate(toks):
            prev = toks[pos - 1] if pos else ""
            if tok == "*":
                mul += 1
            elif tok == "ROBOSYM_FMA":
                mul += 1
                add += 1
            elif tok in "+-" and (re.fullmatch(r"[\w.]+|\d[\w.+-]*", prev) or prev in (")", "]")):
                add += 1
            elif tok in ("sin", "cos") and toks[pos + 1 : pos + 2] == ["("]:
                fn += 1
            elif tok in ("/", "**", "%"):
                raise AssertionError(f"unexpected operator {tok!r} in {line!r}")
    return OpCount(mul, add, fn)


def header_count(code: str) -> OpCount:
    m = re.search(r"operations: mul (\d+), add (\d+), fn (\d+), total (\d+)", code)
    assert m is not None
    c = OpCount(int(m.group(1)), int(m.group(2)), int(m.group(3)))
    assert c.total == int(m.group(4))
    return c


def _roots(graph: CalculatingGraph, quantities: list[str]) -> list[int]:
    chosen = quantities or ["H", "C", "G", "B", "P"]
    return [e.code for e in graph.elements if e.quantity in chosen]


# -- the tests -----------------------------------------------------------------------------


def _check_all_languages(db: str, tmp: Path, quantities: list[str], seed: int,
                         reference_graph: CalculatingGraph | None = None) -> dict[str, str]:
    info, graph = _load(db)
    n, k = info.n, info.n_constraints
    st = _states(n, k, 4, seed)
    ref = Plan(reference_graph or graph).evaluate(n, k, st)
    printed = {}
    for lang in ("text", "python", "c"):
        code = print_db(db, lang, quantities)
        printed[lang] = code
        assert header_count(code) == graph_cost(graph, _roots(graph, quantities))
        assert count_operators(code) == header_count(code), lang
        if lang == "python":
            got = run_python(code, st)
        elif lang == "c":
            require_gcc()
            got = run_c(code, compile_c(code, tmp, f"m{seed}"), n, k, st)
        else:
            got = run_text(code, n, st)
        chosen = quantities or [q for q in "HCGBP" if q != "B" or k]
        if lang != "text":
            assert sorted(got) == sorted(chosen)
        for q in chosen:
            assert rel_err(got[q], ref[q]) <= TOL, (lang, q)
    return printed


@pytest.mark.parametrize("which", MODELS)
def test_printed_code_matches_the_reference_evaluator(
        models: dict[str, str], which: str, tmp_path: Path) -> None:
    _check_all_languages(models[which], tmp_path, [], 1)


@pytest.mark.parametrize("quantities", [["G"], ["H", "P"], ["C"], ["B", "G"]])
def test_chosen_quantities_only(models: dict[str, str], quantities: list[str],
                                tmp_path: Path) -> None:
    printed = _check_all_languages(models["fourbar"], tmp_path, quantities, 2)
    name, args = c_signature(printed["c"])
    assert name == "fourbar"
    assert [a for a in args if a in "HCGBP"] == [q for q in "HCGBP" if q in quantities]
    if quantities == ["G"]:
        assert args == ["q", "qd", "qdd", "sigma", "param", "G"]
        fn = python_function(printed["python"])
        assert list(inspect.signature(fn).parameters) == PY_SIGNATURE
    if "P" in quantities:
        assert args[:4] == ["q", "qd", "qdd", "sigma"]
    # the header's layout line names the printed arrays of more than one axis, no other
    layout = next(ln[3:] for ln in printed["c"].splitlines() if "0-based" in ln)
    with Model(models["fourbar"]) as m:
        n, k = m.info().n, m.info().n_constraints
    want = {"G": "every output is a vector (0-based)",
            "B": f"row-major, 0-based: B[i*{k}+j] ({n}x{k})",
            "C": f"row-major, 0-based: C[(i*{n}+j)*{n}+k] ({n}x{n}x{n}, C[i][j][k] = C[i][k][j])",
            "H": f"row-major, 0-based: H[i*{n}+j] ({n}x{n}, symmetric)"}
    assert layout == want[next((q for q in "HCB" if q in quantities), "G")]


def test_header_count_is_the_status_count(models: dict[str, str]) -> None:
    db = models["puma560"]
    ops = status_db(db).operations
    for lang in ("text", "python", "c"):
        c = header_count(print_db(db, lang, []))
        assert c.as_dict() == ops


@pytest.mark.parametrize("which", ["puma560", "planar_2r"])
def test_printed_code_matches_pinocchio(models: dict[str, str], which: str,
                                        tmp_path: Path) -> None:
    mech = load_mechanism(EXAMPLES / f"{which}.yaml")
    model = model_from_mechanism(mech)
    data = model.createData()
    n = mech.n
    st = _states(n, 0, 3, 3)
    db = models[which]
    py = run_python(print_db(db, "python", []), st)
    outs = [py]
    require_gcc()
    code = print_db(db, "c", [])
    outs.append(run_c(code, compile_c(code, tmp_path, which), n, 0, st))
    for out in outs:
        for s in range(st.count):
            qp = pin_configuration(model, st.q[s])
            M = pin.crba(model, data, qp).copy()
            H = np.triu(M) + np.triu(M, 1).T
            g = pin.computeGeneralizedGravity(model, data, qp).copy()
            assert st.qd is not None and st.qdd is not None
            cor = pin.rnea(model, data, qp, st.qd[s], np.zeros(n)) - g
            assert rel_err(out["H"][s], H) <= TOL
            assert rel_err(out["G"][s], g) <= TOL
            assert rel_err(np.einsum("ijk,j,k->i", out["C"][s], st.qd[s], st.qd[s]), cor) <= TOL
            assert rel_err(out["P"][s], pin.rnea(model, data, qp, st.qd[s], st.qdd[s])) <= TOL


def test_python_is_vectorised_and_takes_parameters(models: dict[str, str],
                                                   tmp_path: Path) -> None:
    db = models["planar_2r"]
    _info, graph = _load(db)
    code = print_db(db, "python", [])
    fn = python_function(code)
    assert list(inspect.signature(fn).parameters) == PY_SIGNATURE
    rng = np.random.default_rng(4)
    q, qd, qdd = (rng.normal(size=(2, 3, 2)) for _ in range(3))
    params = {"m1": 3.5, "lc2": 0.25}
    out = fn(q, qd, qdd, params=params)
    assert out["H"].shape == (2, 3, 2, 2) and out["C"].shape == (2, 3, 2, 2, 2)
    assert out["G"].shape == (2, 3, 2) and out["P"].shape == (2, 3, 2)
    st = State(q.reshape(6, 2), qd.reshape(6, 2), qdd.reshape(6, 2))
    ref = Plan(graph).evaluate(2, 0, st, params)
    for key in "HCGP":
        assert rel_err(out[key].reshape(ref[key].shape), ref[key]) <= TOL
    # one state without batch axes; qd, qdd default to zero
    one = fn(q[0, 0])
    assert one["H"].shape == (2, 2)
    assert rel_err(one["P"], one["G"]) <= TOL
    with pytest.raises(ValueError, match="unknown parameter"):
        fn(q, params={"nope": 1.0})
    require_gcc()
    c = print_db(db, "c", [])
    assert [p for p, _ in c_parameters(c)] == [v.name for v in graph.variables
                                                if v.type == 1]
    got = run_c(c, compile_c(c, tmp_path, "p2r"), 2, 0, st, params)
    for key in "HCGP":
        assert rel_err(got[key], ref[key]) <= TOL


def test_c_layout(models: dict[str, str]) -> None:
    code = print_db(models["puma560"], "c", [])
    name, args = c_signature(code)
    assert name == "puma560" and args == ["q", "qd", "qdd", "sigma", "param", "H", "C", "G", "P"]
    assert "const double t1 = " in code
    for i in range(1, 7):
        assert code.count(f"const double S{i} = sin(q[{i - 1}]);") <= 1
    assert re.search(r"^ \* operations: mul \d+, add \d+, fn \d+, total \d+$", code, re.M)
    assert re.search(r"^ \* void puma560\(.*\);$", code, re.M)
    text = print_db(models["puma560"], "text", [])
    assert "H[1,1] = " in text and re.search(r"^C\[\d\]\[\d\]\[\d\] = ", text, re.M)
    assert re.search(r"^# joints \(6\): 1 q1 \(revolute\)", text, re.M)


def test_printing_after_redundant_operations(tmp_path: Path) -> None:
    for which in ("puma560", "fourbar", "planar_2r"):
        db = _form(tmp_path, which)
        _, before = _load(db)
        step_db(db, "redundant")
        _check_all_languages(db, tmp_path, [], 5, reference_graph=before)
        _check_all_languages(db, tmp_path, [], 6)


def test_cli_print_writes_the_file(models: dict[str, str], tmp_path: Path) -> None:
    db = models["fourbar"]
    out = tmp_path / "fourbar.c"
    res = CliRunner().invoke(cli, ["print", "--db", db, "--lang", "c", "-o", str(out)],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert out.read_text() == print_db(db, "c", [])
    require_gcc()
    compile_c(out.read_text(), tmp_path, "cli")
    res = CliRunner().invoke(cli, ["print", "--db", db, "--quantity", "G,H"],
                             catch_exceptions=False)
    assert res.exit_code == 0 and "G[1] = " in res.output and "P[1]" not in res.output
    res = CliRunner().invoke(cli, ["print", "--db", models["puma560"], "--quantity", "B"])
    assert res.exit_code == 2
    res = CliRunner().invoke(cli, ["print", "--db", db, "--quantity", "X"])
    assert res.exit_code == 2


# -- hostile names -------------------------------------------------------------------------

HOSTILE_PARAMS = {
    "int": 1.1, "return": 0.9, "class": 0.7, "S1": 0.45, "t1": 0.35, "1abc": 0.2,
    "a b": 0.15, "a_b": 0.12, "a-b": 0.11, "π": 0.31, "l*/1": 0.6, "x'\n\"": 0.3,
    "sin": 2.5, "np": 1.7, "q": 0.05, "param": 0.08, "__import__": 0.09,
}


def _hostile_mechanism() -> Mechanism:
    p = list(HOSTILE_PARAMS)
    zero = lin_vector([0.0, 0.0, 0.0])

    def body(name: str, joint: str, parent: int, x: str | float, m: str, c: str, i: str) -> Body:
        return Body(name=name, joint_name=joint, joint_kind="revolute", parent=parent,
                    origin_rotation=np.eye(3), origin_translation=lin_vector([x, 0.0, 0.0]),
                    axis=np.array([0.0, 0.0, 1.0]), mass=Lin.of(m), com=lin_vector([c, 0.0, 0.0]),
                    inertia=(zero, zero, lin_vector([0.0, 0.0, i])))

    bodies = [body("l1", 'return */ exit(1); /* "\n', -1, 0.0, p[0], p[1], p[2]),
              body("l2", "int", 0, p[3], p[4], p[5], p[6]),
              body("l3", "déjà\\", 1, p[7], p[8], p[9], p[10]),
              body("l4", "??/", 2, p[11], p[12], p[13], p[14])]
    name = 'int */\n#include <stdio.h>\n"""); import os; os.system("x") #\\'
    return Mechanism(name, bodies, gravity=np.array([0.0, -9.81, 0.0]),
                     parameters=dict(HOSTILE_PARAMS), source_text="hostile")


def test_hostile_names(tmp_path: Path) -> None:
    db = str(tmp_path / "hostile.db")
    init_database(db)
    mech = _hostile_mechanism()
    _save(db, mech)
    _info, graph = _load(db)
    used = {v.name for v in graph.variables if v.type == 1}
    assert len(used) >= 12
    st = _states(4, 0, 3, 7)
    # (formation renames a parameter whose name is taken, e.g. S1 -> S1_17; the graph's
    # names are the ones the evaluator and the printed code take)
    params = {v.name: 1.3 * (v.value or 0.0) for v in graph.variables if v.type == 1}
    ref = Plan(graph).evaluate(4, 0, st, params)
    ref0 = Plan(graph).evaluate(4, 0, st)
    for lang in ("text", "python", "c"):
        code = print_db(db, lang, [])
        assert count_operators(code) == header_count(code) == graph_cost(graph)
        for line in code.splitlines():  # what the names say stays inside comments
            if "os.system" in line or "exit(1)" in line:
                assert line.startswith(("# ", " * ")), line
        comments = re.findall(r"/\*.*?\*/", code, re.S) if lang == "c" else \
            [line for line in code.splitlines() if line.lstrip().startswith("#")]
        for c in comments:
            assert "\\" not in c and "??" not in c
        if lang == "c":
            # exactly one comment open and one close per comment
            assert code.count("/*") == code.count("*/") == len(comments)
            # no directive but the printer's own (the sin/cos kernel's, ROBOSYM_FMA's)
            ours = {"#include <math.h>", "#include <stdint.h>", "#include <string.h>",
                    "#if !defined(__ASSOCIATIVE_MATH__)", "#pragma GCC unroll 1",
                    "#if defined(__ASSOCIATIVE_MATH__)  /* libm */", "#else", "#endif",
                    *(d for d in fma_lines("fma") if d.startswith("#"))}
            assert set(re.findall(r"^[ \t]*#.*$", code, re.M)) <= ours
            require_gcc()
            name, _args = c_signature(code)
            assert re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name)
            lib = compile_c(code, tmp_path, "hostile")
            cpar = c_parameters(code)
            assert len(cpar) == len(used) and len({n for n, _ in cpar}) == len(used)
            order = [v.name for v in graph.variables if v.type == 1]
            got = run_c(code, lib, 4, 0, st)
            by_name = dict(zip([n for n, _ in cpar], order, strict=False))
            got2 = run_c(code, lib, 4, 0, st, {n: params[by_name[n]] for n, _ in cpar})
        elif lang == "python":
            tree = ast.parse(code)
            assert [type(node).__name__ for node in tree.body] == \
                ["Import"] + ["Assign"] * 3 + ["FunctionDef"]
            fn = python_function(code)
            got = fn(st.q, st.qd, st.qdd)
            got2 = fn(st.q, st.qd, st.qdd, params=params)
            assert set(fn.__globals__["PARAMETERS"]) == used
        else:
            continue
        for key in "HCGP":
            assert rel_err(got[key], ref0[key]) <= TOL, (lang, key)
            assert rel_err(got2[key], ref[key]) <= TOL, (lang, key)


def test_namer_makes_distinct_safe_identifiers() -> None:
    namer = Namer()
    names = [namer.identifier(x) for x in ["a b", "a_b", "a-b", "int", "return", "def",
                                           "1x", "", "π", "t1", "S2", "sin", "main", "x__y"]]
    assert len(set(names)) == len(names)
    for n in names:
        assert re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", n) and "__" not in n
    for bad in ("int", "return", "def", "t1", "S2", "sin", "main"):
        assert bad not in names
    assert comment_safe("a */ b\n/* c \\ ??/") .count("*/") == 0
    assert "\n" not in comment_safe("a\nb")


def test_unknown_language_and_quantity(models: dict[str, str]) -> None:
    info, graph = _load(models["planar_2r"])
    with pytest.raises(InputError):
        print_graph(graph, info, "fortran", [])
    with pytest.raises(InputError):
        print_graph(graph, info, "c", ["B"])
    with pytest.raises(InputError):
        print_graph(graph, info, "c", ["Q"])


def test_reduce_reports_each_quantity_alone_as_its_printed_code_counts(tmp_path: Path) -> None:
    """reduce prints each quantity's operation count alone; each is the number of operators
    in the printed C of that quantity (counted in the code, not by robosym), and status
    shows the same line."""
    db = f"sqlite:///{tmp_path / 'q.db'}"
    run = CliRunner().invoke
    assert run(cli, ["form", str(EXAMPLES / "puma560.yaml"), "--db", db,
                     "--coriolis-matrix"]).exit_code == 0
    res = run(cli, ["reduce", "--db", db])
    assert res.exit_code == 0, res.output
    line = next(x for x in res.output.splitlines() if x.startswith("operations by quantity"))
    got = dict(item.rsplit(" ", 1) for item in line.split(": ", 1)[1].split(", "))
    assert list(got) == ["H", "C", "G", "P", "Cm"]
    with Model(db) as m:
        for q, total in got.items():
            assert count_operators(m.print("c", [q])).total == int(total), q
    status = run(cli, ["status", "--db", db])
    assert line in status.output
