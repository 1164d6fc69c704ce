"""CasADi baseline: textbook RNEA and CRBA in ``casadi.SX`` beside robosym's
printed C and Pinocchio C++, operation counts and ns per call, side by side in one run.

    python benchmarks/casadi_baseline.py [MECHANISM ...] [--states N] [--repeats R] [--rounds K]
    # default: examples/puma560.yaml examples/arm7.urdf

For each mechanism:

* Pinocchio's model of the file (URDF: ``pin.buildModelFromUrdf``; robosym YAML:
  ``tests/pin_document.build_model``, an independent conversion of the document); its joint
  placements, inertias, joint axes and gravity, constants below 1e-12 rounded to zero, are the
  numbers of the CasADi functions;
* ``ca_p(q, qd, qdd) -> tau``: the textbook recursive Newton–Euler (Featherstone; Pinocchio's
  conventions: spatial vectors (linear, angular), joint frame = placement · joint motion),
  written with scalar SX operations (products by constant 0 / ±1 dropped, as any hand-written
  SX code would); ``ca_hg(q) -> (H, G)``: the composite-rigid-body algorithm for H
  (composite inertias as mass, first moment and rotational inertia about the frame origin,
  carried to the parent by the rigid-body formulas, symmetric parts computed once; the
  columns Ic S carried up as forces) and the RNEA at
  q̇ = q̈ = 0 for G; both verified against ``pin.rnea`` / ``pin.crba`` /
  ``pin.computeGeneralizedGravity`` at random states (1e-9, relative to the largest entry)
  before anything is counted (the articulated-body algorithm in the same style:
  benchmarks/casadi_aba.py, used by benchmarks/bench_derivatives.py);
* ``casadi.cse`` on the outputs and ``Function(..., {"cse": True})``, C by
  ``casadi.CodeGenerator``;
* robosym: ``Model.form`` + ``Model.reduce`` (the ``robosym run`` path), ``Model.print("c",
  ["P"])`` and ``Model.print("c", ["H", "G"])``;
* one operation counter (:func:`count_ops`) for both C texts: in the body of the computing
  function, ``*``, ``/``, binary ``+`` and ``-`` (also ``+=``, ``-=``...), ``sin``, ``cos``;
  ``casadi_sq(x)`` counts as one ``*``; unary minus and assignments are free;
* one C driver (benchmarks/cpp/bench_casadi.c) timing the four functions interleaved on the
  same random states, compiled with the flags of benchmarks/bench_eval_speed.py
  (``gcc -O3 -march=native``, separate translation units, no LTO); Pinocchio C++ ``rnea`` and
  ``crba`` + ``nonLinearEffects`` by bench_eval_speed's driver (benchmarks/cpp/
  bench_pinocchio.cpp, its build cached) on the same states file, alternated with the C
  driver ``--rounds`` times, best kept; every output checked against Pinocchio at state 0.

Prints Markdown.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import datetime
import json
import os
import platform
import re
import sys
import sysconfig
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_eval_speed as bes  # noqa: E402

import robosym  # noqa: E402
from robosym.core.mechanism import Lin, Mechanism  # noqa: E402
from robosym.loaders import load_mechanism  # noqa: E402

EPS = 1e-12
DEFAULT = ["examples/puma560.yaml", "examples/arm7.urdf"]


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# -- the operation counter (one rule for both C texts) ------------------------------------

TOKEN = re.compile(r"""
    (?P<num>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?[fFlLuU]*)
  | (?P<id>[A-Za-z_]\w*)
  | (?P<op>\+=|-=|\*=|/=|\+\+|--|->|==|!=|<=|>=|&&|\|\||[-+*/%=<>!&|^~?:;,.()\[\]{}])
  | (?P<ws>\s+)
  | (?P<other>.)
