"""exp_form's database half: the expansion written in checkpointed batches of top variables
(:class:`ExpandInBatches`), for the step registry (:data:`robosym.app.steps.STEPS`).  The pure
method is :mod:`robosym.passes.exp_form`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sqlalchemy import delete, func, insert, select
from sqlalchemy.orm import Session

from robosym.app.step_context import (
    EXPAND_SKIP_KEY,
    SHADOW_KEY,
    StepOutcome,
    load_checkpoint,
    marked_roots,
    save_checkpoint,
)
from robosym.core import phases as ph
from robosym.core import quantities as qty
from robosym.core.analytic import MAIN, AnalyticExpressions
from robosym.core.graph import COMPUTED, Addend, CalculatingGraph, Variable
from robosym.core.model_info import ModelInfo
from robosym.core.opcount import OpCount, model_cost
from robosym.db import schema as t
from robosym.db import store
from robosym.db.edits import GraphEdit, apply_edit
from robosym.db.expression_cache import in_stored_order
from robosym.passes.cost_gate import MAX_SHRINK, NOT_EXPANDED, budget_weight


class ExpandInBatches:
    """exp_form, written in checkpointed batches of top variables.

    Each batch of roots (in increasing code) is expanded and its expressions are written in
    their own committed transaction, together with the checkpoint (how many batches are
    done); the analytic expressions stay in phase 0 ("no expressions") until the last
    transaction, which adds the shadows, moves the phase and writes the pass log.  A run that
    is killed is resumed by running `robosym expand` (or `reduce`) again: finished batches
    are kept, and since batches are fixed by the roots alone, the result is the same as an
    uninterrupted run.  Elementary variables are shared between batches by graph code, and
    so are the developments (one :class:`~robosym.passes.exp_form.Expander` per run).
    """

    KEY = "exp_form"
    BATCH_ROOTS = 16

    def start(self, s: Session, info: ModelInfo, options: Mapping[str, Any],
              before: OpCount, rows_before: int) -> dict[str, Any]:
        from robosym.passes.exp_form import DEFAULT_BUDGET

        g = store.load_graph(s, info.graph_id)
        roots = marked_roots(s, info.graph_id)
        # P_i = Σ H_ij q̈_j + ... (or its recursive form) and Cm_ij = Σ_k C_ijk q̇_k stay over
        # the other top variables rather than being expanded through them.
        p_codes = {e.code for e in g.elements if not qty.spec(e.quantity).expand}
        others = roots - p_codes
        expand_roots = sorted(others if others else roots)
        cp = load_checkpoint(s, info.graph_id, self.KEY)
        expander = None
        if cp is None:
            eid = store.insert_id(s, insert(t.AnalyticExpressions).values(
                graph_id=info.graph_id, phase=ph.NO_EXPRESSIONS))
            cp = {"expressions_id": int(eid), "done": 0,
                  "budget": int(options.get("budget") or DEFAULT_BUDGET),
                  "before": before.as_dict(), "rows_before": rows_before}
            # The budget before expansion: the quantities that cannot pay are decided here,
            # in memory, before any row is written (kept in the checkpoint, so a resumed
            # run takes the same batches).
            from robosym.passes.exp_form import Expander

            expander = Expander(g, cp["budget"])
            cp["sum_angles"], pairs = _sum_angles(s, info)
            cp["skipped"] = over_expand_budget(g, expander, expand_roots, cp["sum_angles"],
                                               pairs)
            save_checkpoint(s, info.graph_id, self.KEY, cp)
        skipped = cp.get("skipped") or {}
        if skipped:
            keep = {e.code for e in g.elements if e.quantity not in skipped}
            expand_roots = [r for r in expand_roots if r in keep]
        batches = [expand_roots[i:i + self.BATCH_ROOTS]
                   for i in range(0, len(expand_roots), self.BATCH_ROOTS)]
        # Started from the first batch, the run holds every batch it writes in memory too
        # (``built``), so neither a batch nor finish has to read the earlier ones back.
        # ``top`` (the largest analytic code stored) and ``existing`` ({graph code: code} of
        # the stored elementary variables) are kept up to date by each batch; a resumed run
        # reads them once here.
        built = AnalyticExpressions() if cp["done"] == 0 else None
        top, existing = 0, {}
        if built is None:
            av = t.AnalyticVariable.__table__
            eid = cp["expressions_id"]
            existing = {
                r.graph_code: r.code
                for r in s.execute(select(av.c.code, av.c.graph_code).where(
                    av.c.expressions_id == eid, av.c.kind != MAIN))
                if r.graph_code is not None
            }
            top = int(s.execute(select(func.max(av.c.code)).where(
                av.c.expressions_id == eid)).scalar() or 0)
        ctx = {"g": g, "roots": expand_roots, "batches": batches, "cp": cp, "built": built,
               "top": top, "existing": existing}
        if expander is not None:
            ctx["expander"] = expander  # its memo holds what the budget developed
        return ctx

    def remaining(self, ctx: dict[str, Any]) -> range:
        return range(ctx["cp"]["done"], len(ctx["batches"]))

    def step(self, s: Session, info: ModelInfo, ctx: dict[str, Any], b: int) -> None:
        from robosym.passes.exp_form import Expander

        cp = ctx["cp"]
        eid = cp["expressions_id"]
        # One Expander for all the batches of this run: developments shared between batches
        # are computed once (the result is that of a fresh expansion of each batch).
        if "expander" not in ctx:
            ctx["expander"] = Expander(ctx["g"], cp["budget"])
        existing: dict[int, int] = ctx["existing"]
        # The batch's main variables take the codes after the stored ones; its elementary
        # variables stored by an earlier batch keep their codes (shared by graph code).
        fresh = ctx["expander"].expand(set(ctx["batches"][b]), first=ctx["top"] + 1,
                                       known=existing)
        store.write_expressions(s, eid, fresh)
        ctx["top"] = max(fresh.variables, default=ctx["top"])
        existing.update((v.graph_code, c) for c, v in fresh.variables.items()
                        if v.kind != MAIN and v.graph_code is not None)
        built: AnalyticExpressions | None = ctx["built"]
        if built is not None:
            built.variables.update(fresh.variables)
            built.expressions.update(fresh.expressions)
        cp["done"] = b + 1
        save_checkpoint(s, info.graph_id, self.KEY, cp)

    def finish(self, s: Session, info: ModelInfo, ctx: dict[str, Any]) -> StepOutcome:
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
        apply_edit(s, info, g, GraphEdit(new_variables=new_vars, rewritten=new_adds))
        save_checkpoint(s, info.graph_id, SHADOW_KEY, shadows)
        s.execute(delete(t.PassCheckpoint).where(t.PassCheckpoint.graph_id == info.graph_id,
                                                 t.PassCheckpoint.pass_name == self.KEY))
        built = ctx.get("built")
        stored = None if built is None else in_stored_order(built)
        a = stored if stored is not None else ctx["cache"].load(s, cp["expressions_id"])
        by = g.by_code()
        opaque = sum(1 for v in a.variables.values()
                     if v.kind != MAIN and v.graph_code is not None
                     and by[v.graph_code].type == COMPUTED)
        terms = sum(len(e) for e in a.expressions.values())
        skipped = cp.get("skipped") or {}
        save_checkpoint(s, info.graph_id, EXPAND_SKIP_KEY, skipped)
        note = (f"{len(a.expressions)} expressions, {terms} addends, {opaque} opaque elementary "
                f"variables (budget {cp['budget']}), {len(ctx['batches'])} batches")
        why = {q: skipped_reason(q, skip, cp.get("sum_angles", True))
               for q, skip in sorted(skipped.items())}
        if why:
            note += f"; {NOT_EXPANDED}: " + ", ".join(f"{q} ({w})" for q, w in why.items())
        return StepOutcome(note, model_cost(g, a), stored=a,
                           skipped=tuple((q, f"not expanded: {w}") for q, w in why.items()))


def skipped_reason(q: str, skip: list[float], sum_angles: bool) -> str:
    """Why quantity ``q`` was not expanded (``skip``: its entry of :func:`over_expand_budget`),
    for the pass log and run's table."""
    x, r, factor = skip[:3]
    weighted = (f" (its {int(skip[3])} of {int(skip[4])} entries where no sum angle can "
                f"form x {budget_weight(q, sum_angles):.2f})" if len(skip) > 3 and skip[3]
                else "")
    return (f"its development{weighted} reached {round(x)} > {factor:g} x {round(r)}, its "
            f"recursive form, before trig; " + ("a sum angle can form" if sum_angles else
                                                "no sum angle can form")
            + f", and trig has shrunk {q} at most {MAX_SHRINK[sum_angles][q]:g} x")


