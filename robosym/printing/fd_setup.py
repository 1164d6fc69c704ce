"""The forward dynamics in a printed function: its arrays, its unrolled solves and the
header lines that describe them (for :class:`robosym.printing.base.Printer`).

Pure module.  FD's elements are its right-hand side; the function also computes H (an
internal array) and ends with the unrolled LTDL solve (a closed chain: the constrained
solve, σ an output, B and γ read).  The derivatives dFD_dq, dFD_dqd, dFD_dtau
(:mod:`robosym.formation.derivatives`) are right-hand sides too, solved column by column
after FD; dFD_dq's (and a closed chain's dFDgamma_dq) are computed in a second stage, after
the solve, with qdd := FD and σ := FDsigma.
"""

from __future__ import annotations

from collections.abc import Sequence

from robosym.core import quantities as qty
from robosym.core.graph import Element
from robosym.formation import fd_program as fdp
from robosym.formation import forward_dynamics as fdyn


def outputs_and_internals(quantities: Sequence[str], nc: int,
                          elements: Sequence[Element]) -> tuple[list[str], list[str]]:
    """(the printed quantities, the internal arrays) of an FD function for the chosen
    ``quantities`` of a model with ``nc`` closure constraints and these ``elements``."""
    if not nc:
        return list(quantities), ["H"] + ([] if "FD" in quantities else ["FD"])
    derivs = [q for q in quantities if q in qty.FD_DERIVATIVES]
    stored = {e.quantity for e in elements}
    return ["FD", "FDsigma", *derivs], ["H", "B", "gamma"] + [
        r for q, r in qty.CLOSURE_ROWS.items() if q in derivs and r in stored]


def solve_programs(n: int, nc: int, quantities: Sequence[str], elements: Sequence[Element],
                   printed: Sequence[Element], rows: bool = False
                   ) -> tuple[list[fdp.Op], list[fdp.Op]]:
    """The unrolled solves: (FD's and the derivative columns of the first stage, those
    after the second stage: dFD_dq's), over the ``printed`` elements (``elements``: all the
    graph's, for the parents); ``rows``: the derivatives' solves as row operations
    (fdp.row_solve, the printer writes loops)."""
    lam = fdyn.parents(elements, n)
    nz = {(e.i, e.j) for e in printed if e.quantity == "H"}
    B_nz = {(e.i, e.j) for e in printed if e.quantity == "B"}
    ops = fdp.ltdl_program(n, lam, nz) if not nc else fdp.constrained_program(
        n, lam, nz, B_nz, {e.i for e in printed if e.quantity == "gamma"})
    cols: dict[str, dict[int, set[int]]] = {q: {} for q in qty.FD_DERIVATIVES
                                            if q in quantities}
    for e in printed:
        if e.quantity in cols or e.quantity in qty.FD_CLOSURE_ROWS:
            cols.setdefault(e.quantity, {}).setdefault(e.j, set()).add(e.i)
    closure = fdp.ClosureColumns(
        B_nz, {q: (r, cols.pop(r, {})) for q, r in qty.CLOSURE_ROWS.items()}) if nc else None
    first = {q: c for q, c in cols.items() if q != "dFD_dq"}
    ops += fdp.derivative_program(n, lam, nz, first, closure, rows)
    second = fdp.derivative_program(n, lam, nz, {"dFD_dq": cols["dFD_dq"]}, closure, rows) \
        if "dFD_dq" in cols else []
    return ops, second


def header_lines(quantities: Sequence[str], nc: int, n_ops: int) -> list[str]:
    """What the FD function computes, for its header (``n_ops``: the solve's lines)."""
    lines = ["FD = qdd = H^-1 (tau - qd' C qd - G): the right-hand side from the graph, then "
             "the LTDL factorization H = L'DL (sparse, in place) and the solve: "
             f"{n_ops} lines"]
    derivs = [q for q in qty.FD_DERIVATIVES if q in quantities]
    if derivs:
        how = {"dFD_dq": "dFD_dq = -H^-1 dP/dq with qdd := FD (its right-hand side "
                         "computed after the solve)",
               "dFD_dqd": "dFD_dqd = -H^-1 dP/dqd", "dFD_dtau": "dFD_dtau = H^-1"}
        lines.append("derivatives, column by column over the same factorization: "
                     + "; ".join(how[q] for q in derivs))
    if nc:
        lines.append("closed chain: [H B; B' 0] [qdd; FDsigma] = [tau - qd' C qd - G; "
                     "-gamma] by the Schur complement S = B' H^-1 B (E_Y = H^-1 B, "
                     "E_S = S); FDsigma = 0 in the directions whose column of B is 0")
        if derivs:
            lines.append("closed chain derivatives: each column by the same constrained "
                         "solve, with d(B' qdd + gamma)/dq (qdd := FD), dgamma/dqd, 0 in the "
                         "place of gamma and sigma := FDsigma in dP/dq (E_R: its reactions)")
    return lines
