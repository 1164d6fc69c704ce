"""Independent evaluators and random inputs for the tests of the pure reduction passes.

``graph_values`` evaluates a CalculatingGraph bottom-up (its own topological walk, no use of
the stored levels); ``analytic_values`` evaluates AnalyticExpressions with the elementary
variables taken from graph values through their graph codes.  ``random_point`` draws
consistent inputs (S_i = sin q_i, C_i = cos q_i).  ``random_graph`` builds small graphs full
of the redundancies redundant_operations removes.
"""

from __future__ import annotations

import math
import random

from robosym.core.analytic import ELEMENTARY, AnalyticExpressions
from robosym.core.graph import (
    COMPUTED,
    CONSTANT,
    COORDINATE,
    PARAMETER,
    Addend,
    CalculatingGraph,
    Element,
    Variable,
)


def graph_values(g: CalculatingGraph, point: dict[int, float]) -> dict[int, float]:
    """Value of every variable: types 0-2 from ``point`` (type 0 falls back to its value)."""
    by_code = g.by_code()
    defs: dict[int, list[Addend]] = {}
    for a in g.addends:
        defs.setdefault(a.code, []).append(a)
    values: dict[int, float] = {}

    def inputs_of(code: int) -> list[int]:
        return [f for a in defs.get(code, []) for f in a.factors]

    for start in by_code:
        if start in values:
            continue
        stack = [start]
        while stack:
            c = stack[-1]
            if c in values:
                stack.pop()
                continue
            v = by_code[c]
            if v.type != COMPUTED:
                values[c] = point[c] if c in point else float(v.value or 0.0)
                stack.pop()
                continue
            missing = [f for f in inputs_of(c) if f not in values]
            if missing:
                stack.extend(missing)
                continue
            total = 0.0
            for a in defs.get(c, []):
                t = a.value
                for f in a.factors:
                    t *= values[f]
                total += t
            values[c] = total
            stack.pop()
    return values


def element_values(g: CalculatingGraph, point: dict[int, float]) -> dict[tuple, float]:
    """{(quantity, i, j, k): value} of every Element."""
    vals = graph_values(g, point)
    return {(e.quantity, e.i, e.j, e.k): vals[e.code] for e in g.elements}


def analytic_values(a: AnalyticExpressions, gvals: dict[int, float]) -> dict[int, float]:
    """Value of every main expression; elementary variables from graph values."""
    memo: dict[int, float] = {}

    def value(code: int) -> float:
        v = a.variables[code]
        if v.kind == ELEMENTARY:
            return gvals[v.graph_code]  # type: ignore[index]
        if code not in memo:
            memo[code] = sum(
                k * math.prod(value(x) ** d for x, d in mono)
                for mono, k in a.expressions[code].items()
            )
        return memo[code]

    return {c: value(c) for c in a.expressions}


def random_point(g: CalculatingGraph, rng: random.Random) -> dict[int, float]:
    """Random consistent inputs: one angle per joint index, sin/cos of it, others uniform."""
    angles: dict[int, float] = {}
    point: dict[int, float] = {}
    for v in g.variables:
        if v.type == PARAMETER:
            point[v.code] = rng.uniform(0.5, 2.0)
        elif v.type == COORDINATE:
            kind, i = v.input_kind, v.input_index if v.input_index is not None else 0
            if kind in ("sin", "cos", "q"):
                q = angles.setdefault(i, rng.uniform(-math.pi, math.pi))
                point[v.code] = math.sin(q) if kind == "sin" else (
                    math.cos(q) if kind == "cos" else q)
            else:
                point[v.code] = rng.uniform(-2.0, 2.0)
    return point


def close(x: float, y: float, scale: float, rel: float = 1e-9) -> bool:
    """|x − y| <= rel · max(1, |x|, |y|, scale): relative error with a floor for values that
    are sums of much larger terms."""
    return abs(x - y) <= rel * max(1.0, abs(x), abs(y), scale)


COEFFICIENTS = (0.0, 1.0, -1.0, 2.0, 0.5, -3.0, 1.25)


def random_graph(rng: random.Random, n_joints: int = 2, n_computed: int = 14,
                 n_params: int = 2) -> CalculatingGraph:
    """A small random graph with constants 0 and 1, aliases, zero coefficients, repeated
    factors, duplicate addends and definitions, sin/cos inputs and Elements on top."""
    g = CalculatingGraph()
    code = 0

    def new(name: str, type_: int, **kw: object) -> int:
        nonlocal code
        code += 1
        g.variables.append(Variable(code, name, type_, **kw))  # type: ignore[arg-type]
        return code

    inputs = [new("zero", CONSTANT, value=0.0), new("one", CONSTANT, value=1.0),
              new("k", CONSTANT, value=rng.choice([2.0, -0.5, 3.0]))]
    for p in range(n_params):
        inputs.append(new(f"p{p + 1}", PARAMETER, value=1.0))
    for j in range(n_joints):
        inputs.append(new(f"S{j + 1}", COORDINATE, input_kind="sin", input_index=j))
        inputs.append(new(f"C{j + 1}", COORDINATE, input_kind="cos", input_index=j))
        inputs.append(new(f"qd{j + 1}", COORDINATE, input_kind="qd", input_index=j))
    pool = list(inputs)
    computed: list[int] = []
    for v in range(n_computed):
        c = new(f"x{v + 1}", COMPUTED, level=0)
        r = rng.random()
        if r < 0.25 and pool:
            # an alias k·y (or y)
            g.addends.append(Addend(c, rng.choice((1.0, 1.0, -1.0, 2.0)), (rng.choice(pool),)))
        elif r < 0.3:
            g.addends.append(Addend(c, rng.choice(COEFFICIENTS), ()))  # a constant
        elif r < 0.35 and computed:
            # a copy of an earlier definition
            src = rng.choice(computed)
            g.addends.extend(Addend(c, a.value, a.factors) for a in list(g.addends)
                             if a.code == src)
        else:
            for _ in range(rng.randint(0, 4)):
                k = rng.choice(COEFFICIENTS) if rng.random() < 0.7 else rng.uniform(-2, 2)
                factors = tuple(rng.choice(pool) for _ in range(rng.randint(0, 3)))
                g.addends.append(Addend(c, k, factors))
                if rng.random() < 0.2:  # a duplicate addend, maybe cancelling
                    g.addends.append(Addend(c, rng.choice((k, -k)), factors[::-1]))
        pool.append(c)
        computed.append(c)
    tops = rng.sample(computed, k=min(len(computed), rng.randint(1, 5)))
    for i, c in enumerate(tops):
        g.elements.append(Element("G", i, 0, 0, c))
    if rng.random() < 0.3:
        g.elements.append(Element("P", 0, 0, 0, rng.choice(inputs[3:])))
    return g


def abs_graph(g: CalculatingGraph) -> CalculatingGraph:
    """The graph with every coefficient and constant replaced by its absolute value: evaluated
    at |point| it bounds the magnitude of the terms (the scale of round-off)."""
    return CalculatingGraph(
        [Variable(v.code, v.name, v.type, v.level,
                  abs(v.value) if v.value is not None else None, v.input_kind, v.input_index)
         for v in g.variables],
        [Addend(a.code, abs(a.value), a.factors) for a in g.addends],
        list(g.elements),
    )


def element_scales(g: CalculatingGraph, point: dict[int, float]) -> dict[tuple, float]:
    """{element key: Σ|terms|} (see abs_graph)."""
    return element_values(abs_graph(g), {c: abs(x) for c, x in point.items()})