""", re.X)
C_KEYWORDS = {"if", "while", "for", "switch", "return", "sizeof"}
COMMENTS = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)
PREPROCESSOR_ELSE = re.compile(r"^[ \t]*#else\b.*?^[ \t]*#endif\b[^\n]*", re.S | re.M)


def function_body(code: str, name: str) -> str:
    """The text between the braces of the definition of ``name`` in C source ``code``."""
    code = COMMENTS.sub(" ", code)
    m = re.search(rf"\b{re.escape(name)}\s*\([^;{{]*\)\s*\{{", code)
    if m is None:
        raise ValueError(f"no definition of {name} in the C source")
    depth, i = 1, m.end()
    while depth:
        depth += {"{": 1, "}": -1}.get(code[i], 0)
        i += 1
    return code[m.end():i - 1]


def count_ops(code: str, name: str) -> dict[str, int]:
    """Operators in the body of function ``name``: mul (``*``, ``casadi_sq``), div, add (binary
    ``+``/``-`` and their compound assignments), fn (sin, cos); other calls are listed
    separately (none is expected).  A ``+``/``-`` is binary when the token before it ends an
    operand (a name, a number, ``)`` or ``]``); otherwise it is a sign (free)."""
    body = function_body(code, name)
    # robosym's one-state C takes its sines and cosines by libm under -fassociative-math and
    # by its NAME__sincosK kernel otherwise: count the libm branch (one fn per sin or cos).
    body = PREPROCESSOR_ELSE.sub("", body)
    body = "\n".join(x for x in body.splitlines() if not x.lstrip().startswith("#"))
    c = {"mul": 0, "div": 0, "add": 0, "fn": 0, "other_calls": 0}
    prev: tuple[str, str] | None = None
    toks = [(m.lastgroup, m.group()) for m in TOKEN.finditer(body) if m.lastgroup != "ws"]
    for k, (kind, text) in enumerate(toks):
        if kind == "other":
            raise ValueError(f"unexpected character {text!r} in {name}")
        nxt = toks[k + 1][1] if k + 1 < len(toks) else ""
        operand_before = prev is not None and (prev[0] in ("num", "id") or prev[1] in (")", "]"))
        if kind == "op":
            if text in ("*", "*="):
                if text == "*" and not operand_before:
                    raise ValueError(f"pointer dereference in {name}: not a computing body")
                c["mul"] += 1
            elif text in ("/", "/="):
                c["div"] += 1
            elif text in ("+=", "-=") or (text in ("+", "-") and operand_before):
                c["add"] += 1
            elif text in ("++", "--"):
                raise ValueError(f"loop counter in {name}: not a straight-line body")
        elif kind == "id" and nxt == "(":
            if text in ("sin", "cos"):
                c["fn"] += 1
            elif text == "casadi_sq":
                c["mul"] += 1
            elif text == "ROBOSYM_FMA":  # robosym's a*b + c (fused where the target has fma)
                c["mul"] += 1
                c["add"] += 1
            elif text not in C_KEYWORDS and not text.startswith("casadi_f"):
                c["other_calls"] += 1
        prev = (kind, text)
    c["total"] = c["mul"] + c["div"] + c["add"] + c["fn"]
    return c


def casadi_body_name(code: str, name: str) -> str:
    """CasADi's exported ``name`` only forwards to a static casadi_fN: count that one."""
    m = re.search(r"return\s+(casadi_f\d+)\s*\(", function_body(code, name))
    return m.group(1) if m else name


# -- Pinocchio's model, rounded -------------------------------------------------------------


def pin_model_of(path: Path) -> pin.Model:
    if path.suffix.lower() == ".urdf":
        return pin.buildModelFromUrdf(str(path))
    import yaml

    from tests.pin_document import build_model

    return build_model(yaml.safe_load(path.read_text()))[0]


def rnd(a: Any) -> Any:
    a = np.array(a, dtype=float)
    a[np.abs(a) < EPS] = 0.0
    return a


AXES = {"X": 0, "Y": 1, "Z": 2}


def joint_of(j: Any) -> tuple[str, np.ndarray, int | None]:
    """(kind 'R'/'P', unit axis, index of the coordinate axis if aligned)."""
    s = j.shortname()
    m = re.fullmatch(r"JointModel([RP])([XYZ])", s)
    if m:
        axis = np.zeros(3)
        axis[AXES[m.group(2)]] = 1.0
        return m.group(1), axis, AXES[m.group(2)]
    if s in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = rnd(j.extract().axis)
        return s[10], axis / np.linalg.norm(axis), None
    raise SystemExit(f"joint type {s} is not handled (revolute / prismatic only)")


