"""The database half of each reduction step: load what the pass needs, call the pass's pure
core (one module per method of the paper in :mod:`robosym.passes`), write the result back in
bulk.  The runner (:func:`robosym.api.run_pass`) owns the transaction, the phase move and the
pass log.

Each function takes (session, model info, options) and returns a note for the pass log.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from typing import Any

from sqlalchemy import bindparam, delete, func, insert, select, text, update
from sqlalchemy.orm import Session

from robosym import phases as ph
from robosym import schema as t
from robosym import store
from robosym.analytic import MAIN, AnalyticExpressions, AnalyticVariable
from robosym.errors import InputError
from robosym.graph import (
    COMPUTED,
    Addend,
    CalculatingGraph,
    Variable,
    compute_levels,
    with_levels,
)
from robosym.opcount import OpCount, addend_cost, expression_cost, graph_cost
from robosym.store import ModelInfo


def model_cost(s: Session, info: ModelInfo) -> OpCount:
    """Operation count of the model as stored now.

    Without analytic expressions: the calculating graph reachable from the elements.  With
    them: every main expression's analytic count, plus the graph part the expressions do not
    cover (unmarked elements, opaque elementary variables), where a main variable's graph node
    counts as computed by its expression."""
    g = store.load_graph(s, info.graph_id)
    if info.expressions_id is None or info.expr_phase == ph.NO_EXPRESSIONS:
        return graph_cost(g)  # no expressions, or exp_form still writing its batches
    return model_cost_of(g, store.load_expressions(s, info.expressions_id))


def model_cost_of(g: CalculatingGraph, a: AnalyticExpressions | None) -> OpCount:
    """:func:`model_cost` of a graph and its expressions in memory (None: no expressions).
    The steps below return it for the state they leave, so the runner need not reload it."""
    if a is None:
        return graph_cost(g)
    covered = {v.graph_code for v in a.variables.values() if v.kind == MAIN and v.graph_code}
    cost = OpCount()
    for expr in a.expressions.values():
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


def redundant(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> PassOutcome:
    """redundant_operations: ×0, ×1, +0, constants, aliases, unneeded variables."""
    from robosym.passes.redundant_operations import reduce_graph

    g = store.load_graph(s, info.graph_id)
    new = reduce_graph(g)
    store.replace_graph(s, info.graph_id, new)
    return f"{len(g.variables)} -> {len(new.variables)} variables", graph_cost(new)


def choose(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> str:
    """graph_choice: mark the chosen elements and everything they depend on (recursive CTE)."""
    from robosym.passes.graph_choice import select_roots

    quantities = options.get("quantities") or None
    elements = options.get("elements") or None
    # Only the elements are needed here: the dependencies are marked by the CTE below.
    g = CalculatingGraph(elements=store.load_elements(s, info.graph_id))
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


# -- exp_form ... extraction_of_monomes ---------------------------------------------------
#
# While the analytic expressions exist, the marked top variables (roots) keep their recursive
# form in *shadow* variables: exp_form copies each root's addends to a new variable (named
# "<root>~recursive"), so reconnect_ident and connect_prod may rewrite the roots, and the
# cost gate of extraction_of_monomes can still compare both forms.  The shadows are dropped
# (unreachable) when the graph is reduced again.

SHADOW_KEY = "recursive_forms"


def _roots(s: Session, graph_id: int) -> set[int]:
    return set(s.execute(select(t.GraphVariable.code).where(
        t.GraphVariable.graph_id == graph_id, t.GraphVariable.marked == 2)).scalars())


def _save_state(s: Session, graph_id: int, key: str, state: Any) -> None:
    s.execute(delete(t.PassCheckpoint).where(t.PassCheckpoint.graph_id == graph_id,
                                             t.PassCheckpoint.pass_name == key))
    s.execute(insert(t.PassCheckpoint).values(graph_id=graph_id, pass_name=key,
                                              state=json.dumps(state)))


def _load_state(s: Session, graph_id: int, key: str) -> Any:
    raw = s.execute(select(t.PassCheckpoint.state).where(
        t.PassCheckpoint.graph_id == graph_id, t.PassCheckpoint.pass_name == key)).scalar()
    return json.loads(raw) if raw else None


def _rewrite_roots(s: Session, info: ModelInfo, g: CalculatingGraph,
                   new_addends: dict[int, list[Addend]], new_vars: list[Variable]) -> None:
    """Replace the addends of some variables and add new variables, then recompute every
    level (bulk: changed rows only)."""
    old_levels = {v.code: v.level for v in g.variables}
    g.variables.extend(new_vars)
    g.addends = [a for a in g.addends if a.code not in new_addends]
    for adds in new_addends.values():
        g.addends.extend(adds)
    levels = compute_levels(g)
    # New variables first (their factors exist already or are among them, any order works
    # for the FK because factors reference variables, not levels).
    store.bulk_insert(s, t.GraphVariable.__table__, [
        {"graph_id": info.graph_id, "code": v.code, "name": v.name, "type": v.type,
         "level": levels[v.code], "value": v.value, "input_kind": v.input_kind,
         "input_index": v.input_index, "marked": 1}
        for v in new_vars
    ])
    codes = list(new_addends)
    for i in range(0, len(codes), 500):
        chunk = codes[i:i + 500]
        ids = select(t.GraphAddend.id).where(t.GraphAddend.graph_id == info.graph_id,
                                             t.GraphAddend.code.in_(chunk))
        s.execute(delete(t.GraphFactor).where(t.GraphFactor.addend_id.in_(ids)))
        s.execute(delete(t.GraphAddend).where(t.GraphAddend.graph_id == info.graph_id,
                                              t.GraphAddend.code.in_(chunk)))
    store.insert_addends(s, info.graph_id, [a for adds in new_addends.values() for a in adds])
    changed = [{"g": info.graph_id, "c": c, "lv": lv} for c, lv in levels.items()
               if c in old_levels and old_levels[c] != lv]
    if changed:
        gv = t.GraphVariable.__table__
        s.execute(update(gv).where(gv.c.graph_id == bindparam("g"), gv.c.code == bindparam("c"))
                  .values(level=bindparam("lv")), changed)


class ExpandInBatches:
    """exp_form, written in checkpointed batches of top variables.

    Each batch of roots (in increasing code) is expanded and its expressions are written in
    their own committed transaction, together with the checkpoint (how many batches are
    done); the analytic expressions stay in phase 0 ("no expressions") until the last
    transaction, which adds the shadows, moves the phase and writes the pass log.  A run that
    is killed is resumed by running `robosym expand` (or `reduce`) again: finished batches
    are kept, and since batches are fixed by the roots alone, the result is the same as an
    uninterrupted run.  Elementary variables are shared between batches by graph code.
    """

    KEY = "exp_form"
    BATCH_ROOTS = 16

    def start(self, s: Session, info: ModelInfo, options: Mapping[str, Any],
              before: OpCount, rows_before: int) -> dict[str, Any]:
        from robosym.passes.exp_form import DEFAULT_BUDGET

        g = store.load_graph(s, info.graph_id)
        roots = _roots(s, info.graph_id)
        # P_i = Σ H_ij q̈_j + ... (or its recursive form) stays over the other top variables
        # rather than being expanded through them.
        p_codes = {e.code for e in g.elements if e.quantity == "P"}
        others = roots - p_codes
        expand_roots = sorted(others if others else roots)
        cp = _load_state(s, info.graph_id, self.KEY)
        if cp is None:
            eid = s.execute(insert(t.AnalyticExpressions).values(
                graph_id=info.graph_id, phase=ph.NO_EXPRESSIONS)).inserted_primary_key[0]
            cp = {"expressions_id": int(eid), "done": 0,
                  "budget": int(options.get("budget") or DEFAULT_BUDGET),
                  "before": before.as_dict(), "rows_before": rows_before}
            _save_state(s, info.graph_id, self.KEY, cp)
        batches = [expand_roots[i:i + self.BATCH_ROOTS]
                   for i in range(0, len(expand_roots), self.BATCH_ROOTS)]
        return {"g": g, "roots": expand_roots, "batches": batches, "cp": cp}

    def remaining(self, ctx: dict[str, Any]) -> range:
        return range(ctx["cp"]["done"], len(ctx["batches"]))

    def step(self, s: Session, info: ModelInfo, ctx: dict[str, Any], b: int) -> None:
        from robosym.passes.exp_form import expand as exp_form

        cp = ctx["cp"]
        eid = cp["expressions_id"]
        part = exp_form(ctx["g"], set(ctx["batches"][b]), cp["budget"])
        av = t.AnalyticVariable.__table__
        existing = {
            r.graph_code: r.code
            for r in s.execute(select(av.c.code, av.c.graph_code).where(
                av.c.expressions_id == eid, av.c.kind != MAIN))
        }
        top = s.execute(select(func.max(av.c.code)).where(av.c.expressions_id == eid)).scalar()
        top = int(top or 0)
        remap: dict[int, int] = {}
        fresh = AnalyticExpressions()
        for code in sorted(part.variables):
            v = part.variables[code]
            if v.kind != MAIN and v.graph_code in existing:
                remap[code] = existing[v.graph_code]
                continue
            top += 1
            remap[code] = top
            fresh.variables[top] = AnalyticVariable(top, v.kind, v.name, v.graph_code)
        for code, expr in part.expressions.items():
            fresh.expressions[remap[code]] = {
                tuple(sorted((remap[f], d) for f, d in mono)): k for mono, k in expr.items()
            }
        store.write_expressions(s, eid, fresh)
        cp["done"] = b + 1
        _save_state(s, info.graph_id, self.KEY, cp)

    def finish(self, s: Session, info: ModelInfo, ctx: dict[str, Any]) -> PassOutcome:
        g: CalculatingGraph = ctx["g"]
        cp = ctx["cp"]
        # Shadows: the recursive form of every root, for the cost gate of extraction.
        top = max(v.code for v in g.variables)
        shadows: dict[str, int] = {}
        new_vars, new_adds = [], {}
        names = {v.code: v.name for v in g.variables}
        by_lhs: dict[int, list[Addend]] = {}
        for ad in g.addends:
            by_lhs.setdefault(ad.code, []).append(ad)
        for r in ctx["roots"]:
            top += 1
            shadows[str(r)] = top
            new_vars.append(Variable(top, f"{names[r]}~recursive", COMPUTED))
            new_adds[top] = [Addend(top, ad.value, ad.factors) for ad in by_lhs.get(r, [])]
        _rewrite_roots(s, info, g, new_adds, new_vars)
        _save_state(s, info.graph_id, SHADOW_KEY, shadows)
        s.execute(delete(t.PassCheckpoint).where(t.PassCheckpoint.graph_id == info.graph_id,
                                                 t.PassCheckpoint.pass_name == self.KEY))
        a = store.load_expressions(s, cp["expressions_id"])
        by = g.by_code()
        opaque = sum(1 for v in a.variables.values()
                     if v.kind != MAIN and v.graph_code is not None
                     and by[v.graph_code].type == COMPUTED)
        terms = sum(len(e) for e in a.expressions.values())
        return (f"{len(a.expressions)} expressions, {terms} addends, {opaque} opaque elementary "
                f"variables (budget {cp['budget']}), {len(ctx['batches'])} batches",
                model_cost_of(g, a))


BATCHED: dict[str, Any] = {"expand": ExpandInBatches()}


def trig(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> PassOutcome:
    """trigonometric_ident: C² = 1 − S², sum angles as new graph variables."""
    from robosym.passes.trigonometric_ident import apply_trig

    assert info.expressions_id is not None
    g = store.load_graph(s, info.graph_id)
    a = store.load_expressions(s, info.expressions_id)
    before = sum(len(e) for e in a.expressions.values())
    a2, new_vars, new_adds = apply_trig(a, g)
    by: dict[int, list[Addend]] = {}
    for ad in new_adds:
        by.setdefault(ad.code, []).append(ad)
    _rewrite_roots(s, info, g, by, new_vars)
    store.replace_expressions(s, info.expressions_id, a2)
    after = sum(len(e) for e in a2.expressions.values())
    return (f"{before} -> {after} addends, {len(new_vars)} sum-angle variables",
            model_cost_of(g, a2))


def dedupe(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> PassOutcome:
    """neglect_ident + reconnect_ident: identical expressions kept once; the erased one's
    graph node is disconnected from its factors and connected to the kept one's node."""
    from robosym.passes.neglect_ident import find_identical

    assert info.expressions_id is not None
    g = store.load_graph(s, info.graph_id)
    a = store.load_expressions(s, info.expressions_id)
    a2, erased = find_identical(a)
    rewired: dict[int, list[Addend]] = {}
    for gone, (kept, factor) in erased.items():
        ge, gk = a.variables[gone].graph_code, a.variables[kept].graph_code
        if ge is None or gk is None:
            continue
        rewired[ge] = [Addend(ge, factor, (gk,))]
    _rewrite_roots(s, info, g, rewired, [])
    store.replace_expressions(s, info.expressions_id, a2)
    return f"{len(erased)} identical expressions reconnected", model_cost_of(g, a2)


