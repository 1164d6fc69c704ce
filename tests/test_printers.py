"""Issue 16 items 2-3: the model as SymPy matrices (Model.to_sympy, print --lang sympy), as a
MATLAB/Octave function file (--lang matlab) and as a C++/Eigen header (--lang cpp), each
run and compared with Pinocchio (crba, computeGeneralizedGravity, rnea) on planar_2r and
puma560."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym.app.model import Model
from robosym.errors import InputError
from robosym.formation.newton_euler import form_graph
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, print_graph
from tests.conftest import EXAMPLES
from tests.pinref import model_from_mechanism, pin_configuration
from tests.test_printing import count_operators, header_count, rel_err

TOL = 1e-9
WHICH = ["planar_2r", "puma560"]
OCTAVE = shutil.which("octave-cli")
GXX = shutil.which("g++")


def _eigen_include() -> Path | None:
    """The Eigen headers that the cmeel-eigen pip package ships."""
    roots = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"], *sys.path}
    for root in roots:
        inc = Path(root) / "cmeel.prefix" / "include" / "eigen3"
        if (inc / "Eigen" / "Core").is_file():
            return inc
    return None


EIGEN = _eigen_include()


def _ok(*args: str) -> str:
    res = CliRunner().invoke(cli, list(args))
    assert res.exit_code == 0, res.output
    return res.output


@pytest.fixture(scope="module")
def formed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """planar_2r and puma560 formed (graph_form only) into their databases."""
    tmp = tmp_path_factory.mktemp("printers")
    out = {}
    for which in WHICH:
        db = str(tmp / f"{which}.db")
        _ok("form", str(EXAMPLES / f"{which}.yaml"), "--db", db, "-q")
        out[which] = db
    return out


def _states(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
            rng.normal(size=(count, n)))


def _pinocchio(which: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
               ) -> dict[str, np.ndarray]:
    """H = crba, G = computeGeneralizedGravity, qd' C qd = rnea(q, qd, 0) - G,
    P = rnea(q, qd, qdd), for every state."""
    model = model_from_mechanism(load_mechanism(EXAMPLES / f"{which}.yaml"))
    data = model.createData()
    out: dict[str, list[np.ndarray]] = {"H": [], "G": [], "Cqd": [], "P": []}
    for s in range(len(q)):
        qp = pin_configuration(model, q[s])
        M = pin.crba(model, data, qp).copy()
        out["H"].append(np.triu(M) + np.triu(M, 1).T)
        g = pin.computeGeneralizedGravity(model, data, qp).copy()
        out["G"].append(g)
        out["Cqd"].append(pin.rnea(model, data, qp, qd[s], np.zeros_like(qd[s])).copy() - g)
        out["P"].append(pin.rnea(model, data, qp, qd[s], qdd[s]).copy())
    return {k: np.array(v) for k, v in out.items()}


def _compare(got: dict[str, np.ndarray], ref: dict[str, np.ndarray], qd: np.ndarray,
             what: str) -> None:
    """got: H (N, n, n), C (N, n, n, n), G (N, n), P (N, n)."""
    for s in range(len(qd)):
        assert rel_err(got["H"][s], ref["H"][s]) <= TOL, (what, "H", s)
        assert rel_err(got["G"][s], ref["G"][s]) <= TOL, (what, "G", s)
        assert rel_err(got["P"][s], ref["P"][s]) <= TOL, (what, "P", s)
        cqd = np.einsum("ijk,j,k->i", got["C"][s], qd[s], qd[s])
        assert rel_err(cqd, ref["Cqd"][s]) <= TOL, (what, "C", s)


# -- SymPy ---------------------------------------------------------------------------------


def _lambdified(mats: dict[str, Any], n: int, params: dict[Any, float | None]) -> Any:
    """One NumPy function (q, qd, qdd) -> dict of arrays from the SymPy matrices."""
    import sympy

    syms = [sympy.Symbol(f"{p}{i + 1}", real=True) for p in ("q", "qd", "qdd")
            for i in range(n)]
    exprs = [mats["H"], *mats["C"], mats["G"], mats["P"]]
    sub = {k: v for k, v in params.items() if v is not None}
    exprs = [e.subs(sub) for e in exprs]
    fn = sympy.lambdify(syms, exprs, modules="numpy", cse=True)

    def call(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, np.ndarray]:
        outs: dict[str, list[np.ndarray]] = {"H": [], "C": [], "G": [], "P": []}
        for s in range(len(q)):
            r = [np.asarray(x, dtype=float) for x in fn(*q[s], *qd[s], *qdd[s])]
            outs["H"].append(r[0])
            outs["C"].append(np.array(r[1:1 + n]))
            outs["G"].append(r[1 + n].ravel())
            outs["P"].append(r[2 + n].ravel())
        return {k: np.array(v) for k, v in outs.items()}

    return call


def _nominal(db: str) -> dict[Any, float | None]:
    import sympy

    with Model(db) as m:
        return {sympy.Symbol(k, real=True): v
                for k, v in m.info().options.get("parameters", {}).items()}


@pytest.mark.parametrize("which", WHICH)
def test_to_sympy_matches_pinocchio(formed: dict[str, str], which: str) -> None:
    import sympy

    with Model(formed[which]) as m:
        mats = m.to_sympy()
        n = m.info().n
    assert sorted(mats) == ["C", "G", "H", "P"]
    assert isinstance(mats["H"], sympy.Matrix) and mats["H"].shape == (n, n)
    assert len(mats["C"]) == n and all(c.shape == (n, n) for c in mats["C"])
    assert mats["G"].shape == (n, 1) and mats["P"].shape == (n, 1)
    assert mats["H"] == mats["H"].T
    free = set().union(*(e.free_symbols for e in [mats["H"], *mats["C"], mats["G"],
                                                  mats["P"]]))
    inputs = {f"{p}{i + 1}" for p in ("q", "qd", "qdd") for i in range(n)}
    params = _nominal(formed[which])
    assert {s.name for s in free} <= inputs | {s.name for s in params}
    q, qd, qdd = _states(n, 4, 11)
    got = _lambdified(mats, n, params)(q, qd, qdd)
    _compare(got, _pinocchio(which, q, qd, qdd), qd, f"sympy {which}")


@pytest.mark.parametrize("which", WHICH)
def test_sympy_diff_of_h_is_the_finite_difference_of_crba(formed: dict[str, str],
                                                          which: str) -> None:
    """d/dq_j of H by sympy.diff (a real symbolic object) against central differences of
    pin.crba."""
    import sympy

    with Model(formed[which]) as m:
        H = m.to_sympy(["H"])["H"]
        n = m.info().n
    params = {k: v for k, v in _nominal(formed[which]).items() if v is not None}
    qs = [sympy.Symbol(f"q{i + 1}", real=True) for i in range(n)]
    model = model_from_mechanism(load_mechanism(EXAMPLES / f"{which}.yaml"))
    data = model.createData()

    def crba(q: np.ndarray) -> np.ndarray:
        M = pin.crba(model, data, pin_configuration(model, q)).copy()
        return np.triu(M) + np.triu(M, 1).T

    q0 = _states(n, 1, 5)[0][0]
    h = 1e-6
    for j in range(n):
        dH = sympy.lambdify(qs, H.diff(qs[j]).subs(params), modules="numpy", cse=True)
        got = np.asarray(dH(*q0), dtype=float)
        e = np.zeros(n)
        e[j] = h
        fd = (crba(q0 + e) - crba(q0 - e)) / (2 * h)
        assert rel_err(got, fd) <= 1e-6, (which, j)


def test_to_sympy_needs_no_database_and_chosen_elements() -> None:
    import sympy

    from robosym.printing.sympy_export import graph_to_sympy, parameter_values

    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    graph, header = form_graph(mech), PrintHeader.from_mechanism(mech)
    full = graph_to_sympy(graph, header)
    part = graph_to_sympy(graph, header, ["H[1,2]", "G"])
    assert sorted(part) == ["G", "H"]
    assert part["H"][0, 1] == part["H"][1, 0] == full["H"][0, 1]
    assert part["H"][0, 0] == 0 and part["G"] == full["G"]
    values = parameter_values(graph, header)
    assert values[sympy.Symbol("l1", real=True)] == 1.0


def test_missing_sympy_is_one_clear_input_error(formed: dict[str, str],
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "sympy", None)  # import sympy raises ImportError
    with Model(formed["planar_2r"]) as m, pytest.raises(InputError) as err:
        m.to_sympy()
    assert str(err.value) == "sympy is not installed: pip install 'robosym[sympy]'"
    # printing the SymPy module is only text: it does not need sympy
    assert "import sympy" in _ok("print", "--db", formed["planar_2r"], "--lang", "sympy")


@pytest.mark.parametrize("which", WHICH)
def test_printed_sympy_module_runs_standalone(formed: dict[str, str], which: str,
                                              tmp_path: Path) -> None:
    path = tmp_path / f"{which}_sym.py"
    _ok("print", "--db", formed[which], "--lang", "sympy", "-o", str(path))
    code = path.read_text()
    assert header_count(code) == count_operators(code)
    # A fresh interpreter runs the file: as a script (its __main__ block prints every
    # matrix) for planar_2r; puma560's module is imported and its matrices built, since
    # SymPy's str of them alone takes ~8 s and the __main__ block is the same text.
    main = code[code.index('if __name__ == "__main__":'):]
    assert f"in {which}().items():" in main
    script = [str(path)] if which == "planar_2r" else [
        "-c", f"import {path.stem} as m; print('H =', type(m.{which}()['H']).__name__)"]
    run = subprocess.run([sys.executable, *script], capture_output=True, text=True,
                         cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("H = Matrix(" if which == "planar_2r"
                                 else "H = MutableDenseMatrix")  # sympy.Matrix's class
    ns: dict[str, Any] = {}
    exec(compile(code, str(path), "exec"), ns)
    mats = ns[which]()
    import sympy

    params = {sympy.Symbol(k, real=True): v for k, v in ns["PARAMETERS"].items()}
    n = ns["N_JOINTS"]
    q, qd, qdd = _states(n, 3, 12)
    _compare(_lambdified(mats, n, params)(q, qd, qdd), _pinocchio(which, q, qd, qdd), qd,
             f"printed sympy {which}")


# -- MATLAB / Octave -----------------------------------------------------------------------


def _m_vector(x: np.ndarray) -> str:
    return "[" + ", ".join(repr(float(v)) for v in x) + "]"


def _run_octave(tmp: Path, name: str, calls: list[str]) -> list[list[float]]:
    """Run each call (which sets H, C, G, P) and read every output back, column-major."""
    lines = []
    for call in calls:
        lines.append(call)
        for out in ("H", "C", "G", "P"):
            lines.append(f"printf('%.17g ', {out}(:)); printf('\\n');")
    script = tmp / "drive_model.m"
    script.write_text("\n".join(lines) + "\n")
    assert OCTAVE is not None
    res = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--no-init-file", "--eval",
                          f"addpath('{tmp}'); drive_model"], capture_output=True, text=True,
                         cwd=tmp, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    rows = [[float(x) for x in line.split()] for line in res.stdout.splitlines() if line]
    assert len(rows) == 4 * len(calls), res.stdout
    return rows


@pytest.mark.skipif(OCTAVE is None, reason="octave-cli not on PATH (.ci/run installs it)")
@pytest.mark.parametrize("which", WHICH)
def test_matlab_function_in_octave_matches_pinocchio(formed: dict[str, str], which: str,
                                                     tmp_path: Path) -> None:
    path = tmp_path / f"{which}.m"
    _ok("print", "--db", formed[which], "--lang", "matlab", "-o", str(path))
    code = path.read_text()
    assert code.startswith(f"function [H, C, G, P] = {which}(q, qd, qdd, sigma, param)\n")
    assert header_count(code) == count_operators(code.replace("%", "#"))
    with Model(formed[which]) as m:
        n = m.info().n
    q, qd, qdd = _states(n, 3, 13)
    calls = [f"[H, C, G, P] = {which}({_m_vector(q[s])}, {_m_vector(qd[s])}', "
             f"{_m_vector(qdd[s])});" for s in range(len(q))]  # qd a column, sigma left out
    if "param(1)" in code:  # the nominal parameters passed explicitly give the same
        nominal = code.split("param = [", 1)[1].split("]", 1)[0]
        calls.append(f"[H, C, G, P] = {which}({_m_vector(q[0])}, {_m_vector(qd[0])}, "
                     f"{_m_vector(qdd[0])}, [], [{nominal}]);")
    rows = _run_octave(tmp_path, which, calls)
    got: dict[str, list[np.ndarray]] = {"H": [], "C": [], "G": [], "P": []}
    for c in range(len(calls)):
        H, C, G, P = rows[4 * c: 4 * c + 4]
        got["H"].append(np.reshape(H, (n, n), order="F"))
        got["C"].append(np.reshape(C, (n, n, n), order="F"))
        got["G"].append(np.array(G))
        got["P"].append(np.array(P))
    arr = {k: np.array(v) for k, v in got.items()}
    idx = list(range(len(q))) + ([0] if len(calls) > len(q) else [])
    ref = _pinocchio(which, q[idx], qd[idx], qdd[idx])
    _compare(arr, ref, qd[idx], f"octave {which}")


# -- C++ / Eigen ---------------------------------------------------------------------------


def _cpp_vector(x: np.ndarray) -> str:
    return ", ".join(repr(float(v)) for v in x)


@pytest.mark.skipif(GXX is None or EIGEN is None,
                    reason="g++ or the cmeel-eigen headers missing (.ci/run installs g++; "
                           "pip install cmeel-eigen)")
@pytest.mark.parametrize("which", WHICH)
def test_cpp_header_with_eigen_matches_pinocchio(formed: dict[str, str], which: str,
                                                 tmp_path: Path) -> None:
    header = tmp_path / f"{which}.hpp"
    _ok("print", "--db", formed[which], "--lang", "cpp", "-o", str(header))
    code = header.read_text()
    assert header_count(code) == count_operators(code.replace("//", "#"))
    with Model(formed[which]) as m:
        n = m.info().n
    assert f"inline void {which}(const Eigen::Matrix<double, {n}, 1>& q" in code
    q, qd, qdd = _states(n, 3, 14)
    nominal = [float(x.split("nominal ")[1].rstrip(")")) for x in code.splitlines()
               if x.startswith("// param(")]
    m_par = len(nominal)
    body = []
    for s in range(len(q)):
        body.append("    {\n"
                    f"        V q; q << {_cpp_vector(q[s])};\n"
                    f"        V qd; qd << {_cpp_vector(qd[s])};\n"
                    f"        V qdd; qdd << {_cpp_vector(qdd[s])};\n"
                    f"        {which}(q, qd, qdd, sigma, param, H, C, G, P);\n"
                    "        show(H, C, G, P);\n    }")
    main = f"""#include "{which}.hpp"