# -- scalar SX algebra with constant zeros and ones dropped --------------------------------


def is_num(x: Any) -> bool:
    return isinstance(x, float | int)


def mul(a: Any, b: Any) -> Any:
    if is_num(a) and is_num(b):
        return float(a) * float(b)
    if is_num(b):
        a, b = b, a
    if is_num(a):
        if a == 0.0:
            return 0.0
        if a == 1.0:
            return b
        if a == -1.0:
            return -b
    return a * b


def add(a: Any, b: Any) -> Any:
    if is_num(a) and is_num(b):
        return float(a) + float(b)
    if is_num(a) and a == 0.0:
        return b
    if is_num(b) and b == 0.0:
        return a
    return a + b


def neg(a: Any) -> Any:
    return -float(a) if is_num(a) else -a


def dot(u: Sequence[Any], v: Sequence[Any]) -> Any:
    s: Any = 0.0
    for a, b in zip(u, v, strict=True):
        s = add(s, mul(a, b))
    return s


def vadd(u: Sequence[Any], v: Sequence[Any]) -> list[Any]:
    return [add(a, b) for a, b in zip(u, v, strict=True)]


def vsub(u: Sequence[Any], v: Sequence[Any]) -> list[Any]:
    return [add(a, neg(b)) for a, b in zip(u, v, strict=True)]


def scale(s: Any, v: Sequence[Any]) -> list[Any]:
    return [mul(s, x) for x in v]


def cross(u: Sequence[Any], v: Sequence[Any]) -> list[Any]:
    return [add(mul(u[1], v[2]), neg(mul(u[2], v[1]))),
            add(mul(u[2], v[0]), neg(mul(u[0], v[2]))),
            add(mul(u[0], v[1]), neg(mul(u[1], v[0])))]


def matvec(M: Sequence[Sequence[Any]], v: Sequence[Any]) -> list[Any]:
    return [dot(row, v) for row in M]


def tmatvec(M: Sequence[Sequence[Any]], v: Sequence[Any]) -> list[Any]:
    return [dot([M[r][c] for r in range(len(M))], v) for c in range(len(M[0]))]


def matmul(A: Sequence[Sequence[Any]], B: Sequence[Sequence[Any]]) -> list[list[Any]]:
    return [[dot(A[i], [B[k][j] for k in range(len(B))]) for j in range(len(B[0]))]
            for i in range(len(A))]


def num_mat(M: np.ndarray) -> list[list[Any]]:
    return [[float(x) for x in row] for row in rnd(M)]


