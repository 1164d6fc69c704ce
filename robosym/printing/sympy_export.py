"""The model as SymPy matrices (``Model.to_sympy``), built from an in-memory calculating graph
and a :class:`robosym.printing.PrintHeader`; no database.

The inputs are the real symbols ``q1..qn`` (a revolute joint's S_i/C_i are ``sympy.sin(q_i)``
/ ``sympy.cos(q_i)``, a prismatic joint's q_i is the symbol itself), ``qd1..qdn``,
``qdd1..qddn``, ``sigma1..sigmak`` and the parameters (type-1 graph variables, symbols named
as the variables; should a name be an input's, q1 say, or two clash, every parameter symbol
takes its printed identifier instead).  Each graph variable becomes one SymPy expression,
built once in level order from the expressions of its factors (Σ k·Π x, nothing expanded),
so shared subexpressions stay shared.  SymPy is optional and imported only here, lazily.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from robosym.core import quantities as qty
from robosym.core.graph import COMPUTED, CONSTANT, PARAMETER, CalculatingGraph
from robosym.errors import InputError
from robosym.printing import PrintHeader, SympyPrinter

MISSING = "sympy is not installed: pip install 'robosym[sympy]'"


def require_sympy() -> Any:
    """The sympy module, or InputError with the one-line install hint."""
    try:
        import sympy
    except ImportError:
        raise InputError(MISSING) from None
    return sympy


def symbol(name: str) -> Any:
    """The symbol robosym uses for input or parameter ``name`` (real)."""
    return require_sympy().Symbol(name, real=True)


def graph_to_sympy(graph: CalculatingGraph, header: PrintHeader,
                   quantities: Sequence[str] = ()) -> dict[str, Any]:
    """The chosen quantities (H, C, G, B, P or single elements such as ``H[1,2]``; empty: all
    the model has) as SymPy matrices: H n×n, C a list of n n×n matrices (C[i][j, k]), G and
    P n×1, B n×k.  Entries of a quantity chosen only by some elements are left 0."""
    sp = require_sympy()
    pr = SympyPrinter(graph, header, quantities)
    n, nc = pr.n, pr.nc
    names = pr.parameter_symbols()
    expr: dict[int, Any] = {}
    for c in pr.order:
        v = pr.by_code[c]
        if v.type == COMPUTED:
            terms = []
            for k, fs in pr.addends.get(c, ()):
                prod = sp.Mul(*[expr[f] for f in fs])
                if abs(k) == 1.0:
                    terms.append(prod if math.copysign(1.0, k) > 0 else -prod)
                else:
                    terms.append(sp.Float(k) * prod)
            expr[c] = sp.Add(*terms)
        elif v.type == PARAMETER:
            expr[c] = sp.Symbol(names[c], real=True)
        elif v.type == CONSTANT:
            expr[c] = sp.Float(v.value or 0.0)
        else:
            kind, i = v.input_kind, v.input_index
            if i is None:
                raise InputError(f"graph input {v.name!r} has no index; it cannot be exported")
            if kind in ("sin", "cos"):
                qi = sp.Symbol(f"q{i + 1}", real=True)
                expr[c] = sp.sin(qi) if kind == "sin" else sp.cos(qi)
            elif kind in ("msin", "mcos"):  # a mimic joint: sin/cos(k·q_source), k in value
                arg = sp.Float(v.value if v.value is not None else 1.0) * sp.Symbol(
                    f"q{i + 1}", real=True)
                expr[c] = sp.sin(arg) if kind == "msin" else sp.cos(arg)
            elif kind == "sgn":  # Coulomb friction's sign(qd_i), sign(0) = 0
                expr[c] = sp.sign(sp.Symbol(f"qd{i + 1}", real=True))
            elif kind in ("q", "qd", "qdd", "sigma"):
                expr[c] = sp.Symbol(f"{kind}{i + 1}", real=True)
            else:
                raise InputError(f"graph input of unknown kind {kind!r}; it cannot be exported")
    out: dict[str, Any] = {}
    for q in pr.quantities:
        if q == "C":
            out[q] = [sp.zeros(n, n) for _ in range(n)]
        else:
            shape = (*qty.shape(q, n, nc, pr.carried.get(q, 0)), 1)[:2]
            out[q] = sp.zeros(*shape)
    for e in pr.elements:
        for i, j, k in qty.mirrors(e.quantity, e.i, e.j, e.k):
            if e.quantity == "C":
                out["C"][i][j, k] = expr[e.code]
            elif qty.spec(e.quantity).ndim == 2:
                out[e.quantity][i, j] = expr[e.code]
            else:
                out[e.quantity][i, 0] = expr[e.code]
    return out


def parameter_values(graph: CalculatingGraph, header: PrintHeader) -> dict[Any, float | None]:
    """The parameter symbols the model reads with their nominal values (the header's, else
    the stored; None if neither), ready for ``.subs``."""
    sp = require_sympy()
    pr = SympyPrinter(graph, header, ())
    names = pr.parameter_symbols()
    return {sp.Symbol(names[v.code], real=True): pr.nominal(v) for v in pr.parameters}
