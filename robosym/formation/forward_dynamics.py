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
  :func:`solve` does it in NumPy for evaluation; :func:`ltdl_program` unrolls it for the
  printers (structurally zero entries of H — absent elements — are skipped, so the printed
  program has only the operations the sparsity needs).
* **The derivatives' columns** (:mod:`robosym.formation.derivatives`): each column of
  dFD_dq, dFD_dqd, dFD_dtau is solved over the same factorization (:func:`forward_dynamics`,
  :func:`derivative_program`); for a closed chain by the same constrained solve
  (:class:`Constrained`), with the closure rows in the place of γ.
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
from robosym.core.opcount import OpCount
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


# ---- the unrolled solve (printing) --------------------------------------------------------
@dataclass(frozen=True)
class Op:
    """One line of the unrolled solve.  ``kind``: "ratio" (temp = x / y, or x = y with one
    operand), "update" (x = x − y·z), "fill" (x = −y·z: fill-in of an entry that was
    structurally zero), "scale" (x = x / y), "set" (x = y), "zero" (x = 0), "product"
    (x = y·z), "accumulate" (x = x + y·z).  Operands: ("H", i, j) (i >= j: the lower
    triangle holds L after the factorization), ("FD", i, 0), ("temp", k, i), and for the
    constrained solve ("B", i, l), ("gamma", l, 0), ("FDsigma", l, 0) and the local arrays
    ("Y", i, l) (n × k) and ("S", l, m) (k × k); the derivatives' columns (q, i, c), their
    closure rows (e.g. ("dFDgamma_dq", l, c)) and the local vector ("R", l, 0) (k)."""

    kind: str
    target: tuple[str, int, int]
    args: tuple[tuple[str, int, int], ...]


Ref = tuple[str, int, int]


def _factor(n: int, lam: Sequence[int], nz: set[tuple[int, int]], mat: str,
            idx: Sequence[int]) -> list[Op]:
    """H = LᵀDL in place over the lower entries ``nz`` of matrix ``mat`` (positions 0…n−1,
    written at the indices ``idx``); ``nz`` gains the fill-in."""
    ops: list[Op] = []
    for k in reversed(range(n)):
        for i in chain(lam, k):
            if (k, i) not in nz:
                continue
            a: Ref = ("temp" if mat == "H" else f"temp{mat}", idx[k], idx[i])
            ops.append(Op("ratio", a, ((mat, idx[k], idx[i]), (mat, idx[k], idx[k]))))
            for j in [i, *chain(lam, i)]:
                if (k, j) in nz:
                    # fill-in inside the chain: an entry that was zero is set, not updated
                    ops.append(Op("update" if (i, j) in nz else "fill", (mat, idx[i], idx[j]),
                                  (a, (mat, idx[k], idx[j]))))
                    nz.add((i, j))
            ops.append(Op("ratio", (mat, idx[k], idx[i]), (a,)))
    return ops


def _solve(n: int, lam: Sequence[int], nz: set[tuple[int, int]], mat: str, idx: Sequence[int],
           vec: Callable[[int], Ref]) -> list[Op]:
    """x := (LᵀDL)⁻¹x for the vector whose entry i is ``vec(i)``, over the factored ``mat``."""
    ops: list[Op] = []
    for i in reversed(range(n)):
        for j in chain(lam, i):
            if (i, j) in nz:
                ops.append(Op("update", vec(j), ((mat, idx[i], idx[j]), vec(i))))
    for i in range(n):
        ops.append(Op("scale", vec(i), ((mat, idx[i], idx[i]),)))
    for i in range(n):
        for j in chain(lam, i):
            if (i, j) in nz:
                ops.append(Op("update", vec(i), ((mat, idx[i], idx[j]), vec(j))))
    return ops


def ltdl_program(n: int, lam: Sequence[int], nonzero: set[tuple[int, int]]) -> list[Op]:
    """The LTDL factorization and solve unrolled over the structurally nonzero entries
    ``nonzero`` of H (pairs (i, j), either order; the diagonal is taken as nonzero)."""
    nz = {(max(i, j), min(i, j)) for i, j in nonzero} | {(i, i) for i in range(n)}
    ident = list(range(n))
    ops = _factor(n, lam, nz, "H", ident)
    return ops + _solve(n, lam, nz, "H", ident, lambda i: ("FD", i, 0))