class Joint:
    """One joint of the rounded pin.Model: placement (R, p), kind, axis, inertia."""

    def __init__(self, model: pin.Model, i: int) -> None:
        M = model.jointPlacements[i]
        self.parent = int(model.parents[i])
        self.R = num_mat(M.rotation)
        self.p = [float(x) for x in rnd(M.translation)]
        self.kind, axis, self.aligned = joint_of(model.joints[i])
        self.axis = [float(x) for x in axis]
        self.iq = int(model.joints[i].idx_q)
        Y = model.inertias[i]
        self.m = float(rnd([Y.mass])[0])
        self.c = [float(x) for x in rnd(Y.lever)]
        self.Ic = num_mat(Y.inertia)

    def rot(self, q: Any) -> list[list[Any]]:
        """The joint's rotation Rj(q) (identity for a prismatic joint)."""
        if self.kind == "P":
            return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        c, s = ca.cos(q), ca.sin(q)
        if self.aligned is not None:
            k = self.aligned
            i, j = (k + 1) % 3, (k + 2) % 3
            R: list[list[Any]] = [[0.0] * 3 for _ in range(3)]
            R[k][k] = 1.0
            R[i][i], R[j][j], R[i][j], R[j][i] = c, c, -s, s
            return R
        a = self.axis
        t = 1 - c
        K = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
        return [[add(add(c if r == cc else 0.0, mul(K[r][cc], s)), mul(a[r] * a[cc], t))
                 for cc in range(3)] for r in range(3)]

    def trans(self, q: Any) -> list[Any]:
        """The joint's translation (a q for a prismatic joint)."""
        return scale(q, self.axis) if self.kind == "P" else [0.0, 0.0, 0.0]

    # motion parent -> child (actInv) and force child -> parent (act), in two stages:
    # the constant placement, then the joint motion

    def motion_in(self, q: Any, v: list[Any], w: list[Any]) -> tuple[list[Any], list[Any]]:
        v1 = tmatvec(self.R, vsub(v, cross(self.p, w)))
        w1 = tmatvec(self.R, w)
        Rj, t = self.rot(q), self.trans(q)
        return tmatvec(Rj, vsub(v1, cross(t, w1))), tmatvec(Rj, w1)

    def force_out(self, q: Any, f: list[Any], n: list[Any]) -> tuple[list[Any], list[Any]]:
        Rj, t = self.rot(q), self.trans(q)
        f1 = matvec(Rj, f)
        n1 = vadd(matvec(Rj, n), cross(t, f1))
        f2 = matvec(self.R, f1)
        return f2, vadd(matvec(self.R, n1), cross(self.p, f2))

    def S(self) -> tuple[list[float], list[float]]:
        z = [0.0, 0.0, 0.0]
        return (self.axis, z) if self.kind == "P" else (z, self.axis)

    def inertia_times(self, v: list[Any], w: list[Any]) -> tuple[list[Any], list[Any]]:
        f = scale(self.m, vsub(v, cross(self.c, w)))
        return f, vadd(matvec(self.Ic, w), cross(self.c, f))


def rnea(joints: list[Joint], g: list[float], q: Any, qd: Any, qdd: Any) -> list[Any]:
    n = len(joints)
    V: dict[int, tuple[list[Any], list[Any]]] = {0: ([0.0] * 3, [0.0] * 3)}
    A: dict[int, tuple[list[Any], list[Any]]] = {0: ([-x for x in g], [0.0] * 3)}
    F: dict[int, tuple[list[Any], list[Any]]] = {}
    for i, J in enumerate(joints, start=1):
        qi, qdi, qddi = q[J.iq], qd[J.iq], qdd[J.iq]
        sv, sw = J.S()
        v, w = J.motion_in(qi, *V[J.parent])
        a, al = J.motion_in(qi, *A[J.parent])
        v, w = vadd(v, scale(qdi, sv)), vadd(w, scale(qdi, sw))
        # a + S q̈ + v × (S q̇)
        svq, swq = scale(qdi, sv), scale(qdi, sw)
        a = vadd(vadd(a, scale(qddi, sv)), vadd(cross(w, svq), cross(v, swq)))
        al = vadd(vadd(al, scale(qddi, sw)), cross(w, swq))
        V[i], A[i] = (v, w), (a, al)
        f, nn = J.inertia_times(a, al)
        hf, hn = J.inertia_times(v, w)
        F[i] = (vadd(f, cross(w, hf)), vadd(nn, vadd(cross(w, hn), cross(v, hf))))
    tau: list[Any] = [0.0] * n
    for i in range(n, 0, -1):
        J = joints[i - 1]
        sv, sw = J.S()
        tau[J.iq] = add(dot(sv, F[i][0]), dot(sw, F[i][1]))
        if J.parent > 0:
            f, nn = J.force_out(q[J.iq], *F[i])
            F[J.parent] = (vadd(F[J.parent][0], f), vadd(F[J.parent][1], nn))
    return tau


def skew(v: Sequence[Any]) -> list[list[Any]]:
    return [[0.0, neg(v[2]), v[1]], [v[2], 0.0, neg(v[0])], [neg(v[1]), v[0], 0.0]]


def rot_sym(R: Sequence[Sequence[Any]], I: Sequence[Sequence[Any]]) -> list[list[Any]]:
    """R I Rᵀ for symmetric I, the upper triangle computed (mirrored)."""
    A = matmul(R, I)
    Z: list[list[Any]] = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            Z[i][j] = Z[j][i] = dot(A[i], R[j])
    return Z


Body = tuple[Any, list[Any], list[list[Any]]]  # (m, h = m c, I about the frame origin)


