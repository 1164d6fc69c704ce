"""The graph builder: hash-consed graph variables during formation, and 3-vectors over atoms.

Pure module.  :class:`GraphBuilder` accumulates the variables of a
:class:`~robosym.core.graph.CalculatingGraph` while :mod:`robosym.formation.newton_euler`,
:mod:`robosym.formation.rnea_form` and :mod:`robosym.formation.closure` form their expressions:

* identical expressions are hash-consed into one variable (:meth:`GraphBuilder.node`);
* an *atom* (a constant, or k·x of one variable) never gets a variable of its own;
* levels are set on creation: level(y) = 1 + the highest level of y's factors;
* :meth:`GraphBuilder.graph` prunes what the elements do not reach and renumbers the codes
  1…N in creation order (which is topological).

The vector helpers work on 3-vectors whose components are polynomials (usually atoms):
``matvec_into``/``matvec`` (M·v or Mᵀ·v), ``cross_into`` (acc += c·u × v), ``dot``,
``vadd_into`` (acc += c·v), ``vnode`` (components as atoms).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from robosym.core import poly as P
from robosym.core.graph import (
    COMPUTED,
    CONSTANT,
    COORDINATE,
    PARAMETER,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
    reachable,
)
from robosym.core.mechanism import Lin
from robosym.core.numeric import FloatVector
from robosym.errors import InputError

Poly = P.Poly
Vec3 = tuple[Poly, Poly, Poly]
Mat3 = tuple[Vec3, Vec3, Vec3]


def is_atom(p: Poly) -> bool:
    """A constant or k·x: usable as a factor without a variable of its own."""
    if len(p) > 1:
        return False
    for mono in p:
        return len(mono) <= 1
    return True  # zero


class GraphBuilder:
    """Accumulates graph variables with hash-consing; shared by formation, the recursive P
    (:mod:`robosym.formation.rnea_form`) and closure.B."""

    def __init__(self) -> None:
        self.variables: dict[int, Variable] = {}
        self.expr: dict[int, Poly] = {}
        self._cons: dict[tuple[object, ...], int] = {}
        self._constants: dict[float, int] = {}
        self._params: dict[str, int] = {}
        self._names: set[str] = set()
        self._renamed: set[int] = set()
        self._refs: set[int] | None = None
        self._kept: set[int] = set()  # parameters kept even when unreached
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

    def input(self, kind: str, index: int, name: str, value: float | None = None) -> int:
        """A type-2 variable fed from the state (``value``: the multiplier k of a mimic
        input, kinds msin/mcos = sin/cos(k·q[index]), see :mod:`robosym.formation.mimic`)."""
        return self._new(name, COORDINATE, 0, input_kind=kind, input_index=index, value=value)

    def parameter(self, name: str, value: float, *, keep: bool = False) -> int:
        """The type-1 variable of parameter ``name`` (created on first use).  ``keep``: it
        stays in the graph even when no element reaches it (the symbolic inertial
        parameters: all ten of every link are part of the model)."""
        code = self._params.get(name)
        if code is None:
            code = self._new(name, PARAMETER, 0, value=float(value))
            self._params[name] = code
        elif self.variables[code].value != float(value):
            raise InputError(f"parameter name {name!r} is used for two different quantities")
        if keep:
            self._kept.add(code)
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
        if is_atom(p):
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
        """The pruned, renumbered graph reaching ``elements`` (type-2 inputs and the
        parameters created with ``keep`` are kept)."""
        deps = {c: [x for mono in e for x in mono] for c, e in self.expr.items()}
        keep = reachable(deps, [e.code for e in elements])
        keep.update(c for c, v in self.variables.items() if v.type == COORDINATE)
        keep.update(self._kept)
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

    def element(self, elements: list[Element], quantity: str, ijk: tuple[int, int, int],
                p: Poly, name: str, label: str | None = None) -> int:
        """Define element ``quantity[ijk]`` = p: the variable ``name`` (hash-consed), renamed
        ``label`` (default ``name``), appended to ``elements``; returns its code."""
        code = self.define(p, name)
        self.rename(code, label or name)
        elements.append(Element(quantity, *ijk, code))
        return code


# ---- vector helpers over atoms -----------------------------------------------------------
def cvec(v: FloatVector) -> Vec3:
    """A constant 3-vector."""
    return (P.const(v[0]), P.const(v[1]), P.const(v[2]))


def nonzero(v: Sequence[Poly]) -> bool:
    return bool(v[0] or v[1] or v[2])


def matvec_into(acc: Sequence[Poly], M: Sequence[Sequence[Poly]], v: Sequence[Poly],
                transpose: bool) -> None:
    """acc += M·v (``transpose``: Mᵀ·v)."""
    for r in range(3):
        for k in range(3):
            m = M[k][r] if transpose else M[r][k]
            if m and v[k]:
                P.mul_into(acc[r], m, v[k])


def matvec(M: Sequence[Sequence[Poly]], v: Sequence[Poly], transpose: bool) -> list[Poly]:
    """M·v (``transpose``: Mᵀ·v) as raw polynomials."""
    out: list[Poly] = [{}, {}, {}]
    matvec_into(out, M, v, transpose)
    return out


def cross_into(acc: Sequence[Poly], u: Sequence[Poly], v: Sequence[Poly], c: float = 1.0) -> None:
    """acc += c·u × v."""
    for r, (a, b) in enumerate(((1, 2), (2, 0), (0, 1))):
        if u[a] and v[b]:
            P.mul_into(acc[r], u[a], v[b], c)
        if u[b] and v[a]:
            P.mul_into(acc[r], u[b], v[a], -c)


def dot(u: Sequence[Poly], v: Sequence[Poly]) -> Poly:
    """u·v as a raw polynomial."""
    acc: Poly = {}
    for k in range(3):
        if u[k] and v[k]:
            P.mul_into(acc, u[k], v[k])
    return acc


def vadd_into(acc: Sequence[Poly], v: Sequence[Poly], c: float = 1.0) -> None:
    """acc += c·v."""
    for r in range(3):
        if v[r]:
            P.add_into(acc[r], v[r], c)


def vnode(b: GraphBuilder, raw: Sequence[Poly], name: str) -> Vec3:
    """The components of a raw vector as atoms (variables where needed)."""
    return tuple(b.node(raw[c], f"{name}{'xyz'[c]}") if raw[c] else {}  # type: ignore[return-value]
                 for c in range(3))


def scaled(s: Poly, v: FloatVector) -> Vec3:
    """The atoms s·v for a variable atom s and a constant vector v."""
    return tuple(P.scale(s, float(v[c])) if v[c] != 0.0 else {}  # type: ignore[return-value]
                 for c in range(3))
