"""The SymPy baseline: the symbolic Newton–Euler model by SymPy, for comparison with robosym.

    python benchmarks/sympy_baseline.py examples/puma560.yaml      # one mechanism, plain text

From the same :class:`robosym.core.mechanism.Mechanism` objects robosym forms (made numeric):

* a symbolic recursive Newton–Euler in body frames (q, q̇, q̈ as SymPy symbols, sin/cos of
  each revolute joint angle as symbols S_i, C_i) giving the joint torques τ(q, q̇, q̈);
* for the model: every Newton–Euler quantity expanded as it is formed (sympy.expand, float
  residues below 1e-12 dropped), then the terms of τ_i split by their q̇/q̈ monomial:
  H_ij = coefficient of q̈_j (i <= j), hG_i = the q̇/q̈-free part, C_ijj = coefficient of q̇_j²,
  C_ijk = half the coefficient of q̇_j q̇_k (j < k);
* one ``sympy.cse`` over all requested expressions, and the docs/DESIGN.md section 5 count of the
  result (replacements and reduced expressions): a product of f factors with coefficient k costs
  f − 1 multiplications plus one if |k| ≠ 1, a sum of N terms N − 1 additions, a power x^e
  e − 1 multiplications, and each S_i / C_i symbol used one function call.

Variants: H + hG + C (tensor), H + hG + C q̇q̇ (Coriolis vector Σ_{j<=k} c_ijk q̇_j q̇_k),
P = τ alone (the recursive, unexpanded Newton–Euler + cse), hG alone, H alone.

The *recursive* variant (closer to the published PUMA 560 figure, 2,777 ops): the recursive,
unexpanded Newton–Euler τ, the coefficients taken by differentiation without expanding
(H_ij = ∂τ_i/∂q̈_j at q̇ = 0, hG_i = τ_i at q̇ = q̈ = 0, C_ijk = ½ ∂²τ_i/∂q̇_j∂q̇_k at q̈ = 0),
then ONE ``sympy.cse`` over all of H, hG and C.  Neither variant applies C² = 1 − S² to C.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from robosym.core.mechanism import Mechanism

CHOP = 1e-12


# -- operation count (docs/DESIGN.md section 5) -------------------------------------------------


@dataclass
class Count:
    mul: int = 0
    add: int = 0
    fn: int = 0

    @property
    def total(self) -> int:
        return self.mul + self.add + self.fn


def _cost(e: sp.Expr, acc: Count) -> None:
    if e.is_Atom:
        return
    if e.is_Add:
        acc.add += len(e.args) - 1
        for a in e.args:
            _cost(a, acc)
        return
    if e.is_Mul:
        k, factors = e.as_coeff_mul()
        f = len(factors)
        if f:
            acc.mul += f - 1 + (1 if abs(float(k)) != 1.0 else 0)
        for a in factors:
            _cost(a, acc)
        return
    if e.is_Pow:
        b, x = e.args
        if x.is_Integer and int(x) >= 1:
            acc.mul += int(x) - 1
            _cost(b, acc)
            return
        raise ValueError(f"unexpected power {e}")
    raise ValueError(f"unexpected node {type(e).__name__}: {e}")


def count_cse(replacements: Sequence[tuple[sp.Symbol, sp.Expr]], reduced: Sequence[sp.Expr],
              trig: set[sp.Symbol]) -> Count:
    acc = Count()
    used: set[sp.Symbol] = set()
    for _, rhs in replacements:
        _cost(rhs, acc)
        used |= rhs.free_symbols
    for e in reduced:
        _cost(e, acc)
        used |= e.free_symbols
    acc.fn = len(used & trig)
    return acc


# -- Newton–Euler --------------------------------------------------------------------------


def _num(x: float) -> sp.Expr:
    x = float(x)
    if x == round(x) and abs(x) < 1e6:
        return sp.Integer(int(round(x)))
    return sp.Float(x)


def _chop(e: sp.Expr) -> sp.Expr:
    """Expand and drop terms whose numeric coefficient is below CHOP (float residues)."""
    e = sp.expand(e)
    if not e.is_Add:
        k, _ = e.as_coeff_Mul()
        return sp.Integer(0) if k.is_Float and abs(float(k)) < CHOP else e
    keep = [t for t in e.args if not (t.as_coeff_Mul()[0].is_Float
                                      and abs(float(t.as_coeff_Mul()[0])) < CHOP)]
    return sp.Add(*keep)


def _mv(M, v):
    return [sp.Add(*[M[i][j] * v[j] for j in range(3)]) for i in range(3)]


def _mtv(M, v):  # Mᵀ v
    return [sp.Add(*[M[j][i] * v[j] for j in range(3)]) for i in range(3)]


def _mm(A, B):
    return [[sp.Add(*[A[i][k] * B[k][j] for k in range(3)]) for j in range(3)] for i in range(3)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _add(*vs):
    return [sp.Add(*[v[i] for v in vs]) for i in range(3)]


def _scale(k, v):
    return [k * x for x in v]


@dataclass
class Symbols:
    q: list[sp.Symbol]
    qd: list[sp.Symbol]
    qdd: list[sp.Symbol]
    S: dict[int, sp.Symbol] = field(default_factory=dict)
    C: dict[int, sp.Symbol] = field(default_factory=dict)

    @property
    def trig(self) -> set[sp.Symbol]:
        return set(self.S.values()) | set(self.C.values())


def symbols_for(mech: Mechanism) -> Symbols:
    n = mech.n
    sy = Symbols([sp.Symbol(f"q{i + 1}") for i in range(n)],
                 [sp.Symbol(f"qd{i + 1}") for i in range(n)],
                 [sp.Symbol(f"qdd{i + 1}") for i in range(n)])
    for i, b in enumerate(mech.bodies):
        if b.joint_kind == "revolute":
            sy.S[i] = sp.Symbol(f"S{i + 1}")
            sy.C[i] = sp.Symbol(f"C{i + 1}")
    return sy


def newton_euler(mech: Mechanism, sy: Symbols, expand: bool) -> list[sp.Expr]:
    """Joint torques τ(q, q̇, q̈) of a (numeric) serial chain or tree, body-frame RNEA."""
    if mech.closures:
        raise ValueError("closed chains are not part of the SymPy baseline")
    post: Callable[[sp.Expr], sp.Expr] = _chop if expand else (lambda e: e)
    P = lambda v: [post(x) for x in v]  # noqa: E731
    n = mech.n
    zero = [sp.Integer(0)] * 3
    R: list = [None] * n      # rotation body -> parent (3x3 of expressions)
    r: list = [None] * n      # joint origin in the parent frame
    axis: list = [None] * n
    w: list = [None] * n
    wd: list = [None] * n
    vd: list = [None] * n
    F: list = [None] * n
    N: list = [None] * n
    com: list = [None] * n
    for i, b in enumerate(mech.bodies):
        a = [_num(x) for x in np.asarray(b.axis, dtype=float)]
        axis[i] = a
        Ro = [[_num(b.origin_rotation[u, v]) for v in range(3)] for u in range(3)]
        t = [_num(x.const) for x in b.origin_translation]
        if b.joint_kind == "revolute":
            s, c = sy.S[i], sy.C[i]
            ax = [[sp.Integer(0), -a[2], a[1]], [a[2], sp.Integer(0), -a[0]],
                  [-a[1], a[0], sp.Integer(0)]]
            J = [[(c if u == v else 0) + s * ax[u][v] + (1 - c) * a[u] * a[v]
                  for v in range(3)] for u in range(3)]
            J = [[post(x) for x in row] for row in J]
            R[i] = [[post(x) for x in row] for row in _mm(Ro, J)]
            r[i] = t
        else:
            R[i] = Ro
            r[i] = P(_add(t, _scale(sy.q[i], _mv(Ro, a))))
        p = b.parent
        if p < 0:
            wp, wdp = zero, zero
            vdp = [_num(-g) for g in mech.gravity]
        else:
            wp, wdp, vdp = w[p], wd[p], vd[p]
        wp_i = P(_mtv(R[i], wp))
        wdp_i = P(_mtv(R[i], wdp))
        lin = _add(vdp, _cross(wdp, r[i]), _cross(wp, _cross(wp, r[i])))
        vd_i = P(_mtv(R[i], P(lin)))
        if b.joint_kind == "revolute":
            w[i] = P(_add(wp_i, _scale(sy.qd[i], a)))
            wd[i] = P(_add(wdp_i, _scale(sy.qdd[i], a), _cross(wp_i, _scale(sy.qd[i], a))))
            vd[i] = vd_i
        else:
            w[i] = wp_i
            wd[i] = wdp_i
            vd[i] = P(_add(vd_i, _scale(2, _cross(w[i], _scale(sy.qd[i], a))),
                           _scale(sy.qdd[i], a)))
        m = _num(b.mass.const)
        cc = [_num(x.const) for x in b.com]
        com[i] = cc
        I = [[_num(b.inertia[u][v].const) for v in range(3)] for u in range(3)]
        ac = P(_add(vd[i], _cross(wd[i], cc), _cross(w[i], _cross(w[i], cc))))
        F[i] = P(_scale(m, ac))
        N[i] = P(_add(_mv(I, wd[i]), _cross(w[i], _mv(I, w[i]))))
    f: list = [None] * n
    nn: list = [None] * n
    tau: list = [None] * n
    for i in reversed(range(n)):
        fi = list(F[i])
        ni = _add(N[i], _cross(com[i], F[i]))
        for k in mech.children(i):
            fk = P(_mv(R[k], f[k]))
            fi = _add(fi, fk)
            ni = _add(ni, _mv(R[k], nn[k]), _cross(r[k], fk))
        f[i], nn[i] = P(fi), P(ni)
        vec = nn[i] if mech.bodies[i].joint_kind == "revolute" else f[i]
        tau[i] = post(sp.Add(*[axis[i][u] * vec[u] for u in range(3)]))
    return tau


# -- extraction ----------------------------------------------------------------------------


@dataclass
class Model:
    H: dict[tuple[int, int], sp.Expr]
    G: dict[int, sp.Expr]
    C: dict[tuple[int, int, int], sp.Expr]
    coriolis: dict[int, sp.Expr]
    seconds_ne: float
    seconds_extract: float


def extract(mech: Mechanism, sy: Symbols, tau: Sequence[sp.Expr]) -> dict:
    """Split the expanded τ_i by q̇/q̈ monomial."""
    idx_qd = {s: j for j, s in enumerate(sy.qd)}
    idx_qdd = {s: j for j, s in enumerate(sy.qdd)}
    H: dict = {}
    G: dict = {}
    C: dict = {}
    for i, t in enumerate(tau):
        groups: dict[tuple, list] = {}
        for term in sp.Add.make_args(t):
            if term == 0:
                continue
            key: list = []
            rest = []
            for fac, e in term.as_powers_dict().items():
                if fac in idx_qd:
                    key += [("d", idx_qd[fac])] * int(e)
                elif fac in idx_qdd:
                    key += [("dd", idx_qdd[fac])] * int(e)
                else:
                    rest.append(fac ** e)
            groups.setdefault(tuple(sorted(key)), []).append(sp.Mul(*rest))
        for key, terms in groups.items():
            val = sp.Add(*terms)
            if val == 0:
                continue
            if not key:
                G[i] = val
            elif len(key) == 1 and key[0][0] == "dd":
                j = key[0][1]
                if i <= j:
                    H[(i, j)] = val
            elif len(key) == 2 and key[0][0] == key[1][0] == "d":
                j, k = sorted((key[0][1], key[1][1]))
                C[(i, j, k)] = val if j == k else sp.Rational(1, 2) * val
            else:
                raise ValueError(f"τ{i + 1} has an unexpected monomial {key}")
    return {"H": H, "G": G, "C": C}


def extract_recursive(mech: Mechanism, sy: Symbols, tau: Sequence[sp.Expr]) -> dict:
    """H, hG and C of the *unexpanded* τ by differentiation (τ is linear in q̈ and quadratic
    in q̇): H_ij = ∂τ_i/∂q̈_j with q̇ = 0 (i <= j), hG_i = τ_i with q̇ = q̈ = 0,
    C_ijk = ½ ∂²τ_i/∂q̇_j∂q̇_k with q̈ = 0 (j <= k; for j = k that is the coefficient of q̇_j²,
    for j < k half the coefficient of q̇_j q̇_k, as :func:`extract`).  Zero entries dropped."""
    no_qd = {s: sp.Integer(0) for s in sy.qd}
    no_qdd = {s: sp.Integer(0) for s in sy.qdd}
    H: dict = {}
    G: dict = {}
    C: dict = {}
    n = mech.n
    for i, t in enumerate(tau):
        t_h = t.xreplace(no_qd)            # H q̈ + hG
        t_c = t.xreplace(no_qdd)           # q̇ᵀCq̇ + hG
        g = t_h.xreplace(no_qdd)
        if g != 0:
            G[i] = g
        for j in range(i, n):
            h = sp.diff(t_h, sy.qdd[j]).xreplace(no_qdd)
            if h != 0:
                H[(i, j)] = h
        first = [sp.diff(t_c, sy.qd[j]) for j in range(n)]
        for j in range(n):
            if first[j] == 0:
                continue
            for k in range(j, n):
                c = sp.diff(first[j], sy.qd[k]).xreplace(no_qd)
                if c != 0:
                    C[(i, j, k)] = sp.Rational(1, 2) * c
    return {"H": H, "G": G, "C": C}


def _pyth_one(e: sp.Expr, a: sp.Symbol, b: sp.Symbol) -> sp.Expr:
    """a^k -> a^(k mod 2) (1 - b^2)^(k div 2), expanded."""
    def rep(x):
        k = int(x.exp)
        return a ** (k % 2) * (1 - b ** 2) ** (k // 2)
    return _chop(e.replace(lambda x: x.is_Pow and x.base == a and x.exp.is_Integer
                           and int(x.exp) >= 2, rep))


def pythagoras(sy: Symbols, e: sp.Expr) -> sp.Expr:
    """C_i² = 1 − S_i² or S_i² = 1 − C_i², per joint, whichever leaves fewer terms."""
    for i in sy.S:
        s, c = sy.S[i], sy.C[i]
        if not e.has(s ** 2) and not e.has(c ** 2) and not any(
                x.is_Pow and x.base in (s, c) for x in sp.preorder_traversal(e)):
            continue
        e1, e2 = _pyth_one(e, c, s), _pyth_one(e, s, c)
        e = e1 if len(sp.Add.make_args(e1)) <= len(sp.Add.make_args(e2)) else e2
    return e


def coriolis_vector(sy: Symbols, C: dict) -> dict[int, sp.Expr]:
    out: dict[int, list] = {}
    for (i, j, k), v in C.items():
        c = v if j == k else 2 * v  # back to the coefficient of q̇_j q̇_k
        out.setdefault(i, []).append(c * sy.qd[j] * sy.qd[k])
    return {i: sp.Add(*ts) for i, ts in out.items()}


# -- the measurements ----------------------------------------------------------------------


@dataclass
class Baseline:
    name: str
    n: int
    counts: dict[str, Count]          # "H+C+hG", "H+Cqq+hG", "P", "hG", "H", "... rec"
    seconds: dict[str, float]          # "generation" (NE + extraction + cse of H + hG + C),
    #                                    "generation rec" (the recursive variant), ...
    skipped: str = ""


def _cse_count(exprs: Sequence[sp.Expr], trig: set) -> tuple[Count, float]:
    t0 = time.perf_counter()
    repl, red = sp.cse(list(exprs), order="none")
    dt = time.perf_counter() - t0
    return count_cse(repl, red, trig), dt


def run_recursive(mech: Mechanism, sy: Symbols, counts: dict[str, Count],
                  secs: dict[str, float]) -> None:
    """The recursive variant: unexpanded NE, coefficients by differentiation, one cse."""
    trig = sy.trig
    t0 = time.perf_counter()
    tau = newton_euler(mech, sy, expand=False)
    parts = extract_recursive(mech, sy, tau)
    secs["extract rec"] = time.perf_counter() - t0
    H = [parts["H"][k] for k in sorted(parts["H"])]
    G = [parts["G"][k] for k in sorted(parts["G"])]
    C = [parts["C"][k] for k in sorted(parts["C"])]
    counts["H+C+hG rec"], secs["cse rec"] = _cse_count(H + G + C, trig)
    secs["generation rec"] = time.perf_counter() - t0
    counts["hG rec"], _ = _cse_count(G, trig)
    counts["H rec"], _ = _cse_count(H, trig)


def run_baseline(mech: Mechanism, *, budget: float = 180.0,
                 variants: Sequence[str] = ("recursive", "expanded")) -> Baseline:
    """All the SymPy figures of one (numeric) mechanism.  The expanded formation is abandoned
    (reported as skipped) when NE + extraction alone passes ``budget`` seconds — checked
    after the fact, so the caller should run this in a subprocess with a hard timeout."""
    mech = mech.numeric()
    sy = symbols_for(mech)
    trig = sy.trig
    counts: dict[str, Count] = {}
    secs: dict[str, float] = {}

    # P: recursive NE, unexpanded, + cse
    t0 = time.perf_counter()
    tau_rec = newton_euler(mech, sy, expand=False)
    counts["P"], dt_cse = _cse_count(tau_rec, trig)
    secs["P"] = time.perf_counter() - t0

    if "recursive" in variants:
        run_recursive(mech, sy, counts, secs)
    if "expanded" not in variants:
        return Baseline(mech.name, mech.n, counts, secs)

    # H + hG + C: expanded NE, extraction, one cse
    t0 = time.perf_counter()
    tau = newton_euler(mech, sy, expand=True)
    secs["ne"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    parts = extract(mech, sy, tau)
    secs["extract"] = time.perf_counter() - t1
    if time.perf_counter() - t0 > budget:
        return Baseline(mech.name, mech.n, counts, secs,
                        f"SymPy baseline skipped: > {budget:.0f} s")
    H = [parts["H"][k] for k in sorted(parts["H"])]
    G = [parts["G"][k] for k in sorted(parts["G"])]
    C = [parts["C"][k] for k in sorted(parts["C"])]
    counts["H+C+hG"], secs["cse"] = _cse_count(H + G + C, trig)
    secs["generation"] = time.perf_counter() - t0
    cv = coriolis_vector(sy, parts["C"])
    counts["H+Cqq+hG"], _ = _cse_count(H + G + [cv[k] for k in sorted(cv)], trig)
    counts["hG"], _ = _cse_count(G, trig)
    counts["H"], _ = _cse_count(H, trig)
    counts["hG pyth"], _ = _cse_count([pythagoras(sy, e) for e in G], trig)
    counts["H pyth"], _ = _cse_count([pythagoras(sy, e) for e in H], trig)
    secs["terms"] = float(sum(len(sp.Add.make_args(e)) for e in H + G + C))
    return Baseline(mech.name, mech.n, counts, secs)


def check_against_numbers(mech: Mechanism, q, qd, qdd) -> list[float]:
    """τ(q, q̇, q̈) of the recursive SymPy NE, evaluated numerically (for cross-checks)."""
    mech = mech.numeric()
    sy = symbols_for(mech)
    tau = newton_euler(mech, sy, expand=False)
    sub = {}
    for i in range(mech.n):
        sub[sy.q[i]] = q[i]
        sub[sy.qd[i]] = qd[i]
        sub[sy.qdd[i]] = qdd[i]
        if i in sy.S:
            sub[sy.S[i]] = float(np.sin(q[i]))
            sub[sy.C[i]] = float(np.cos(q[i]))
    return [float(t.subs(sub)) for t in tau]


def run_isolated(path: str, timeout: float = 180.0) -> Baseline:
    """run_baseline in child processes with a hard time limit each: the recursive variant
    (with P) in one, the expanded variant in another; a variant that times out is reported
    as skipped (P, the recursive NE + cse, is fast and measured here if need be)."""
    import multiprocessing as mp

    from robosym.loaders import load_mechanism

    ctx = mp.get_context("fork")
    counts: dict[str, Count] = {}
    secs: dict[str, float] = {}
    notes = []
    name, n = "", 0
    for variant in ("recursive", "expanded"):
        with ctx.Pool(1) as pool:
            job = pool.apply_async(_child, (path, variant))
            try:
                b = job.get(timeout)
            except mp.TimeoutError:
                pool.terminate()
                notes.append(f"SymPy {variant} variant skipped: > {timeout:.0f} s")
                continue
        name, n = b.name, b.n
        counts.update(b.counts)
        secs.update(b.seconds)
    if "P" not in counts:
        mech = load_mechanism(path).numeric()
        sy = symbols_for(mech)
        t0 = time.perf_counter()
        tau = newton_euler(mech, sy, expand=False)
        counts["P"], _ = _cse_count(tau, sy.trig)
        secs["P"] = time.perf_counter() - t0
        name, n = mech.name, mech.n
    return Baseline(name, n, counts, secs, "; ".join(notes))


def _child(path: str, variant: str) -> Baseline:
    from robosym.loaders import load_mechanism

    return run_baseline(load_mechanism(path), budget=float("inf"), variants=(variant,))


def main(argv: Sequence[str]) -> None:
    from robosym.loaders import load_mechanism

    for path in argv or ["examples/puma560.yaml"]:
        b = run_baseline(load_mechanism(path))
        print(f"{b.name} (n = {b.n}) {b.skipped}")
        for k, c in b.counts.items():
            print(f"  {k:10} mul {c.mul:6d} add {c.add:6d} fn {c.fn:3d} total {c.total:6d}")
        print("  seconds:", {k: round(v, 2) for k, v in b.seconds.items()})


if __name__ == "__main__":
    main(sys.argv[1:])
