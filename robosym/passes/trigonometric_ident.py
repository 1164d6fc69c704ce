"""trigonometric_ident: reduce analytic expressions with the trigonometric identities.

Pure pass (no database):
``apply_trig(a, g) -> (a', new graph variables, new graph addends)``.

Angles.  An *angle* is a set of joints U with a sine S_U and a cosine C_U that are elementary
variables: S_i = sin qᵢ and C_i = cos qᵢ of the graph's type-2 variables (``input_kind``
'sin'/'cos', ``input_index`` i − 1), and the sum-angle variables this pass introduces.

1. Pythagoras, C_U² = 1 − S_U² or S_U² = 1 − C_U².  The terms of an expression are grouped
   by their cofactor r (the monomial without S_U and C_U), E = Σ_r r · p_r(S_U, C_U); the
   groups never share a monomial, so each is rewritten on its own into the cheapest of
   (a) p_r as it is, (b) every C_U^(2m+e) → C_U^e (1 − S_U²)^m, (c) the same with S and C
   swapped, (d) pairs k·C_U²·Y + k·S_U²·Y → k·Y only — cheapest by the operation count
   (robosym.core.opcount), then fewer terms.  This is at least as fine as a choice per
   expression and never raises the count.  Terms are re-collected with the cancellation
   rule against the largest contribution (|Σ| <= 1e-12·max|k|: a round-off residue never
   survives as a term).  Repeated over all angles until nothing changes.
2. Sum angles, for disjoint angles A and B:
       S_{A∪B} = S_A·C_B + C_A·S_B,      C_{A∪B} = C_A·C_B − S_A·S_B.
   In an expression the pairs k·r·S_A·C_B + k·r·C_A·S_B → k·r·S_{A∪B} and
   k·r·C_A·C_B − k·r·S_A·S_B → k·r·C_{A∪B} are substituted in every expression where that
   lowers its count; the candidate (A, B, sin|cos) with the largest saving over all
   expressions, less the new variable's own definition (2 mul + 1 add, paid once), is taken,
   as a new type-3 graph variable (codes from max graph code + 1, names "S23", "C234") and
   an elementary analytic variable pointing at it.  Repeated while a candidate saves;
   longer sums such as S234 = S23·C4 + C23·S4 come from later rounds.
3. Steps 1 and 2 alternate until neither changes anything (S23² + C23² = 1 is step 1 again).

Speed (the same choices as a full rescan, in the same order): every expression keeps its
count, its codes, its squared codes and (on demand) a MonoIndex: code -> monomials and a
linear 64-bit weight per monomial; the expressions that use a code are indexed.  A
candidate (A, B, kind) is evaluated only on the expressions with all of S_A, C_A, S_B,
C_B, only on their monomials with both factors of the first product whose partner the
weights do not rule out (absent, or another coefficient), and its saving is computed
without building the new expression; savings are cached per expression version, so a
round re-evaluates only the expressions the last step changed.  Pythagoras runs one
expression at a time, looks at an angle only where its sine or cosine is squared, and
remembers the rewriting of every group it has met in the run.

Stop (optional ``stop``): in every sum-angle round, once the candidates are evaluated, the
caller is shown each expression's operation count and the largest saving any one candidate
offers it; the expressions it names are left out from then on (not searched, not returned).
:mod:`robosym.passes.cost_gate` uses it to drop a quantity that cannot pay
(:class:`~robosym.passes.cost_gate.StallWatch`).
"""
from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from typing import cast

from robosym.core.analytic import (
    ELEMENTARY,
    AnalyticExpressions,
    AnalyticMonomial,
    AnalyticVariable,
    Expression,
)
from robosym.core.graph import COMPUTED, Addend, CalculatingGraph, Variable
from robosym.core.opcount import addend_cost
from robosym.passes.trig_identities import (
    MAX_ROUNDS,
    SUM_ANGLE_DEFINITION_COST,
    SUM_KINDS,
    Angle,
    GroupMemo,
    MonoIndex,
    SumKind,
    _angle_name,
    _index,
    _loose,
    _pythagoras,
    _substitute_sum,
    _sum_saving,
)

