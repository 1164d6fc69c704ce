"""Formation: the Newton–Euler method in closed form, into the calculating graph.

Pure module.  ``form_graph(mech)`` builds the model P = H(q)q̈ + q̇ᵀC(q)q̇ + hG(q) + B(q)σ as a
:class:`~robosym.graph.CalculatingGraph` whose every expression has the form of Eq. 2.

Closed form.  Every velocity, acceleration and force is carried as coefficients over the
*basis* {q̈ⱼ}, {q̇ⱼq̇ₖ, j ≤ k} and gravity ("g", coefficient 1): a vector quantity X is
``{basis key: (x, y, z)}``, and each component of each coefficient is one graph variable (or
an *atom*: a constant, or k·x of one variable, which needs no variable of its own).  Only
ancestors' coefficients ever exist, so the representation is sparse.

Frames are the body frames of :mod:`robosym.mechanism`: the pose of body i in its parent p is
T(origin)·J(qᵢ).  With ``Q = ᵖRᵢ`` and ``r`` the origin of i in p (both in p's axes):

* revolute about the unit axis a:  J = I + S[a]× + (1 − C)[a]×²  (entries linear in S, C, 1);
* prismatic along a:  Q = R_origin and r = t + R_origin·a·qᵢ.

Forward recursion (body axes; the base has ω = ω̇ = 0 and v̇₀ = −gravity·"g", which puts
gravity into every body's acceleration):

    ωᵢ  = Qᵀωₚ + a q̇ᵢ                                     (revolute only: + a q̇ᵢ)
    ω̇ᵢ  = Qᵀω̇ₚ + a q̈ᵢ + (Qᵀωₚ) × a q̇ᵢ                    (revolute)
    v̇ᵢ  = Qᵀ(v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r)) [+ a q̈ᵢ + 2 ωᵢ × a q̇ᵢ   (prismatic)]

with ω × (ω × r) over ω = Σⱼ wⱼ q̇ⱼ written through dots, wⱼ × (wₖ × r) = wₖ(wⱼ·r) − r(wⱼ·wₖ).
Body wrench about the body origin, with m, h = m·c and I_O = I_c + m(|c|²1 − c cᵀ):

    Fᵢ = m v̇ᵢ + ω̇ᵢ × h + ωᵢ × (ωᵢ × h)
    Nᵢ = I_O ω̇ᵢ + ωᵢ × (I_O ωᵢ) + h × v̇ᵢ

Backward recursion:  fᵢ = Fᵢ + Σ_c Q_c f_c,  nᵢ = Nᵢ + Σ_c (Q_c n_c + r_c × Q_c f_c),
and τᵢ = a·nᵢ (revolute) or a·fᵢ (prismatic).  Reading off the basis,

    τᵢ = Σⱼ Hᵢⱼ q̈ⱼ + Σ_{j≤k} Dᵢʲᵏ q̇ⱼq̇ₖ + Gᵢ,    hG = G,   Cᵢⱼⱼ = Dᵢʲʲ,  Cᵢⱼₖ = Cᵢₖⱼ = Dᵢʲᵏ/2.

H is stored once per i ≤ j (of the two expressions τᵢ[q̈ⱼ] and τⱼ[q̈ᵢ] the one of lower level
is kept).  B comes from :mod:`robosym.closure`.  Finally Pᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σⱼ Cᵢⱼⱼq̇ⱼ² +
Σ_{j<k} 2Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ + Σₗ Bᵢₗσₗ is one variable over the element variables.

Graph hygiene: identical expressions are hash-consed into one variable; nothing identically
zero is stored; atoms are never materialised during formation; levels are set on creation;
variables that no element reaches are pruned and codes renumbered 1…N in creation order
(which is topological).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import poly as P
from .errors import InputError
from .graph import (
    COMPUTED,
    CONSTANT,
    COORDINATE,
    PARAMETER,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
)
from .mechanism import Body, Lin, Mechanism, snap_array

Poly = P.Poly
Vec3 = tuple[Poly, Poly, Poly]
Mat3 = tuple[Vec3, Vec3, Vec3]
Key = Hashable  # basis key: ("a", j) for q̈ⱼ, ("v", j, k) for q̇ⱼq̇ₖ (j <= k), "g"
BasisVec = dict[Key, Vec3]
GRAVITY: Key = "g"



def _key_name(key: Key) -> str:
    if key == GRAVITY:
        return "g"
    if isinstance(key, int):  # angular velocity coefficient of q̇ⱼ
        return f"q{key + 1}"
    if key[0] == "a":  # type: ignore[index]
        return f"dd{key[1] + 1}"  # type: ignore[index]
    return f"d{key[1] + 1}d{key[2] + 1}"  # type: ignore[index]


def _is_atom(p: Poly) -> bool:
    """A constant or k·x: usable as a factor without a variable of its own."""
    if len(p) > 1:
        return False
    for mono in p:
        return len(mono) <= 1
    return True  # zero


class GraphBuilder:
    """Accumulates graph variables with hash-consing; shared by formation and closure.B."""

    def __init__(self) -> None:
        self.variables: dict[int, Variable] = {}
        self.expr: dict[int, Poly] = {}
        self._cons: dict[tuple, int] = {}
        self._constants: dict[float, int] = {}
        self._params: dict[str, int] = {}
        self._names: set[str] = set()
        self._renamed: set[int] = set()
        self._refs: set[int] | None = None
        self._next = 1

    # -- leaves -------------------------------------------------------------------------
    def _new(self, name: str, type_: int, level: int, **kw: object) -> int:
        code = self._next
        self._next += 1
        if name in self._names:
            name = f"{name}_{code}"
        self._names.add(name)
        self.variables[code] = Variable(code, name, type_, level, **kw)  # type: ignore[arg-type]
        return code

    def input(self, kind: str, index: int, name: str) -> int:
        """A type-2 variable fed from the state."""
        return self._new(name, COORDINATE, 0, input_kind=kind, input_index=index)

    def parameter(self, name: str, value: float) -> int:
        """The type-1 variable of parameter ``name`` (created on first use)."""
        code = self._params.get(name)
        if code is None:
            code = self._new(name, PARAMETER, 0, value=float(value))
            self._params[name] = code
        elif self.variables[code].value != float(value):
            raise InputError(f"parameter name {name!r} is used for two different quantities")
        return code

    def constant(self, value: float) -> int:
        """A type-0 variable (only for elements that are constants)."""
        code = self._constants.get(value)
        if code is None:
            code = self._new(f"K{len(self._constants) + 1}", CONSTANT, 0, value=float(value))
            self._constants[value] = code
        return code

    # -- computed -----------------------------------------------------------------------
    def level_of(self, p: Poly) -> int:
        """Level a variable defined by p would get: 1 + highest factor level."""
        return 1 + max((self.variables[x].level for m in p for x in m), default=0)

    def _materialise(self, p: Poly, name: str) -> int:
        k = P.key(p)
        code = self._cons.get(k)
        if code is None:
            code = self._new(name, COMPUTED, self.level_of(p))
            self.expr[code] = dict(p)
            self._cons[k] = code
            if self._refs is not None:
                self._refs.update(x for m in p for x in m)
        return code

    def node(self, p: Poly, name: str) -> Poly:
        """p itself if it is an atom, else the (hash-consed) variable holding p, as 1·x."""
        if _is_atom(p):
            return p
        return {(self._materialise(p, name),): 1.0}

    def define(self, p: Poly, name: str) -> int:
        """A variable code whose value is p (p nonzero): x itself for p = 1·x, a type-0
        constant for a constant, else the hash-consed variable of p."""
        if len(p) == 1:
            (mono, k), = p.items()
            if not mono:
                return self.constant(k)
            if len(mono) == 1 and k == 1.0:
                return mono[0]
            x = mono[0]
            if len(mono) == 1 and x in self.expr and x not in self._referenced():
                # k·x with x used nowhere else: one variable k·expr(x) instead of an alias.
                return self._materialise(P.scale(self.expr[x], k), name)
        return self._materialise(p, name)

    def _referenced(self) -> set[int]:
        """Codes that occur as factors (computed once, when the elements are defined)."""
        if self._refs is None:
            self._refs = {x for e in self.expr.values() for m in e for x in m}
        return self._refs

    def lin(self, x: Lin, params: Mapping[str, float]) -> Poly:
        """A Lin value as a polynomial over parameter variables."""
        out = P.const(x.const)
        for name, k in x.terms:
            P.add_term_into(out, (self.parameter(name, params[name]),), k)
        return out

    # -- output -------------------------------------------------------------------------
    def graph(self, elements: list[Element]) -> CalculatingGraph:
        """The pruned, renumbered graph reaching ``elements`` (type-2 inputs are kept)."""
        keep = {c for c, v in self.variables.items() if v.type == COORDINATE}
        stack = [e.code for e in elements]
        while stack:
            c = stack.pop()
            if c in keep:
                continue
            keep.add(c)
            for mono in self.expr.get(c, ()):
                stack.extend(x for x in mono if x not in keep)
        order = sorted(keep)
        renum = {old: new for new, old in enumerate(order, start=1)}
        variables, addends = [], []
        for old in order:
            v = self.variables[old]
            variables.append(Variable(renum[old], v.name, v.type, v.level, v.value,
                                      v.input_kind, v.input_index))
            for mono, k in self.expr.get(old, {}).items():
                addends.append(Addend(renum[old], k, tuple(renum[x] for x in mono)))
        els = [Element(e.quantity, e.i, e.j, e.k, renum[e.code]) for e in elements]
        return CalculatingGraph(variables, addends, els)

    def rename(self, code: int, name: str) -> None:
        """Give a computed variable a readable element name (first element wins)."""
        v = self.variables[code]
        if v.type == COMPUTED and code not in self._renamed and name not in self._names:
            self._names.discard(v.name)
            v.name = name
            self._names.add(name)
            self._renamed.add(code)


# ---- vector helpers over atoms -----------------------------------------------------------
ZERO: Poly = {}


def _cvec(v: Sequence[float]) -> Vec3:
    return (P.const(v[0]), P.const(v[1]), P.const(v[2]))


def _nonzero(v: Sequence[Poly]) -> bool:
    return bool(v[0] or v[1] or v[2])


def _matvec_raw(M: Sequence[Sequence[Poly]], v: Sequence[Poly], transpose: bool) -> list[Poly]:
    out: list[Poly] = [{}, {}, {}]
    for r in range(3):
        acc = out[r]
        for k in range(3):
            m = M[k][r] if transpose else M[r][k]
            if m and v[k]:
                P.mul_into(acc, m, v[k])
    return out


def _cross_into(acc: Sequence[Poly], u: Sequence[Poly], v: Sequence[Poly], c: float = 1.0) -> None:
    for r, (a, b) in enumerate(((1, 2), (2, 0), (0, 1))):
        if u[a] and v[b]:
            P.mul_into(acc[r], u[a], v[b], c)
        if u[b] and v[a]:
            P.mul_into(acc[r], u[b], v[a], -c)


def _dot_raw(u: Sequence[Poly], v: Sequence[Poly]) -> Poly:
    acc: Poly = {}
    for k in range(3):
        if u[k] and v[k]:
            P.mul_into(acc, u[k], v[k])
    return acc


class _Acc:
    """Raw accumulation of a basis vector before its components become variables."""

    def __init__(self) -> None:
        self.d: dict[Key, list[Poly]] = {}

    def at(self, key: Key) -> list[Poly]:
        v = self.d.get(key)
        if v is None:
            v = self.d[key] = [{}, {}, {}]
        return v

    def add_vec(self, key: Key, v: Sequence[Poly], c: float = 1.0) -> None:
        acc = self.at(key)
        for r in range(3):
            if v[r]:
                P.add_into(acc[r], v[r], c)

    def add_scaled(self, key: Key, s: Poly, v: Sequence[Poly], c: float = 1.0) -> None:
        """acc[key] += c·s·v for a scalar atom s."""
        if not s:
            return
        acc = self.at(key)
        for r in range(3):
            if v[r]:
                P.mul_into(acc[r], s, v[r], c)

    def add_cross(self, key: Key, u: Sequence[Poly], v: Sequence[Poly], c: float = 1.0) -> None:
        _cross_into(self.at(key), u, v, c)

    def finish(self, b: GraphBuilder, name: str) -> BasisVec:
        out: BasisVec = {}
        for key, v in self.d.items():
            if _nonzero(v):
                kn = _key_name(key)
                out[key] = tuple(b.node(v[r], f"{name}_{kn}{'xyz'[r]}")  # type: ignore[assignment]
                                 for r in range(3))
        return out


def _rotate(b: GraphBuilder, Q: Mat3, X: BasisVec, transpose: bool, name: str) -> BasisVec:
    out: BasisVec = {}
    for key, v in X.items():
        raw = _matvec_raw(Q, v, transpose)
        if _nonzero(raw):
            kn = _key_name(key)
            out[key] = tuple(b.node(raw[r], f"{name}_{kn}{'xyz'[r]}")  # type: ignore[assignment]
                             for r in range(3))
    return out


def _pairs(w: BasisVec) -> list[tuple[int, int]]:
    js = sorted(w)  # type: ignore[type-var]
    return [(j, k) for a, j in enumerate(js) for k in js[a:]]


def _add_omega_omega_cross(b: GraphBuilder, acc: _Acc, w: BasisVec, r: Vec3, name: str) -> None:
    """acc += ω × (ω × r) over the q̇ⱼq̇ₖ basis, ω = Σⱼ wⱼ q̇ⱼ (w keyed by j)."""
    if not w or not _nonzero(r):
        return
    d = {j: b.node(_dot_raw(wj, r), f"{name}_dot{j + 1}") for j, wj in w.items()}
    for j, k in _pairs(w):
        e = b.node(_dot_raw(w[j], w[k]), f"{name}_ww{j + 1}_{k + 1}")
        key = ("v", j, k)
        if j == k:
            acc.add_scaled(key, d[j], w[j])
            acc.add_scaled(key, e, r, -1.0)
        else:
            acc.add_scaled(key, d[j], w[k])
            acc.add_scaled(key, d[k], w[j])
            acc.add_scaled(key, e, r, -2.0)


# ---- mechanism data as polynomials --------------------------------------------------------
@dataclass
class Kinematics:
    """Per body (0-based): Q = ᵖRᵢ (entries atoms), r = origin of i in p (atoms), axis, kind."""

    Q: list[Mat3]
    r: list[Vec3]
    axis: list[np.ndarray]
    kind: list[str]
    params: dict[str, float]


def _joint_kinematics(b: GraphBuilder, mech: Mechanism, sc: list[tuple[int, int] | int]
                      ) -> Kinematics:
    Qs: list[Mat3] = []
    rs: list[Vec3] = []
    params = mech.parameters
    for i, body in enumerate(mech.bodies):
        Ro = np.asarray(body.origin_rotation, dtype=float)
        a = np.asarray(body.axis, dtype=float)
        t = [b.lin(x, params) for x in body.origin_translation]
        if body.joint_kind == "revolute":
            S, C = sc[i]  # type: ignore[misc]
            K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            K2 = K @ K
            A0, AS, AC = (snap_array(Ro + Ro @ K2), snap_array(Ro @ K), snap_array(-(Ro @ K2)))
            rows = []
            for r in range(3):
                row = []
                for c in range(3):
                    e = P.const(A0[r, c])
                    P.add_term_into(e, (S,), float(AS[r, c]))
                    P.add_term_into(e, (C,), float(AC[r, c]))
                    row.append(b.node(e, f"R{i + 1}_{r + 1}{c + 1}"))
                rows.append(tuple(row))
            Qs.append(tuple(rows))  # type: ignore[arg-type]
            rs.append(tuple(b.node(t[r], f"r{i + 1}{'xyz'[r]}") for r in range(3)))  # type: ignore[arg-type]
        else:
            qv = sc[i]
            Ra = snap_array(Ro @ a)
            Qs.append(tuple(tuple(P.const(Ro[r, c]) for c in range(3)) for r in range(3)))  # type: ignore[arg-type]
            comps = []
            for r in range(3):
                e = dict(t[r])
                P.add_term_into(e, (qv,), float(Ra[r]))  # type: ignore[arg-type]
                comps.append(b.node(e, f"r{i + 1}{'xyz'[r]}"))
            rs.append(tuple(comps))  # type: ignore[arg-type]
    return Kinematics(Qs, rs, [np.asarray(x.axis, dtype=float) for x in mech.bodies],
                      [x.joint_kind for x in mech.bodies], dict(params))


def _inertial_polys(body: Body, lin: Callable[[Lin], Poly]
                    ) -> tuple[Poly, list[Poly], list[list[Poly]]]:
    """m, h = m·c and I_O = I_c + m(|c|²1 − c cᵀ) as polynomials (``lin`` maps a Lin)."""
    m = lin(body.mass)
    c = [lin(x) for x in body.com]
    h = [P.mul(m, ci) for ci in c]
    cc = P.total(P.mul(ci, ci) for ci in c)
    I: list[list[Poly]] = [[{} for _ in range(3)] for _ in range(3)]
    for a in range(3):
        for bb in range(a, 3):
            e = dict(lin(body.inertia[a][bb]))
            if a == bb:
                P.mul_into(e, m, cc)
            P.mul_into(e, h[a], c[bb], -1.0)
            I[a][bb] = I[bb][a] = e
    return m, h, I


_TENSOR_NAMES = {(0, 0): "XX", (0, 1): "XY", (0, 2): "XZ", (1, 1): "YY", (1, 2): "YZ", (2, 2): "ZZ"}


def _body_inertia(b: GraphBuilder, mech: Mechanism, i: int, symbolic: bool
                  ) -> tuple[Poly, Vec3, Mat3]:
    """(m, h, I_O) of body i as atoms.  Symbolic: the type-1 parameters m{i}, MX{i}…ZZ{i}
    with nominal values; those identically zero are dropped (they are zero atoms)."""
    body, params = mech.bodies[i], mech.parameters
    if symbolic:
        # Nominal values from a scratch code space (negative codes): the mechanism's own
        # inertial parameters must not become graph variables.
        scratch = {name: -(k + 1) for k, name in enumerate(sorted(params))}
        values = {code: params[name] for name, code in scratch.items()}

        def lin(x: Lin) -> Poly:
            out = P.const(x.const)
            for name, k in x.terms:
                P.add_term_into(out, (scratch[name],), k)
            return out

        def atom(p: Poly, name: str) -> Poly:
            return {} if not p else P.var(b.parameter(f"{name}{i + 1}", P.evaluate(p, values)))

        m, h, I = _inertial_polys(body, lin)
    else:
        m, h, I = _inertial_polys(body, lambda x: b.lin(x, params))

        def atom(p: Poly, name: str) -> Poly:
            return b.node(p, f"{name}{i + 1}")

    II: list[list[Poly]] = [[{} for _ in range(3)] for _ in range(3)]
    for (a, c), name in _TENSOR_NAMES.items():
        II[a][c] = II[c][a] = atom(I[a][c], name)
    hh = (atom(h[0], "MX"), atom(h[1], "MY"), atom(h[2], "MZ"))
    return atom(m, "m"), hh, (tuple(II[0]), tuple(II[1]), tuple(II[2]))  # type: ignore[return-value]



# ---- P by the recursive Newton–Euler algorithm (q̇, q̈ as variables) -----------------------
def _vnode(b: GraphBuilder, raw: Sequence[Poly], name: str) -> Vec3:
    """The components of a raw vector as atoms (variables where needed)."""
    return tuple(b.node(raw[c], f"{name}{'xyz'[c]}") if raw[c] else {}  # type: ignore[return-value]
                 for c in range(3))


def _vadd_into(acc: Sequence[Poly], v: Sequence[Poly], c: float = 1.0) -> None:
    for r in range(3):
        if v[r]:
            P.add_into(acc[r], v[r], c)


def _matvec_into(acc: Sequence[Poly], M: Sequence[Sequence[Poly]], v: Sequence[Poly],
                 transpose: bool) -> None:
    for r in range(3):
        for k in range(3):
            m = M[k][r] if transpose else M[r][k]
            if m and v[k]:
                P.mul_into(acc[r], m, v[k])


def _scaled(s: Poly, v: Sequence[float]) -> Vec3:
    """The atoms s·v for a variable atom s and a constant vector v."""
    return tuple(P.scale(s, float(v[c])) if v[c] != 0.0 else {}  # type: ignore[return-value]
                 for c in range(3))


def _recursive_tau(b: GraphBuilder, mech: Mechanism, kin: Kinematics, qd: list[int],
                   qdd: list[int], grav: np.ndarray, symbolic_inertia: bool) -> list[Poly]:
    """τᵢ of the plain recursive Newton–Euler algorithm in body frames, over q̇ᵢ, q̈ᵢ.

    Forward (body axes, v̇₀ = −gravity):
        ωᵢ = Qᵀωₚ [+ a q̇ᵢ],  ω̇ᵢ = Qᵀω̇ₚ [+ a q̈ᵢ + (Qᵀωₚ) × a q̇ᵢ],
        v̇ᵢ = Qᵀ(v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r)) [+ a q̈ᵢ + 2 ωᵢ × a q̇ᵢ  (prismatic)].
    Wrenches about the body origin: Fᵢ = m v̇ᵢ + ω̇ᵢ × h + ωᵢ × (ωᵢ × h),
    Nᵢ = I_O ω̇ᵢ + ωᵢ × (I_O ωᵢ) + h × v̇ᵢ; backward fᵢ = Fᵢ + Σ Q_c f_c,
    nᵢ = Nᵢ + Σ (Q_c n_c + r_c × Q_c f_c); τᵢ = a·nᵢ or a·fᵢ.  Exact zeros vanish (axis = z
    leaves one component), every sum of products of atoms becomes one variable, and the
    builder shares identical terms.
    """
    n = mech.n
    W: list[Vec3] = []
    WD: list[Vec3] = []
    VD: list[Vec3] = []
    Z: Vec3 = ({}, {}, {})
    for i, body in enumerate(mech.bodies):
        Q, r, ax = kin.Q[i], kin.r[i], kin.axis[i]
        p = body.parent
        nm = str(i + 1)
        if p < 0:
            w_p, wd_p, vd_p = Z, Z, _cvec(grav)
        else:
            w_p, wd_p, vd_p = W[p], WD[p], VD[p]
        # X = v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r) in the parent's axes.
        X: list[Poly] = [dict(vd_p[c]) for c in range(3)]
        if _nonzero(r):
            _cross_into(X, wd_p, r)
            if _nonzero(w_p):
                u: list[Poly] = [{}, {}, {}]
                _cross_into(u, w_p, r)
                _cross_into(X, w_p, _vnode(b, u, f"wr{nm}"))
        Xn = _vnode(b, X, f"X{nm}")
        wq: list[Poly] = [{}, {}, {}]
        _matvec_into(wq, Q, w_p, True)
        wd: list[Poly] = [{}, {}, {}]
        _matvec_into(wd, Q, wd_p, True)
        vd: list[Poly] = [{}, {}, {}]
        _matvec_into(vd, Q, Xn, True)
        aqd = _scaled(P.var(qd[i]), ax)
        aqdd = _scaled(P.var(qdd[i]), ax)
        if kin.kind[i] == "revolute":
            wqn = _vnode(b, wq, f"wq{nm}")
            _vadd_into(wd, aqdd)
            _cross_into(wd, wqn, aqd)
            w = [dict(wqn[c]) for c in range(3)]
            _vadd_into(w, aqd)
            w_i = _vnode(b, w, f"w{nm}")
        else:
            w_i = _vnode(b, wq, f"w{nm}")
            _vadd_into(vd, aqdd)
            _cross_into(vd, w_i, aqd, 2.0)
        W.append(w_i)
        WD.append(_vnode(b, wd, f"wd{nm}"))
        VD.append(_vnode(b, vd, f"vd{nm}"))

    children: list[list[int]] = [[] for _ in range(n)]
    for i, body in enumerate(mech.bodies):
        if body.parent >= 0:
            children[body.parent].append(i)
    f_tot: list[Vec3 | None] = [None] * n
    n_tot: list[Vec3 | None] = [None] * n
    tau: list[Poly] = [{} for _ in range(n)]
    for i in reversed(range(n)):
        nm = str(i + 1)
        m, h, I = _body_inertia(b, mech, i, symbolic_inertia)
        w_i, wd_i, vd_i = W[i], WD[i], VD[i]
        F: list[Poly] = [{}, {}, {}]
        N: list[Poly] = [{}, {}, {}]
        if m:
            for c in range(3):
                if vd_i[c]:
                    P.mul_into(F[c], m, vd_i[c])
        _cross_into(F, wd_i, h)
        if _nonzero(h) and _nonzero(w_i):
            u = [{}, {}, {}]
            _cross_into(u, w_i, h)
            _cross_into(F, w_i, _vnode(b, u, f"wh{nm}"))
        _cross_into(N, h, vd_i)
        _matvec_into(N, I, wd_i, False)
        if _nonzero(w_i):
            Iw: list[Poly] = [{}, {}, {}]
            _matvec_into(Iw, I, w_i, False)
            if _nonzero(Iw):
                _cross_into(N, w_i, _vnode(b, Iw, f"Iw{nm}"))
        for c in children[i]:
            fc = [{}, {}, {}]  # type: list[Poly]
            _matvec_into(fc, kin.Q[c], f_tot[c], False)  # type: ignore[arg-type]
            fcn = _vnode(b, fc, f"Qf{c + 1}")
            _vadd_into(F, fcn)
            _cross_into(N, kin.r[c], fcn)
            _matvec_into(N, kin.Q[c], n_tot[c], False)  # type: ignore[arg-type]
            f_tot[c] = n_tot[c] = None
        f_i = _vnode(b, F, f"f{nm}")
        n_i = _vnode(b, N, f"n{nm}")
        f_tot[i], n_tot[i] = f_i, n_i
        src = n_i if kin.kind[i] == "revolute" else f_i
        ax = kin.axis[i]
        t: Poly = {}
        for c in range(3):
            if ax[c] != 0.0 and src[c]:
                P.add_into(t, src[c], float(ax[c]))
        tau[i] = t
    return tau


# ---- the method ---------------------------------------------------------------------------
P_FORMS = ("recursive", "formula")


def form_graph(mech: Mechanism, *, symbolic_inertia: bool = False,
               p_form: str = "recursive") -> CalculatingGraph:
    """Form P = H q̈ + q̇ᵀC q̇ + hG + Bσ of ``mech`` into a calculating graph.

    Type-2 inputs: S{i}, C{i} (revolute) or q{i} (prismatic), qd{i}, qdd{i}, sigma{l}.
    Type-1: the mechanism's parameters (nominal values); with ``symbolic_inertia`` the
    inertial data of body i are the parameters m{i}, MX{i}..MZ{i} (m·c) and XX{i}..ZZ{i}
    (about the body origin), which makes the model linear in them.  Elements (0-based):
    H (i <= j), C (j <= k), G, B (n × n_constraints), P.

    ``p_form``: "recursive" (default) forms Pᵢ by the recursive Newton–Euler algorithm with
    q̇ᵢ, q̈ᵢ as variables, plus Σₗ Bᵢₗσₗ (far fewer operations); "formula" forms
    Pᵢ = Σⱼ Hᵢⱼq̈ⱼ + Σ Cᵢⱼₖq̇ⱼq̇ₖ + Gᵢ + Σₗ Bᵢₗσₗ over the element variables.
    H, C, G and B do not depend on it.
    """
    if p_form not in P_FORMS:
        raise InputError(f"p_form must be one of {P_FORMS}, not {p_form!r}")
    from .closure import form_closure_matrix  # closure imports this module's builder

    b = GraphBuilder()
    n = mech.n
    sc: list[tuple[int, int] | int] = []
    for i, body in enumerate(mech.bodies):
        if body.joint_kind == "revolute":
            sc.append((b.input("sin", i, f"S{i + 1}"), b.input("cos", i, f"C{i + 1}")))
        elif body.joint_kind == "prismatic":
            sc.append(b.input("q", i, f"q{i + 1}"))
        else:
            raise InputError(f"joint {body.joint_name!r}: unknown kind {body.joint_kind!r}")
        if body.parent >= i:
            raise InputError(f"body {body.name!r}: its parent must come before it")
    qd = [b.input("qd", i, f"qd{i + 1}") for i in range(n)]
    qdd = [b.input("qdd", i, f"qdd{i + 1}") for i in range(n)]
    sigma = [b.input("sigma", l, f"sigma{l + 1}") for l in range(mech.n_constraints)]

    kin = _joint_kinematics(b, mech, sc)
    grav = snap_array(-np.asarray(mech.gravity, dtype=float))

    W: list[BasisVec] = []   # ωᵢ keyed by joint j (coefficient of q̇ⱼ)
    WD: list[BasisVec] = []  # ω̇ᵢ over the basis
    VD: list[BasisVec] = []  # v̇ᵢ (body origin) over the basis
    for i, body in enumerate(mech.bodies):
        Q, r, a = kin.Q[i], kin.r[i], _cvec(kin.axis[i])
        p = body.parent
        if p < 0:
            w_p: BasisVec = {}
            wd_p: BasisVec = {}
            vd_p: BasisVec = {GRAVITY: _cvec(grav)} if np.any(grav) else {}
        else:
            w_p, wd_p, vd_p = W[p], WD[p], VD[p]
        nm = str(i + 1)
        # X = v̇ₚ + ω̇ₚ × r + ωₚ × (ωₚ × r), parent axes, then rotated into body axes.
        X = _Acc()
        for key, v in vd_p.items():
            X.add_vec(key, v)
        for key, v in wd_p.items():
            X.add_cross(key, v, r)
        _add_omega_omega_cross(b, X, w_p, r, f"X{nm}")
        vd_i = _rotate(b, Q, X.finish(b, f"X{nm}"), True, f"vd{nm}")
        w_i = _rotate(b, Q, w_p, True, f"w{nm}")
        wd_i = _rotate(b, Q, wd_p, True, f"wd{nm}")
        if body.joint_kind == "revolute":
            # ω̇ gains a q̈ᵢ + (Qᵀωₚ) × a q̇ᵢ; the keys are new (i is no ancestor of p).
            wd_i[("a", i)] = a
            for j, wj in w_i.items():
                acc: list[Poly] = [{}, {}, {}]
                _cross_into(acc, wj, a)
                if _nonzero(acc):
                    wd_i[("v", j, i)] = tuple(b.node(acc[c], f"wd{nm}_d{j + 1}d{i + 1}{'xyz'[c]}")  # type: ignore[assignment]
                                              for c in range(3))
            w_i[i] = a
        else:
            vd_i[("a", i)] = a
            for j, wj in w_i.items():
                acc = [{}, {}, {}]
                _cross_into(acc, wj, a, 2.0)
                if _nonzero(acc):
                    vd_i[("v", j, i)] = tuple(b.node(acc[c], f"vd{nm}_d{j + 1}d{i + 1}{'xyz'[c]}")  # type: ignore[assignment]
                                              for c in range(3))
        W.append(w_i)
        WD.append(wd_i)
        VD.append(vd_i)

    # Body wrenches and the backward recursion.
    f_tot: list[BasisVec | None] = [None] * n
    n_tot: list[BasisVec | None] = [None] * n
    children = [[] for _ in range(n)]  # type: list[list[int]]
    for i, body in enumerate(mech.bodies):
        if body.parent >= 0:
            children[body.parent].append(i)
    tau: list[dict[Key, Poly]] = [{} for _ in range(n)]
    for i in reversed(range(n)):
        nm = str(i + 1)
        m, h, I = _body_inertia(b, mech, i, symbolic_inertia)
        w_i, wd_i, vd_i = W[i], WD[i], VD[i]
        F, N = _Acc(), _Acc()
        for key, v in vd_i.items():
            F.add_scaled(key, m, v)
            N.add_cross(key, h, v)
        for key, v in wd_i.items():
            F.add_cross(key, v, h)
            acc = N.at(key)
            Iv = _matvec_raw(I, v, False)
            for c in range(3):
                P.add_into(acc[c], Iv[c])
        _add_omega_omega_cross(b, F, w_i, h, f"F{nm}")
        if w_i and any(any(row) for row in I):
            Iw = {j: tuple(b.node(x, f"Iw{nm}_{j + 1}{'xyz'[c]}")
                           for c, x in enumerate(_matvec_raw(I, wj, False)))
                  for j, wj in w_i.items()}
            for j, k in _pairs(w_i):
                N.add_cross(("v", j, k), w_i[j], Iw[k])
                if j != k:
                    N.add_cross(("v", j, k), w_i[k], Iw[j])
        for c in children[i]:
            fc = _rotate(b, kin.Q[c], f_tot[c], False, f"Qf{c + 1}")  # type: ignore[arg-type]
            for key, v in fc.items():
                F.add_vec(key, v)
                N.add_cross(key, kin.r[c], v)
            raw = {key: _matvec_raw(kin.Q[c], v, False) for key, v in n_tot[c].items()}  # type: ignore[union-attr]
            for key, v in raw.items():
                N.add_vec(key, v)
        f_i = F.finish(b, f"f{nm}")
        n_i = N.finish(b, f"n{nm}")
        f_tot[i], n_tot[i] = f_i, n_i
        src = n_i if kin.kind[i] == "revolute" else f_i
        ax = kin.axis[i]
        for key, v in src.items():
            t: Poly = {}
            for c in range(3):
                if ax[c] != 0.0 and v[c]:
                    P.add_into(t, v[c], float(ax[c]))
            if t:
                tau[i][key] = t
        # Children's wrenches are no longer needed once folded into the parent.
        for c in children[i]:
            f_tot[c] = n_tot[c] = None

    elements: list[Element] = []
    H_code: dict[tuple[int, int], int] = {}
    for i in range(n):
        for j in range(i, n):
            cands = [p for p in (tau[i].get(("a", j)), tau[j].get(("a", i))) if p]
            if not cands:
                continue
            best = min(cands, key=b.level_of)  # stable: τᵢ's on a tie
            code = b.define(best, f"H{i + 1}{j + 1}")
            b.rename(code, f"H{i + 1}_{j + 1}")
            H_code[(i, j)] = code
            elements.append(Element("H", i, j, 0, code))
    C_code: dict[tuple[int, int, int], int] = {}
    for i in range(n):
        for key, t in sorted((k, v) for k, v in tau[i].items() if k != GRAVITY and k[0] == "v"):  # type: ignore[index]
            _, j, k = key  # type: ignore[misc]
            if i == j == k:
                # C[i][i][i] = ½ ∂H_ii/∂q_i = 0 in any tree: H_ii is the composite inertia of
                # the subtree of i seen along its own axis, which q_i does not move.  The
                # recursion leaves S·C − C·S round-off here; the element is structurally zero.
                continue
            code = b.define(t if j == k else P.scale(t, 0.5), f"C{i + 1}_{j + 1}_{k + 1}")
            b.rename(code, f"C{i + 1}_{j + 1}_{k + 1}")
            C_code[(i, j, k)] = code
            elements.append(Element("C", i, j, k, code))
    G_code: dict[int, int] = {}
    for i in range(n):
        t = tau[i].get(GRAVITY)
        if t:
            code = b.define(t, f"G{i + 1}")
            b.rename(code, f"G{i + 1}")
            G_code[i] = code
            elements.append(Element("G", i, 0, 0, code))
    B_code: dict[tuple[int, int], int] = {}
    for i, l, t in form_closure_matrix(b, kin, mech):
        code = b.define(t, f"B{i + 1}_{l + 1}")
        b.rename(code, f"B{i + 1}_{l + 1}")
        B_code[(i, l)] = code
        elements.append(Element("B", i, l, 0, code))
    rtau = (_recursive_tau(b, mech, kin, qd, qdd, grav, symbolic_inertia)
             if p_form == "recursive" else None)
    for i in range(n):
        p: Poly = {}
        if rtau is not None:
            P.add_into(p, rtau[i])
        else:
            for j in range(n):
                c = H_code.get((min(i, j), max(i, j)))
                if c is not None:
                    P.add_term_into(p, tuple(sorted((c, qdd[j]))), 1.0)
            for (ii, j, k), c in C_code.items():
                if ii == i:
                    P.add_term_into(p, tuple(sorted((c, qd[j], qd[k]))), 1.0 if j == k else 2.0)
            if i in G_code:
                P.add_term_into(p, (G_code[i],), 1.0)
        for (ii, l), c in B_code.items():
            if ii == i:
                P.add_term_into(p, tuple(sorted((c, sigma[l]))), 1.0)
        if p:
            code = b.define(p, f"P{i + 1}")
            b.rename(code, f"P{i + 1}")
            elements.append(Element("P", i, 0, 0, code))
    return b.graph(elements)