def sparse_solve(n: int, lam: Sequence[int], nz: set[tuple[int, int]],
                 vec: Callable[[int], Ref], present: set[int]) -> list[Op]:
    """x := (LᵀDL)⁻¹x over the factored H (lower entries ``nz``, fill-in included) for a
    vector whose structurally nonzero entries are ``present`` (the others hold 0): only
    the operations on nonzero operands, an entry's first one a fill (x = −y·z);
    ``present`` gains the entries that become nonzero."""
    ops: list[Op] = []
    s = present
    for i in reversed(range(n)):          # Lᵀ y = b
        if i not in s:
            continue
        for j in chain(lam, i):
            if (i, j) in nz:
                ops.append(Op("update" if j in s else "fill", vec(j), (("H", i, j), vec(i))))
                s.add(j)
    for i in range(n):                    # D z = y
        if i in s:
            ops.append(Op("scale", vec(i), (("H", i, i),)))
    for i in range(n):                    # L x = z
        for j in chain(lam, i):
            if (i, j) in nz and j in s:
                ops.append(Op("update" if i in s else "fill", vec(i), (("H", i, j), vec(j))))
                s.add(i)
    return ops


@dataclass(frozen=True)
class ClosureColumns:
    """What the derivatives' column solves of a closed chain read beside H: the nonzero
    entries ``B_nz`` (i, l) of B, and per derivative quantity its closure rows (the
    quantity, e.g. dFDgamma_dq, and {column: the rows l stored})."""

    B_nz: set[tuple[int, int]]
    rows: Mapping[str, tuple[str, Mapping[int, set[int]]]]


def derivative_program(n: int, lam: Sequence[int], nonzero: set[tuple[int, int]],
                       columns: Mapping[str, Mapping[int, set[int]]],
                       closure: ClosureColumns | None = None) -> list[Op]:
    """The column solves of the derivatives over H factored by :func:`ltdl_program` (run
    after it): for each quantity q of ``columns`` (dFD_dq, dFD_dqd, dFD_dtau) and each of
    its columns c, (q, ·, c) := H⁻¹ (q, ·, c), ``columns[q][c]`` the rows stored.  For a
    closed chain (``closure``; after :func:`constrained_program`, whose Y = H⁻¹B and
    factored S it reads) the constrained solve of each column: x₀ = H⁻¹(q, ·, c), the
    local vector R := Bᵀx₀ + (the closure row's column c), R := S⁻¹R, (q, ·, c) := x₀ − Y R."""
    nz = {(max(i, j), min(i, j)) for i, j in nonzero} | {(i, i) for i in range(n)}
    _factor(n, lam, nz, "H", list(range(n)))  # the fill-in of the factorization
    ops: list[Op] = []
    for q, cols in columns.items():
        rq, rows = closure.rows.get(q, ("", {})) if closure else ("", {})
        for c in sorted(set(cols) | set(rows)):
            s = set(cols.get(c, ()))
            ops += sparse_solve(n, lam, nz, _column(q, c), s)
            if closure is not None:
                ops += _closure_correction(n, closure.B_nz, _column(q, c), s,
                                           {l: (rq, l, c) for l in rows.get(c, ())})
    return ops


def _closure_correction(n: int, B_nz: set[tuple[int, int]], vec: Callable[[int], Ref],
                        s: set[int], g: Mapping[int, Ref]) -> list[Op]:
    """x := x − Y S⁻¹(Bᵀx + g) for the vector x (entries ``vec``, nonzero ``s``) over the
    Y and factored S of :func:`constrained_program` (``g``: the nonzero entries of the
    closure row)."""
    cols = sorted({l for _, l in B_nz})
    ops: list[Op] = []
    for l in cols:
        terms = [(("B", i, l), vec(i)) for i in sorted(s) if (i, l) in B_nz]
        r: Ref = ("R", l, 0)
        if l in g:
            ops.append(Op("set", r, (g[l],)))
        elif terms:
            ops.append(Op("product", r, terms.pop(0)))
        else:
            ops.append(Op("zero", r, ()))
        ops += [Op("accumulate", r, t) for t in terms]
    if all(op.kind == "zero" for op in ops):
        return []  # no reaction changes: x = x₀
    m = len(cols)
    ops += _solve(m, [i - 1 for i in range(m)], {(i, j) for i in range(m) for j in range(i + 1)},
                  "S", cols, lambda a: ("R", cols[a], 0))
    for i in range(n):
        for l in cols:
            ops.append(Op("update" if i in s else "fill", vec(i), (("Y", i, l), ("R", l, 0))))
            s.add(i)
    return ops


