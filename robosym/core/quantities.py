"""The model's quantities, declared once: names, shapes, storage rules, how people write them.

Pure module.  Every quantity of a model is a set of :class:`~robosym.core.graph.Element` rows
``(quantity, i, j, k, code)`` (0-based).  This table says, per *kind* of quantity, its shape
as a function of n (joints) and k (closure constraints), which stored element stands for
which full-array positions (the symmetric storage rule), and how a person reads an element
(1-based).  :mod:`robosym.evaluation.evaluate`, :mod:`robosym.printing`,
:mod:`robosym.passes.graph_choice` and :class:`robosym.app.model.Model` read it.

=========  ============  ==========================================  =====================
kind       shape         stored                                      read as (1-based)
=========  ============  ==========================================  =====================
H          n × n         i <= j;  H[j,i] = H[i,j]                    H[i,j]
C          n × n × n     j <= k;  C[i][k][j] = C[i][j][k]            C[i][j][k], C[i,j,k]
G          n             every i (hG = G)                            G[i], hG[i]
B          n × k         every (i, l)                                B[i,l]
P          n             every i                                     P[i]
V          n             no elements: q̇ᵀCq̇, derived                  V[i]      (eval, print)
Cm         n × n         every (i, j): Cmᵢⱼ = Σₖ Cᵢⱼₖ q̇ₖ              Cm[i,j]   (on request)
T:<link>   3 × 4         (r, c, b): [R₀ᵦ | p₀ᵦ], b the body index     T:<link>[r,c]
J:<link>   6 × n         (r, j, b): rows v (1–3) then ω (4–6)         J:<link>[r,j]
F          n             every i: Fv q̇ + Fc sign(q̇) + Fo              F[i]  (friction)
Y          n × 14n       (i, c, w): ∂Pᵢ/∂π_c; floating: n × w, w = 10+14nⱼ  Y[i,c]  (identification)
Yb         n × b         (i, a, b): the base regressor, b its width  Yb[i,a]  (robosym base)
FD         n             (i, 0, λᵢ+1): b = τ − q̇ᵀCq̇ − hG; q̈ = H⁻¹b    FD[i]     (on request)
FDsigma    k             no elements: σ of the constrained solve      FDsigma[l]
gamma      k             every l: γ = (d/dt Bᵀ) q̇                     gamma[l]  (closed, FD)
dP_dq      n × n         every (i, j): ∂Pᵢ/∂qⱼ                        dP_dq[i,j] (derivatives)
dP_dqd     n × n         every (i, j): ∂Pᵢ/∂q̇ⱼ                        dP_dqd[i,j]
dFD_dq     n × n         (i, j): −∂Pᵢ/∂qⱼ over q̈; value H⁻¹(·) at q̈=FD  dFD_dq[i,j] (FD, deriv.)
dFD_dqd    n × n         (i, j): −∂Pᵢ/∂q̇ⱼ; value H⁻¹(·)               dFD_dqd[i,j]
dFD_dtau   n × n         (i, i): the constant 1; value H⁻¹               dFD_dtau[i,j]
dFDgamma_dq  k × n     (l, j): ∂(Bᵀq̈ + γ)ₗ/∂qⱼ over q̈ (closed chains)    dFDgamma_dq[l,j]
dFDgamma_dqd k × n     (l, j): ∂γₗ/∂q̇ⱼ; both read by the solve, no output  dFDgamma_dqd[l,j]
com        3             every r: centre of mass, world frame         com[r]    (centroidal)
Jcom       3 × n         every (r, j): d com/dt = Jcom q̇              Jcom[r,j] (centroidal)
Ag         6 × n         (r, j): h_G = Ag q̇, linear rows first        Ag[r,j]   (centroidal)
=========  ============  ==========================================  =====================

Cm is Pinocchio's ``computeCoriolisMatrix``, formed by :mod:`robosym.formation.coriolis_form`; with
a fixed base it equals Σₖ Cᵢⱼₖ q̇ₖ (with a floating base C's base rows are no Christoffel
symbols, and only Cm v = vᵀCv holds).

π is the standard parameter vector of :mod:`robosym.formation.regressor` (14 per joint), b the
number of base parameters (:mod:`robosym.formation.base_parameters`).  Yb's elements carry b in
``k`` (it is not an array index), as the frames' carry their body: its shape is known from
its elements.

Frame quantities.  ``T:<link>`` is the pose of body (link) ``<link>`` in the world frame (a
fixed base's frame; with a floating base, the frame the base moves in), ``[R | p]`` with
R = ⁰R_b and p the body-frame origin in world axes; ``J:<link>`` is its Jacobian in
Pinocchio's LOCAL_WORLD_ALIGNED convention: [v; ω] = J v with v the velocity of the
body-frame origin and ω the angular velocity, both in world axes.  ``<link>`` is the body's
name as the mechanism names it; ``T:3`` / ``J:3`` (the 1-based body number) are aliases.
Their elements carry the 0-based body index in ``k`` (it is not an array index), so the
elements of one frame can be found without knowing its name.

Forward dynamics.  ``FD`` is kept in factored form: its graph elements hold the right-hand side
b = τ − q̇ᵀCq̇ − hG (τ an input), and its value q̈ = H⁻¹b is the sparse LTDL solve that
evaluation and the printers apply after the graph (:mod:`robosym.formation.forward_dynamics`); the
element's ``k`` is λᵢ + 1, the 1-based parent coordinate of joint i (0: the base).  For a
closed chain the solve is the constrained one, [H B; Bᵀ 0][q̈; σ] = [b; −γ], with γ formed
(``gamma``) and σ (``FDsigma``) an output of the solve only.

Derivatives (:mod:`robosym.formation.derivatives`).  ``dP_dq``, ``dP_dqd``: row i, column j
= ∂Pᵢ/∂qⱼ, ∂Pᵢ/∂q̇ⱼ (Pinocchio's ``dtau_dq``, ``dtau_dv``).  ``dFD_dq``, ``dFD_dqd``,
``dFD_dtau`` (``ddq_dq``, ``ddq_dv``, ``Minv``) are kept in factored form as FD is: their
elements are right-hand sides (−∂P/∂q over the q̈ inputs, −∂P/∂q̇, the identity) and their
value is H⁻¹ times them, column by column, with q̈ := FD in dFD_dq's (a second stage of the
evaluation after the solve).  For a closed chain the column solves are the constrained
solve's, with ``dFDgamma_dq``, ``dFDgamma_dqd`` (∂(Bᵀq̈ + γ)/∂q, ∂γ/∂q̇; 0 for τ) in the place
of γ and q̈ := FD, σ := FDsigma in the second stage.

Velocity torques.  ``V`` = q̇ᵀCq̇ (Pinocchio's ``nonLinearEffects − computeGeneralizedGravity``:
no gravity, no friction) is never stored: evaluation computes it from C (or Cm), the printers
from variables they add to the graph in memory (:mod:`robosym.printing.velocity`).

Empty (structurally zero) elements are never stored.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

from robosym.errors import InputError


@dataclass(frozen=True)
class QuantitySpec:
    """One kind of quantity.

    ``shape(n, k, w)``: the full array's shape (w: the number its elements carry, Yb's
    width); ``symmetric``: the pair of array axes whose swap gives the same element ("ij"
    for H, "jk" for C, "" else); ``reads``: how a person writes an element; ``what``: one
    line for people; ``default``: printed when no quantity is chosen; ``expand``: exp_form
    develops it (False: it stays a combination of the other elements, as P does);
    ``per_frame``: named ``KIND:<link>``; ``carries``: the k of its elements is a number
    carried along (frames: the body; Yb: its width), not an array index; ``option``: the
    :class:`~robosym.core.options.FormOptions` field that asks for it (its former:
    :mod:`robosym.formation.formers`; "": formed whenever the mechanism has it)."""

    kind: str
    shape: Callable[[int, int, int], tuple[int, ...]]
    symmetric: str
    reads: str
    what: str
    default: bool = True
    expand: bool = True
    per_frame: bool = False
    carries: bool = False  # ``k`` of its elements is a number carried along, not an index
    option: str = ""  # the FormOptions field that asks for it ("": formed whenever it exists)

    @property
    def ndim(self) -> int:
        return len(self.shape(1, 1, 1))


SPECS: dict[str, QuantitySpec] = {s.kind: s for s in (
    QuantitySpec("H", lambda n, k, w: (n, n), "ij", "H[i,j]", "inertia matrix"),
    QuantitySpec("C", lambda n, k, w: (n, n, n), "jk", "C[i][j][k]",
                 "Coriolis/centrifugal tensor (Christoffel symbols)"),
    QuantitySpec("G", lambda n, k, w: (n,), "", "G[i]", "gravity vector hG"),
    QuantitySpec("B", lambda n, k, w: (n, k), "", "B[i,l]", "chain closure matrix"),
    QuantitySpec("V", lambda n, k, w: (n,), "", "V[i]",
                 "velocity torques qd' C qd (no gravity, no friction)", default=False,
                 expand=False),
    QuantitySpec("P", lambda n, k, w: (n,), "", "P[i]", "joint torques/forces", expand=False),
    QuantitySpec("Cm", lambda n, k, w: (n, n), "", "Cm[i,j]",
                 "Coriolis matrix Cm = sum_k C[:, :, k] qd_k", expand=False,
                 option="coriolis_matrix"),
    QuantitySpec("T", lambda n, k, w: (3, 4), "", "T:<link>[r,c]",
                 "pose [R | p] of the link in the world frame", per_frame=True, carries=True,
                 option="frames"),
    QuantitySpec("J", lambda n, k, w: (6, n), "", "J:<link>[r,j]",
                 "Jacobian [v; w] of the link, LOCAL_WORLD_ALIGNED", per_frame=True,
                 carries=True, option="frames"),
    QuantitySpec("F", lambda n, k, w: (n,), "", "F[i]",
                 "joint friction torques Fv qd + Fc sign(qd) + Fo"),
    QuantitySpec("Y", lambda n, k, w: (n, w or 14 * n), "", "Y[i,c]",
                 "regressor: P = Y pi (standard parameters)", default=False, carries=True,
                 option="identification"),
    QuantitySpec("Yb", lambda n, k, w: (n, w), "", "Yb[i,a]",
                 "base regressor: P = Yb beta (base parameters)", default=False,
                 carries=True),
    QuantitySpec("com", lambda n, k, w: (3,), "", "com[r]",
                 "centre of mass in the world (base) frame", expand=False,
                 option="centroidal"),
    QuantitySpec("Jcom", lambda n, k, w: (3, n), "", "Jcom[r,j]",
                 "Jacobian of the centre of mass: d com/dt = Jcom qd", expand=False,
                 option="centroidal"),
    QuantitySpec("Ag", lambda n, k, w: (6, n), "", "Ag[r,j]",
                 "centroidal momentum map (linear, angular about com; world axes)",
                 expand=False, option="centroidal"),
    QuantitySpec("FD", lambda n, k, w: (n,), "", "FD[i]",
                 "forward dynamics qdd = H^-1 (tau - qd'C qd - hG - F)", default=False,
                 expand=False, option="forward_dynamics"),
    QuantitySpec("FDsigma", lambda n, k, w: (k,), "", "FDsigma[l]",
                 "closure reactions sigma of the constrained forward dynamics", default=False,
                 expand=False, option="forward_dynamics"),
    QuantitySpec("gamma", lambda n, k, w: (k,), "", "gamma[l]",
                 "closure bias acceleration gamma = (d/dt B') qd", default=False,
                 expand=False, option="forward_dynamics"),
    QuantitySpec("dP_dq", lambda n, k, w: (n, n), "", "dP_dq[i,j]",
                 "derivative of the joint torques dP_i/dq_j", expand=False,
                 option="derivatives"),
    QuantitySpec("dP_dqd", lambda n, k, w: (n, n), "", "dP_dqd[i,j]",
                 "derivative of the joint torques dP_i/dqd_j", expand=False,
                 option="derivatives"),
    QuantitySpec("dFD_dq", lambda n, k, w: (n, n), "", "dFD_dq[i,j]",
                 "derivative of the forward dynamics dqdd_i/dq_j = -H^-1 dP/dq at qdd = FD",
                 default=False, expand=False, option="derivatives"),
    QuantitySpec("dFD_dqd", lambda n, k, w: (n, n), "", "dFD_dqd[i,j]",
                 "derivative of the forward dynamics dqdd_i/dqd_j = -H^-1 dP/dqd",
                 default=False, expand=False, option="derivatives"),
    QuantitySpec("dFD_dtau", lambda n, k, w: (n, n), "", "dFD_dtau[i,j]",
                 "derivative of the forward dynamics dqdd_i/dtau_j = H^-1", default=False,
                 expand=False, option="derivatives"),
    QuantitySpec("dFDgamma_dq", lambda n, k, w: (k, n), "", "dFDgamma_dq[l,j]",
                 "closure rows of dFD_dq's right-hand side d(B' qdd + gamma)_l/dq_j",
                 default=False, expand=False, option="derivatives"),
    QuantitySpec("dFDgamma_dqd", lambda n, k, w: (k, n), "", "dFDgamma_dqd[l,j]",
                 "closure rows of dFD_dqd's right-hand side dgamma_l/dqd_j",
                 default=False, expand=False, option="derivatives"),
)}

BASE: tuple[str, ...] = ("H", "C", "G", "B", "P")  # the dynamic model, P = H q̈ + q̇ᵀCq̇ + hG + Bσ
ORDER: tuple[str, ...] = ("H", "C", "G", "B", "V", "P", "Cm", "F", "FD", "FDsigma", "gamma",
                          "dP_dq", "dP_dqd", "dFD_dq", "dFD_dqd", "dFD_dtau", "dFDgamma_dq",
                          "dFDgamma_dqd", "Y", "Yb",
                          "com", "Jcom", "Ag", "T", "J")
# the forward-dynamics family: values by the solve after the graph (their elements are
# right-hand sides; docs/DESIGN.md §6)
FD_FAMILY: tuple[str, ...] = ("FD", "FDsigma", "dFD_dq", "dFD_dqd", "dFD_dtau")
FD_DERIVATIVES: tuple[str, ...] = FD_FAMILY[2:]
# the closure rows of the dFD right-hand sides (closed chains), by derivative: read by the
# constrained solve, no output of their own (as B and gamma are to FD)
CLOSURE_ROWS: dict[str, str] = {"dFD_dq": "dFDgamma_dq", "dFD_dqd": "dFDgamma_dqd"}
FD_CLOSURE_ROWS: tuple[str, ...] = tuple(CLOSURE_ROWS.values())


def frame_names(link: str) -> tuple[str, str]:
    """The two quantities of one frame: ('T:<link>', 'J:<link>')."""
    return f"T:{link}", f"J:{link}"


def how_to_form(name: str) -> str:
    """What forms a quantity a model lacks, in a few words for a message ("form it with
    --coriolis-matrix"; Yb: "robosym base forms it"; B: "it has no closure")."""
    from robosym.core.options import FormOptions

    kind = kind_of(name)
    if kind == "V":
        return "V is computed from the stored quantities when printed or evaluated, not stored"
    if kind == "Yb":
        return "robosym base forms it, from a model formed with --identification"
    if kind in ("B", "gamma", "FDsigma"):
        return "it has no closure"
    option = SPECS[kind].option if kind in SPECS else ""
    flags = {f.name: f.metadata["flag"] for f in FormOptions.__dataclass_fields__.values()}
    if option in flags:
        extra = " --forward-dynamics" if kind.startswith("dFD") else ""
        return f"form it with {flags[option]}{extra}"
    if kind == "F":
        return "its joints have no friction"
    return "formed before it existed"


def kind_of(name: str) -> str:
    """'T:link3' -> 'T'; 'H' -> 'H'."""
    return name.split(":", 1)[0] if ":" in name else name


def link_of(name: str) -> str | None:
    """'T:link3' -> 'link3'; None for a quantity that is no frame's."""
    return name.split(":", 1)[1] if ":" in name else None


def spec(name: str) -> QuantitySpec:
    """The spec of a quantity name (InputError for an unknown one)."""
    s = SPECS.get(kind_of(name))
    if s is None or (s.per_frame != (":" in name)):
        raise InputError(f"unknown quantity {name!r}")
    return s


def is_quantity(name: str) -> bool:
    try:
        spec(name)
    except InputError:
        return False
    return True


def order_key(name: str) -> tuple[int, str]:
    """Sort key: the order of ORDER (H, C, G, B, V, P, Cm, F, FD, …), the frames in name
    order."""
    return ORDER.index(kind_of(name)), link_of(name) or ""


def shape(name: str, n: int, k: int, carried: int = 0) -> tuple[int, ...]:
    """The full array's shape (``carried``: the number the elements carry, Yb's width)."""
    return spec(name).shape(n, k, carried)


def carried(elements: Iterable[tuple[str, int]]) -> dict[str, int]:
    """{quantity: the number its elements carry in k} over (quantity, k) pairs, for the
    quantities that carry one (frames: the body; Yb: its width)."""
    out: dict[str, int] = {}
    for q, k in elements:
        if is_quantity(q) and spec(q).carries:
            out.setdefault(q, k)
    return out


def size(name: str, n: int, k: int, carried: int = 0) -> int:
    out = 1
    for d in shape(name, n, k, carried):
        out *= d
    return out


def index(name: str, i: int, j: int, k: int) -> tuple[int, ...]:
    """The array index of element position (i, j, k) (frames: (i, j); k is the body)."""
    return (i, j, k)[:spec(name).ndim]


def mirrors(name: str, i: int, j: int, k: int) -> list[tuple[int, int, int]]:
    """Every position (i, j, k) the stored element stands for (H: (i,j), (j,i); C:
    (i,j,k), (i,k,j); else itself)."""
    sym = spec(name).symmetric
    if sym == "ij":
        return sorted({(i, j, 0), (j, i, 0)})
    if sym == "jk":
        return sorted({(i, j, k), (i, k, j)})
    return [(i, j, k)]


def canonical(name: str, i: int, j: int, k: int) -> tuple[int, int, int]:
    """The stored position of (i, j, k): H with i <= j, C with j <= k."""
    sym = spec(name).symmetric
    if sym == "ij" and i > j:
        i, j = j, i
    if sym == "jk" and j > k:
        j, k = k, j
    return i, j, k


def positions(name: str, n: int, k: int, body: int = 0) -> list[tuple[int, int, int]]:
    """Every full-array position of the quantity as (i, j, k) (frames: k = ``body``; Yb:
    k = ``body`` = its width)."""
    fill = (body,) if spec(name).carries else (0, 0, 0)
    out = []
    for idx in itertools.product(*map(range, shape(name, n, k, body))):
        a, b, c = (*idx, *fill)[:3]
        out.append((a, b, c))
    return out


def flat(name: str, i: int, j: int, k: int, n: int, nk: int) -> int:
    """Row-major offset of position (i, j, k) in the quantity's array."""
    idx = index(name, i, j, k)
    shp = shape(name, n, nk, k)
    off = 0
    for x, d in zip(idx, shp, strict=True):
        off = off * d + x
    return off


def expected_count(name: str, n: int, k: int, carried: int = 0) -> int:
    """Number of distinct elements (stored ones plus structurally zero ones)."""
    sym = spec(name).symmetric
    if sym == "ij":
        return n * (n + 1) // 2
    if sym == "jk":
        return n * n * (n + 1) // 2
    return size(name, n, k, carried)


def element_name(name: str, i: int, j: int, k: int) -> str:
    """1-based name as people write it: H[1,2], C[1][2][3], G[1], Cm[1,2], T:link3[1,4]."""
    s = spec(name)
    if s.kind == "C":
        return f"C[{i + 1}][{j + 1}][{k + 1}]"
    idx = index(name, i, j, k)
    return f"{name}[{','.join(str(x + 1) for x in idx)}]"


def frames_of(names_and_bodies: Iterable[tuple[str, int]]) -> dict[str, int]:
    """{link name: 0-based body index} of the frame quantities among (quantity, k) pairs
    (the elements' quantity and k)."""
    out: dict[str, int] = {}
    for q, body in names_and_bodies:
        link = link_of(q)
        if link is not None:
            out.setdefault(link, body)
    return out


def resolve(text: str, frames: Mapping[str, int]) -> str:
    """The quantity a person named: 'h' -> 'H', 'cm' -> 'Cm', 'J:link3' or 'J:3' (the
    1-based body number) -> 'J:link3' (``frames``: link name -> 0-based body index of the
    model's frames).  InputError for anything else."""
    t = str(text).strip()
    if ":" not in t:
        for kind in ORDER:
            if not SPECS[kind].per_frame and t.upper() == kind.upper():
                return kind
        if t == "hG":
            return "G"
        raise InputError(f"unknown quantity {t!r}")
    kind, link = t.split(":", 1)
    kind = kind.strip().upper()
    link = link.strip()
    if kind not in SPECS or not SPECS[kind].per_frame:
        raise InputError(f"unknown quantity {t!r}")
    if link in frames:
        return f"{kind}:{link}"
    if link.isdigit():
        for name, body in frames.items():
            if body == int(link) - 1:
                return f"{kind}:{name}"
    have = ", ".join(sorted(frames)) or "none (form with --frame LINK)"
    raise InputError(f"the model has no frame {link!r}; its frames are: {have}")
