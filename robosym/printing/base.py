"""The printer base: what every language shares — the header object a printer needs
(:class:`PrintHeader`), the element positions of each quantity, and :class:`Printer`, which
chooses the reachable variables, names them and walks them in level order; a language is a
subclass that sets its syntax as class attributes (:mod:`robosym.printing.languages`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

from robosym.core import quantities as qty
from robosym.core.graph import (
    COMPUTED,
    CONSTANT,
    PARAMETER,
    CalculatingGraph,
    Element,
    compute_levels,
    reachable,
)
from robosym.core.model_info import ModelInfo
from robosym.core.opcount import OpCount, graph_cost
from robosym.errors import DatabaseError, InputError
from robosym.formation import fd_program as fdp
from robosym.passes.graph_choice import parse_element
from robosym.printing import fd_setup, schedule, velocity
from robosym.printing.names import (
    _INTERNAL,
    Namer,
    comment_safe,
    format_constant,
    function_name,
    message_safe,
)


@dataclass(frozen=True)
class PrintHeader:
    """What printing needs to know of the model besides its graph (no database).

    ``parameters``: nominal values by graph variable name; a parameter not listed takes the
    value stored in its graph variable."""

    name: str
    joint_names: Sequence[str]
    joint_kinds: Sequence[str]
    n: int
    n_constraints: int = 0
    parameters: Mapping[str, float | None] = field(default_factory=dict)
    nq: int | None = None  # length of q when not n (a floating base: n + 1)

    @classmethod
    def from_info(cls, info: ModelInfo) -> PrintHeader:
        return cls(info.name, list(info.joint_names), list(info.joint_kinds), info.n,
                   info.n_constraints, dict(info.options.get("parameters", {})), info.nq)

    @classmethod
    def from_mechanism(cls, mech: Any) -> PrintHeader:
        """The header of a :class:`robosym.core.mechanism.Mechanism` formed in memory (its
        coordinates: the joints less the mimic joints, :mod:`robosym.formation.mimic`)."""
        return cls(mech.name, list(mech.coordinate_names), list(mech.coordinate_kinds),
                   mech.n_coordinates, mech.n_constraints, {}, mech.nq)


@dataclass
class Statement:
    """One line of the computation: ``target = expr`` (``kind``: 'fn', 'temp', 'element',
    'copy', 'zero', 'input'; 'line': ``expr`` is the whole line)."""

    kind: str
    target: str
    expr: str
    note: str = ""  # the graph variable's database name and code


class Printer:
    """The language-independent part: which variables, in which order, under which names,
    and every expression with exactly the operators of the operation count.  Subclasses set
    the language's details as class attributes and write the frame around the body."""

    lang: ClassVar[str] = ""  # the language's name (--lang)
    suffix: ClassVar[str] = ""  # the printed file's suffix (run -o default: MODEL + suffix)
    comment: ClassVar[str] = "# {}"
    statement: ClassVar[str] = "{target} = {expr}"
    temp_statement: ClassVar[str] = "{target} = {expr}"
    indent: ClassVar[str] = ""
    sin: ClassVar[str] = "sin"
    cos: ClassVar[str] = "cos"
    q_input: ClassVar[str] = "q{i1}"      # how joint i's q appears inside sin()/cos()
    inputs: ClassVar[dict[str, str]] = {}  # kind -> read of the input (empty: a bare name)
    print_zeros: ClassVar[bool] = False     # zero elements written explicitly
    print_mirrors: ClassVar[bool] = True    # H[j,i] and C[i][k][j] written too

    line_comment: ClassVar[str] = "# {}"
    #: the language's fused multiply-add a·b + c ("{a}", "{b}", "{c}"; empty: none): a sum of
    #: products is printed as its chain, the same operations counted (docs/DESIGN.md §5)
    fma: ClassVar[str] = ""
    prints_fd: ClassVar[bool] = False       # the language prints the forward dynamics FD
    row_loops: ClassVar[bool] = False       # the derivatives' solves as loops (row_line)
    #: why ``batch=True`` (a function over a leading axis of states) is refused in this
    #: language; empty: the language prints one (C)
    no_batch: ClassVar[str] = "it has no batch form"

    def __init__(self, graph: CalculatingGraph, info: PrintHeader,
                 quantities: Sequence[str], name: str | None = None,
                 batch: bool = False) -> None:
        if batch:
            self.check_batch()
        self.batch = batch
        self.graph, self.info = graph, info
        self.n, self.nc = info.n, info.n_constraints
        self.nq = info.n if info.nq is None else info.nq
        self.chosen_name = None if name is None else function_name(name)
        self.partial: dict[str, set[tuple[int, int, int]]] = {}
        self.frames = qty.frames_of((e.quantity, e.k) for e in graph.elements)
        self.carried = qty.carried((e.quantity, e.k) for e in graph.elements)
        self.quantities = self._choose(quantities)
        # The velocity torques V are no stored quantity: their variables are added to the
        # graph in memory (robosym.printing.velocity), by the cheapest way beside the rest.
        self.derived: set[int] = set()
        self.v_way: str | None = None
        self.hidden: list[str] = []
        if "V" in self.quantities or "V" in self.partial:
            others = [e.code for e in graph.elements if self._prints(e)]
            vt = velocity.with_velocity_torques(graph, self.n, others)
            graph, self.graph, self.derived, self.v_way = vt.graph, vt.graph, vt.codes, vt.way
        # The forward dynamics (robosym.printing.fd_setup): outputs, internal arrays, solves.
        self.fd = bool(set(self.quantities) & set(qty.FD_FAMILY))
        self.fd_ops: list[fdp.Op] = []
        self.fd_ops2: list[fdp.Op] = []  # after the second stage (dFD_dq)
        if self.fd:
            self._check_fd()
            self.quantities, self.hidden = fd_setup.outputs_and_internals(
                self.quantities, self.nc, graph.elements)
        self.elements = sorted((e for e in graph.elements if self._prints(e)),
                               key=lambda e: (qty.order_key(e.quantity), e.i, e.j, e.k))
        roots = [e.code for e in self.elements]
        self.cost: OpCount = graph_cost(graph, roots)
        if self.fd:
            self.fd_ops, self.fd_ops2 = fd_setup.solve_programs(
                self.n, self.nc, self.quantities, graph.elements, self.elements, self.row_loops)
            self.cost = self.cost + fdp.program_cost(self.fd_ops + self.fd_ops2)
        self.live = reachable(graph, roots)
        self.by_code = graph.by_code()
        self.addends: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
        for a in graph.addends:
            if a.code in self.live:
                self.addends.setdefault(a.code, []).append((a.value, a.factors))
        levels = compute_levels(graph)
        self.order = sorted(self.live, key=lambda c: (levels.get(c, 0), c))
        self.order = schedule.line_order(self.order, self.elements, self.addends)
        # the second stage: what reads q̈ (dFD_dq's right-hand side, at q̈ := FD) or, for a
        # closed chain, σ (at σ := FDsigma)
        self.second: set[int] = set()
        if self.fd_ops2:
            for c in self.order:
                v = self.by_code[c]
                if v.input_kind in ("qdd", "sigma") or any(f in self.second for _, fs in
                                                self.addends.get(c, ()) for f in fs):
                    self.second.add(c)
            # and what only the second stage needs (computed after the solve, near its use)
            needed = reachable(graph, [e.code for e in self.elements
                                       if e.quantity not in
                                       ("dFD_dq", qty.CLOSURE_ROWS["dFD_dq"])])
            self.second |= {c for c in self.live - needed if self.by_code[c].type == COMPUTED}
        self.used_kinds = {self.by_code[c].input_kind for c in self.live
                           if c in self.by_code and self.by_code[c].type not in
                           (CONSTANT, PARAMETER, COMPUTED)}
        self._name_things()

    @classmethod
    def check_batch(cls) -> None:
        """InputError (one line) if the language has no batch form."""
        if cls.no_batch:
            raise InputError(f"--batch is not for --lang {cls.lang}: {cls.no_batch}")

    # -- choosing and naming ---------------------------------------------------------------

    def _prints(self, e: Element) -> bool:
        """Element ``e`` is printed (or computed for the forward dynamics)."""
        return (e.quantity in self.quantities or e.quantity in self.hidden) and (
            e.quantity not in self.partial or (e.i, e.j, e.k) in self.partial[e.quantity])

    def _choose(self, chosen: Sequence[str]) -> list[str]:
        """Whole quantities (``H``) and single elements (``H[1,2]``, as graph_choice reads
        them); an element's quantity is printed with only its chosen elements."""
        have = [q for q in qty.BASE if q != "B" or self.nc]
        if velocity.derivable(self.graph.elements):
            have.append("V")
        have = sorted({*have, *(e.quantity for e in self.graph.elements)}, key=qty.order_key)
        if not chosen:  # all the model has
            return [q for q in have if qty.spec(q).default]
        full: list[str] = []
        for item in chosen:
            text = str(item).strip()
            if "[" in text:
                Q, i, j, k = parse_element(text, self.n, self.frames)
                if Q == "B" and j >= self.nc:
                    raise InputError(f"bad element name {comment_safe(text)!r}: B has "
                                     f"{self.nc} column(s)")
            else:
                try:
                    Q = qty.resolve(text, self.frames)
                except InputError as exc:
                    raise InputError(f"{message_safe(str(exc))}; choose from "
                                     + ", ".join(comment_safe(q, 40) for q in have)
                                     + " or an element such as H[1,2]") from None
            if Q not in have:
                why = qty.how_to_form(Q)
                raise InputError(f"the model of {comment_safe(self.info.name)} has no "
                                 f"{comment_safe(Q)} ({why})")
            if "[" in text:
                self.partial.setdefault(Q, set()).add((i, j, k))
            elif Q not in full:
                full.append(Q)
        for Q in full:
            self.partial.pop(Q, None)
        return sorted((q for q in have if q in full or q in self.partial),
                      key=qty.order_key)

    def _check_fd(self) -> None:
        if set(self.quantities) - set(qty.FD_FAMILY) or set(self.partial) & set(qty.FD_FAMILY):
            raise InputError("the forward dynamics FD is printed alone and whole (its "
                             "function reads tau instead of qdd): print --quantity FD "
                             "(with its derivatives: --quantity FD,dFD_dq,dFD_dqd,dFD_dtau)")
        if not self.prints_fd:
            which = ", ".join(q for q in self.quantities if q in qty.FD_FAMILY)
            raise InputError(f"the forward dynamics ({which}) is not printed in {self.lang}")

    def _name_things(self) -> None:
        namer = Namer()
        if self.chosen_name is not None:
            namer.used.add(self.chosen_name)
            self.function_name = self.chosen_name
        else:
            self.function_name = namer.identifier(self.info.name, "model")
        # The arrays of the quantities: H, C, ... as they are; a frame's T_<link>, J_<link>.
        self.ident = {q: q if q in _INTERNAL else namer.identifier(q.replace(":", "_"), "F")
                      for q in [*self.quantities, *self.hidden]}
        self.parameters = [self.by_code[c] for c in sorted(self.live)
                           if c in self.by_code and self.by_code[c].type == PARAMETER]
        self.param_names = {v.code: namer.identifier(v.name, "p") for v in self.parameters}
        self.joint_names = [comment_safe(j, 40) for j in self.info.joint_names]
        # Element variables written straight into their element: one element, no other use.
        uses: dict[int, int] = {}
        for c in self.live:
            for _, fs in self.addends.get(c, ()):
                for f in set(fs):
                    uses[f] = uses.get(f, 0) + 1
        per_code: dict[int, list[Element]] = {}
        for e in self.elements:
            per_code.setdefault(e.code, []).append(e)
        self.element_of: dict[int, Element] = {
            c: es[0] for c, es in per_code.items()
            if len(es) == 1 and not uses.get(c) and self.by_code[c].type == COMPUTED}
        self.per_code = per_code
        self.names: dict[int, str] = {}
        t = 0
        mimic = 0  # mimic inputs SM1 = sin(k*q[i]), CM1 = cos(k*q[i]) (robosym.formation.mimic)
        for c in self.order:
            v = self.by_code[c]
            if v.type == PARAMETER:
                self.names[c] = self.param_names[c]
            elif v.type == CONSTANT:
                self.names[c] = self._constant(v.value or 0.0)
            elif v.input_kind in ("msin", "mcos"):
                mimic += 1
                self.names[c] = f"{'SM' if v.input_kind == 'msin' else 'CM'}{mimic}"
            elif v.type != COMPUTED:
                self.names[c] = self._input_name(v.input_kind, v.input_index)
            elif c not in self.element_of:
                t += 1
                self.names[c] = f"t{t}"

    @staticmethod
    def _input_name(kind: str | None, index: int | None) -> str:
        prefix = {"sin": "S", "cos": "C", "q": "q", "qd": "qd", "qdd": "qdd", "sigma": "sigma",
                  "sgn": "sgn", "tau": "tau"}
        if kind not in prefix or index is None:
            raise InputError(f"graph input of unknown kind {kind!r}; it cannot be printed")
        return f"{prefix[kind]}{index + 1}"

    def nominal(self, v: Any) -> float | None:
        """The nominal value of parameter variable ``v`` (the header's, else the stored)."""
        val = self.info.parameters.get(v.name, v.value)
        return None if val is None else float(val)

    def note(self, code: int) -> str:
        v = self.by_code[code]
        if code in self.derived:
            return f"{comment_safe(v.name, 40)} (derived for V, not stored)"
        return f"{comment_safe(v.name, 40)} (code {code})"

    @staticmethod
    def _constant(x: float) -> str:
        s = format_constant(x)
        return f"({s})" if s.startswith("-") else s

    # -- expressions -----------------------------------------------------------------------

    def expression(self, code: int) -> str:
        """Σ k·Πx of a computed variable with exactly its counted operators (with
        :attr:`fma`: each further product term t = y·z fused, fma(±y, z, the sum so far))."""
        terms = self.addends.get(code, [])
        if not terms:
            return "0.0"
        out = ""
        for pos, (k, fs) in enumerate(terms):
            names = [self.names[f] for f in fs]
            neg = math.copysign(1.0, k) < 0
            mag = abs(k)
            factors = names if mag == 1.0 and names else [format_constant(mag), *names]
            if pos == 0:
                out = ("-" if neg else "") + "*".join(factors)
            elif self.fma and len(factors) > 1:
                out = self.fma.format(a=("-" if neg else "") + "*".join(factors[:-1]),
                                      b=factors[-1], c=out)
            else:
                out += (" - " if neg else " + ") + "*".join(factors)
        return out

    def unused_inputs(self) -> list[str]:
        """The inputs of the fixed signature this model does not read."""
        used = set(self.used_kinds)
        if used & {"sin", "cos", "msin", "mcos"}:
            used.add("q")
        if "sgn" in used:
            used.add("qd")
        out = [a for a in self.input_names() if a not in used]
        if not self.parameters:
            out.append("param")
        return out

    def input_names(self) -> tuple[str, ...]:
        """The state inputs of the printed function: (q, qd, qdd, sigma), or (q, qd, tau)
        for the forward dynamics."""
        return ("q", "qd", "tau") if self.fd else ("q", "qd", "qdd", "sigma")

    def fd_ref(self, x: tuple[str, int, int]) -> str:
        """An operand of the unrolled solve: an H entry (the lower triangle, or its stored
        upper mirror where mirrors are not written), an FD entry, or a temporary E_k_i."""
        kind, i, j = x
        if kind.startswith("temp"):
            return f"E_{kind[4:]}{i + 1}_{j + 1}"
        if kind in ("FD", "FDsigma", "gamma"):
            return self.element_target(kind, i, 0, 0)
        if kind in (*qty.FD_DERIVATIVES, *qty.FD_CLOSURE_ROWS):
            return self.element_target(kind, i, j, 0)
        if kind == "R":  # the derivatives' constrained solve's local vector (k)
            return self.local_target("E_R", i, 0, 1)
        if kind == "B":
            return self.element_target("B", i, j, 0)
        if kind in ("Y", "S"):  # the constrained solve's local arrays, n × k and k × k
            return self.local_target(f"E_{kind}", i, j, self.nc)
        return self.element_target("H", i, j, 0) if self.print_mirrors else \
            self.element_target("H", j, i, 0)

    def fd_statements(self, ops: Sequence[fdp.Op] | None = None) -> list[Statement]:
        """The LTDL factorization H = LᵀDL in place and the solve of FD := H⁻¹ FD
        (:func:`robosym.formation.forward_dynamics.ltdl_program`), then the derivatives'
        column solves (``ops``: those lines instead)."""
        out = []
        for op in self.fd_ops if ops is None else ops:
            line = self.row_line(op) if op.width else None
            out += [Statement("line", "", line)] if line else [
                Statement("temp" if kind == "temp" else "element", t, e)
                for kind, t, e in fdp.render([op], self.fd_ref, self.fma)]
        return out

    def row_line(self, op: fdp.Op) -> str | None:
        """A row operation of the solves as one line (a loop), or None: one line per column."""
        return None

    def local_arrays(self) -> list[tuple[str, int, int]]:
        """(name, rows, columns) of the local arrays of the constrained solve."""
        if not (self.fd and self.nc):
            return []
        return [("E_Y", self.n, self.nc), ("E_S", self.nc, self.nc)] + (
            [("E_R", self.nc, 1)] if set(self.quantities) & set(qty.FD_DERIVATIVES) else [])

    def local_target(self, name: str, i: int, j: int, cols: int) -> str:
        return f"{name}[{i + 1},{j + 1}]"

    # -- language hooks --------------------------------------------------------------------

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        raise NotImplementedError

    def frame(self, header: list[str], body: list[str]) -> str:
        raise NotImplementedError

    # -- the body --------------------------------------------------------------------------

    def statements(self) -> list[Statement]:
        out = self.variable_statements([c for c in self.order if c not in self.second])
        out += self.zero_statements()
        if self.fd:
            out.extend(self.fd_statements())
        if self.second:  # q̈ := FD, the graph part that reads q̈, its column solves
            out += self.variable_statements([c for c in self.order if c in self.second])
            out.extend(self.fd_statements(self.fd_ops2))
        return out

    def q_read(self, index: int) -> str:
        """Joint ``index``'s q as the argument of sin()/cos()."""
        return self.q_input.format(i=index, i1=index + 1)

    def input_read(self, kind: str, index: int) -> str:
        if self.second and kind in ("qdd", "sigma"):  # the forward dynamics' second stage
            return self.element_target("FD" if kind == "qdd" else "FDsigma", index, 0, 0)
        return self.inputs[kind].format(i=index, i1=index + 1)

    def variable_statements(self, codes: Sequence[int]) -> list[Statement]:
        """The lines of the graph variables ``codes`` (level order)."""
        out: list[Statement] = []
        for c in codes:
            v = self.by_code[c]
            if v.type == COMPUTED:
                expr = self.expression(c)
                if c in self.element_of:
                    e = self.element_of[c]
                    out.append(Statement("element", self.element_target(e.quantity, e.i, e.j,
                                                                        e.k), expr, self.note(c)))
                    out.extend(self._mirror_statements(e))
                    continue
                out.append(Statement("temp", self.names[c], expr, self.note(c)))
            elif v.input_kind in ("sin", "cos") and v.input_index is not None:
                fn = self.sin if v.input_kind == "sin" else self.cos
                arg = self.q_read(v.input_index)
                out.append(Statement("fn", self.names[c], f"{fn}({arg})"))
            elif v.input_kind in ("msin", "mcos") and v.input_index is not None:
                fn = self.sin if v.input_kind == "msin" else self.cos
                arg = self.q_read(v.input_index)
                k = self._constant(float(v.value if v.value is not None else 1.0))
                out.append(Statement("fn", self.names[c], f"{fn}({k}*{arg})"))
            elif v.type not in (CONSTANT, PARAMETER) and (self.inputs or c in self.second):
                if v.input_kind is None or v.input_index is None:
                    raise DatabaseError(f"graph input {self.names[c]} has no kind or index")
                out.append(Statement("input", self.names[c],
                                     self.input_read(v.input_kind, v.input_index)))
            if c in self.per_code and c not in self.element_of:
                for e in self.per_code[c]:
                    out.append(Statement("element", self.element_target(
                        e.quantity, e.i, e.j, e.k), self.names[c]))
                    out.extend(self._mirror_statements(e))
        return out

    def zero_statements(self) -> list[Statement]:
        """The zero elements, written explicitly (``print_zeros``)."""
        out: list[Statement] = []
        if self.print_zeros:
            # compared by array index: FD's k (the parent) and a frame's k (the body) are no
            # array positions
            written = {(e.quantity, *qty.index(e.quantity, *m)) for e in self.elements
                       for m in qty.mirrors(e.quantity, e.i, e.j, e.k)}
            for q in self.quantities:
                if q in self.partial:  # only the chosen elements (zero: not in the graph)
                    positions = sorted({m for i, j, k in self.partial[q]
                                        for m in qty.mirrors(q, i, j, k)})
                else:
                    positions = qty.positions(q, self.n, self.nc, self.carried.get(q, 0))
                for pos in positions:
                    if (q, *qty.index(q, *pos)) not in written:
                        out.append(Statement("zero", self.element_target(q, *pos), "0.0"))
        return out

    def _mirror_statements(self, e: Element) -> list[Statement]:
        if not self.print_mirrors:
            return []
        first = (e.i, e.j, e.k)
        src = self.element_target(e.quantity, *first)
        return [Statement("copy", self.element_target(e.quantity, *m), src)
                for m in qty.mirrors(e.quantity, e.i, e.j, e.k) if m != first]

    def body_lines(self) -> list[str]:
        return self.statement_lines(self.statements())

    def statement_lines(self, statements: Sequence[Statement]) -> list[str]:
        lines = []
        for s in statements:
            tmpl = self.temp_statement if s.kind in ("temp", "fn", "input") else \
                "{expr}" if s.kind == "line" else self.statement
            line = self.indent + tmpl.format(target=s.target, expr=s.expr)
            if s.note:
                line += "  " + self.line_comment.format(s.note)
            lines.append(line)
        return lines

    # -- header ----------------------------------------------------------------------------

    def header_lines(self) -> list[str]:
        c = self.cost
        joints = ", ".join(f"{i + 1} {name} ({comment_safe(kind, 12)})" for i, (name, kind)
                           in enumerate(zip(self.joint_names, self.info.joint_kinds, strict=False)))
        lines = [
            f"model {comment_safe(self.info.name)}: dynamic model "
            "P = H(q) qdd + qd' C(q) qd + G(q) + B(q) sigma, printed by robosym",
            f"joints ({self.n}): {joints}",
        ]
        if self.nc:
            lines.append(f"closure constraints: {self.nc} (columns of B, reactions sigma)")
        if self.nq != self.n:
            lines.append(f"floating base (Pinocchio's free-flyer): q ({self.nq}) = base position "
                         "(3), base quaternion x y z w (q[3..6]), joints; qd, qdd "
                         f"({self.n}) = base twist in the base frame (linear, angular), joint "
                         "rates; S8 = sin q[7]")
        lines += ["quantities: " + ", ".join(comment_safe(q, 60) for q in self.quantities)]
        for q in self.partial:
            lines.append(f"{comment_safe(q, 60)}: only " + ", ".join(
                comment_safe(qty.element_name(q, *key), 80) for key in
                                                    sorted(self.partial[q]))
                         + " (and mirrors) are computed; the other entries are not written")
        if self.v_way is not None:
            lines.append("V = qd' C qd, the velocity torques (Pinocchio's nonLinearEffects - "
                         "G: no gravity, no friction), from "
                         f"{velocity.WAYS[self.v_way]}; its lines marked 'derived for V' are "
                         "not in the database")
        if self.fd:
            lines += fd_setup.header_lines(self.quantities, self.nc, len(self.fd_ops))
        lines += [
            f"operations: mul {c.mul}, add {c.add}, fn {c.fn}, total {c.total}"
            + (" (a division counts as a multiplication)" if self.fd else ""),
            "(S1 = sin q1, C1 = cos q1, qd1 = dq1/dt, qdd1 = d2q1/dt2, sigma1 = reaction 1"
            + (", sgn1 = sign(qd1) with sign(0) = 0)" if "sgn" in self.used_kinds else ")"),
            "each computed line names its database variable: graph_variable.name (code)",
        ]
        return lines

    def print(self) -> str:
        return self.frame(self.header_lines(), self.body_lines())

    def commented(self, lines: Sequence[str]) -> list[str]:
        return [self.comment.format(line) for line in lines]