def body_to_parent(R: Sequence[Sequence[Any]], p: Sequence[Any], Y: Body) -> Body:
    """A rigid body's inertia (m, h, I_o) in the frame (R, p) of its parent:
    h' = R h + m p, I_o' = R I_o Rᵀ − ([h_r]×[p]× + [p]×[h_r]×) − m [p]×² with h_r = R h."""
    m, h, I = Y
    hr = matvec(R, h)
    I2 = rot_sym(R, I)
    if all(is_num(x) and x == 0.0 for x in p):
        return m, hr, I2
    hx, px = skew(hr), skew(p)
    hp, pp = matmul(hx, px), matmul(px, px)
    Z: list[list[Any]] = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            Z[i][j] = Z[j][i] = add(I2[i][j], neg(add(add(hp[i][j], hp[j][i]),
                                                      mul(m, pp[i][j]))))
    return m, vadd(hr, scale(m, p)), Z


def crba(joints: list[Joint], q: Any) -> list[list[Any]]:
    """Composite-rigid-body algorithm: composite inertias as (m, h, I_o) carried to the
    parent through the joint motion then the placement; F = Ic S carried up as a force."""
    n = len(joints)
    Ic: dict[int, Body] = {}
    for i, J in enumerate(joints, start=1):
        cx = skew(J.c)
        cxcx = matmul(cx, cx)
        Ic[i] = (J.m, scale(J.m, J.c),
                 [[J.Ic[r][c] - J.m * cxcx[r][c] for c in range(3)] for r in range(3)])
    for i in range(n, 0, -1):
        J = joints[i - 1]
        if J.parent > 0:
            qi = q[J.iq]
            Y = body_to_parent(J.rot(qi), J.trans(qi), Ic[i])
            Y = body_to_parent(J.R, J.p, Y)
            m0, h0, I0 = Ic[J.parent]
            Ic[J.parent] = (add(m0, Y[0]), vadd(h0, Y[1]),
                            [[add(a, b) for a, b in zip(r1, r2, strict=True)]
                             for r1, r2 in zip(I0, Y[2], strict=True)])
    H: list[list[Any]] = [[0.0] * n for _ in range(n)]
    for i in range(1, n + 1):
        Ji = joints[i - 1]
        m, h, I = Ic[i]
        a = Ji.axis
        if Ji.kind == "R":   # Ic (0, a) = (a × h, I_o a)
            f, nn = cross(a, h), matvec(I, a)
        else:                # Ic (a, 0) = (m a, h × a)
            f, nn = scale(m, a), cross(h, a)
        sv, sw = Ji.S()
        H[Ji.iq][Ji.iq] = add(dot(sv, f), dot(sw, nn))
        j = i
        while joints[j - 1].parent > 0:
            Jc = joints[j - 1]
            f, nn = Jc.force_out(q[Jc.iq], f, nn)
            j = Jc.parent
            Jj = joints[j - 1]
            sv, sw = Jj.S()
            H[Ji.iq][Jj.iq] = H[Jj.iq][Ji.iq] = add(dot(sv, f), dot(sw, nn))
    return H


def sx(v: Any) -> ca.SX:
    return ca.SX(v) if is_num(v) else v


def without_friction(mech: Mechanism) -> Mechanism:
    """The mechanism with no joint friction (viscous, Coulomb, offset), the rest unchanged."""
    return dataclasses.replace(mech, bodies=[
        dataclasses.replace(b, viscous=Lin(), coulomb=Lin(), friction_offset=Lin())
        for b in mech.bodies])


