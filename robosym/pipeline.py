"""The database half of each reduction step: load what the pass needs, call the pass's pure
core (one module per method of the paper in :mod:`robosym.passes`), write the result back in
bulk.  The runner (:func:`robosym.api.run_pass`) owns the transaction, the phase move and the
pass log.

Each function takes (session, model info, options) and returns a note for the pass log.
"""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping

from sqlalchemy import text, update
from sqlalchemy.orm import Session

from robosym import schema as t
from robosym import store
from robosym.analytic import MAIN
from robosym.errors import InputError
from robosym.graph import COMPUTED, CalculatingGraph
from robosym.opcount import OpCount, addend_cost, expression_cost, graph_cost
from robosym.store import ModelInfo


def model_cost(s: Session, info: ModelInfo) -> OpCount:
    """Operation count of the model as stored now.

    Without analytic expressions: the calculating graph reachable from the elements.  With
    them: every main expression's analytic count, plus the graph part the expressions do not
    cover (unmarked elements, opaque elementary variables), where a main variable's graph node
    counts as computed by its expression."""
    g = store.load_graph(s, info.graph_id)
    if info.expressions_id is None:
        return graph_cost(g)
    a = store.load_expressions(s, info.expressions_id)
    covered = {v.graph_code for v in a.variables.values() if v.kind == MAIN and v.graph_code}
    cost = OpCount()
    for code, expr in a.expressions.items():
        cost = cost + expression_cost(expr)
    roots = {e.code for e in g.elements if e.code not in covered}
    roots |= {v.graph_code for v in a.variables.values()
              if v.kind != MAIN and v.graph_code is not None and v.graph_code not in covered}
    deps: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
    for ad in g.addends:
        deps.setdefault(ad.code, []).append((ad.value, ad.factors))
    seen: set[int] = set()
    stack = list(roots)
    mul = add = 0
    while stack:
        c = stack.pop()
        if c in seen or c in covered:
            continue
        seen.add(c)
        rows = deps.get(c, [])
        add += max(len(rows) - 1, 0)
        for value, factors in rows:
            mul += addend_cost(value, len(factors))
            stack.extend(factors)
    by = g.by_code()
    fn_codes = {c for c in seen if c in by and by[c].input_kind in ("sin", "cos")}
    fn_codes |= {v.graph_code for v in a.variables.values()
                 if v.graph_code in by and by[v.graph_code].input_kind in ("sin", "cos")}
    return cost + OpCount(mul, add, len(fn_codes))


def redundant(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> str:
    """redundant_operations: ×0, ×1, +0, constants, aliases, unneeded variables."""
    from robosym.passes.redundant_operations import reduce_graph

    g = store.load_graph(s, info.graph_id)
    new = reduce_graph(g)
    store.replace_graph(s, info.graph_id, new)
    return f"{len(g.variables)} -> {len(new.variables)} variables"


QUANTITY_LETTERS = ("H", "C", "G", "B", "P")


def choose(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> str:
    """graph_choice: mark the chosen elements and everything they depend on (recursive CTE)."""
    from robosym.passes.graph_choice import select_roots

    quantities = options.get("quantities") or None
    elements = options.get("elements") or None
    g = store.load_graph(s, info.graph_id)
    if quantities:
        bad = [q for q in quantities if q not in QUANTITY_LETTERS]
        if bad:
            raise InputError(f"unknown quantity {bad[0]}; choose among H, C, G, B, P")
    roots = select_roots(g, set(quantities) if quantities else None, elements, info.n)
    if not roots:
        raise InputError("the chosen quantities have no nonzero element to reduce")
    s.execute(update(t.GraphVariable).where(t.GraphVariable.graph_id == info.graph_id)
              .values(marked=0))
    s.execute(text("CREATE TEMP TABLE IF NOT EXISTS robosym_roots (code INTEGER PRIMARY KEY)"))
    s.execute(text("DELETE FROM robosym_roots"))
    s.execute(text("INSERT INTO robosym_roots (code) VALUES (:c)"), [{"c": c} for c in roots])
    s.execute(text(
        """
        WITH RECURSIVE dep(code) AS (
            SELECT code FROM robosym_roots
            UNION
            SELECT f.variable_code FROM dep
            JOIN graph_addend a ON a.graph_id = :g AND a.code = dep.code
            JOIN graph_factor f ON f.addend_id = a.id
        )
        UPDATE graph_variable SET marked = CASE WHEN code IN (SELECT code FROM robosym_roots)
                                                THEN 2 ELSE 1 END
        WHERE graph_id = :g AND code IN (SELECT code FROM dep)
        """
    ), {"g": info.graph_id})
    s.execute(text("DROP TABLE robosym_roots"))
    marked = s.execute(text("SELECT count(*) FROM graph_variable WHERE graph_id=:g AND marked>0"),
                       {"g": info.graph_id}).scalar()
    opts = dict(info.options)
    opts["chosen"] = {"quantities": quantities, "elements": elements}
    s.execute(update(t.Mechanism).where(t.Mechanism.id == info.mechanism_id)
              .values(options=json.dumps(opts)))
    return f"{len(roots)} top variables marked, {marked} variables in the subgraph"


PASSES: dict[str, Callable[[Session, ModelInfo, Mapping[str, Any]], str]] = {}


def _register() -> None:
    """Register the steps whose pure core exists; the others report 'not built yet'."""
    import importlib

    needs = {
        "redundant": ("robosym.passes.redundant_operations", "reduce_graph", redundant),
        "choose": ("robosym.passes.graph_choice", "select_roots", choose),
    }
    for command, (module, attr, fn) in needs.items():
        try:
            mod = importlib.import_module(module)
        except ImportError:
            continue
        if hasattr(mod, attr):
            PASSES[command] = fn


_register()

__all__ = ["COMPUTED", "CalculatingGraph", "PASSES", "model_cost"]