def _graph_addends(a: AnalyticExpressions, code: int) -> list[Addend]:
    """An analytic expression written as graph addends (a degree e is e repeated factors)."""
    gc = {c: v.graph_code for c, v in a.variables.items()}
    lhs = gc[code]
    assert lhs is not None
    out = []
    for mono, coef in a.expressions[code].items():
        factors = tuple(f for var, d in mono for f in [gc[var]] * d)
        out.append(Addend(lhs, coef, factors))  # type: ignore[arg-type]
    return out or [Addend(lhs, 0.0, ())]


def divide(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> PassOutcome:
    """divide_prod + connect_prod: E = Σ A·B + R; every new product expression gets a graph
    node and the divided expressions are connected to them in the graph."""
    from robosym.passes.divide_prod import divide_products

    assert info.expressions_id is not None
    g = store.load_graph(s, info.graph_id)
    a = store.load_expressions(s, info.expressions_id)
    a2 = divide_products(a)
    top = max(v.code for v in g.variables)
    new_vars = []
    for c in sorted(a2.variables):
        v = a2.variables[c]
        if v.kind == MAIN and v.graph_code is None:
            top += 1
            v.graph_code = top
            new_vars.append(Variable(top, v.name, COMPUTED))
    g_types = {v.code: v.type for v in g.variables} | {v.code: COMPUTED for v in new_vars}
    rewritten = {a2.variables[c].graph_code: _graph_addends(a2, c) for c in a2.expressions
                 if g_types.get(a2.variables[c].graph_code) == COMPUTED}
    _rewrite_roots(s, info, g, rewritten, new_vars)  # type: ignore[arg-type]
    store.replace_expressions(s, info.expressions_id, a2)
    return f"{len(new_vars)} product expressions", model_cost_of(g, a2)


def extract(s: Session, info: ModelInfo, options: Mapping[str, Any]) -> PassOutcome:
    """extraction_of_monomes (new calculating graph, with levels), the cost gate per quantity,
    exp_destruct, and the clean-up of what no element needs any more."""
    from robosym.passes.cost_gate import gate
    from robosym.passes.extraction_of_monomes import extract_monomials
    from robosym.passes.redundant_operations import reduce_graph

    assert info.expressions_id is not None
    g = store.load_graph(s, info.graph_id)
    a = store.load_expressions(s, info.expressions_id)
    new_vars, new_adds, _ = extract_monomials(a, g)
    replaced = {ad.code for ad in new_adds}
    new = CalculatingGraph(
        [Variable(v.code, v.name, v.type, v.level, v.value, v.input_kind, v.input_index)
         for v in [*g.variables, *new_vars]],
        [ad for ad in g.addends if ad.code not in replaced] + list(new_adds),
        list(g.elements),
    )
    with_levels(new)
    shadows = {int(k): v for k, v in (_load_state(s, info.graph_id, SHADOW_KEY) or {}).items()}
    old = CalculatingGraph(list(g.variables), [
        ad for ad in g.addends if ad.code not in shadows
    ] + [Addend(r, ad.value, ad.factors) for r, sh in shadows.items()
         for ad in g.addends if ad.code == sh], list(g.elements))
    with_levels(old)
    quantities = sorted({e.quantity for e in g.elements})
    final, choice = gate(old, new, quantities)
    final = reduce_graph(final)
    with_levels(final)
    store.destroy_expressions(s, info.expressions_id)
    s.execute(delete(t.PassCheckpoint).where(t.PassCheckpoint.graph_id == info.graph_id))
    store.replace_graph(s, info.graph_id, final, forms=choice)
    return "kept " + ", ".join(f"{q}: {f}" for q, f in sorted(choice.items())), graph_cost(final)


# A step returns its pass-log note, or (note, the operation count of the state it leaves).
PassOutcome = str | tuple[str, OpCount]

# The database half of every step done in one transaction; exp_form is in BATCHED.
PASSES: dict[str, Callable[[Session, ModelInfo, Mapping[str, Any]], PassOutcome]] = {
    "redundant": redundant,
    "choose": choose,
    "trig": trig,
    "dedupe": dedupe,
    "divide": divide,
    "extract": extract,
}

__all__ = ["BATCHED", "PASSES", "model_cost", "model_cost_of"]