__all__ = ["Angle", "Stop", "apply_trig"]

# stop(costs, gains) -> codes to leave out: {main code: operation count} and {main code:
# the largest saving one sum-angle candidate offers it (absent: none saves)}.
Stop = Callable[[Mapping[int, int], Mapping[int, int]], Collection[int]]


class _Indexed:
    """The expressions of one run with what the searches need, kept up to date per change:
    the operation count, the codes (and the expressions that use each code), the codes of
    degree >= 2 and, built on demand, the
    :class:`~robosym.passes.trig_identities.MonoIndex` of an expression."""

    def __init__(self, expressions: dict[int, Expression]) -> None:
        self.expressions = expressions
        self.version: dict[int, int] = {}
        self.mul: dict[int, int] = {}
        self.cost: dict[int, int] = {}
        self.codes: dict[int, set[int]] = {}
        self.squared: dict[int, set[int]] = {}
        self.loose: dict[int, set[AnalyticMonomial]] = {}
        self.users: dict[int, set[int]] = {}
        self._index: dict[int, MonoIndex] = {}
        for c in sorted(expressions):
            self._update(c)

    def _update(self, c: int) -> None:
        e = self.expressions[c]
        self.version[c] = self.version.get(c, 0) + 1
        mul = 0
        codes: set[int] = set()
        squared: set[int] = set()
        loose: set[AnalyticMonomial] = set()
        for mono, k in e.items():
            n = 0
            for v, d in mono:
                n += d
                codes.add(v)
                if d >= 2:
                    squared.add(v)
            mul += addend_cost(k, n)
            if k != 1.0 and k != -1.0 and _loose(k):  # ±1 is never loose
                loose.add(mono)
        self.mul[c] = mul
        self.cost[c] = mul + max(len(e) - 1, 0)
        for v in self.codes.get(c, set()) - codes:
            self.users[v].discard(c)
        for v in codes:
            self.users.setdefault(v, set()).add(c)
        self.codes[c] = codes
        self.squared[c] = squared
        self.loose[c] = loose
        self._index.pop(c, None)

    def drop(self, c: int) -> None:
        """Leave expression ``c`` out of every search from now on."""
        for v in self.codes.pop(c, set()):
            self.users[v].discard(c)
        self.mul.pop(c, None)
        self.cost.pop(c, None)
        self.squared.pop(c, None)
        self.loose.pop(c, None)
        self._index.pop(c, None)
        del self.expressions[c]

    def set(self, c: int, e: Expression) -> None:
        self.expressions[c] = e
        self._update(c)

    def index(self, c: int) -> MonoIndex:
        idx = self._index.get(c)
        if idx is None:
            idx = self._index[c] = _index(self.expressions[c])
        return idx

    def with_all(self, codes: list[int]) -> list[int]:
        """The expressions that use every code of ``codes``, in increasing main code."""
        sets = [self.users.get(v, set()) for v in codes]
        sets.sort(key=len)
        common = set(sets[0])
        for s in sets[1:]:
            common &= s
            if not common:
                break
        return sorted(common)