#include "{which}.hpp"  // the include guard
#include <cstdio>

typedef Eigen::Matrix<double, {n}, 1> V;
typedef Eigen::Matrix<double, {n}, {n}> M;

static void show(const M& H, const std::array<M, {n}>& C, const V& G, const V& P)
{{
    for (int i = 0; i < {n}; ++i) for (int j = 0; j < {n}; ++j) std::printf("%.17g ", H(i, j));
    std::printf("\\n");
    for (int i = 0; i < {n}; ++i) for (int j = 0; j < {n}; ++j) for (int k = 0; k < {n}; ++k)
        std::printf("%.17g ", C[i](j, k));
    std::printf("\\n");
    for (int i = 0; i < {n}; ++i) std::printf("%.17g ", G(i));
    std::printf("\\n");
    for (int i = 0; i < {n}; ++i) std::printf("%.17g ", P(i));
    std::printf("\\n");
}}

int main()
{{
    Eigen::Matrix<double, 0, 1> sigma;
    Eigen::Matrix<double, {m_par}, 1> param;
    {"param << " + _cpp_vector(np.array(nominal)) + ";" if m_par else ""}
    M H; std::array<M, {n}> C; V G; V P;
    H.setConstant(1e300); G.setConstant(1e300); P.setConstant(1e300);
    for (auto& c : C) c.setConstant(1e300);  // every entry must be overwritten
{chr(10).join(body)}
    return 0;
}}
"""
    (tmp_path / "main.cpp").write_text(main)
    exe = tmp_path / "main"
    assert GXX is not None
    res = subprocess.run([GXX, "-std=c++17", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic",
                          "-isystem", str(EIGEN), "-I", str(tmp_path), str(tmp_path / "main.cpp"),
                          "-o", str(exe)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    rows = [[float(x) for x in line.split()] for line in run.stdout.splitlines()]
    got = {"H": np.array([np.reshape(rows[4 * s], (n, n)) for s in range(len(q))]),
           "C": np.array([np.reshape(rows[4 * s + 1], (n, n, n)) for s in range(len(q))]),
           "G": np.array([rows[4 * s + 2] for s in range(len(q))]),
           "P": np.array([rows[4 * s + 3] for s in range(len(q))])}
    _compare(got, _pinocchio(which, q, qd, qdd), qd, f"c++ {which}")


def test_new_languages_print_without_a_database_and_chosen_quantities() -> None:
    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    graph, header = form_graph(mech), PrintHeader.from_mechanism(mech)
    m = print_graph(graph, header, "matlab", ["G"], name="grav")
    assert m.startswith("function [G] = grav(q, qd, qdd, sigma, param)\n")
    assert "not read by this model (may be [] or left out): qd, qdd, sigma" in m
    cpp = print_graph(graph, header, "cpp", ["G", "H"])
    assert "#ifndef ROBOSYM_PLANAR_2R_HPP" in cpp and cpp.rstrip().endswith(
        "#endif  // ROBOSYM_PLANAR_2R_HPP")
    assert "Eigen::Matrix<double, 2, 2>& H, Eigen::Matrix<double, 2, 1>& G)" in cpp
    s = print_graph(graph, header, "sympy", ["H"])
    assert "return {'H': H}" in s


def test_parameter_named_like_an_input_gets_its_own_symbol(tmp_path: Path) -> None:
    """A parameter named q2 must not become the joint coordinate q2."""
    import sympy

    from robosym.printing.sympy_export import graph_to_sympy, parameter_values

    text = (EXAMPLES / "planar_2r.yaml").read_text()
    path = tmp_path / "clash.yaml"
    path.write_text(text.replace("l1", "q2"))
    mech = load_mechanism(path)
    graph, header = form_graph(mech), PrintHeader.from_mechanism(mech)
    H = graph_to_sympy(graph, header, ["H"])["H"]
    values = parameter_values(graph, header)
    assert sympy.Symbol("q2", real=True) not in values
    q2 = sympy.Symbol("q2", real=True)
    at = H.subs({k: v for k, v in values.items()}).subs(q2, 0.7)
    ref = _pinocchio("planar_2r", np.array([[0.0, 0.7]]), np.zeros((1, 2)),
                     np.zeros((1, 2)))["H"][0]
    assert rel_err(np.array(at, dtype=float), ref) <= TOL
    code = print_graph(graph, header, "sympy", ["H"])
    ns: dict[str, Any] = {}
    exec(compile(code, "<clash>", "exec"), ns)
    assert set(ns["PARAMETERS"]) == {s.name for s in values}



def test_parameter_named_like_a_torque_in_the_printed_forward_dynamics(tmp_path: Path) -> None:
    """A parameter named tau1 must not become the torque tau1 of the printed SymPy FD: its
    statements run with numbers (the nominal parameters by the keys of PARAMETERS) equal aba."""
    from tests.test_closed_derivatives import _sympy_numeric
    from tests.test_derivatives import pin_model

    path = tmp_path / "clash.yaml"
    path.write_text((EXAMPLES / "planar_2r.yaml").read_text().replace("l1", "tau1"))
    mech = load_mechanism(path)
    code = print_graph(form_graph(mech, forward_dynamics=True), PrintHeader.from_mechanism(mech),
                       "sympy", ["FD"])
    ns: dict[str, Any] = {}
    exec(compile(code, "<clash>", "exec"), ns)
    assert "tau1" not in ns["PARAMETERS"]
    model = pin_model("planar_2r.yaml")
    q, qd, tau = _states(2, 3, 14)
    for s in range(3):
        values = {f"{a}{i + 1}": float(x[s][i]) for a, x in (("q", q), ("qd", qd), ("tau", tau))
                  for i in range(2)}
        got = _sympy_numeric(code, values | ns["PARAMETERS"])["FD"][:, 0]
        want = pin.aba(model, model.createData(), pin_configuration(model, q[s]), qd[s], tau[s])
        assert rel_err(got, want) <= TOL, s


# -- the forward dynamics in C++ -------------------------------------------------------------


def _run_cpp_fd(code: str, tmp: Path, ins: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                outs: list[tuple[str, int, int]], third: str = "tau"
                ) -> list[dict[str, np.ndarray]]:
    """Compile the printed C++ forward dynamics with a main that calls it at every state
    (q, qd, tau) and prints each output (name, rows, cols), every entry set to 1e300 first;
    third="qdd": a P-side function (q, qd, qdd, sigma with no constraints, param)."""
    name = code.split("inline void ", 1)[1].split("(", 1)[0]
    nominal = [float(x.split("nominal ")[1].rstrip(")")) for x in code.splitlines()
               if x.startswith("// param(")]
    nq, n = len(ins[0][0]), len(ins[0][1])
    decl = "".join(f"    Eigen::Matrix<double, {r}, {c}> {o}; {o}.setConstant(1e300);\n"
                   for o, r, c in outs)
    show = "".join(f"        for (int i = 0; i < {r}; ++i) for (int j = 0; j < {c}; ++j) "
                   f"std::printf(\"%.17g \", {o}(i, j));\n        std::printf(\"\\n\");\n"
                   for o, r, c in outs)
    sigma = "sigma, " if third == "qdd" else ""
    body = "".join(
        "    {\n"
        f"        Eigen::Matrix<double, {nq}, 1> q; q << {_cpp_vector(q)};\n"
        f"        Eigen::Matrix<double, {n}, 1> qd; qd << {_cpp_vector(qd)};\n"
        f"        Eigen::Matrix<double, {n}, 1> {third}; {third} << {_cpp_vector(tau)};\n"
        f"        {name}(q, qd, {third}, {sigma}param, {', '.join(o for o, _, _ in outs)});\n"
        f"{show}    }}\n" for q, qd, tau in ins)
    par = f"    param << {_cpp_vector(np.array(nominal))};\n" if nominal else ""
    par += "    Eigen::Matrix<double, 0, 1> sigma;\n" if sigma else ""
    main = (f'#include "{name}.hpp"\n#include <cstdio>\n\nint main()\n{{\n'
            f"    Eigen::Matrix<double, {len(nominal)}, 1> param;\n{par}{decl}{body}"
            "    return 0;\n}\n")
    (tmp / f"{name}.hpp").write_text(code)
    (tmp / "main.cpp").write_text(main)
    exe = tmp / "main"
    assert GXX is not None and EIGEN is not None
    # -march=native: std::fma where the machine has it (ROBOSYM_FMA; the H, C, G, P header
    # above is compiled without, a*b + c)
    res = subprocess.run([GXX, "-std=c++17", "-O1", "-march=native", "-Wall", "-Wextra",
                          "-Werror", "-pedantic", "-isystem", str(EIGEN), "-I", str(tmp),
                          str(tmp / "main.cpp"), "-o", str(exe)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    rows = [[float(x) for x in line.split()] for line in run.stdout.splitlines()]
    assert len(rows) == len(ins) * len(outs)
    return [{o: np.reshape(rows[s * len(outs) + m], (r, c)) for m, (o, r, c) in enumerate(outs)}
            for s in range(len(ins))]


@pytest.mark.skipif(GXX is None or EIGEN is None, reason="g++ or the cmeel-eigen headers missing")
def test_cpp_forward_dynamics_and_derivatives_match_pinocchio(tmp_path: Path) -> None:
    """The printed C++ FD (alone, and with dFD_dq, dFD_dqd, dFD_dtau) of puma560 formed
    with --forward-dynamics --derivatives equals aba and computeABADerivatives."""
    from tests.test_derivatives import pin_model, reference, states

    db = str(tmp_path / "puma560.db")
    _ok("form", str(EXAMPLES / "puma560.yaml"), "--db", db, "-q", "--forward-dynamics",
        "--derivatives")
    n = 6
    q, qd, qdd, tau = states(n, 3, 21)
    model = pin_model("puma560.yaml")
    data = model.createData()
    aba = [pin.aba(model, data, pin_configuration(model, q[s]), qd[s], tau[s]).copy()
           for s in range(len(q))]
    ref = reference(model, q, qd, qdd, tau)
    ins = list(zip(q, qd, tau, strict=True))
    fd_only = tmp_path / "fd"
    fd_only.mkdir()
    code = _ok("print", "--db", db, "--lang", "cpp", "--quantity", "FD")
    assert f"const Eigen::Matrix<double, {n}, 1>& tau" in code
    for s, got in enumerate(_run_cpp_fd(code, fd_only, ins, [("FD", n, 1)])):
        assert rel_err(got["FD"][:, 0], aba[s]) <= TOL, s
    code = _ok("print", "--db", db, "--lang", "cpp", "--quantity", "FD,dFD_dq,dFD_dqd,dFD_dtau")
    outs = [("FD", n, 1), ("dFD_dq", n, n), ("dFD_dqd", n, n), ("dFD_dtau", n, n)]
    for s, got in enumerate(_run_cpp_fd(code, tmp_path, ins, outs)):
        assert rel_err(got["FD"][:, 0], aba[s]) <= TOL, s
        for k in ("dFD_dq", "dFD_dqd", "dFD_dtau"):
            assert rel_err(got[k], ref[k][s]) <= TOL, (k, s)
    # the derivatives alone: FD is then an internal matrix of the function
    code = _ok("print", "--db", db, "--lang", "cpp", "--quantity", "dFD_dq")
    only = tmp_path / "dq"
    only.mkdir()
    for s, got in enumerate(_run_cpp_fd(code, only, ins, [("dFD_dq", n, n)])):
        assert rel_err(got["dFD_dq"], ref["dFD_dq"][s]) <= TOL, s


def _fourbar_constrained() -> tuple[Any, np.ndarray, np.ndarray,
                                    Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]]:
    """fourbar.yaml at a closed state (q, q̇) and Pinocchio's reference: τ → (q̈, σ) by
    pin.constraintDynamics (σ: its three reactions, then zeros for the rest of k)."""
    from tests import pinref
    from tests.test_forward_dynamics import _closed_state

    mech, q, qd = _closed_state("fourbar.yaml")
    model = pinref.model_from_mechanism(mech)
    data, models, datas = pinref.constraint_dynamics(mech, model)
    prox = pin.ProximalSettings(1e-14, 1e-12, 200)

    def constrained(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = pin.constraintDynamics(model, data, q, qd, tau, models, datas, prox).copy()
        return a, np.r_[data.lambda_c, np.zeros(mech.n_constraints - 3)]

    return mech, q, qd, constrained


@pytest.mark.skipif(GXX is None or EIGEN is None, reason="g++ or the cmeel-eigen headers missing")
def test_cpp_constrained_forward_dynamics_matches_constraint_dynamics(tmp_path: Path) -> None:
    """The closed chain fourbar (formed --forward-dynamics, reduced): the printed C++ q̈ and
    σ equal pin.constraintDynamics's, as the printed C does."""
    mech, q, qd, constrained = _fourbar_constrained()
    n, k = mech.n, mech.n_constraints
    taus = np.random.default_rng(4).normal(size=(3, n))
    m = Model(f"sqlite:///{tmp_path / 'c.db'}")
    m.form(str(EXAMPLES / "fourbar.yaml"), forward_dynamics=True)
    m.reduce()
    code = m.print("cpp", ["FD"])
    got = _run_cpp_fd(code, tmp_path, [(q, qd, t) for t in taus], [("FD", n, 1),
                                                                     ("FDsigma", k, 1)])
    for s, tau in enumerate(taus):
        a, lam = constrained(tau)
        assert rel_err(got[s]["FD"][:, 0], a) <= 1e-8, s
        assert rel_err(got[s]["FDsigma"][:, 0], lam) <= 1e-8, s