def over_expand_budget(g: CalculatingGraph, expander: Any, roots: list[int],
                       sum_angles: bool, pairs: list[list[int]] | None = None
                       ) -> dict[str, list[float]]:
    """{quantity: [its development's count (stopped past the limit), its recursive count,
    its factor, the entries weighted, its entries]} of the quantities among ``roots`` whose
    main expressions would cost more than :func:`robosym.passes.cost_gate.expand_factor`
    times their recursive form (developed in ``expander``'s memo, nothing written).

    ``pairs`` (:func:`robosym.passes.cost_gate.sum_angle_inputs`; None: not known): in a
    mechanism where a sum angle can form, an entry whose expression can meet none
    (:func:`robosym.passes.cost_gate.no_sum_angle_roots`) counts with
    :func:`robosym.passes.cost_gate.budget_weight` (trig shrinks it as in the class without
    a pair), and those entries are developed first, so the sum passes the limit soonest."""
    from robosym.core.opcount import CostIndex
    from robosym.passes.cost_gate import budget_weight, expand_factor, no_sum_angle_roots

    wanted = set(roots)
    by_q: dict[str, list[int]] = {}
    for e in g.elements:
        if e.code in wanted:
            by_q.setdefault(e.quantity, []).append(e.code)
    out: dict[str, list[float]] = {}
    index = CostIndex(g)
    for q in sorted(by_q, key=lambda q: len(by_q[q])):  # the small ones first
        factor = expand_factor(q, sum_angles)
        if factor is None:
            continue
        rs = sorted(set(by_q[q]))
        rec = index.cost(rs).total
        limit = factor * rec
        w = budget_weight(q, sum_angles)
        heavy = (no_sum_angle_roots(g, expander.deps, rs, pairs)
                 if pairs and w != 1.0 else set())
        # The decision does not depend on the order (every count is >= 0), the time does:
        # in decreasing code the sum passes the limit with fewer shared developments (r:12
        # 4.7 against 8.3 s, talos_reduced's C 3.2 against 5.5 s).
        order = ([r for r in reversed(rs) if r in heavy]
                 + [r for r in reversed(rs) if r not in heavy])
        x = expander.development_cost(order, limit, dict.fromkeys(heavy, w))
        if x > limit:
            out[q] = [x, rec, factor, len(heavy), len(rs)]
    return out


def _sum_angles(s: Session, info: ModelInfo) -> tuple[bool, list[list[int]] | None]:
    """Whether the model's mechanism has a pair of revolute joints where a sum angle can form
    (:func:`robosym.passes.cost_gate.sum_angle_pairs`, stored by Model.form, else of the
    stored document; True when it cannot be told), and those pairs as input indices
    (:func:`robosym.passes.cost_gate.sum_angle_inputs`; None when not known)."""
    from robosym.errors import RobosymError
    from robosym.loaders import load_mechanism_text
    from robosym.passes.cost_gate import sum_angle_inputs, sum_angle_pairs

    pairs = info.options.get("sum_angle_pairs")
    if pairs is not None:
        return bool(pairs), info.options.get("sum_angle_inputs")
    try:
        mech = load_mechanism_text(*store.stored_source(s, info))
    except RobosymError:
        return True, None
    inputs = sum_angle_inputs(mech)
    return bool(sum_angle_pairs(mech)), None if inputs is None else [list(p) for p in inputs]