def apply_trig(a: AnalyticExpressions, g: CalculatingGraph, stop: Stop | None = None
               ) -> tuple[AnalyticExpressions, list[Variable], list[Addend]]:
    """Reduce every expression of ``a`` with the trigonometric identities.

    ``stop``: see the module docstring; the expressions it names are absent from the
    result (their variables stay).

    Returns the new expressions (``a`` is not modified), the new type-3 graph variables of
    the sum angles and their addends (the caller inserts both into the graph; their codes
    start at max graph code + 1).  The value of every main variable is unchanged for
    consistent inputs (S_i = sin qᵢ, C_i = cos qᵢ) and its operation count never rises.
    """
    out = AnalyticExpressions(
        variables={c: AnalyticVariable(v.code, v.kind, v.name, v.graph_code)
                   for c, v in a.variables.items()},
        expressions={c: dict(e) for c, e in a.expressions.items()},
    )
    by_code = g.by_code()
    analytic_of: dict[int, int] = {
        v.graph_code: c for c, v in out.variables.items()
        if v.kind == ELEMENTARY and v.graph_code is not None
    }

    # Base angles: joints with both sin and cos in the graph.
    angles: dict[frozenset[int], Angle] = {}
    for v in g.variables:
        if v.input_kind in ("sin", "cos") and v.input_index is not None:
            ang = angles.setdefault(frozenset([v.input_index]), Angle(frozenset([v.input_index])))
            if v.input_kind == "sin":
                ang.sin_graph = v.code
            else:
                ang.cos_graph = v.code

    def analytic_code(graph_code: int) -> int:
        ac = analytic_of.get(graph_code)
        if ac is None:
            ac = out.next_code()
            gv = by_code[graph_code]
            out.variables[ac] = AnalyticVariable(ac, ELEMENTARY, gv.name, graph_code)
            analytic_of[graph_code] = ac
        return ac

    for ang in angles.values():
        if ang.sin_graph is not None and ang.cos_graph is not None:
            ang.sin = analytic_code(ang.sin_graph)
            ang.cos = analytic_code(ang.cos_graph)
    angles = {j: ang for j, ang in angles.items() if ang.sin is not None}

    new_vars: list[Variable] = []
    new_addends: list[Addend] = []
    next_graph = max((v.code for v in g.variables), default=0) + 1
    level: dict[int, int] = {v.code: v.level for v in g.variables}

    ix = _Indexed(out.expressions)

    memo: GroupMemo = {}  # the groups Pythagoras has rewritten (or kept) in this run

    def pythagoras_all(dirty: set[int]) -> None:
        """Pythagoras over every angle until nothing changes; only the expressions changed
        since they were last reduced (``dirty``) can change, and only an angle with a
        squared sine or cosine in the expression.

        An expression's rewriting depends on that expression alone, so the sweep of every
        angle over all the expressions, round after round for those the last round changed,
        is done one expression at a time: its rounds, its angles in the same order, the
        same results, and the index updated once per expression.  Which codes are squared
        is followed exactly: a rewriting by an angle changes the degrees of that angle's
        sine and cosine only (the cofactors stay), and says whether either is still
        squared; an angle with neither squared finds no group and is not looked at."""
        full = [ang for ang in angles.values() if ang.sin is not None and ang.cos is not None]
        for code in sorted(dirty):
            start = expr = out.expressions[code]
            sq = set(ix.squared[code])
            for _ in range(MAX_ROUNDS):
                changed = False
                for ang in full:
                    if ang.sin not in sq and ang.cos not in sq:
                        continue
                    new, squared = _pythagoras(expr, ang, memo)
                    if new is None or new == expr:
                        continue
                    expr, changed = new, True
                    if squared:
                        sq.add(cast(int, ang.sin))
                        sq.add(cast(int, ang.cos))
                    else:
                        sq.discard(cast(int, ang.sin))
                        sq.discard(cast(int, ang.cos))
                if not changed:
                    break
            if expr is not start:
                cost = ix.cost[code]
                ix.set(code, expr)
                if ix.cost[code] > cost:  # never: no group's rewriting costs more
                    ix.set(code, start)

    # Savings of the sum-angle substitutions per expression, valid while the expression's
    # version is unchanged: (code, A, B, kind, target) -> (version, saving or None).
    savings: dict[tuple[int, frozenset[int], frozenset[int], SumKind, int],
                  tuple[int, int | None]] = {}

    def saving_of(c: int, x: Angle, y: Angle, kind: SumKind, target: int) -> int | None:
        key = (c, x.joints, y.joints, kind, target)
        hit = savings.get(key)
        ver = ix.version[c]
        if hit is not None and hit[0] == ver:
            return hit[1]
        sv = _sum_saving(out.expressions[c], ix.index(c), ix.mul[c], x, y, kind, target,
                         ix.loose[c])
        savings[key] = (ver, sv)
        return sv

    def sum_angles_once() -> bool:
        """Take the best sum-angle candidate if it saves operations; True if one was taken.

        Candidates in the order (A, B by sorted joints, sin before cos); the first with the
        largest net saving wins.  Only the expressions with all four factors can change."""
        full = [x for x in angles.values() if x.sin is not None and x.cos is not None]
        full.sort(key=lambda x: sorted(x.joints))
        best: tuple[int, tuple[Angle, Angle, SumKind, int | None, list[int]]] | None = None
        placeholder = -1  # analytic code of a not yet existing target
        top: dict[int, int] = {}  # expression -> the largest saving one candidate offers
        for i, x in enumerate(full):
            for y in full[i + 1:]:
                if x.joints & y.joints:
                    continue
                union = x.joints | y.joints
                existing = angles.get(union)
                candidates = None
                for kind in SUM_KINDS:
                    target = None if existing is None else \
                        (existing.sin if kind == "sin" else existing.cos)
                    if candidates is None:
                        candidates = ix.with_all([*x.pair(), *y.pair()])
                        if not candidates:
                            break
                    t = target if target is not None else placeholder
                    saving = 0
                    changes: list[int] = []
                    for c in candidates:
                        sv = saving_of(c, x, y, kind, t)
                        if sv is not None and sv > 0:
                            saving += sv
                            changes.append(c)
                            if sv > top.get(c, 0):
                                top[c] = sv
                    net = saving - (0 if target is not None else SUM_ANGLE_DEFINITION_COST)
                    if changes and net > 0 and (best is None or net > best[0]):
                        best = (net, (x, y, kind, target, changes))
        if stop is not None:
            gone = [c for c in stop(ix.cost, top) if c in ix.cost]
            if gone:
                for c in gone:
                    ix.drop(c)
                    touched.discard(c)
                return True  # choose again among the expressions left
        if best is None:
            return False
        x, y, kind, target, codes = best[1]
        union = x.joints | y.joints
        if target is None:
            nonlocal next_graph
            gcode = next_graph
            next_graph += 1
            name = _angle_name("S" if kind == "sin" else "C", union)
            xs, xc = x.graph_pair()
            ys, yc = y.graph_pair()
            if kind == "sin":
                pairs = [(1.0, (xs, yc)), (1.0, (xc, ys))]
            else:
                pairs = [(1.0, (xc, yc)), (-1.0, (xs, ys))]
            lvl = 1 + max(level[f] for _, fs in pairs for f in fs)
            level[gcode] = lvl
            new_vars.append(Variable(gcode, name, COMPUTED, lvl))
            new_addends.extend(Addend(gcode, k, fs) for k, fs in pairs)
            target = out.next_code()
            out.variables[target] = AnalyticVariable(target, ELEMENTARY, name, gcode)
            ang = angles.setdefault(union, Angle(union))
            if kind == "sin":
                ang.sin, ang.sin_graph = target, gcode
            else:
                ang.cos, ang.cos_graph = target, gcode
        for c in codes:
            new = _substitute_sum(out.expressions[c], x, y, kind, target, ix.index(c))
            if new is None:
                raise RuntimeError(f"sum angle {sorted(union)} no longer applies to expression {c}")
            ix.set(c, new)
        touched.update(codes)
        return True

    touched: set[int] = set(out.expressions)  # expressions Pythagoras has to look at
    for _ in range(MAX_ROUNDS):
        pythagoras_all(touched)
        touched = set()
        while sum_angles_once():
            pass
        if not touched:
            break  # Pythagoras has just run to its fixed point
    return out, new_vars, new_addends
