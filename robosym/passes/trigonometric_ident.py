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
   (robosym.opcount), then fewer terms.  This is at least as fine as a choice per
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
"""

from __future__ import annotations

from dataclasses import dataclass

from robosym.analytic import ELEMENTARY, AnalyticExpressions, AnalyticVariable, Expression
from robosym.graph import COMPUTED, Addend, CalculatingGraph, Variable
from robosym.opcount import addend_cost, expression_cost
from robosym.passes.exp_form import CANCEL_TOLERANCE, Accumulator

Monomial = tuple[tuple[int, int], ...]
# A small polynomial in (S, C) of one group: {(sin degree, cos degree): coefficient}.
SCPoly = dict[tuple[int, int], float]

SUM_ANGLE_DEFINITION_COST = 3  # 2 multiplications + 1 addition
MAX_ROUNDS = 50


@dataclass
class Angle:
    """Joint set and the analytic and graph codes of its sine and cosine (None if absent)."""

    joints: frozenset[int]
    sin: int | None = None
    cos: int | None = None
    sin_graph: int | None = None
    cos_graph: int | None = None


def _angle_name(prefix: str, joints: frozenset[int]) -> str:
    nums = [str(j + 1) for j in sorted(joints)]
    sep = "" if all(len(s) == 1 for s in nums) else "_"
    return prefix + sep.join(nums)


def _cost(expr: Expression) -> int:
    return expression_cost(expr).total


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= CANCEL_TOLERANCE * max(abs(a), abs(b))


# --- step 1: Pythagoras -------------------------------------------------------------------


def _binomial_row(m: int) -> list[int]:
    row = [1]
    for i in range(m):
        row.append(row[-1] * (m - i) // (i + 1))
    return row


def _reduce_full(p: SCPoly, swap: bool) -> SCPoly:
    """Every C^(2m+e) → C^e (1 − S²)^m (swap: the same with S and C exchanged)."""
    acc = Accumulator()
    for (s, c), k in p.items():
        if swap:
            s, c = c, s
        m, e = divmod(c, 2)
        for t, b in enumerate(_binomial_row(m)):
            key = (s + 2 * t, e)
            if swap:
                key = (key[1], key[0])
            acc.add(key, k * b * (-1 if t % 2 else 1))
    return acc.result()


def _reduce_pairs(p: SCPoly) -> SCPoly:
    """Only k·C²·Y + k·S²·Y → k·Y (equal coefficients), repeated while it applies."""
    q = dict(p)
    changed = True
    while changed:
        changed = False
        for s, c in sorted(q):
            partner = (s + 2, c - 2)
            if c < 2 or (s, c) not in q or partner not in q or not _close(q[partner], q[(s, c)]):
                continue
            k = q.pop((s, c))
            del q[partner]
            target = (s, c - 2)
            old = q.get(target)
            if old is None:
                q[target] = k
            elif abs(old + k) <= CANCEL_TOLERANCE * max(abs(old), abs(k)):
                del q[target]
            else:
                q[target] = old + k
            changed = True
    return q


def _group_cost(p: SCPoly, rest_degree: int) -> tuple[int, int]:
    """(addend costs + one addition per term, number of terms) of r·p(S, C)."""
    cost = sum(addend_cost(k, rest_degree + s + c) for (s, c), k in p.items()) + len(p)
    return cost, len(p)


def _pythagoras(expr: Expression, angle: Angle) -> Expression | None:
    """``expr`` with the cheapest Pythagorean rewriting of each group, or None if unchanged."""
    sa, ca = angle.sin, angle.cos
    if not any(d >= 2 and c in (sa, ca) for mono in expr for c, d in mono):
        return None
    groups: dict[Monomial, SCPoly] = {}
    reducible: set[Monomial] = set()
    for mono, k in expr.items():
        s = c = 0
        rest: list[tuple[int, int]] = []
        for code, d in mono:
            if code == sa:
                s = d
            elif code == ca:
                c = d
            else:
                rest.append((code, d))
        r = tuple(rest)
        groups.setdefault(r, {})[(s, c)] = k
        if s >= 2 or c >= 2:
            reducible.add(r)
    if not reducible:
        return None
    changed = False
    out: Expression = {}
    for r, p in groups.items():
        best = p
        if r in reducible:
            rdeg = sum(d for _, d in r)
            best_key = _group_cost(p, rdeg)
            for q in (_reduce_full(p, False), _reduce_full(p, True), _reduce_pairs(p)):
                key = _group_cost(q, rdeg)
                if key < best_key:
                    best, best_key = q, key
            if best is not p:
                changed = True
        for (s, c), k in best.items():
            mono = list(r)
            if s:
                mono.append((sa, s))
            if c:
                mono.append((ca, c))
            out[tuple(sorted(mono))] = k
    return out if changed else None


# --- step 2: sum angles -------------------------------------------------------------------


def _divide(mono: Monomial, x: int, y: int) -> Monomial | None:
    """mono / (x·y), or None if x·y does not divide mono."""
    d = dict(mono)
    for v in (x, y):
        e = d.get(v, 0)
        if e < 1:
            return None
        if e == 1:
            del d[v]
        else:
            d[v] = e - 1
    return tuple(sorted(d.items()))


def _times(mono: Monomial, *codes: int) -> Monomial:
    d = dict(mono)
    for v in codes:
        d[v] = d.get(v, 0) + 1
    return tuple(sorted(d.items()))


def _substitute_sum(expr: Expression, a: Angle, b: Angle, kind: str, target: int
                    ) -> Expression | None:
    """``expr`` with the sum-angle pairs of (a, b, kind) replaced by ``target``, or None."""
    if kind == "sin":
        # k·r·S_A·C_B + k·r·C_A·S_B → k·r·S_AB
        first, second, sign = (a.sin, b.cos), (a.cos, b.sin), 1.0
    else:
        # k·r·C_A·C_B − k·r·S_A·S_B → k·r·C_AB
        first, second, sign = (a.cos, b.cos), (a.sin, b.sin), -1.0
    assert None not in first and None not in second
    used: set[Monomial] = set()
    acc = Accumulator()
    for mono in sorted(expr):
        if mono in used:
            continue
        r = _divide(mono, *first)  # type: ignore[arg-type]
        if r is None:
            continue
        partner = _times(r, *second)  # type: ignore[arg-type]
        if partner == mono or partner in used or partner not in expr:
            continue
        k = expr[mono]
        if not _close(expr[partner], sign * k):
            continue
        used.add(mono)
        used.add(partner)
        acc.add(_times(r, target), k)
    if not used:
        return None
    for mono, k in expr.items():
        if mono not in used:
            acc.add(mono, k)
    return acc.result()


def _codes(expr: Expression) -> set[int]:
    return {c for m in expr for c, _ in m}


def apply_trig(a: AnalyticExpressions, g: CalculatingGraph
               ) -> tuple[AnalyticExpressions, list[Variable], list[Addend]]:
    """Reduce every expression of ``a`` with the trigonometric identities.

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

    def pythagoras_all(dirty: set[int]) -> None:
        """Pythagoras over every angle until nothing changes; only the expressions changed
        since they were last reduced (``dirty``) can change."""
        for _ in range(MAX_ROUNDS):
            changed: set[int] = set()
            for ang in list(angles.values()):
                if ang.sin is None or ang.cos is None:
                    continue
                for code in dirty:
                    expr = out.expressions[code]
                    new = _pythagoras(expr, ang)
                    if new is not None and _cost(new) <= _cost(expr) and new != expr:
                        out.expressions[code] = new
                        changed.add(code)
            if not changed:
                break
            dirty = changed

    def sum_angles_once() -> bool:
        """Take the best sum-angle candidate if it saves operations; True if one was taken."""
        codes_of = {c: _codes(e) for c, e in out.expressions.items()}
        costs = {c: _cost(e) for c, e in out.expressions.items()}
        full = [x for x in angles.values() if x.sin is not None and x.cos is not None]
        full.sort(key=lambda x: sorted(x.joints))
        best: tuple[int, tuple] | None = None
        placeholder = -1  # analytic code of a not yet existing target
        for i, x in enumerate(full):
            for y in full[i + 1:]:
                if x.joints & y.joints:
                    continue
                union = x.joints | y.joints
                existing = angles.get(union)
                for kind in ("sin", "cos"):
                    target = None if existing is None else \
                        (existing.sin if kind == "sin" else existing.cos)
                    need = {x.sin, x.cos, y.sin, y.cos}
                    saving = 0
                    changes: dict[int, Expression] = {}
                    for c, e in out.expressions.items():
                        if not need <= codes_of[c]:
                            continue
                        new = _substitute_sum(e, x, y, kind,
                                              target if target is not None else placeholder)
                        if new is None:
                            continue
                        s = costs[c] - _cost(new)
                        if s > 0:
                            saving += s
                            changes[c] = new
                    net = saving - (0 if target is not None else SUM_ANGLE_DEFINITION_COST)
                    if changes and net > 0 and (best is None or net > best[0]):
                        best = (net, (x, y, kind, target, changes))
        if best is None:
            return False
        x, y, kind, target, changes = best[1]
        union = x.joints | y.joints
        if target is None:
            nonlocal next_graph
            gcode = next_graph
            next_graph += 1
            name = _angle_name("S" if kind == "sin" else "C", union)
            if kind == "sin":
                pairs = [(1.0, (x.sin_graph, y.cos_graph)), (1.0, (x.cos_graph, y.sin_graph))]
            else:
                pairs = [(1.0, (x.cos_graph, y.cos_graph)), (-1.0, (x.sin_graph, y.sin_graph))]
            lvl = 1 + max(level[f] for _, fs in pairs for f in fs)  # type: ignore[index]
            level[gcode] = lvl
            new_vars.append(Variable(gcode, name, COMPUTED, lvl))
            new_addends.extend(Addend(gcode, k, fs) for k, fs in pairs)  # type: ignore[arg-type]
            target = out.next_code()
            out.variables[target] = AnalyticVariable(target, ELEMENTARY, name, gcode)
            ang = angles.setdefault(union, Angle(union))
            if kind == "sin":
                ang.sin, ang.sin_graph = target, gcode
            else:
                ang.cos, ang.cos_graph = target, gcode
            # Redo the substitution with the real code (the placeholder stood for it).
            for c in changes:
                changes[c] = _substitute_sum(out.expressions[c], x, y, kind, target)  # type: ignore[assignment]
        out.expressions.update(changes)
        touched.update(changes)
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
