"""Forward dynamics q̈ = H⁻¹(τ − q̇ᵀCq̇ − hG): the right-hand side in the graph, the sparse
LTDL solve after it.

Pure module.  Three parts, one method:

* **Formation** (:func:`form_FD`, ``form_graph(forward_dynamics=True)``): the joint torques
  τᵢ become graph inputs (type 2, input kind ``"tau"``) and the elements ``FD`` (i, 0, λᵢ+1)
  hold the right-hand side

      bᵢ = τᵢ − biasᵢ,      bias = q̇ᵀCq̇ + hG = the recursive Newton–Euler torques at q̈ = 0

  (:func:`robosym.rnea_form.recursive_tau` with no q̈: O(n), not the n³ tensor C).  The
  bias is formed by one function, :func:`bias`, so that a further term (friction F) is one
  line there.  The element's ``k`` carries λᵢ + 1, the 1-based parent coordinate of joint i
  (0: the base), so the solve needs nothing but the elements.
* **The solve**: q̈ = H⁻¹b by Featherstone's LTDL factorization H = LᵀDL (RBDA §6.5),
  which exploits the branch-induced sparsity of H: Hᵢⱼ ≠ 0 only if j is an ancestor of i
  (or i of j), and the factorization's fill-in stays inside the parent chain λ.  In place,
  for k = n…1, for i on k's chain: a = Hₖᵢ/Hₖₖ; Hᵢⱼ −= a·Hₖⱼ for j on i's chain (i itself
  included); Hₖᵢ = a.  Then b is solved through Lᵀ, D and L walking the same chains.
  :func:`solve` does it in NumPy for evaluation; :func:`ltdl_program` unrolls it for the
  printers (structurally zero entries of H — absent elements — are skipped, so the printed
  program has only the operations the sparsity needs).
* The graph itself stays polynomial (docs/DESIGN.md §1): the division lives in the solve,
  after the graph, not in graph variables.  So every reduction pass treats ``FD`` as it
  treats P (a combination of graph variables, ``expand=False``).

Mechanisms with coupled mimic joints (H' = JᵀHJ loses the tree sparsity) are refused.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import poly as P
from .errors import InputError
from .graph import Element
from .graph_builder import GraphBuilder, Poly
from .kinematics import JointInputs, Kinematics
from .mechanism import Mechanism
from .opcount import OpCount
from .rnea_form import recursive_tau


# ---- formation ----------------------------------------------------------------------------
def bias(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
         grav: np.ndarray, symbolic_inertia: bool) -> list[Poly]:
    """q̇ᵀCq̇ + hG per joint: the recursive Newton–Euler torques with q̈ = 0 (the one place
    the forward dynamics' bias is formed)."""
    return recursive_tau(b, mech, kin, inputs.qd, None, grav, symbolic_inertia)


def form_FD(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
            grav: np.ndarray, symbolic_inertia: bool, elements: list[Element]) -> None:
    """Inputs tau{i} and the elements FD (i, 0, λᵢ + 1) = τᵢ − biasᵢ."""
    from .newton_euler import _element  # the one way an element is defined

    if mech.mimics:
        raise InputError("the forward dynamics is not formed for a mechanism with coupled "
                         "mimic joints yet; use --mimic independent")
    tau = [b.input("tau", i, f"tau{i + 1}") for i in range(mech.n)]
    rhs = bias(b, mech, kin, inputs, grav, symbolic_inertia)
    for i in range(mech.n):
        p = P.sub(P.var(tau[i]), rhs[i])
        name = f"FDb{i + 1}"
        _element(b, elements, "FD", (i, 0, mech.bodies[i].parent + 1), p, name, name)


# ---- the parent chains --------------------------------------------------------------------
def parents(elements: Sequence[Element], n: int) -> list[int]:
    """λ (0-based parents, −1 for the base) of the coordinates, read from the FD elements'
    ``k`` (λᵢ + 1).  InputError when the model has no forward dynamics."""
    lam: dict[int, int] = {e.i: e.k - 1 for e in elements if e.quantity == "FD"}
    if len(lam) != n:
        raise InputError("the model has no forward dynamics; form it with "
                         "--forward-dynamics")
    out = [lam[i] for i in range(n)]
    if any(not -1 <= p < i for i, p in enumerate(out)):
        raise InputError("the forward-dynamics elements name a parent after its child")
    return out


def chain(lam: Sequence[int], i: int) -> list[int]:
    """i's ancestors, nearest first (i itself not included)."""
    out = []
    j = lam[i]
    while j >= 0:
        out.append(j)
        j = lam[j]
    return out


# ---- numeric solve (evaluation) -----------------------------------------------------------
def solve(H: np.ndarray, b: np.ndarray, lam: Sequence[int]) -> np.ndarray:
    """x = H⁻¹b for every state by the sparse LTDL factorization (H: (N, n, n) symmetric,
    b: (N, n)); H and b are not changed."""
    H = np.array(H, dtype=float, copy=True)
    x = np.array(b, dtype=float, copy=True)
    n = H.shape[-1]
    for k in reversed(range(n)):
        for i in chain(lam, k):
            a = H[:, k, i] / H[:, k, k]
            for j in [i, *chain(lam, i)]:
                H[:, i, j] -= a * H[:, k, j]
            H[:, k, i] = a
    for i in reversed(range(n)):          # Lᵀ y = b
        for j in chain(lam, i):
            x[:, j] -= H[:, i, j] * x[:, i]
    for i in range(n):                    # D z = y
        x[:, i] /= H[:, i, i]
    for i in range(n):                    # L x = z
        for j in chain(lam, i):
            x[:, i] -= H[:, i, j] * x[:, j]
    return x


def forward_dynamics(arrays: Mapping[str, np.ndarray], elements: Sequence[Element], n: int
                     ) -> np.ndarray:
    """q̈ (N, n) from the evaluated H (N, n, n) and right-hand side ``arrays["FD"]``."""
    return solve(arrays["H"], arrays["FD"], parents(elements, n))


# ---- the unrolled solve (printing) --------------------------------------------------------
@dataclass(frozen=True)
class Op:
    """One line of the unrolled solve.  ``kind``: "ratio" (temp = x / y, or x = y with one
    operand), "update" (x = x − y·z), "fill" (x = −y·z: fill-in of an entry that was
    structurally zero), "scale" (x = x / y).  Operands: ("H", i, j) (i >= j: the lower triangle
    holds L after the factorization), ("FD", i, 0) or ("temp", k, i)."""

    kind: str
    target: tuple[str, int, int]
    args: tuple[tuple[str, int, int], ...]


def ltdl_program(n: int, lam: Sequence[int], nonzero: set[tuple[int, int]]) -> list[Op]:
    """The LTDL factorization and solve unrolled over the structurally nonzero entries
    ``nonzero`` of H (pairs (i, j), either order; the diagonal is taken as nonzero)."""
    nz = {(max(i, j), min(i, j)) for i, j in nonzero} | {(i, i) for i in range(n)}
    ops: list[Op] = []
    for k in reversed(range(n)):
        for i in chain(lam, k):
            if (k, i) not in nz:
                continue
            a = ("temp", k, i)
            ops.append(Op("ratio", a, (("H", k, i), ("H", k, k))))
            for j in [i, *chain(lam, i)]:
                if (k, j) in nz:
                    # fill-in inside the chain: an entry that was zero is set, not updated
                    ops.append(Op("update" if (i, j) in nz else "fill", ("H", i, j),
                                  (a, ("H", k, j))))
                    nz.add((i, j))
            ops.append(Op("ratio", ("H", k, i), (a,)))
    for i in reversed(range(n)):
        for j in chain(lam, i):
            if (i, j) in nz:
                ops.append(Op("update", ("FD", j, 0), (("H", i, j), ("FD", i, 0))))
    for i in range(n):
        ops.append(Op("scale", ("FD", i, 0), (("H", i, i),)))
    for i in range(n):
        for j in chain(lam, i):
            if (i, j) in nz:
                ops.append(Op("update", ("FD", i, 0), (("H", i, j), ("FD", j, 0))))
    return ops


def program_cost(ops: Sequence[Op]) -> OpCount:
    """Operations of the unrolled solve, in the count of docs/DESIGN.md §5: a division
    counts as one multiplication; x − y·z is one multiplication and one addition, −y·z
    one multiplication; the copy Hₖᵢ = a is free."""
    mul = add = 0
    for op in ops:
        if op.kind == "fill":
            mul += 1
        elif op.kind == "update":
            mul += 1
            add += 1
        elif op.kind == "scale" or len(op.args) == 2:
            mul += 1
    return OpCount(mul, add, 0)


def render(ops: Sequence[Op], ref: Callable[[tuple[str, int, int]], str]
           ) -> list[tuple[str, str, str]]:
    """(kind, target, expr) per op — kind "temp" for a new temporary, else "assign" —
    with the operands written by ``ref`` (the language's element and temporary names)."""
    out = []
    for op in ops:
        t = ref(op.target)
        a = [ref(x) for x in op.args]
        if op.kind == "update":
            out.append(("assign", t, f"{t} - {a[0]}*{a[1]}"))
        elif op.kind == "fill":
            out.append(("assign", t, f"-{a[0]}*{a[1]}"))
        elif op.kind == "scale":
            out.append(("assign", t, f"{t} / {a[0]}"))
        elif len(a) == 2:
            out.append(("temp", t, f"{a[0]} / {a[1]}"))
        else:
            out.append(("assign", t, a[0]))
    return out