def casadi_functions(model: pin.Model) -> tuple[ca.Function, ca.Function]:
    n = model.nv
    if model.nq != n or model.njoints - 1 != n:
        raise SystemExit(f"nq {model.nq}, nv {n}, {model.njoints - 1} joints: only 1-DOF "
                         "revolute / prismatic joints are handled")
    joints = [Joint(model, i) for i in range(1, model.njoints)]
    g = [float(x) for x in rnd(model.gravity.linear)]
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    qs, qds, qdds = ([x[i] for i in range(n)] for x in (q, qd, qdd))
    tau = ca.vertcat(*[sx(t) for t in rnea(joints, g, qs, qds, qdds)])
    Hs = crba(joints, qs)
    H = ca.vertcat(*[ca.horzcat(*[sx(x) for x in row]) for row in Hs])
    G = ca.vertcat(*[sx(t) for t in rnea(joints, g, qs, [0.0] * n, [0.0] * n)])
    (tau_c,) = ca.cse([tau])
    H_c, G_c = ca.cse([H, G])
    f_p = ca.Function("ca_p", [q, qd, qdd], [ca.densify(tau_c)], ["q", "qd", "qdd"], ["tau"],
                      {"cse": True})
    f_hg = ca.Function("ca_hg", [q], [ca.densify(H_c), ca.densify(G_c)], ["q"], ["H", "G"],
                       {"cse": True})
    return f_p, f_hg


def verify(model: pin.Model, f_p: ca.Function, f_hg: ca.Function, rng: np.random.Generator,
           count: int = 5) -> float:
    """Largest error relative to the largest entry, against Pinocchio, at random states."""
    data = model.createData()
    n = model.nv
    worst = 0.0
    for _ in range(count):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n)
        tau = pin.rnea(model, data, q, qd, qdd)
        M = np.triu(pin.crba(model, data, q))
        M = M + np.triu(M, 1).T
        G = pin.computeGeneralizedGravity(model, data, q)
        H_c, G_c = (np.array(x) for x in f_hg(q))
        t_c = np.array(f_p(q, qd, qdd)).ravel()
        for mine, ref in ((t_c, tau), (H_c, M), (G_c.ravel(), G)):
            worst = max(worst, float(np.abs(mine - ref).max() / max(1.0, np.abs(ref).max())))
    if worst > 1e-9:
        raise SystemExit(f"CasADi RNEA/CRBA disagree with Pinocchio: {worst:.3e}")
    return worst


# -- robosym's printed C ---------------------------------------------------------------------


glue = bes.glue  # one glue for both drivers (benchmarks/bench_eval_speed.py)


def header_ops(code: str) -> str:
    m = re.search(r"operations: (.*)", code)
    return m.group(1) if m else "?"


# -- one mechanism ---------------------------------------------------------------------------


