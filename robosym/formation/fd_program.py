"""The forward dynamics' solves unrolled for the printers: the LTDL factorization of H, the
solve of FD, the constrained solve of a closed chain and the columns of the derivatives, as
lists of :class:`Op` lines over named entries, their operation count and their text.

Pure module.  The method is :mod:`robosym.formation.forward_dynamics`'s (the same chains λ,
the same order), written out over the structurally nonzero entries only, so the printed
program has just the operations the sparsity needs; evaluation runs the same solves in
NumPy there.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from robosym.core.opcount import OpCount
from robosym.formation.forward_dynamics import chain


@dataclass(frozen=True)
class Op:
    """One line of the unrolled solve.  ``kind``: "ratio" (temp = x / y, or x = y with one
    operand), "update" (x = x − y·z), "fill" (x = −y·z: fill-in of an entry that was
    structurally zero), "scale" (x = x / y), "set" (x = y), "zero" (x = 0), "product"
    (x = y·z), "accumulate" (x = x + y·z).  Operands: ("H", i, j) (i >= j: the lower
    triangle holds L after the factorization), ("FD", i, 0), ("temp", k, i), and for the
    constrained solve ("B", i, l), ("gamma", l, 0), ("FDsigma", l, 0) and the local arrays
    ("Y", i, l) (n × k) and ("S", l, m) (k × k); the derivatives' columns (q, i, c), their
    closure rows (e.g. ("dFDgamma_dq", l, c)) and the local vector ("R", l, 0) (k).
    ``width`` > 0: a row operation, the same line for the columns c = 0…width−1 of the
    operands (q, i, 0) of a derivative (:func:`row_solve`)."""

    kind: str
    target: tuple[str, int, int]
    args: tuple[tuple[str, int, int], ...]
    width: int = 0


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


def row_solve(n: int, lam: Sequence[int], nz: set[tuple[int, int]], q: str) -> list[Op]:
    """X := (LᵀDL)⁻¹X for all n columns of derivative q at once, as row operations
    (row j −= Lᵢⱼ · row i; row i /= Dᵢ): a printer that writes each as a loop over the
    columns (C) lets the compiler vectorise it.  Dense in the columns: the structurally
    zero entries are computed too (the printed arrays hold their zeros)."""
    ops: list[Op] = []
    for i in reversed(range(n)):          # Lᵀ Y = B
        ops += [Op("update", (q, j, 0), (("H", i, j), (q, i, 0)), n)
                for j in chain(lam, i) if (i, j) in nz]
    ops += [Op("scale", (q, i, 0), (("H", i, i),), n) for i in range(n)]   # D Z = Y
    for i in range(n):                    # L X = Z
        ops += [Op("update", (q, i, 0), (("H", i, j), (q, j, 0)), n)
                for j in chain(lam, i) if (i, j) in nz]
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
                       closure: ClosureColumns | None = None, rows: bool = False) -> list[Op]:
    """The column solves of the derivatives over H factored by :func:`ltdl_program` (run
    after it): for each quantity q of ``columns`` (dFD_dq, dFD_dqd, dFD_dtau) and each of
    its columns c, (q, ·, c) := H⁻¹ (q, ·, c), ``columns[q][c]`` the rows stored; ``rows``
    (an open chain): all columns at once by :func:`row_solve`.  For a
    closed chain (``closure``; after :func:`constrained_program`, whose Y = H⁻¹B and
    factored S it reads) the constrained solve of each column: x₀ = H⁻¹(q, ·, c), the
    local vector R := Bᵀx₀ + (the closure row's column c), R := S⁻¹R, (q, ·, c) := x₀ − Y R."""
    nz = {(max(i, j), min(i, j)) for i, j in nonzero} | {(i, i) for i in range(n)}
    _factor(n, lam, nz, "H", list(range(n)))  # the fill-in of the factorization
    ops: list[Op] = []
    for q, cols in columns.items():
        if rows and closure is None:
            ops += row_solve(n, lam, nz, q)
            continue
        rq, crows = closure.rows.get(q, ("", {})) if closure else ("", {})
        for c in sorted(set(cols) | set(crows)):
            s = set(cols.get(c, ()))
            ops += sparse_solve(n, lam, nz, _column(q, c), s)
            if closure is not None:
                ops += _closure_correction(n, closure.B_nz, _column(q, c), s,
                                           {l: (rq, l, c) for l in crows.get(c, ())})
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


def columns_of(op: Op) -> list[Op]:
    """A row operation as its ``width`` single-column operations (any other: itself)."""
    if not op.width:
        return [op]
    def at(x: Ref, c: int) -> Ref:
        return (x[0], x[1], c) if x[0] != "H" else x
    return [Op(op.kind, at(op.target, c), tuple(at(a, c) for a in op.args))
            for c in range(op.width)]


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
        w = max(1, op.width)
        if op.kind in ("update", "accumulate"):
            mul += w
            add += w
        elif op.kind in ("fill", "product", "scale") or (op.kind == "ratio"
                                                         and len(op.args) == 2):
            mul += w
    return OpCount(mul, add, 0)


def render(ops: Sequence[Op], ref: Callable[[tuple[str, int, int]], str], fma: str = ""
           ) -> list[tuple[str, str, str]]:
    """(kind, target, expr) per op — kind "temp" for a new temporary, else "assign" —
    with the operands written by ``ref`` (the language's element and temporary names); a
    row operation as one line per column; ``fma``: the language's fused multiply-add
    a·b + c ("{a}", "{b}", "{c}"; empty: none) for x ∓ y·z."""
    out = []
    for op in (x for o in ops for x in columns_of(o)):
        t = ref(op.target)
        a = [ref(x) for x in op.args]
        if op.kind in ("update", "accumulate") and fma:
            sign = "-" if op.kind == "update" else ""
            out.append(("assign", t, fma.format(a=f"{sign}{a[0]}", b=a[1], c=t)))
        elif op.kind == "update":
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