# -- the forward dynamics in MATLAB / Octave -------------------------------------------------


def _run_octave_fd(code: str, tmp: Path, ins: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                   outs: list[tuple[str, int, int]]) -> list[dict[str, np.ndarray]]:
    """Run the printed MATLAB forward dynamics in Octave at every state (q, qd, tau) and
    read each output (name, rows, cols) back."""
    name = code.split(" = ", 1)[1].split("(", 1)[0]
    (tmp / f"{name}.m").write_text(code)
    lines = []
    for q, qd, tau in ins:  # qd a column, the nominal param left out
        lines.append(f"[{', '.join(o for o, _, _ in outs)}] = {name}({_m_vector(q)}, "
                     f"{_m_vector(qd)}', {_m_vector(tau)});")
        lines += [f"printf('%.17g ', {o}(:)); printf('\\n');" for o, _, _ in outs]
    (tmp / "drive_fd.m").write_text("\n".join(lines) + "\n")
    assert OCTAVE is not None
    res = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--no-init-file", "--eval",
                          f"addpath('{tmp}'); drive_fd"], capture_output=True, text=True,
                         cwd=tmp, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    rows = [[float(x) for x in line.split()] for line in res.stdout.splitlines() if line]
    assert len(rows) == len(ins) * len(outs), res.stdout
    return [{o: np.reshape(rows[s * len(outs) + m], (r, c), order="F")
             for m, (o, r, c) in enumerate(outs)} for s in range(len(ins))]