def measure(path: Path, args: argparse.Namespace, work: Path) -> dict[str, Any]:
    rng = np.random.default_rng(args.seed)
    model = pin_model_of(path)
    n = model.nv
    log(f"  {path.name}: CasADi SX RNEA / CRBA ...")
    t0 = time.perf_counter()
    f_p, f_hg = casadi_functions(model)
    t_casadi = time.perf_counter() - t0
    err_ca = verify(model, f_p, f_hg, rng)
    cg = ca.CodeGenerator("casadi_gen.c", {"with_header": False, "casadi_real": "double"})
    cg.add(f_p)
    cg.add(f_hg)
    ca_code = cg.dump()
    (work / "casadi_gen.c").write_text(ca_code)

    log(f"  {path.name}: robosym form + reduce + print ...")
    t0 = time.perf_counter()
    with robosym.Model(str(work / "model.db")) as m:
        # the textbook RNEA/CRBA has no joint friction: the URDF's <dynamics> is left out so
        # that both sides compute the same P (robosym's P would add F = Fv q̇ + Fc sign q̇)
        m.form(without_friction(load_mechanism(str(path))), replace=True)
        m.reduce()
        rs_p = m.print("c", ["P"])
        rs_hg = m.print("c", ["H", "G"])
    t_robosym = time.perf_counter() - t0
    (work / "glue.c").write_text("/* written by benchmarks/casadi_baseline.py */\n"
                                 + glue(rs_p, "rs_p_impl", "rs_p", ["P"]) + "\n"
                                 + glue(rs_hg, "rs_hg_impl", "rs_hg", ["H", "G"]))
    ops = {"rs_p": count_ops(rs_p, bes.SIGNATURE.search(rs_p).group(1)),  # type: ignore[union-attr]
           "rs_hg": count_ops(rs_hg, bes.SIGNATURE.search(rs_hg).group(1)),  # type: ignore[union-attr]
           "ca_p": count_ops(ca_code, casadi_body_name(ca_code, "ca_p")),
           "ca_hg": count_ops(ca_code, casadi_body_name(ca_code, "ca_hg"))}
    headers = {"rs_p": header_ops(rs_p), "rs_hg": header_ops(rs_hg)}

    log(f"  {path.name}: compiling ...")
    exe = work / "bench_casadi"
    bes.run(["gcc", *bes.CFLAGS, "-std=c99", "-D_POSIX_C_SOURCE=199309L", f"-I{bes.CPP}",
             str(bes.CPP / "bench_casadi.c"), str(work / "glue.c"), str(work / "casadi_gen.c"),
             "-o", str(exe), "-lm"])
    pin_exe = bes.build_pinocchio()
    mech = load_mechanism(str(path))
    (work / "model.txt").write_text(bes.model_text(mech))
    N = args.states
    q = rng.uniform(-np.pi, np.pi, (N, n))
    qd, qdd = rng.normal(size=(N, n)), rng.normal(size=(N, n))
    bes.write_states(work / "states.bin", q, qd, qdd)

    log(f"  {path.name}: timing ({args.rounds} rounds) ...")
    cres: dict[str, Any] = {}
    pres: dict[str, Any] = {}
    for _ in range(args.rounds):
        c1 = json.loads(bes.run([str(exe), str(work / "states.bin"), str(args.repeats)]))
        p1 = json.loads(bes.run([str(pin_exe), str(work / "model.txt"),
                                 str(work / "states.bin"), str(args.repeats)]))
        for dst, src, keys in ((cres, c1, ("ns_rs_p", "ns_ca_p", "ns_rs_hg", "ns_ca_hg")),
                               (pres, p1, ("ns_crba_nle", "ns_rnea"))):
            best = {k: min(dst.get(k, float("inf")), src[k]) for k in keys}
            dst.update(src)
            dst.update(best)

    # cross-check at state 0 against pin (Python) of the file's model
    data = model.createData()
    tau = pin.rnea(model, data, q[0], qd[0], qdd[0])
    M = np.triu(pin.crba(model, data, q[0]))
    M = (M + np.triu(M, 1).T).ravel()
    G = pin.computeGeneralizedGravity(model, data, q[0])
    ref = {"P": tau, "H": M, "G": G}
    scale_ = max(np.abs(tau).max(), np.abs(M).max(), 1.0)
    err = {}
    for who in ("rs", "ca"):
        err[who] = max(float(np.abs(np.array(cres[f"{who}_{k}"]) - ref[k]).max())
                       for k in ("P", "H", "G")) / scale_
    err["pin_cpp"] = max(float(np.abs(np.array(pres["P"]) - tau).max()),
                         float(np.abs(np.array(pres["H"]) - M).max())) / scale_
    return {"name": path.name, "n": n, "ops": ops, "headers": headers, "c": cres, "pin": pres,
            "err": err, "err_casadi_verify": err_ca, "t_casadi": t_casadi,
            "t_robosym": t_robosym}


