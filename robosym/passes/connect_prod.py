"""connect_prod: connect the products of divide_prod in the calculating graph.

Pure pass (no database).  divide_prod writes each expression as E = Σ A·B + R with new main
expressions A, B; every new main expression gets a graph node (a computed variable), and
every computed node whose expression changed is redefined by its expression written as graph
addends (an analytic factor of degree e becomes e repeated factor rows):

    node(E) := Σ_terms k · Π node(x)^e
"""

from __future__ import annotations

from robosym.core.analytic import MAIN, AnalyticExpressions
from robosym.core.graph import COMPUTED, Addend, CalculatingGraph, Variable


def graph_addends(a: AnalyticExpressions, code: int) -> list[Addend]:
    """The analytic expression ``code`` written as graph addends over graph codes."""
    lhs = a.variables[code].graph_code
    if lhs is None:
        raise ValueError(f"analytic variable {code} has no graph node")
    out = []
    for mono, coef in a.expressions[code].items():
        factors: list[int] = []
        for var, degree in mono:
            gcode = a.variables[var].graph_code
            if gcode is None:
                raise ValueError(f"analytic variable {var} has no graph node")
            factors.extend([gcode] * degree)
        out.append(Addend(lhs, coef, tuple(factors)))
    return out or [Addend(lhs, 0.0, ())]


def connect(g: CalculatingGraph,
            a: AnalyticExpressions) -> tuple[list[Variable], dict[int, list[Addend]]]:
    """Give every new main expression of ``a`` a graph node (codes above the graph's) and
    return (new variables, {graph code: new addends}) for every computed node.

    Sets ``graph_code`` on the new main variables of ``a`` in place."""
    top = max((v.code for v in g.variables), default=0)
    new_vars = []
    for c in sorted(a.variables):
        v = a.variables[c]
        if v.kind == MAIN and v.graph_code is None:
            top += 1
            v.graph_code = top
            new_vars.append(Variable(top, v.name, COMPUTED))
    types = {v.code: v.type for v in g.variables} | {v.code: COMPUTED for v in new_vars}
    rewritten: dict[int, list[Addend]] = {}
    for c in a.expressions:
        gcode = a.variables[c].graph_code
        if gcode is not None and types.get(gcode) == COMPUTED:
            rewritten[gcode] = graph_addends(a, c)
    return new_vars, rewritten
