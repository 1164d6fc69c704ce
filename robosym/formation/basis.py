"""Vectors over the closed-form basis of the Newton–Euler formation
(:mod:`robosym.formation.newton_euler`).

Pure module.  Every velocity, acceleration and force of the formation is carried as
coefficients over the basis {q̈ⱼ} (key ``("a", j)``), {q̇ⱼq̇ₖ, j ≤ k} (``("v", j, k)``) and
gravity (``"g"``, coefficient 1): a vector quantity X is ``{basis key: (x, y, z)}``.  An
angular velocity ω = Σⱼ wⱼ q̇ⱼ is kept by its coefficients wⱼ, keyed by j (:data:`OmegaVec`).
This module holds those types and the operations on them that both the body recursions and
the floating root stage use: accumulation, rotation, ω × (ω × r), the joint terms and the
body wrench.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, TypeVar

from robosym.core import poly as P
from robosym.formation.graph_builder import (
    GraphBuilder,
    Mat3,
    Poly,
    Vec3,
    cross_into,
    dot,
    matvec,
    nonzero,
    vadd_into,
)
from robosym.formation.kinematics import Kinematics

AccelKey = tuple[Literal["a"], int]          # coefficient of q̈ⱼ
VelKey = tuple[Literal["v"], int, int]       # coefficient of q̇ⱼq̇ₖ, j <= k
Key = AccelKey | VelKey | Literal["g"]       # the basis; "g": gravity (coefficient 1)
BasisVec = dict[Key, Vec3]
OmegaVec = dict[int, Vec3]                   # ω = Σⱼ wⱼ q̇ⱼ, keyed by j
GRAVITY: Literal["g"] = "g"
Tau = list[dict[Key, Poly]]  # τᵢ over the basis
K = TypeVar("K", Key, int)


def key_name(key: Key | int) -> str:
    match key:
        case int():  # angular velocity coefficient of q̇ⱼ
            return f"q{key + 1}"
        case ("a", j):
            return f"dd{j + 1}"
        case ("v", j, k):
            return f"d{j + 1}d{k + 1}"
    return "g"


def nodes(b: GraphBuilder, v: Sequence[Poly], name: str) -> Vec3:
    """The three components of v as nodes ``{name}x``, ``{name}y``, ``{name}z``."""
    return (b.node(v[0], f"{name}x"), b.node(v[1], f"{name}y"), b.node(v[2], f"{name}z"))


class BasisAcc:
    """Raw accumulation of a basis vector before its components become variables."""

    def __init__(self) -> None:
        self.d: dict[Key, list[Poly]] = {}

    def at(self, key: Key) -> list[Poly]:
        v = self.d.get(key)
        if v is None:
            v = self.d[key] = [{}, {}, {}]
        return v

    def add_vec(self, key: Key, v: Sequence[Poly], c: float = 1.0) -> None:
        vadd_into(self.at(key), v, c)

    def add_scaled(self, key: Key, s: Poly, v: Sequence[Poly], c: float = 1.0) -> None:
        """acc[key] += c·s·v for a scalar atom s."""
        if not s:
            return
        acc = self.at(key)
        for r in range(3):
            if v[r]:
                P.mul_into(acc[r], s, v[r], c)

    def add_cross(self, key: Key, u: Sequence[Poly], v: Sequence[Poly], c: float = 1.0) -> None:
        cross_into(self.at(key), u, v, c)

    def finish(self, b: GraphBuilder, name: str) -> BasisVec:
        out: BasisVec = {}
        for key, v in self.d.items():
            if nonzero(v):
                kn = key_name(key)
                out[key] = nodes(b, v, f"{name}_{kn}")
        return out


def rotate(b: GraphBuilder, Q: Mat3, X: dict[K, Vec3], transpose: bool, name: str
            ) -> dict[K, Vec3]:
    out: dict[K, Vec3] = {}
    for key, v in X.items():
        raw = matvec(Q, v, transpose)
        if nonzero(raw):
            kn = key_name(key)
            out[key] = nodes(b, raw, f"{name}_{kn}")
    return out


def pairs(w: OmegaVec) -> list[tuple[int, int]]:
    js = sorted(w)
    return [(j, k) for a, j in enumerate(js) for k in js[a:]]


def add_omega_omega_cross(b: GraphBuilder, acc: BasisAcc, w: OmegaVec, r: Vec3, name: str) -> None:
    """acc += ω × (ω × r) over the q̇ⱼq̇ₖ basis, ω = Σⱼ wⱼ q̇ⱼ (w keyed by j):
    wⱼ × (wₖ × r) + wₖ × (wⱼ × r) = wₖ(wⱼ·r) + wⱼ(wₖ·r) − 2r(wⱼ·wₖ) for j < k."""
    if not w or not nonzero(r):
        return
    d = {j: b.node(dot(wj, r), f"{name}_dot{j + 1}") for j, wj in w.items()}
    for j, k in pairs(w):
        e = b.node(dot(w[j], w[k]), f"{name}_ww{j + 1}_{k + 1}")
        key: VelKey = ("v", j, k)
        if j == k:
            acc.add_scaled(key, d[j], w[j])
            acc.add_scaled(key, e, r, -1.0)
        else:
            acc.add_scaled(key, d[j], w[k])
            acc.add_scaled(key, d[k], w[j])
            acc.add_scaled(key, e, r, -2.0)


def joint_term(b: GraphBuilder, w_i: OmegaVec, a: Vec3, i: int, c: float, name: str
                ) -> BasisVec:
    """Σⱼ c·wⱼ × a over the keys ("v", j, i): the q̇ⱼq̇ᵢ terms of c·(Qᵀωₚ) × a q̇ᵢ."""
    out: BasisVec = {}
    for j, wj in w_i.items():
        acc: list[Poly] = [{}, {}, {}]
        cross_into(acc, wj, a, c)
        if nonzero(acc):
            out[("v", j, i)] = nodes(b, acc, f"{name}_d{j + 1}d{i + 1}")
    return out


def body_wrench(b: GraphBuilder, m: Poly, h: Vec3, I: Mat3, w_i: OmegaVec, wd_i: BasisVec,
                 vd_i: BasisVec, nm: str) -> tuple[BasisAcc, BasisAcc]:
    """(Fᵢ, Nᵢ) of one body about its origin over the basis (:func:`backward_recursion`)."""
    F, N = BasisAcc(), BasisAcc()
    for key, v in vd_i.items():
        F.add_scaled(key, m, v)
        N.add_cross(key, h, v)
    for key, v in wd_i.items():
        F.add_cross(key, v, h)
        N.add_vec(key, matvec(I, v, False))
    add_omega_omega_cross(b, F, w_i, h, f"F{nm}")
    if w_i and any(any(row) for row in I):
        Iw = {j: tuple(b.node(x, f"Iw{nm}_{j + 1}{'xyz'[c]}")
                       for c, x in enumerate(matvec(I, wj, False)))
              for j, wj in w_i.items()}
        for j, k in pairs(w_i):
            N.add_cross(("v", j, k), w_i[j], Iw[k])
            if j != k:
                N.add_cross(("v", j, k), w_i[k], Iw[j])
    return F, N


def add_child_wrench(b: GraphBuilder, kin: Kinematics, F: BasisAcc, N: BasisAcc, c: int,
                      f_c: BasisVec, n_c: BasisVec) -> None:
    """F += Q_c f_c,  N += Q_c n_c + r_c × Q_c f_c (child c's wrench in its parent's axes)."""
    fc = rotate(b, kin.Q[c], f_c, False, f"Qf{c + 1}")
    for key, v in fc.items():
        F.add_vec(key, v)
        N.add_cross(key, kin.r[c], v)
    for key, v in n_c.items():
        N.add_vec(key, matvec(kin.Q[c], v, False))
