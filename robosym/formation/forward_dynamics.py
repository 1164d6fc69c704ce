"""Forward dynamics q̈ = H⁻¹(τ − q̇ᵀCq̇ − hG): the right-hand side in the graph, the sparse
LTDL solve after it.

Pure module.  Four parts, one method:

* **Formation** (:func:`form_FD`, ``form_graph(forward_dynamics=True)``): the joint torques
  τᵢ become graph inputs (type 2, input kind ``"tau"``) and the elements ``FD`` (i, 0, λᵢ+1)
  hold the right-hand side

      bᵢ = τᵢ − biasᵢ,      bias = q̇ᵀCq̇ + hG = the recursive Newton–Euler torques at q̈ = 0

  (:func:`robosym.formation.rnea_form.recursive_tau` with no q̈: O(n), not the n³ tensor C).  The
  bias is formed by one function, :func:`bias`, so that a further term (friction F) is one
  line there.  The element's ``k`` carries λᵢ + 1, the 1-based parent coordinate of joint i
  (0: the base), so the solve needs nothing but the elements.
* **The solve**: q̈ = H⁻¹b by Featherstone's LTDL factorization H = LᵀDL (RBDA §6.5),
  which exploits the branch-induced sparsity of H: Hᵢⱼ ≠ 0 only if j is an ancestor of i
  (or i of j), and the factorization's fill-in stays inside the parent chain λ.  In place,
  for k = n…1, for i on k's chain: a = Hₖᵢ/Hₖₖ; Hᵢⱼ −= a·Hₖⱼ for j on i's chain (i itself
  included); Hₖᵢ = a.  Then b is solved through Lᵀ, D and L walking the same chains.
  :func:`solve` does it in NumPy for evaluation;
  :func:`robosym.formation.fd_program.ltdl_program` unrolls it for the printers
  (structurally zero entries of H — absent elements — are skipped, so the printed program
  has only the operations the sparsity needs).
* **The derivatives' columns** (:mod:`robosym.formation.derivatives`): each column of
  dFD_dq, dFD_dqd, dFD_dtau is solved over the same factorization (:func:`forward_dynamics`;
  unrolled, :func:`robosym.formation.fd_program.derivative_program`); for a closed chain by
  the same constrained solve (:class:`Constrained`), with the closure rows in the place of γ.
* The graph itself stays polynomial (docs/DESIGN.md §1): the division lives in the solve,
  after the graph, not in graph variables.  So every reduction pass treats ``FD`` as it
  treats P (a combination of graph variables, ``expand=False``).

Coupled mimic joints: τ and the solve are in the independent coordinates; H' = JᵀHJ need not
keep the tree's sparsity, so its parent chains λ' are those of the elimination tree of H'
(:func:`robosym.formation.mimic.coupled_parents`).  Closed chains with them are refused
(:func:`check_forward_dynamics`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from robosym.core import poly as P
from robosym.core.graph import Element
from robosym.core.mechanism import Mechanism
from robosym.errors import InputError
from robosym.formation.graph_builder import GraphBuilder, Poly
from robosym.formation.kinematics import JointInputs, Kinematics
from robosym.formation.rnea_form import recursive_tau


# ---- formation ----------------------------------------------------------------------------
def bias(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
         grav: np.ndarray, symbolic_inertia: bool) -> list[Poly]:
    """q̇ᵀCq̇ + hG per joint: the recursive Newton–Euler torques with q̈ = 0 (the one place
    the forward dynamics' bias is formed)."""
    return recursive_tau(b, mech, kin, inputs.qd, None, grav, symbolic_inertia, inputs.root)


def time_derivative(b: GraphBuilder, inputs: JointInputs) -> Callable[[Poly], Poly]:
    """d/dt of polynomials of the builder along the motion: dSᵢ/dt = Cᵢq̇ᵢ, dCᵢ/dt = −Sᵢq̇ᵢ,
    dqᵢ/dt = q̇ᵢ (prismatic), parameters and constants 0; a computed variable's derivative
    is formed once (memoised) from its definition, so the result shares the graph."""
    rate: dict[int, Poly] = {}
    for i, sc in enumerate(inputs.sc):
        if isinstance(sc, tuple):
            S, C = sc
            rate[S] = {tuple(sorted((C, inputs.qd[i]))): 1.0}
            rate[C] = {tuple(sorted((S, inputs.qd[i]))): -1.0}
        else:
            rate[sc] = P.var(inputs.qd[i])
    memo: dict[int, Poly] = {}

    def of_code(x: int) -> Poly:
        if x in rate:
            return rate[x]
        if x not in b.expr:
            return {}  # a parameter or a constant
        if x not in memo:
            # children first (iteratively: the definitions are deep)
            stack = [x]
            while stack:
                c = stack[-1]
                todo = [f for m in b.expr[c] for f in m
                        if f in b.expr and f not in memo and f not in rate]
                if todo:
                    stack.extend(todo)
                    continue
                stack.pop()
                if c not in memo:
                    memo[c] = b.node(poly(b.expr[c]), f"d{b.variables[c].name}")
        return memo[x]

    def poly(p: Poly) -> Poly:
        out: Poly = {}
        for mono, k in p.items():
            for pos, f in enumerate(mono):
                d = of_code(f)
                if d:
                    P.mul_into(out, {mono[:pos] + mono[pos + 1:]: k}, d)
        return out

    return poly


def form_gamma(b: GraphBuilder, inputs: JointInputs, B_code: Mapping[tuple[int, int], int],
               elements: list[Element]) -> None:
    """γₗ = Σᵢ (dBᵢₗ/dt) q̇ᵢ, the elements gamma (l, 0, 0): with Bᵀq̇ = 0 along the motion,
    Bᵀq̈ = −γ (Bᵀq̇ is the relative velocity at the cut, so γ is its velocity-product
    acceleration)."""

    ddt = time_derivative(b, inputs)
    acc: dict[int, Poly] = {}
    for (i, l), code in sorted(B_code.items()):
        d = ddt(P.var(code))
        if d:
            P.mul_into(acc.setdefault(l, {}), d, P.var(inputs.qd[i]))
    for l, p in sorted(acc.items()):
        if p:
            b.element(elements, "gamma", (l, 0, 0), p, f"gamma{l + 1}", f"gamma{l + 1}")


def check_forward_dynamics(mech: Mechanism) -> str | None:
    """The one-line reason the forward dynamics is not formed for ``mech``, or None."""
    if mech.mimics and mech.closures:
        return ("the forward dynamics is not formed for a closed chain with coupled mimic "
                "joints yet; use --mimic independent")
    return None


def form_FD(b: GraphBuilder, mech: Mechanism, kin: Kinematics, inputs: JointInputs,
            grav: np.ndarray, symbolic_inertia: bool, elements: list[Element],
            B_code: Mapping[tuple[int, int], int] | None = None,
            F_code: Mapping[int, int] | None = None) -> None:
    """Inputs tau{i} and the elements FD (i, 0, λᵢ + 1) = τᵢ − biasᵢ − Fᵢ (``F_code``: the
    friction elements of :mod:`robosym.formation.friction`; the armature is in H already); for a
    closed chain (``B_code``: the B element codes) also gamma (:func:`form_gamma`)."""

    off = mech.v_offset  # a floating base: τ₀…τ₅ the base wrench, joint j at 6 + j
    # with coupled mimic joints τ is in the independent coordinates and the rows below in
    # the full ones, τₐ on the row of coordinate a's own joint (robosym.formation.mimic
    # couples them: FD'ₐ = τₐ − Σᵢ Jᵢₐ (biasᵢ + Fᵢ), and sets λ' of H' = JᵀHJ)
    tau = [b.input("tau", i, f"tau{i + 1}") for i in range(mech.n_coordinates)]
    tau_of = {i: i for i in range(off)} | {off + i: off + a
                                            for a, i in enumerate(mech.coordinates)}
    rhs = bias(b, mech, kin, inputs, grav, symbolic_inertia)
    for i in range(off + mech.n):
        p = P.sub(P.var(tau[tau_of[i]]), rhs[i]) if i in tau_of else P.scale(rhs[i], -1.0)
        if F_code and i in F_code:
            P.add_term_into(p, (F_code[i],), -1.0)
        name = f"FDb{i + 1}"
        b.element(elements, "FD", (i, 0, coordinate_parent(mech, i) + 1), p, name, name)
    if mech.n_constraints and B_code:
        form_gamma(b, inputs, B_code, elements)


def coordinate_parent(mech: Mechanism, i: int) -> int:
    """λᵢ, the 0-based parent coordinate of coordinate i (−1: none).  A floating base's six
    coordinates are a chain 0 → 1 → … → 5 (its 6 × 6 block of H is dense), and a joint on
    the base hangs from coordinate 5; joint j is coordinate 6 + j."""
    off = mech.v_offset
    if i < off:
        return i - 1
    p = mech.bodies[i - off].parent
    return off + p if p >= 0 else off - 1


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
def factor(H: np.ndarray, lam: Sequence[int]) -> np.ndarray:
    """H = LᵀDL in place of a copy, for every state (H: (N, n, n) symmetric): the lower
    triangle of the result holds L (unit diagonal implied), the diagonal D."""
    H = np.array(H, dtype=float, copy=True)
    n = H.shape[-1]
    for k in reversed(range(n)):
        for i in chain(lam, k):
            a = H[:, k, i] / H[:, k, k]
            for j in [i, *chain(lam, i)]:
                H[:, i, j] -= a * H[:, k, j]
            H[:, k, i] = a
    return H


def solve_factored(L: np.ndarray, b: np.ndarray, lam: Sequence[int]) -> np.ndarray:
    """x = H⁻¹b over the factorization of :func:`factor`; b: (N, n) or (N, n, m) (m
    right-hand sides at once)."""
    x = np.array(b, dtype=float, copy=True)
    n = L.shape[-1]
    Lx = L if x.ndim == 2 else L[..., None]
    for i in reversed(range(n)):          # Lᵀ y = b
        for j in chain(lam, i):
            x[:, j] -= Lx[:, i, j] * x[:, i]
    for i in range(n):                    # D z = y
        x[:, i] /= Lx[:, i, i]
    for i in range(n):                    # L x = z
        for j in chain(lam, i):
            x[:, i] -= Lx[:, i, j] * x[:, j]
    return x


def solve(H: np.ndarray, b: np.ndarray, lam: Sequence[int]) -> np.ndarray:
    """x = H⁻¹b for every state by the sparse LTDL factorization (H: (N, n, n) symmetric,
    b: (N, n) or (N, n, m)); H and b are not changed."""
    return solve_factored(factor(H, lam), b, lam)


@dataclass(frozen=True)
class Constrained:
    """The constrained solve's factors for every state (:func:`constrained_factor`): L of
    H = LᵀDL, B over the ``cols`` carrying a reaction, Y = H⁻¹B and S = BᵀY."""

    L: np.ndarray
    lam: Sequence[int]
    k: int
    cols: list[int]
    B: np.ndarray
    Y: np.ndarray
    S: np.ndarray

    def solve(self, b: np.ndarray, gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, s) of [H B; Bᵀ 0][x; s] = [b; −γ]: b (N, n) with γ (N, k), or m right-hand
        sides at once, b (N, n, m) with γ (N, k, m); s is 0 in the columns without a
        reaction.  x₀ = H⁻¹b, S s = Bᵀx₀ + γ, x = x₀ − Y s."""
        x0 = solve_factored(self.L, b, self.lam)
        sigma = np.zeros((b.shape[0], self.k, *b.shape[2:]))
        if not self.cols:
            return x0, sigma
        r = np.einsum("nic,ni...->nc...", self.B, x0) + gamma[:, self.cols]
        s = np.linalg.solve(self.S, r if r.ndim == 3 else r[..., None])
        s = s if r.ndim == 3 else s[..., 0]
        sigma[:, self.cols] = s
        return x0 - np.einsum("nic,nc...->ni...", self.Y, s), sigma


def constrained_factor(H: np.ndarray, B: np.ndarray, lam: Sequence[int],
                       columns: Sequence[int]) -> Constrained:
    """The factors of [H B; Bᵀ 0] through the Schur complement S = BᵀH⁻¹B over the
    ``columns`` of B that are not structurally zero (the others carry no reaction: σ = 0
    there, as Pinocchio's proximal solution gives)."""
    L = factor(H, lam)
    cols = list(columns)
    Bc = B[:, :, cols]
    Y = solve_factored(L, Bc, lam) if cols else Bc
    return Constrained(L, lam, B.shape[-1], cols, Bc, Y, np.einsum("nic,nid->ncd", Bc, Y))


def constrained(H: np.ndarray, b: np.ndarray, B: np.ndarray, gamma: np.ndarray,
                lam: Sequence[int], columns: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """(q̈, σ) of [H B; Bᵀ 0][q̈; σ] = [b; −γ] for every state (:class:`Constrained`)."""
    return constrained_factor(H, B, lam, columns).solve(b, gamma)


def forward_dynamics(arrays: Mapping[str, np.ndarray], elements: Sequence[Element], n: int,
                     second: Callable[[np.ndarray, np.ndarray | None],
                                      Mapping[str, np.ndarray]] | None = None
                     ) -> dict[str, np.ndarray]:
    """{"FD": q̈ (N, n)} from the evaluated H (N, n, n) and right-hand side ``arrays["FD"]``;
    for a closed chain (B in ``arrays``) the constrained solve, and "FDsigma" (N, k).
    The derivatives (:mod:`robosym.formation.derivatives`), when formed: "dFD_dqd",
    "dFD_dtau" = H⁻¹ (their right-hand sides), and "dFD_dq" = H⁻¹ (its right-hand side
    evaluated at q̈ = FD, σ = FDsigma: ``second(FD, FDsigma)`` gives {"dFD_dq": (N, n, n),
    and for a closed chain "dFDgamma_dq": (N, k, n)}); for a closed chain each column by
    the constrained solve, with the closure rows dFDgamma_dq, dFDgamma_dqd (0 for τ) in
    the place of γ."""
    lam = parents(elements, n)
    N = arrays["FD"].shape[0]
    closed = "B" in arrays and arrays["B"].shape[-1] > 0
    k = arrays["B"].shape[-1] if closed else 0
    if closed:
        cols = sorted({e.j for e in elements if e.quantity == "B"})
        fac = constrained_factor(arrays["H"], arrays["B"], lam, cols)
        qdd, sigma = fac.solve(arrays["FD"], arrays.get("gamma", np.zeros((N, k))))
        out = {"FD": qdd, "FDsigma": sigma}
    else:
        L = factor(arrays["H"], lam)
        out = {"FD": solve_factored(L, arrays["FD"], lam)}
    for q in ("dFD_dq", "dFD_dqd", "dFD_dtau"):
        if q not in arrays:
            continue
        rows = {"dFD_dq": "dFDgamma_dq", "dFD_dqd": "dFDgamma_dqd"}.get(q, "")
        if q == "dFD_dq":
            if second is None:
                raise RuntimeError("dFD_dq needs the graph evaluated at qdd = FD")
            got = second(out["FD"], out.get("FDsigma"))
            rhs, grows = got["dFD_dq"], got.get(rows)
        else:
            rhs, grows = arrays[q], arrays.get(rows)
        if closed:
            out[q] = fac.solve(rhs, np.zeros((N, k, n)) if grows is None else grows)[0]
        else:
            out[q] = solve_factored(L, rhs, lam)
    return out
