"""The printed C of a free-flyer (solo12): the forward dynamics FD and, in one function, com,
Jcom, Ag and a foot's J, compiled (strict flags, and with ``-march=native``: the fused
multiply-adds where the machine has them) and run, against Pinocchio's ``aba``,
``centerOfMass``, ``jacobianCenterOfMass``, ``computeCentroidalMap`` and
``getFrameJacobian(LOCAL_WORLD_ALIGNED)`` at random unit quaternions (relative 1e-9)."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robosym.formation.floating import floating
from robosym.formation.newton_euler import form_graph
from robosym.loaders import load_mechanism
from robosym.printing import PrintHeader, print_graph
from tests.pinref import urdf_friction
from tests.test_floating_complete import (
    ROBOT_FILES,
    ROBOTS,
    _close,
    _reference,
    _states,
    needs_erd,
)
from tests.test_printing import GCC, c_signature, compile_c

pytestmark = [needs_erd, pytest.mark.skipif(GCC is None, reason="gcc not on PATH")]
FOOT = "FL_FOOT"


def _run(code: str, lib: ctypes.CDLL, inputs: dict[str, np.ndarray],
         sizes: dict[str, int]) -> dict[str, np.ndarray]:
    """Call the printed function with ``inputs`` by name; every output pre-filled with NaN."""
    name, args = c_signature(code)
    fn = getattr(lib, name)
    fn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    arrays = {a: np.ascontiguousarray(inputs[a], dtype=float) if a in inputs
              else np.full(sizes.get(a, 1), np.nan) for a in args}
    fn(*[arrays[a].ctypes.data_as(ptr) for a in args])
    return arrays


@pytest.mark.parametrize("flags", [[], ["-march=native"]], ids=["strict", "native"])
def test_printed_c_fd_and_centroidal_of_a_free_flyer_match_pinocchio(
        tmp_path: Path, flags: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    import tests.test_printing as tp

    monkeypatch.setattr(tp, "STRICT", [*tp.STRICT, *flags])
    path = str(ROBOTS / ROBOT_FILES["solo12"])
    fixed = load_mechanism(path)
    mech = floating(fixed)
    graph = form_graph(mech, frames=[FOOT], forward_dynamics=True, centroidal=True)
    header = PrintHeader.from_mechanism(mech)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    nv = model.nv
    fd_code = print_graph(graph, header, "c", ["FD"])
    cen_code = print_graph(graph, header, "c", ["com", "Jcom", "Ag", f"J:{FOOT}"])
    fd_lib = compile_c(fd_code, tmp_path, "fd")
    cen_lib = compile_c(cen_code, tmp_path, "cen")
    sizes = {"FD": nv, "com": 3, "Jcom": 3 * nv, "Ag": 6 * nv, f"J_{FOOT}": 6 * nv}
    for q, v, tau in _states(model.nq, nv, 3, seed=21):
        friction = np.r_[np.zeros(6), urdf_friction(path, fixed, v[6:])]
        ref = _reference(model, q, v, tau, [FOOT], friction)
        out = _run(fd_code, fd_lib, {"q": q, "qd": v, "tau": tau}, sizes)
        _close(out["FD"], ref["FD"], "printed FD")
        out = _run(cen_code, cen_lib, {"q": q}, sizes)
        _close(out["com"], ref["com"], "printed com")
        _close(out["Jcom"].reshape(3, nv), ref["Jcom"], "printed Jcom")
        _close(out["Ag"].reshape(6, nv), ref["Ag"], "printed Ag")
        _close(out[f"J_{FOOT}"].reshape(6, nv), ref[f"J:{FOOT}"], "printed J")


def test_without_a_fast_fma_the_printed_c_is_the_plain_expression(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Compiled without FP_FAST_FMA (strict flags, no -march), ROBOSYM_FMA(a, b, c) is
    a*b + c: the printed Ag gives the very same bits as the printer without fused chains."""
    from robosym.printing.c_languages import CPrinter

    path = str(ROBOTS / ROBOT_FILES["solo12"])
    mech = floating(load_mechanism(path))
    graph = form_graph(mech, centroidal=True)
    header = PrintHeader.from_mechanism(mech)
    fused = print_graph(graph, header, "c", ["Ag"])
    monkeypatch.setattr(CPrinter, "fma", "")
    plain = print_graph(graph, header, "c", ["Ag"])
    assert "ROBOSYM_FMA(" in fused.split("begin computation")[1]
    assert "ROBOSYM_FMA(" not in plain.split("begin computation")[1]
    (q, _, _), = _states(mech.nq, mech.n_coordinates, 1, seed=4)
    outs = [_run(code, compile_c(code, tmp_path, stem), {"q": q}, {"Ag": 6 * mech.n_coordinates})
            ["Ag"] for code, stem in ((fused, "fused"), (plain, "plain"))]
    assert np.array_equal(outs[0], outs[1])