@pytest.mark.skipif(OCTAVE is None, reason="octave-cli not on PATH (.ci/run installs it)")
def test_matlab_forward_dynamics_and_derivatives_match_pinocchio(tmp_path: Path) -> None:
    """The printed MATLAB FD, dFD_dq, dFD_dqd, dFD_dtau of puma560 (formed with
    --forward-dynamics --derivatives), run in Octave, equal aba and computeABADerivatives."""
    from tests.test_derivatives import pin_model, reference, states

    db = str(tmp_path / "puma560.db")
    _ok("form", str(EXAMPLES / "puma560.yaml"), "--db", db, "-q", "--forward-dynamics",
        "--derivatives")
    n = 6
    q, qd, qdd, tau = states(n, 3, 22)
    model = pin_model("puma560.yaml")
    data = model.createData()
    aba = [pin.aba(model, data, pin_configuration(model, q[s]), qd[s], tau[s]).copy()
           for s in range(len(q))]
    ref = reference(model, q, qd, qdd, tau)
    ins = list(zip(q, qd, tau, strict=True))
    code = _ok("print", "--db", db, "--lang", "matlab", "--quantity", "FD,dFD_dq,dFD_dqd,dFD_dtau")
    assert code.startswith("function [FD, dFD_dq, dFD_dqd, dFD_dtau] = puma560(q, qd, tau, "
                           "param)\n")
    outs = [("FD", n, 1), ("dFD_dq", n, n), ("dFD_dqd", n, n), ("dFD_dtau", n, n)]
    for s, got in enumerate(_run_octave_fd(code, tmp_path, ins, outs)):
        assert rel_err(got["FD"][:, 0], aba[s]) <= TOL, s
        for k in ("dFD_dq", "dFD_dqd", "dFD_dtau"):
            assert rel_err(got[k], ref[k][s]) <= TOL, (k, s)