def _column(name: str, c: int) -> Callable[[int], Ref]:
    """i -> (name, i, c): the entries of column c of a local array."""
    return lambda i: (name, i, c)


def constrained_program(n: int, lam: Sequence[int], nonzero: set[tuple[int, int]],
                        B_nz: set[tuple[int, int]], gamma_nz: set[int]) -> list[Op]:
    """The constrained solve of :func:`constrained` unrolled: the LTDL of H, x₀ = H⁻¹b (in
    FD), Y = H⁻¹B column by column (local array "Y", n × k), S = BᵀY and σ's right-hand
    side Bᵀx₀ + γ (S: local k × k, σ: FDsigma), the dense LTDL of S and its solve, and
    q̈ = x₀ − Yσ — over the columns of B with an entry (the others keep σ = 0)."""
    nz = {(max(i, j), min(i, j)) for i, j in nonzero} | {(i, i) for i in range(n)}
    ident = list(range(n))
    ops = _factor(n, lam, nz, "H", ident)
    ops += _solve(n, lam, nz, "H", ident, lambda i: ("FD", i, 0))
    cols = sorted({l for _, l in B_nz})
    for c in cols:
        for i in range(n):
            ops.append(Op("set", ("Y", i, c), (("B", i, c),)) if (i, c) in B_nz
                       else Op("zero", ("Y", i, c), ()))
        ops += _solve(n, lam, nz, "H", ident, _column("Y", c))
    for a, c in enumerate(cols):
        rows = [i for i in range(n) if (i, c) in B_nz]
        for d in cols[:a + 1]:
            ops.append(Op("product", ("S", c, d), (("B", rows[0], c), ("Y", rows[0], d))))
            ops += [Op("accumulate", ("S", c, d), (("B", i, c), ("Y", i, d))) for i in rows[1:]]
        if c in gamma_nz:
            ops.append(Op("set", ("FDsigma", c, 0), (("gamma", c, 0),)))
            first = rows
        else:
            ops.append(Op("product", ("FDsigma", c, 0), (("B", rows[0], c), ("FD", rows[0], 0))))
            first = rows[1:]
        ops += [Op("accumulate", ("FDsigma", c, 0), (("B", i, c), ("FD", i, 0))) for i in first]
    m = len(cols)
    serial = [i - 1 for i in range(m)]
    dense = {(i, j) for i in range(m) for j in range(i + 1)}
    ops += _factor(m, serial, dense, "S", cols)
    ops += _solve(m, serial, dense, "S", cols, lambda a: ("FDsigma", cols[a], 0))
    for c in cols:
        for i in range(n):
            ops.append(Op("update", ("FD", i, 0), (("Y", i, c), ("FDsigma", c, 0))))
    return ops


def program_cost(ops: Sequence[Op]) -> OpCount:
    """Operations of the unrolled solve, in the count of docs/DESIGN.md §5: a division
    counts as one multiplication; x ∓ y·z is one multiplication and one addition, ±y·z one
    multiplication; copies (Hₖᵢ = a, Y = B) and zeros are free."""
    mul = add = 0
    for op in ops:
        if op.kind in ("update", "accumulate"):
            mul += 1
            add += 1
        elif op.kind in ("fill", "product", "scale") or (op.kind == "ratio"
                                                         and len(op.args) == 2):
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
        elif op.kind == "accumulate":
            out.append(("assign", t, f"{t} + {a[0]}*{a[1]}"))
        elif op.kind == "product":
            out.append(("assign", t, f"{a[0]}*{a[1]}"))
        elif op.kind == "zero":
            out.append(("assign", t, "0.0"))
        elif op.kind == "scale":
            out.append(("assign", t, f"{t} / {a[0]}"))
        elif len(a) == 2:
            out.append(("temp", t, f"{a[0]} / {a[1]}"))
        else:
            out.append(("assign", t, a[0]))
    return out
