"""print --lang c --batch: NAME_batch(int N, ...) over a leading axis of N states gives the
values of the one-state function NAME and Pinocchio's rnea/crba, with and without
-ffast-math (its two ways to sin and cos), for N not a multiple of the block; the one-state
function is unchanged; the languages without a batch form refuse --batch in one line."""

from __future__ import annotations

import ctypes
import itertools
import re
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from robosym.app.model import Model
from robosym.interface.cli import cli
from robosym.loaders import load_mechanism
from robosym.printing import PRINTERS, print_graph
from tests.conftest import EXAMPLES
from tests.pinref import model_from_mechanism, pin_configuration
from tests.test_printing import (  # noqa: F401  (models: the fixture)
    GCC,
    STRICT,
    c_parameters,
    models,
    print_db,
    rel_err,
    require_gcc,
)

N_STATES = 17  # not a multiple of the block (8)
TOL = 1e-9
FLAGS = {"plain": [], "fast-math": ["-ffast-math"]}
_LIBS = itertools.count()
DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def compile_lib(code: str, tmp: Path, stem: str, extra: list[str]) -> ctypes.CDLL:
    """The printed C under the strict flags (warnings are errors) plus ``extra``, -O3
    -march=native as the batch function is meant to be built, as a shared library.

    Compiled with ``extra``, linked without: gcc < 13 links crtfastmath.o into a shared
    library linked with -ffast-math, which sets flush-to-zero for the whole process (here:
    pytest's)."""
    assert GCC is not None
    stem = f"{stem}_{next(_LIBS)}"
    src, obj, lib = tmp / f"{stem}.c", tmp / f"{stem}.o", tmp / f"{stem}.so"
    src.write_text(code)
    flags = [*STRICT, "-O3", "-march=native", *extra]
    for cmd in ([GCC, *flags, "-fPIC", "-c", str(src), "-o", str(obj)],
                [GCC, "-shared", str(obj), "-o", str(lib), "-lm"]):
        res = subprocess.run(cmd, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
    loaded = ctypes.CDLL(str(lib))
    assert (np.array([5e-324]) * 1.0)[0] != 0.0  # subnormals are not flushed
    return loaded


def signature(code: str, batch: bool) -> tuple[str, list[str]]:
    pattern = r"^void (\w+_batch)\(int \w+, ([^)]*)\)$" if batch else \
        r"^void (\w+)\(([^)]*)\)$"
    m = re.search(pattern, code, re.M)
    assert m is not None
    return m.group(1), [a.split("*")[-1].strip() for a in m.group(2).split(",")]


def array_lengths(code: str) -> dict[str, int]:
    line = re.search(r"^ \* array lengths: (.*)$", code, re.M)
    assert line is not None
    return {a: int(k) for a, k in re.findall(r"(\w+)\[(\d+)\]", line.group(1))}


def unread(code: str) -> set[str]:
    line = re.search(r"not read by this model \(may be NULL\): (.*)$", code, re.M)
    return set(line.group(1).split(", ")) if line else set()


INPUTS = ("q", "qd", "qdd", "sigma", "tau")


def random_inputs(code: str, count: int, seed: int, scale: float = np.pi
                  ) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    sizes = array_lengths(code)
    out = {a: rng.uniform(-scale, scale, (count, sizes[a])) if a == "q" else
           rng.normal(size=(count, sizes[a])) for a in INPUTS if a in sizes}
    out["param"] = np.array([v for _, v in c_parameters(code)], dtype=float)
    return out


def call(code: str, lib: ctypes.CDLL, inputs: dict[str, np.ndarray], batch: bool
         ) -> dict[str, np.ndarray]:
    """The batch function once over all states, or the one-state function per state."""
    name, args = signature(code, batch)
    fn = getattr(lib, name)
    fn.restype = None
    sizes, skip = array_lengths(code), unread(code)
    count = len(inputs["q"])
    outs = {a: np.full((count, sizes[a]), np.nan) for a in args if a not in inputs}

    def pointers(s: int | None) -> list[object]:
        ptrs: list[object] = []
        for a in args:
            arr = outs.get(a, inputs.get(a))
            if a in skip or arr is None or arr.size == 0:
                ptrs.append(None)  # an input the model does not read may be NULL
            else:
                x = arr if s is None or a == "param" else arr[s]
                ptrs.append(x.ctypes.data_as(DOUBLE_P))
        return ptrs

    if batch:
        fn.argtypes = [ctypes.c_int] + [DOUBLE_P] * len(args)
        fn(count, *pointers(None))
    else:
        for s in range(count):
            fn(*pointers(s))
    return outs


def assert_batch_is_one_state(code: str, tmp: Path, stem: str,
                              scale: float = np.pi) -> dict[str, np.ndarray]:
    inputs = random_inputs(code, N_STATES, 7, scale)
    ref = None
    for label, extra in FLAGS.items():
        lib = compile_lib(code, tmp, f"{stem}_{label}", extra)
        one = call(code, lib, inputs, batch=False)
        got = call(code, lib, inputs, batch=True)
        ref = one if ref is None else ref
        for q in one:
            assert np.isfinite(got[q]).all(), (label, q)  # every entry written
            assert rel_err(got[q], one[q]) <= 1e-12, (label, q)
            assert rel_err(got[q], ref[q]) <= 1e-12, (label, q)
    assert ref is not None
    return {**ref, **{f"in_{k}": v for k, v in inputs.items()}}


# -- the batch function gives the one-state values ----------------------------------------


@pytest.mark.parametrize("which", ["puma560", "planar_2r", "torso_two_arms", "fourbar",
                                   "random_tree"])
def test_batch_is_the_one_state_function(models: dict[str, str],  # noqa: F811
                                         which: str, tmp_path: Path) -> None:
    require_gcc()
    assert_batch_is_one_state(_batch_code(models[which]), tmp_path, which)


def _batch_code(db: str, quantities: tuple[str, ...] = ()) -> str:
    with Model(db) as m:
        return m.print("c", list(quantities), batch=True)


def test_the_one_state_function_is_unchanged(models: dict[str, str]) -> None:  # noqa: F811
    db = models["puma560"]
    one = print_db(db, "c", [])
    both = _batch_code(db)
    body = one[one.index("\nvoid puma560("):]
    assert both.count(body.rstrip("\n")) == 1
    assert "_batch" not in one
    # the one-state function's own sin/cos kernel (K angles), once in either file
    kernel = r"static void puma560__sincos\d+\(const"
    assert len(re.findall(kernel, one)) == len(re.findall(kernel, both)) == 1


def test_large_angles_and_quadrants(models: dict[str, str],  # noqa: F811
                                    tmp_path: Path) -> None:
    """The printed sin/cos kernel across its range (|q| up to 1e5) and beyond it (libm)."""
    require_gcc()
    code = _batch_code(models["puma560"], ("H", "G"))
    for scale in (1e3, 1e5, 1e8):
        assert_batch_is_one_state(code, tmp_path, f"big{int(np.log10(scale))}", scale)
    inputs = random_inputs(code, N_STATES, 3)
    inputs["q"][:, :] = np.arange(N_STATES)[:, None] * (np.pi / 4)  # multiples of pi/4
    inputs["q"][0, 0], inputs["q"][1, 1] = np.inf, np.nan
    lib = compile_lib(code, tmp_path, "quadrants", [])
    one, got = call(code, lib, inputs, False), call(code, lib, inputs, True)
    for q in one:
        fin = np.isfinite(one[q]).all(axis=1)
        assert not fin[:2].all()
        assert (np.isnan(got[q][~fin]) == np.isnan(one[q][~fin])).all()
        assert rel_err(got[q][fin], one[q][fin]) <= 1e-12


def test_one_state_kernel_against_libm(models: dict[str, str],  # noqa: F811
                                       tmp_path: Path) -> None:
    """The one-state function's sin and cos by its kernel NAME__sincosK against the same
    function under -ffast-math (libm's sin and cos there), across the kernel's range (|q| up
    to 1e5) and beyond it (libm in both)."""
    require_gcc()
    code = print_db(models["puma560"], "c", ["H", "G"])
    assert re.search(r"puma560__sincos\d+\(_fx, _fs, _fc\)", code)
    kernel = compile_lib(code, tmp_path, "kernel", [])
    libm = compile_lib(code, tmp_path, "libm", ["-ffast-math"])
    for scale in (np.pi, 1e3, 1e5, 1e8):
        inputs = random_inputs(code, N_STATES, 7, scale)
        got, want = call(code, kernel, inputs, False), call(code, libm, inputs, False)
        for q in want:
            assert rel_err(got[q], want[q]) <= 1e-9, (scale, q)


def test_forward_dynamics_batch(tmp_path: Path) -> None:
    require_gcc()
    db = str(tmp_path / "fd.db")
    with Model(db) as m:
        m.form(str(EXAMPLES / "puma560.yaml"), forward_dynamics=True)
        code = m.print("c", ["FD"], batch=True)
    assert "void puma560_batch(int N, const double *q, const double *qd, const double *tau" \
        in code
    assert_batch_is_one_state(code, tmp_path, "fd")


def test_a_parameter_named_N(tmp_path: Path) -> None:
    require_gcc()
    doc = (EXAMPLES / "planar_2r.yaml").read_text().replace("m1", "N")
    path = tmp_path / "p2r.yaml"
    path.write_text(doc)
    with Model(str(tmp_path / "n.db")) as m:
        m.form(str(path))
        code = m.print("c", [], batch=True)
    assert "void planar_2r_batch(int _n, " in code
    out = assert_batch_is_one_state(code, tmp_path, "named_n")
    assert out["H"].shape == (N_STATES, 4)


# -- and Pinocchio's ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def reduced(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    tmp = tmp_path_factory.mktemp("reduced")
    out = {}
    for which, path in (("puma560", EXAMPLES / "puma560.yaml"),
                        ("arm7", EXAMPLES / "arm7.urdf")):
        db = str(tmp / f"{which}.db")
        with Model(db) as m:
            m.run(str(path))
        out[which] = db
    return out


@pytest.mark.parametrize("which,quantities", [("puma560", ("P",)), ("puma560", ("H", "G")),
                                              ("arm7", ("P",)), ("arm7", ("H", "G"))])
def test_batch_matches_pinocchio(reduced: dict[str, str], which: str,
                                 quantities: tuple[str, ...], tmp_path: Path) -> None:
    require_gcc()
    path = EXAMPLES / ("puma560.yaml" if which == "puma560" else "arm7.urdf")
    model = model_from_mechanism(load_mechanism(path))
    data = model.createData()
    code = _batch_code(reduced[which], quantities)
    n = model.nv
    for label, extra in FLAGS.items():
        inputs = random_inputs(code, N_STATES, 11)
        got = call(code, compile_lib(code, tmp_path, f"{which}_{label}", extra), inputs, True)
        for s in range(N_STATES):
            qp = pin_configuration(model, inputs["q"][s])
            if "P" in got:
                ref = pin.rnea(model, data, qp, inputs["qd"][s], inputs["qdd"][s])
                assert rel_err(got["P"][s], ref) <= TOL, (label, s)
            if "H" in got:
                M = pin.crba(model, data, qp).copy()
                H = np.triu(M) + np.triu(M, 1).T
                assert rel_err(got["H"][s].reshape(n, n), H) <= TOL, (label, s)
                g = pin.computeGeneralizedGravity(model, data, qp)
                assert rel_err(got["G"][s], g) <= TOL, (label, s)


# -- the flag -----------------------------------------------------------------------------


def test_cli_batch_flag(models: dict[str, str], tmp_path: Path) -> None:  # noqa: F811
    db = models["planar_2r"]
    r = CliRunner().invoke(cli, ["print", "--db", db, "--lang", "c", "--batch"])
    assert r.exit_code == 0, r.output
    assert "void planar_2r_batch(int N, const double *q" in r.output
    assert r.output.count("void planar_2r(") == 2  # the header's prototype and the function
    plain = CliRunner().invoke(cli, ["print", "--db", db, "--lang", "c"])
    assert "_batch" not in plain.output


@pytest.mark.parametrize("lang", [lang for lang in PRINTERS if lang != "c"])
def test_languages_without_a_batch_form_refuse_it(models: dict[str, str],  # noqa: F811
                                                  lang: str, tmp_path: Path) -> None:
    r = CliRunner().invoke(cli, ["print", "--db", models["planar_2r"], "--lang", lang,
                                 "--batch"])
    assert r.exit_code == 2
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and f"--batch is not for --lang {lang}" in lines[0], r.output
    # run refuses it before forming anything
    db = str(tmp_path / "run.db")
    r = CliRunner().invoke(cli, ["run", str(EXAMPLES / "planar_2r.yaml"), "--db", db,
                                 "--lang", lang, "--batch", "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and "--batch is not for" in r.output
    assert not (tmp_path / "x").exists()


def test_run_batch_writes_the_batch_function(tmp_path: Path) -> None:
    out = tmp_path / "p2r.c"
    r = CliRunner().invoke(cli, ["run", str(EXAMPLES / "planar_2r.yaml"), "--db",
                                 str(tmp_path / "r.db"), "--batch", "-o", str(out), "-q"])
    assert r.exit_code == 0, r.output
    assert "void planar_2r_batch(int N, " in out.read_text()


def test_print_graph_batch_without_a_database() -> None:
    from robosym.formation.newton_euler import form_graph
    from robosym.printing import PrintHeader

    mech = load_mechanism(EXAMPLES / "planar_2r.yaml")
    code = print_graph(form_graph(mech), PrintHeader.from_mechanism(mech), "c", ["G"],
                       batch=True)
    assert "void planar_2r_batch(int N, " in code and "planar_2r__sincos" in code
