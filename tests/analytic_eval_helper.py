"""Small independent evaluators for the tests of the reduction passes.

Evaluates :class:`AnalyticExpressions` (main variables recursively, elementary variables
from a given point) and :class:`CalculatingGraph` (bottom-up by recursion) in floats, and
builds random polynomials for the property tests.
"""

from __future__ import annotations

import random

from robosym.core.analytic import (
    ELEMENTARY,
    MAIN,
    AnalyticExpressions,
    AnalyticVariable,
    Expression,
)
from robosym.core.graph import COMPUTED, CalculatingGraph


def eval_analytic(a: AnalyticExpressions, point: dict[int, float]) -> dict[int, float]:
    """Value of every main variable; ``point`` gives the elementary variables by code."""
    memo: dict[int, float] = {}

    def value(code: int) -> float:
        if code in point and code not in a.expressions:
            return point[code]
        if code in memo:
            return memo[code]
        total = 0.0
        for mono, k in a.expressions[code].items():
            term = k
            for v, d in mono:
                term *= value(v) ** d
            total += term
        memo[code] = total
        return total

    return {c: value(c) for c in a.expressions}


def eval_graph(g: CalculatingGraph, point: dict[int, float]) -> dict[int, float]:
    """Value of every graph variable; inputs (types 0-2) from ``point`` or their value."""
    by_code = g.by_code()
    addends: dict[int, list] = {}
    for ad in g.addends:
        addends.setdefault(ad.code, []).append(ad)
    memo: dict[int, float] = {}

    def value(code: int) -> float:
        if code in memo:
            return memo[code]
        var = by_code.get(code)
        if code in point and (var is None or var.type != COMPUTED):
            r = point[code]
        elif var is not None and var.type != COMPUTED:
            r = float(var.value or 0.0)
        else:
            r = 0.0
            for ad in addends.get(code, ()):
                term = ad.value
                for f in ad.factors:
                    term *= value(f)
                r += term
        memo[code] = r
        return r

    return {v.code: value(v.code) for v in g.variables}


def random_expressions(
    rng: random.Random, n_vars: int, n_main: int, n_terms: int, max_deg: int = 3
) -> AnalyticExpressions:
    """Random polynomials over elementary codes 1..n_vars (graph codes 101..), main variables
    n_vars+1.. (graph codes 1001..); coefficients from a small set so that factorizations and
    repeated terms occur."""
    a = AnalyticExpressions()
    for i in range(1, n_vars + 1):
        a.variables[i] = AnalyticVariable(i, ELEMENTARY, f"x{i}", 100 + i)
    coefs = [1.0, -1.0, 2.0, 0.5, 3.0, -2.5, 1.7]
    for j in range(n_main):
        code = n_vars + 1 + j
        a.variables[code] = AnalyticVariable(code, MAIN, f"Y{j}", 1001 + j)
        e: Expression = {}
        for _ in range(rng.randint(1, n_terms)):
            deg = rng.randint(0, max_deg)
            mono: dict[int, int] = {}
            for _ in range(deg):
                v = rng.randint(1, n_vars)
                mono[v] = mono.get(v, 0) + 1
            e[tuple(sorted(mono.items()))] = rng.choice(coefs)
        a.expressions[code] = e
    return a


def product_expressions(
    rng: random.Random, n_vars: int, n_main: int, n_factors: int = 3
) -> AnalyticExpressions:
    """Expanded products of random small sums (rich in rectangles), same codes as above."""
    a = AnalyticExpressions()
    for i in range(1, n_vars + 1):
        a.variables[i] = AnalyticVariable(i, ELEMENTARY, f"x{i}", 100 + i)
    coefs = [1.0, -1.0, 2.0, 0.5, 3.0]
    for j in range(n_main):
        code = n_vars + 1 + j
        a.variables[code] = AnalyticVariable(code, MAIN, f"Y{j}", 1001 + j)
        e: Expression = {(): 1.0}
        for _ in range(rng.randint(1, n_factors)):
            f: Expression = {}
            for _ in range(rng.randint(1, 3)):
                v = rng.randint(1, n_vars)
                f[((v, 1),)] = rng.choice(coefs)
            prod: Expression = {}
            for m1, k1 in e.items():
                for m2, k2 in f.items():
                    d = dict(m1)
                    for v, dd in m2:
                        d[v] = d.get(v, 0) + dd
                    m = tuple(sorted(d.items()))
                    prod[m] = prod.get(m, 0.0) + k1 * k2
            e = {m: k for m, k in prod.items() if k != 0.0}
        for _ in range(rng.randint(0, 2)):
            e[((rng.randint(1, n_vars), 1),)] = rng.choice(coefs)
        a.expressions[code] = e
    return a


def random_point(rng: random.Random, a: AnalyticExpressions) -> dict[int, float]:
    return {c: rng.uniform(0.5, 2.0) for c, v in a.variables.items() if v.kind == ELEMENTARY}


def model_from_names(names: str, exprs: dict[str, dict[tuple[str, ...], float]]) -> AnalyticExpressions:
    """Elementary variables named by the letters of ``names`` (codes 1..), main variables
    by the keys of ``exprs``; a monomial is a tuple of names (repeat for a power)."""
    a = AnalyticExpressions()
    code = {}
    for i, n in enumerate(names, start=1):
        a.variables[i] = AnalyticVariable(i, ELEMENTARY, n, 100 + i)
        code[n] = i
    for j, (name, e) in enumerate(exprs.items()):
        c = len(names) + 1 + j
        a.variables[c] = AnalyticVariable(c, MAIN, name, 1000 + j)
        expr = {}
        for mono, k in e.items():
            d: dict[int, int] = {}
            for n in mono:
                d[code[n]] = d.get(code[n], 0) + 1
            expr[tuple(sorted(d.items()))] = k
        a.expressions[c] = expr
    return a
