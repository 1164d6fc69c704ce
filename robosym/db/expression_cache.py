"""The analytic expressions a Model last wrote or read, kept in memory between its steps.

Each step of trig … extract reads the whole analytic expressions back (tens of thousands of
addend and factor rows on a 7-DOF arm) that the step before it has just written.  A
:class:`ExpressionCache` (one per :class:`robosym.app.model.Model`) keeps the last version in
memory with a *token* of the stored rows of that ``expressions_id``: the number of
addends, their largest id, the sums of their codes and coefficients, the number of factors
and of variables and the largest variable code (aggregates over indexes, milliseconds).  A
token that still matches means the rows are the ones the cached object was read from or
written as; anything else (another process, a rolled-back transaction) reads them again.
A value is remembered only after its transaction committed (:meth:`ExpressionCache.put`
after the ``with`` block).

The passes never modify the expressions they are given (they return new ones), so the
cached object can be handed to them as it is.
"""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from robosym.core.analytic import MAIN, AnalyticExpressions
from robosym.db import schema as t
from robosym.db import store

Token = tuple[int, int, int, int, float, int, int, int]


def token(session: Session, expressions_id: int) -> Token:
    """What identifies the stored rows of one set of analytic expressions (two indexed
    aggregate queries)."""
    ad, fa, av = t.AnalyticAddend, t.Factor, t.AnalyticVariable
    n_add, max_id, codes, values = session.execute(
        select(func.count(), func.max(ad.id), func.sum(ad.code), func.sum(ad.value))
        .where(ad.expressions_id == expressions_id)).one()
    n_fac = session.execute(select(func.count()).select_from(fa)
                            .where(fa.expressions_id == expressions_id)).scalar()
    n_var, max_code = session.execute(select(func.count(), func.max(av.code))
                                      .where(av.expressions_id == expressions_id)).one()
    return (expressions_id, int(n_add or 0), int(max_id or 0), int(codes or 0),
            float(values or 0.0), int(n_fac or 0), int(n_var or 0), int(max_code or 0))


def in_stored_order(a: AnalyticExpressions) -> AnalyticExpressions:
    """``a`` in the order :func:`robosym.db.store.load_expressions` reads it back (variables by
    code, expressions in the order of their rows, a main variable without addends last), so
    that a pass gets the same dictionaries whether they come from memory or from the rows.
    The expressions themselves are shared, not copied."""
    out = AnalyticExpressions(dict(sorted(a.variables.items())),
                              {c: e for c, e in a.expressions.items() if e})
    for v in out.variables.values():
        if v.kind == MAIN:
            out.expressions.setdefault(v.code, {})
    return out


class ExpressionCache:
    """The one set of expressions last read or written, with the token of its rows."""

    def __init__(self) -> None:
        self._token: Token | None = None
        self._value: AnalyticExpressions | None = None
        self.hits = 0

    def load(self, session: Session, expressions_id: int) -> AnalyticExpressions:
        """The stored expressions: the cached object if the rows are still its rows."""
        tok = token(session, expressions_id)
        if self._value is not None and tok == self._token:
            self.hits += 1
            return self._value
        a = store.load_expressions(session, expressions_id)
        self._token, self._value = tok, a
        return a

    def pending(self, session: Session, expressions_id: int, a: AnalyticExpressions
                ) -> tuple[Token, AnalyticExpressions]:
        """The token of ``a`` just written in the open transaction, for :meth:`put` once it
        has committed."""
        return token(session, expressions_id), in_stored_order(a)

    def put(self, entry: tuple[Token, AnalyticExpressions] | None) -> None:
        """Remember an entry of :meth:`pending` (None: forget what is cached)."""
        if entry is None:
            self._token, self._value = None, None
        else:
            self._token, self._value = entry


__all__ = ["ExpressionCache", "in_stored_order", "token"]