def fmt_ops(c: dict[str, int]) -> str:
    return f"{c['total']:,}"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mechanisms", nargs="*", default=DEFAULT)
    ap.add_argument("--states", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=10, help="passes per driver run (best kept)")
    ap.add_argument("--rounds", type=int, default=3, help="driver runs, alternated (best kept)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for k, mech in enumerate(args.mechanisms):
            path = Path(mech)
            if not path.is_absolute():
                path = (Path.cwd() / path) if path.exists() else ROOT / path
            work = Path(d) / str(k)
            work.mkdir()
            rows.append(measure(path, args, work))
    argstr = " ".join(sys.argv[1:] if argv is None else argv)
    erd = str(Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data")
    argstr = argstr.replace(erd + "/robots", "$ERD")  # the reader's own install, not this one
    o: list[str] = []
    w = o.append
    w("### CasADi baseline: operation counts and ns per call")
    w("")
    w(f"Run {datetime.datetime.now().isoformat(timespec='seconds')} on {platform.node()} "
      f"({os.cpu_count()} CPUs, {platform.machine()}), Python {platform.python_version()}, "
      f"{bes.compiler_version('gcc')}, CasADi {ca.__version__}, Pinocchio {pin.__version__}.  "
      f"Command: `python benchmarks/casadi_baseline.py{' ' + argstr if argstr else ''}`.  "
      f"{args.states:,} random states (seed {args.seed}), ns per call = best of "
      f"{args.repeats} passes × {args.rounds} alternated driver runs; flags "
      f"`{' '.join(bes.CFLAGS)}` for all three.  Ops: one counter for both C texts (`*`, `/`, "
      "binary `+`/`-`, sin, cos; unary minus free; `casadi_sq` = one `*`).")
    w("")
    w("| robot | quantity | robosym ops | robosym ns | CasADi ops | CasADi ns | Pinocchio ns "
      "| CasADi / robosym ops | CasADi / robosym ns |")
    w("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        c, p, ops = r["c"], r["pin"], r["ops"]
        for qname, rk, ck, pk, pin_what in (("P (RNEA)", "rs_p", "ca_p", "ns_rnea", "rnea"),
                                            ("H, G (CRBA)", "rs_hg", "ca_hg", "ns_crba_nle",
                                             "crba + nonLinearEffects")):
            w(f"| {r['name']} (n = {r['n']}) | {qname} | {fmt_ops(ops[rk])} | "
              f"{c['ns_' + rk]:.1f} | {fmt_ops(ops[ck])} | {c['ns_' + ck]:.1f} | "
              f"{p[pk]:.1f} ({pin_what}) | {ops[ck]['total'] / ops[rk]['total']:.2f} | "
              f"{c['ns_' + ck] / c['ns_' + rk]:.2f} |")
    w("")
    w("H, G and the velocity terms: Pinocchio's `crba` + "
      "`nonLinearEffects` gives H and C(q, q̇)q̇ + G; the generated codes give the same from "
      "their H, G function plus their P function (P(q, q̇, q̈) − H q̈ = q̇ᵀCq̇ + G; P does the "
      "q̈ terms as well, so the sum over-states what H + V + G costs).  Same run, same states:")
    w("")
    w("| robot | robosym H,G + P ns | CasADi H,G + P ns | Pinocchio crba + nonLinearEffects ns "
      "| Pinocchio / robosym | CasADi / robosym |")
    w("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        c, p = r["c"], r["pin"]
        rs, cs = c["ns_rs_hg"] + c["ns_rs_p"], c["ns_ca_hg"] + c["ns_ca_p"]
        w(f"| {r['name']} (n = {r['n']}) | {rs:.1f} | {cs:.1f} | {p['ns_crba_nle']:.1f} | "
          f"{p['ns_crba_nle'] / rs:.2f} | {cs / rs:.2f} |")
    w("")
    w("Operation counts in detail (mul / div / add / fn = total; robosym's header's count in "
      "brackets; calls other than sin and cos only where there are any):")
    w("")
    for r in rows:
        parts = []
        for k in ("rs_p", "ca_p", "rs_hg", "ca_hg"):
            c = r["ops"][k]
            hdr = f" [{r['headers'][k]}]" if k in r["headers"] else ""
            other = f", other calls {c['other_calls']}" if c["other_calls"] else ""
            parts.append(f"{k} {c['mul']} / {c['div']} / {c['add']} / {c['fn']} = "
                         f"{c['total']}{hdr}{other}")
        w(f"- {r['name']}: " + "; ".join(parts))
    w("")
    w("Checks (error relative to the largest entry): " + "; ".join(
        f"{r['name']}: CasADi vs pin at 5 random states {r['err_casadi_verify']:.1e}, at "
        f"the timed state 0 robosym C {r['err']['rs']:.1e}, CasADi C {r['err']['ca']:.1e}, "
        f"Pinocchio C++ {r['err']['pin_cpp']:.1e}" for r in rows) + ".")
    w("")
    w("Build times: " + "; ".join(
        f"{r['name']}: CasADi SX construction {r['t_casadi']:.2f} s, robosym form + reduce + "
        f"print {r['t_robosym']:.2f} s" for r in rows) + ".")
    print("\n".join(o))


if __name__ == "__main__":
    with contextlib.suppress(BrokenPipeError):
        main()
