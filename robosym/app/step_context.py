"""What a reduction step gets and gives back (:class:`StepContext`, :class:`StepOutcome`), and
the checkpoint rows (table pass_checkpoint) a step keeps between its transactions: exp_form's
progress and the shadows of the recursive forms.  Used by :mod:`robosym.app.steps` (the registry
and the steps) and :mod:`robosym.app.expand_batches`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import delete, insert, select
from sqlalchemy.orm import Session

from robosym.core.analytic import AnalyticExpressions
from robosym.core.graph import CalculatingGraph
from robosym.core.model_info import ModelInfo
from robosym.core.opcount import OpCount, model_cost
from robosym.db import schema as t
from robosym.db.edits import GraphEdit, apply_edit
from robosym.db.expression_cache import ExpressionCache


@dataclass
class StepContext:
    """What a step's function gets: the open session (the runner owns the transaction), the
    stored model, the options the user gave and the operation count before the step."""

    session: Session
    info: ModelInfo
    options: Mapping[str, Any]
    before: OpCount
    cache: ExpressionCache = field(default_factory=ExpressionCache)


@dataclass
class StepOutcome:
    """What every step returns: the note for the pass log, the edit of the calculating graph
    / analytic expressions (None when the step wrote its rows itself) with ``graph``, the
    stored graph in memory the edit applies to, and the operation count of the state the
    step leaves (None: the runner counts the edited graph and expressions).  ``cannot_pay``:
    the quantities the step found a further round of reduction cannot pay for."""

    note: str
    after: OpCount | None = None
    edit: GraphEdit | None = None
    graph: CalculatingGraph | None = None
    stored: AnalyticExpressions | None = None  # the expressions as stored (for the cache)
    cannot_pay: tuple[str, ...] = ()
    # (quantity, what was skipped for it and why), for run's table
    skipped: tuple[tuple[str, str], ...] = ()

    def apply(self, s: Session, info: ModelInfo) -> OpCount:
        """Write the edit and return the operation count of the state it leaves."""
        if self.edit is not None:
            apply_edit(s, info, self.graph, self.edit)
        if self.after is not None:
            return self.after
        if self.graph is None:
            raise ValueError("a step that reports no count must hand over its graph")
        return model_cost(self.graph, None if self.edit is None else self.edit.expressions)


# While the analytic expressions exist, the marked top variables (roots) keep their recursive
# form in *shadow* variables: exp_form copies each root's addends to a new variable (named
# "<root>~recursive"), so reconnect_ident and connect_prod may rewrite the roots, and the
# cost gate of extraction_of_monomes can still compare both forms.  The shadows are dropped
# (unreachable) when the graph is reduced again.

SHADOW_KEY = "recursive_forms"
# trigonometric_ident's whole-round ratio (cost_gate.whole_ratio), read by extraction.
TRIG_RATIO_KEY = "trig_ratio"
# exp_form's budget before expansion: {quantity: [development count, recursive count, factor]}
# of the quantities it did not expand, read by trig (cost_gate.whole_ratio).
EXPAND_SKIP_KEY = "expand_skipped"


def marked_roots(s: Session, graph_id: int) -> set[int]:
    return set(s.execute(select(t.GraphVariable.code).where(
        t.GraphVariable.graph_id == graph_id, t.GraphVariable.marked == 2)).scalars())


def save_checkpoint(s: Session, graph_id: int, key: str, state: Any) -> None:
    s.execute(delete(t.PassCheckpoint).where(t.PassCheckpoint.graph_id == graph_id,
                                             t.PassCheckpoint.pass_name == key))
    s.execute(insert(t.PassCheckpoint).values(graph_id=graph_id, pass_name=key,
                                              state=json.dumps(state)))


def load_checkpoint(s: Session, graph_id: int, key: str) -> Any:
    raw = s.execute(select(t.PassCheckpoint.state).where(
        t.PassCheckpoint.graph_id == graph_id, t.PassCheckpoint.pass_name == key)).scalar()
    return json.loads(raw) if raw else None