@pytest.mark.skipif(OCTAVE is None, reason="octave-cli not on PATH (.ci/run installs it)")
def test_matlab_constrained_forward_dynamics_matches_constraint_dynamics(tmp_path: Path
                                                                         ) -> None:
    """fourbar (formed --forward-dynamics, reduced): the printed MATLAB q̈ and σ equal
    pin.constraintDynamics's."""
    mech, q, qd, constrained = _fourbar_constrained()
    n, k = mech.n, mech.n_constraints
    taus = np.random.default_rng(6).normal(size=(3, n))
    m = Model(f"sqlite:///{tmp_path / 'c.db'}")
    m.form(str(EXAMPLES / "fourbar.yaml"), forward_dynamics=True)
    m.reduce()
    code = m.print("matlab", ["FD"])
    got = _run_octave_fd(code, tmp_path, [(q, qd, t) for t in taus],
                         [("FD", n, 1), ("FDsigma", k, 1)])
    for s, tau in enumerate(taus):
        a, lam = constrained(tau)
        assert rel_err(got[s]["FD"][:, 0], a) <= 1e-8, s
        assert rel_err(got[s]["FDsigma"][:, 0], lam) <= 1e-8, s


# -- the forward dynamics in SymPy ---------------------------------------------------------


def _sympy_fd(code: str, tmp: Path, stem: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """Import the printed SymPy module and build its matrices: (matrices, PARAMETERS)."""
    import importlib.util

    path = tmp / f"{stem}.py"
    path.write_text(code)
    spec = importlib.util.spec_from_file_location(f"printed_{stem}", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    name = code.split("\ndef ", 1)[1].split("(", 1)[0]
    return getattr(mod, name)(), mod.PARAMETERS


def _sympy_at(mats: dict[str, Any], params: dict[str, float], n: int, q: np.ndarray,
              qd: np.ndarray, tau: np.ndarray) -> dict[str, np.ndarray]:
    import sympy

    values = {**{f"q{i + 1}": q[i] for i in range(len(q))},
              **{f"qd{i + 1}": qd[i] for i in range(n)},
              **{f"tau{i + 1}": tau[i] for i in range(n)}, **params}
    out = {}
    for key, mat in mats.items():
        syms = sorted(mat.free_symbols, key=str)
        fn = sympy.lambdify(syms, mat, "numpy", cse=True)
        out[key] = np.array(fn(*[values[str(s)] for s in syms]), dtype=float)
    return out


def test_sympy_forward_dynamics_and_derivatives_match_pinocchio(tmp_path: Path) -> None:
    """The printed SymPy FD, dFD_dq, dFD_dqd, dFD_dtau of planar_2r (formed with
    --forward-dynamics --derivatives), lambdified, equal aba and computeABADerivatives."""
    from tests.test_derivatives import pin_model, reference, states

    db = str(tmp_path / "planar_2r.db")
    _ok("form", str(EXAMPLES / "planar_2r.yaml"), "--db", db, "-q", "--forward-dynamics",
        "--derivatives")
    n = 2
    code = _ok("print", "--db", db, "--lang", "sympy", "--quantity", "FD,dFD_dq,dFD_dqd,dFD_dtau")
    assert "tau1 = sympy.Symbol('tau1', real=True)" in code and "qdd1 = sympy" not in code
    mats, params = _sympy_fd(code, tmp_path, "p2fd")
    q, qd, qdd, tau = states(n, 3, 23)
    model = pin_model("planar_2r.yaml")
    data = model.createData()
    ref = reference(model, q, qd, qdd, tau)
    for s in range(len(q)):
        got = _sympy_at(mats, params, n, q[s], qd[s], tau[s])
        aba = pin.aba(model, data, pin_configuration(model, q[s]), qd[s], tau[s])
        assert rel_err(got["FD"][:, 0], aba) <= TOL, s
        for k in ("dFD_dq", "dFD_dqd", "dFD_dtau"):
            assert rel_err(got[k], ref[k][s]) <= TOL, (k, s)


def test_sympy_constrained_forward_dynamics_matches_constraint_dynamics(tmp_path: Path
                                                                        ) -> None:
    """fourbar (formed --forward-dynamics): the printed SymPy q̈ and σ, lambdified, equal
    pin.constraintDynamics's."""
    mech, q, qd, constrained = _fourbar_constrained()
    n = mech.n
    graph = form_graph(mech, forward_dynamics=True)
    code = print_graph(graph, PrintHeader.from_mechanism(mech), "sympy", ["FD"])
    mats, params = _sympy_fd(code, tmp_path, "fbfd")
    assert set(mats) == {"FD", "FDsigma"}
    for s, tau in enumerate(np.random.default_rng(8).normal(size=(2, n))):
        got = _sympy_at(mats, params, n, q, qd, tau)
        a, lam = constrained(tau)
        assert rel_err(got["FD"][:, 0], a) <= 1e-8, s
        assert rel_err(got["FDsigma"][:, 0], lam) <= 1e-8, s
