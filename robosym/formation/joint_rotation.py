"""The rotation Q = ᵖRᵢ of a joint as a product of cheap factors (Khalil's customised
Newton–Euler: no operation on the zeros and ±1 of a rotation matrix).

Pure module.  A :class:`Rotation` is Q = F₁·F₂···F_k, each factor either

* a :class:`Turn`: the rotation about a coordinate axis k by an angle with cosine c and sine
  s (constants, or the atoms S′, C′ of a joint angle).  With (i, j) = (k+1, k+2) mod 3:
      (R v)ᵢ = c vᵢ − s vⱼ,   (R v)ⱼ = s vᵢ + c vⱼ,   (R v)ₖ = vₖ          (4 mul, 2 add)
  and the congruence R J Rᵀ of a symmetric J, with D = Jᵢᵢ − Jⱼⱼ and c² + s² = 1:
      J′ᵢᵢ = Jᵢᵢ − s² D − 2cs Jᵢⱼ,   J′ⱼⱼ = Jᵢᵢ + Jⱼⱼ − J′ᵢᵢ,   J′ᵢⱼ = cs D + (c² − s²) Jᵢⱼ,
      (J′ᵢₖ, J′ⱼₖ) = R (Jᵢₖ, Jⱼₖ),   J′ₖₖ = Jₖₖ                                (~17 ops)
  (a quarter turn, c·s = 0 with constants, only permutes and negates: no operation);
* a dense 3×3 of atoms (constants, or the joint's general entries A₀ + A_S S + A_C C).

A revolute joint about z (the frames of :mod:`robosym.formation.link_frames`) with origin rotation
R_o = R_z(α) R_x(β) R_z(γ) (ZXZ Euler angles) has Q = R_o R_z(q) = R_z(α) R_x(β) R_z(q + γ):
two constant turns (dropped when trivial) and the joint turn with S′ = sin(q + γ) =
cγ S + sγ C, C′ = cγ C − sγ S (atoms when γ is a multiple of π/2).  A constant part whose
dense product is cheaper than its turns is kept dense (:func:`vector_cost`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robosym.core import poly as P
from robosym.core.mechanism import snap, snap_array
from robosym.formation.graph_builder import GraphBuilder, Mat3, Poly, vnode

_XYZ = "xyz"


@dataclass(frozen=True)
class Turn:
    """The rotation about coordinate axis ``axis`` (0 x, 1 y, 2 z) with cosine ``c`` and
    sine ``s`` (atoms)."""

    axis: int
    c: Poly
    s: Poly

    @property
    def constant(self) -> bool:
        return all(not m for m in self.c) and all(not m for m in self.s)

    @property
    def quarter(self) -> bool:
        """A constant turn by a multiple of π/2: a signed permutation, free."""
        return self.constant and (not self.c or not self.s)


Factor = Turn | Mat3


@dataclass(frozen=True)
class Rotation:
    """Q = factors[0] · factors[1] · … (an empty product is the identity)."""

    factors: tuple[Factor, ...]

    def apply(self, b: GraphBuilder, v: Sequence[Poly], name: str, transpose: bool
              ) -> list[Poly]:
        """Q v (``transpose``: Qᵀ v) of a vector of atoms, as raw polynomials (the
        intermediate vectors become atoms)."""
        order = list(reversed(self.factors)) if not transpose else list(self.factors)
        cur: Sequence[Poly] = v
        out: list[Poly] = [dict(x) for x in v]
        for k, f in enumerate(order):
            if k:
                cur = vnode(b, out, f"{name}{k}")
            out = _apply(f, cur, transpose)
        return out

    def congruence(self, b: GraphBuilder, J: Mat3, name: str) -> list[list[Poly]]:
        """Q J Qᵀ of a symmetric J of atoms, as raw polynomials (full, symmetric)."""
        cur: Mat3 = J
        out: list[list[Poly]] = [[dict(J[r][c]) for c in range(3)] for r in range(3)]
        for k, f in enumerate(reversed(self.factors)):
            if k:
                cur = sym_node(b, out, f"{name}{k}")
            out = _turn_congruence(b, f, cur) if isinstance(f, Turn) \
                else _dense_congruence(b, f, cur, f"{name}{k}M")
        return out


def sym_node(b: GraphBuilder, raw: Sequence[Sequence[Poly]], name: str) -> Mat3:
    """A symmetric 3×3 of raw polynomials (upper triangle used) as atoms."""
    out: list[list[Poly]] = [[{}, {}, {}] for _ in range(3)]
    for r in range(3):
        for c in range(r, 3):
            x = b.node(raw[r][c], f"{name}{_XYZ[r]}{_XYZ[c]}") if raw[r][c] else {}
            out[r][c] = out[c][r] = x
    return tuple(tuple(row) for row in out)  # type: ignore[return-value]


def _apply(f: Factor, v: Sequence[Poly], transpose: bool) -> list[Poly]:
    out: list[Poly] = [{}, {}, {}]
    if isinstance(f, Turn):
        k = f.axis
        i, j = (k + 1) % 3, (k + 2) % 3
        sgn = -1.0 if transpose else 1.0
        if v[i]:
            P.mul_into(out[i], f.c, v[i])
            P.mul_into(out[j], f.s, v[i], sgn)
        if v[j]:
            P.mul_into(out[i], f.s, v[j], -sgn)
            P.mul_into(out[j], f.c, v[j])
        out[k] = dict(v[k])
        return out
    for r in range(3):
        for c in range(3):
            m = f[c][r] if transpose else f[r][c]
            if m and v[c]:
                P.mul_into(out[r], m, v[c])
    return out


def _turn_congruence(b: GraphBuilder, t: Turn, J: Mat3) -> list[list[Poly]]:
    k = t.axis
    i, j = (k + 1) % 3, (k + 2) % 3
    out: list[list[Poly]] = [[{}, {}, {}] for _ in range(3)]

    def put(r: int, c: int, p: Poly) -> None:
        out[r][c] = p
        out[c][r] = p

    put(k, k, dict(J[k][k]))
    vik, vjk = _apply(Turn(2, t.c, t.s), (J[i][k], J[j][k], {}), False)[:2]
    put(i, k, vik)
    put(j, k, vjk)
    if t.constant:
        c = P.evaluate(t.c, {})
        s = P.evaluate(t.s, {})
        cc, ss, cs = P.const(c * c), P.const(s * s), P.const(c * s)
        c2 = P.const(c * c - s * s)
    else:
        ss = b.node(P.mul(t.s, t.s), "ss")
        cs = b.node(P.mul(t.c, t.s), "cs")
        c2 = b.node(P.add(P.const(1.0), P.scale(ss, -2.0)), "c2")
        cc = {}
    if t.quarter:  # signed permutation: direct formulas, atoms only
        ii: Poly = {}
        jj: Poly = {}
        P.mul_into(ii, cc, J[i][i])
        P.mul_into(ii, ss, J[j][j])
        P.mul_into(jj, ss, J[i][i])
        P.mul_into(jj, cc, J[j][j])
        ij: Poly = {}
        P.mul_into(ij, c2, J[i][j])
        put(i, i, ii)
        put(j, j, jj)
        put(i, j, ij)
        return out
    D = b.node(P.sub(J[i][i], J[j][j]), "D")
    ii = dict(J[i][i])
    P.mul_into(ii, ss, D, -1.0)
    P.mul_into(ii, cs, J[j][i], -2.0)
    iin = b.node(ii, "Jii")
    jj = P.add(J[i][i], J[j][j])
    P.add_into(jj, iin, -1.0)
    ij = {}
    P.mul_into(ij, cs, D)
    P.mul_into(ij, c2, J[i][j])
    put(i, i, iin)
    put(j, j, jj)
    put(i, j, ij)
    return out


def _dense_congruence(b: GraphBuilder, Q: Mat3, J: Mat3, name: str) -> list[list[Poly]]:
    """Q J Qᵀ: M = Q J as atoms first, then M Qᵀ (upper triangle, mirrored)."""
    M: list[list[Poly]] = [[{}, {}, {}] for _ in range(3)]
    for r in range(3):
        for c in range(3):
            acc: Poly = {}
            for k in range(3):
                if Q[r][k] and J[k][c]:
                    P.mul_into(acc, Q[r][k], J[k][c])
            M[r][c] = b.node(acc, f"{name}{_XYZ[r]}{_XYZ[c]}") if acc else {}
    out: list[list[Poly]] = [[{}, {}, {}] for _ in range(3)]
    for r in range(3):
        for c in range(r, 3):
            acc = {}
            for k in range(3):
                if M[r][k] and Q[c][k]:
                    P.mul_into(acc, M[r][k], Q[c][k])
            out[r][c] = out[c][r] = acc
    return out


# ---- building a joint's rotation ---------------------------------------------------------
def zxz(R: np.ndarray) -> tuple[float, float, float]:
    """Euler angles (α, β, γ) with R = R_z(α) R_x(β) R_z(γ), β ∈ [0, π]."""
    sb = math.hypot(R[0, 2], R[1, 2])
    beta = math.atan2(sb, R[2, 2])
    if sb > 1e-12:
        return math.atan2(R[0, 2], -R[1, 2]), beta, math.atan2(R[2, 0], R[2, 1])
    if R[2, 2] > 0:  # R = R_z(γ)
        return 0.0, 0.0, math.atan2(R[1, 0], R[0, 0])
    return 0.0, math.pi, math.atan2(-R[1, 0], R[0, 0])  # R = R_x(π) R_z(γ)


def elementary(axis: int, angle: float) -> np.ndarray:
    c, s = snap(math.cos(angle)), snap(math.sin(angle))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def const_turn(axis: int, angle: float) -> Turn | None:
    """The constant turn, None for the identity."""
    c, s = snap(math.cos(angle)), snap(math.sin(angle))
    if c == 1.0:
        return None
    return Turn(axis, P.const(c), P.const(s))


def vector_cost(factors: Sequence[Factor]) -> int:
    """Operations of Q v over these factors for a dense v (the choice between turns and one
    dense matrix)."""
    total = 0
    for f in factors:
        if isinstance(f, Turn):
            total += 0 if f.quarter else 6
            continue
        for row in f:
            nz = [x for x in row if x]
            total += max(len(nz) - 1, 0)
            total += sum(1 for x in nz if not (list(x) == [()] and abs(x[()]) == 1.0))
    return total


def const_matrix(A: np.ndarray) -> Mat3:
    return tuple(tuple(P.const(float(A[r, c])) for c in range(3)) for r in range(3))  # type: ignore[return-value]


def constant_rotation(A: np.ndarray) -> tuple[Factor, ...]:
    """A constant rotation as turns R_z(α) R_x(β) R_z(γ) or as one dense matrix, whichever
    costs less on a vector."""
    al, be, ga = zxz(A)
    turns = tuple(t for t in (const_turn(2, al), const_turn(0, be), const_turn(2, ga))
                  if t is not None)
    dense: tuple[Factor, ...] = (const_matrix(snap_array(A)),)
    if not turns:
        return ()
    return turns if vector_cost(turns) <= vector_cost(dense) else dense


def revolute_z_rotation(b: GraphBuilder, Ro: np.ndarray, S: int, C: int, nm: str
                        ) -> Rotation:
    """Q = R_o R_z(q) for a revolute joint about z with inputs S = sin q, C = cos q."""
    al, be, ga = zxz(Ro)
    head: tuple[Factor, ...] = tuple(t for t in (const_turn(2, al), const_turn(0, be))
                                     if t is not None)
    A = snap_array(elementary(2, al) @ elementary(0, be))
    if head and vector_cost((const_matrix(A),)) < vector_cost(head):
        head = (const_matrix(A),)
    cg, sg = snap(math.cos(ga)), snap(math.sin(ga))
    Sp: Poly = {}
    Cp: Poly = {}
    P.add_term_into(Sp, (S,), cg)
    P.add_term_into(Sp, (C,), sg)
    P.add_term_into(Cp, (C,), cg)
    P.add_term_into(Cp, (S,), -sg)
    joint = Turn(2, b.node(Cp, f"Cq{nm}"), b.node(Sp, f"Sq{nm}"))
    return Rotation((*head, joint))


def check(rot: Rotation, values: dict[int, float]) -> np.ndarray:
    """Q as a number matrix at ``values`` (codes → values; tests and assertions)."""
    Q = np.eye(3)
    for f in rot.factors:
        if isinstance(f, Turn):
            i, j = (f.axis + 1) % 3, (f.axis + 2) % 3
            c, s = P.evaluate(f.c, values), P.evaluate(f.s, values)
            R = np.eye(3)
            R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        else:
            R = np.array([[P.evaluate(x, values) for x in row] for row in f])
        Q = Q @ R
    return Q
