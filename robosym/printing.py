"""model_print: the calculating graph printed as text, Python (NumPy), C99, a SymPy module,
a MATLAB/Octave function file or a C++/Eigen header.

Only the variables reachable from the chosen elements are printed, in level order, each
computed once.  A computed variable that is one element's value and no other variable's
factor is written straight into that element; every other computed variable is a temporary
``t1, t2, ...``; every computed line ends with a comment naming its database variable
(``graph_variable.name`` and ``code``).  Every printed function has one signature per
language whatever the model reads: C ``NAME(q, qd, qdd, sigma, param, outputs...)`` (inputs
not read are ``(void)``-ed and may be NULL), Python ``NAME(q, qd=None, qdd=None, sigma=None,
params=None)``.  Constants are printed by :func:`format_constant`.
The inputs are S1 = sin q1, C1 = cos q1, qᵢ of a prismatic joint, q̇ᵢ
(``qd1``), q̈ᵢ (``qdd1``), σₗ (``sigma1``) and the parameters.

Every expression is printed as the graph stores it, Y = Σ kᵢ · Π xⱼ, so that the printed
operators are exactly the operation count of :func:`robosym.opcount.graph_cost` (docs/DESIGN.md
section 5): one ``*`` per factor beyond the first, one more for a coefficient |k| ≠ 1, one
``+``/``-`` per addend beyond the first (a leading unary minus is free), one ``sin``/``cos``
call per sin/cos input used.  The code between the ``begin computation`` and ``end
computation`` comments holds exactly those operators; the header states the count.

Names that come from the mechanism file (model, joints, parameters) are never printed raw:
:class:`Namer` makes them ASCII identifiers that are no keyword, builtin or generated name of
any printed language, unique after sanitising; comments get :func:`comment_safe` text.
"""

from __future__ import annotations

import builtins
import keyword
import math
import re
import unicodedata
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

from sqlalchemy.orm import Session

from robosym import quantities as qty
from robosym import store
from robosym.errors import InputError
from robosym.graph import (
    COMPUTED,
    CONSTANT,
    PARAMETER,
    CalculatingGraph,
    Element,
    compute_levels,
    reachable,
)
from robosym.opcount import OpCount, graph_cost
from robosym.passes.graph_choice import parse_element

LANGUAGES = ("text", "python", "c", "sympy", "matlab", "cpp")


def _words(text: str) -> list[str]:
    return text.split()


_C_KEYWORDS = _words("""auto break case char const continue default do double else enum
extern float for goto if inline int long register restrict return short signed sizeof static
struct switch typedef union unsigned void volatile while _Bool _Complex _Imaginary bool true
false NULL asm typeof main""")
# Names of the C library (math.h, stdlib.h, string.h, stdio.h) that gcc knows as builtins or
# macros: a function or local of that name would clash with <math.h> or a builtin.
_C_LIBRARY = set(_words("""abort abs atexit atof atoi atol calloc div exit free getenv labs
malloc qsort rand realloc srand strtod strtol system memchr memcmp memcpy memmove memset strcat
strchr strcmp strcpy strlen strncat strncmp strncpy strrchr strstr printf fprintf sprintf
snprintf puts putchar scanf fopen fclose fputs errno assert offsetof stdin stdout stderr EOF
HUGE_VAL HUGE_VALF HUGE_VALL INFINITY NAN MATH_ERRNO MATH_ERREXCEPT math_errhandling
fpclassify isfinite isinf isnan isnormal signbit isgreater isgreaterequal isless islessequal
islessgreater isunordered float_t double_t linux unix i386 param"""))
for _f in _words("""acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp
exp2 expm1 frexp ldexp log log10 log1p log2 logb ilogb modf scalbn scalbln cbrt fabs hypot pow
sqrt erf erfc lgamma tgamma ceil floor nearbyint rint lrint llrint round lround llround trunc
fmod remainder remquo copysign nan nextafter nexttoward fdim fmax fmin fma gamma j0 j1 jn y0 y1
yn sincos exp10 pow10 significand drem"""):
    _C_LIBRARY.update((_f, _f + "f", _f + "l"))

_CPP_KEYWORDS = _words("""alignas alignof and and_eq bitand bitor catch char8_t char16_t
char32_t class compl concept consteval constexpr constinit const_cast co_await co_return
co_yield decltype delete dynamic_cast explicit export final friend import module mutable
namespace new noexcept not not_eq nullptr operator or or_eq override private protected public
reinterpret_cast requires static_assert static_cast template this thread_local throw try
typeid typename using virtual wchar_t xor xor_eq std Eigen array""")
# MATLAB / Octave keywords and the functions the printed .m file calls.
_MATLAB_NAMES = _words("""function end endfunction if elseif else endif for endfor parfor
while endwhile do until switch case otherwise endswitch try catch end_try_catch
unwind_protect unwind_protect_cleanup end_unwind_protect break continue return global
persistent spmd classdef methods properties events enumeration zeros nargin nargout isempty
numel error pi eps Inf NaN ans size reshape varargin varargout""")
# Names the printed code itself uses (inputs, outputs, module constants, helpers).
_INTERNAL = {"q", "qd", "qdd", "sigma", "param", "params", "H", "C", "G", "B", "P", "Cm", "np",
             "numpy", "PARAMETERS", "N_JOINTS", "N_CONSTRAINTS", "value", "given", "missing",
             "unknown", "shape", "out", "sin", "cos", "sympy", "Symbol", "Matrix", "Ci",
             "key"}
_RESERVED = (set(_C_KEYWORDS) | _C_LIBRARY | set(keyword.kwlist) | set(keyword.softkwlist)
             | set(dir(builtins)) | set(_CPP_KEYWORDS) | set(_MATLAB_NAMES) | _INTERNAL)
_GENERATED = re.compile(r"(S|C|SM|CM|q|qd|qdd|sigma|t)[0-9]+|(FP|M|E)_.*|_.*|.*__.*", re.ASCII)


def _ascii_word(name: str) -> str:
    s = unicodedata.normalize("NFKD", str(name))
    s = s.encode("ascii", "ignore").decode("ascii")
    s = re.sub(r"[^A-Za-z0-9_]", "_", s)
    s = re.sub(r"_+", "_", s).strip("_")
    return s


class Namer:
    """Safe, unique identifiers for names from a mechanism file."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def identifier(self, name: str, fallback: str = "x") -> str:
        s = _ascii_word(name)[:60].rstrip("_") or fallback
        if s[0].isdigit():
            s = f"{fallback}_{s}"
        if s in _RESERVED or _GENERATED.fullmatch(s):
            s = f"{s}_"
        base, k = s, 2
        while s in self.used or s in _RESERVED or _GENERATED.fullmatch(s):
            s = f"{base}{k}"
            k += 1
        self.used.add(s)
        return s


def comment_safe(text: str, limit: int = 80) -> str:
    """Text that can sit inside any comment of any printed language: printable ASCII without
    comment delimiters, backslashes, question marks (C trigraphs) or line breaks."""
    s = unicodedata.normalize("NFKD", str(text)).encode("ascii", "ignore").decode("ascii")
    s = re.sub(r"[^A-Za-z0-9 _.,:;=+\-()\[\]{}<>!@#$%^&|~]", "_", s)
    s = s.replace("*/", "_").replace("/*", "_")
    return s[:limit]


def format_constant(x: float) -> str:
    """The shortest decimal literal within 1e-14 relative of ``x`` (0.18 for
    0.18000000000000002, 0.0001 for 9.999999999997511e-05), valid in Python and C, never
    longer than ``repr(x)``; exact zeros stay exact.  Raises InputError for NaN or infinity."""
    x = float(x)
    if not math.isfinite(x):
        raise InputError(f"the graph holds a non-finite number {x!r}; it cannot be printed")
    best = repr(x)
    for digits in range(1, 18):
        y = float(f"{x:.{digits}g}")
        if abs(y - x) <= 1e-14 * abs(x):
            s = repr(y)
            if len(s) < len(best):
                best = s
            break
    if "e" not in best and "." not in best and "n" not in best:
        best += ".0"
    return best


number = format_constant  # the name used before format_constant


def _flat(q: str, i: int, j: int, k: int, n: int, nc: int) -> int:
    return qty.flat(q, i, j, k, n, nc)


def _element_name(q: str, i: int, j: int, k: int) -> str:
    """1-based name of an element as graph_choice reads it: H[1,2], C[1][2][3], G[1]."""
    return qty.element_name(q, i, j, k)


def _shape(q: str, n: int, nc: int) -> tuple[int, ...]:
    return qty.shape(q, n, nc)


def _mirrors(e: Element) -> list[tuple[int, int, int]]:
    """Every full-array position (i, j, k) the stored element stands for."""
    return qty.mirrors(e.quantity, e.i, e.j, e.k)


def _positions(q: str, n: int, nc: int, body: int = 0) -> list[tuple[int, int, int]]:
    return qty.positions(q, n, nc, body)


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

    @classmethod
    def from_info(cls, info: store.ModelInfo) -> PrintHeader:
        return cls(info.name, list(info.joint_names), list(info.joint_kinds), info.n,
                   info.n_constraints, dict(info.options.get("parameters", {})))

    @classmethod
    def from_mechanism(cls, mech: Any) -> PrintHeader:
        """The header of a :class:`robosym.mechanism.Mechanism` formed in memory (its
        coordinates: the joints less the mimic joints, :mod:`robosym.mimic`)."""
        return cls(mech.name, list(mech.coordinate_names), list(mech.coordinate_kinds),
                   mech.n_coordinates, mech.n_constraints, {})


_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*", re.ASCII)


def function_name(name: str) -> str:
    """``name`` checked as the printed function's name: an ASCII identifier of C and Python
    that is no keyword, library or generated name of the printed code."""
    s = str(name)
    if not _IDENTIFIER.fullmatch(s) or len(s) > 60:
        raise InputError(f"function name {comment_safe(s, 40)!r} is not an identifier: use "
                         "letters, digits and _ (a letter first, at most 60)")
    if s in _RESERVED or _GENERATED.fullmatch(s):
        raise InputError(f"function name {s!r} is reserved (a C or Python keyword, a library "
                         "name or a name the printed code uses); choose another")
    return s


@dataclass
class Statement:
    """One line of the computation: ``target = expr`` (``kind``: 'fn', 'temp', 'element',
    'copy', 'zero', 'input')."""

    kind: str
    target: str
    expr: str
    note: str = ""  # the graph variable's database name and code


class Printer:
    """The language-independent part: which variables, in which order, under which names,
    and every expression with exactly the operators of the operation count.  Subclasses set
    the language's details as class attributes and write the frame around the body."""

    lang: ClassVar[str] = ""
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

    def __init__(self, graph: CalculatingGraph, info: PrintHeader,
                 quantities: Sequence[str], name: str | None = None) -> None:
        self.graph, self.info = graph, info
        self.n, self.nc = info.n, info.n_constraints
        self.chosen_name = None if name is None else function_name(name)
        self.partial: dict[str, set[tuple[int, int, int]]] = {}
        self.frames = qty.frames_of((e.quantity, e.k) for e in graph.elements)
        self.quantities = self._choose(quantities)
        self.elements = sorted(
            (e for e in graph.elements if e.quantity in self.quantities
             and (e.quantity not in self.partial
                  or (e.i, e.j, e.k) in self.partial[e.quantity])),
            key=lambda e: (qty.order_key(e.quantity), e.i, e.j, e.k))
        roots = [e.code for e in self.elements]
        self.cost: OpCount = graph_cost(graph, roots)
        self.live = reachable(graph, roots)
        self.by_code = graph.by_code()
        self.addends: dict[int, list[tuple[float, tuple[int, ...]]]] = {}
        for a in graph.addends:
            if a.code in self.live:
                self.addends.setdefault(a.code, []).append((a.value, a.factors))
        levels = compute_levels(graph)
        self.order = sorted(self.live, key=lambda c: (levels.get(c, 0), c))
        self.used_kinds = {self.by_code[c].input_kind for c in self.live
                           if c in self.by_code and self.by_code[c].type not in
                           (CONSTANT, PARAMETER, COMPUTED)}
        self._name_things()

    # -- choosing and naming ---------------------------------------------------------------

    def _choose(self, chosen: Sequence[str]) -> list[str]:
        """Whole quantities (``H``) and single elements (``H[1,2]``, as graph_choice reads
        them); an element's quantity is printed with only its chosen elements."""
        have = [q for q in qty.BASE if q != "B" or self.nc]
        have += sorted({e.quantity for e in self.graph.elements} - set(have),
                       key=qty.order_key)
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
                    raise InputError(f"{comment_safe(str(exc), 200)}; choose from "
                                     + ", ".join(comment_safe(q, 40) for q in have)
                                     + " or an element such as H[1,2]") from None
            if Q not in have:
                why = "it has no closure" if Q == "B" else "formed before it existed"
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

    def _name_things(self) -> None:
        namer = Namer()
        if self.chosen_name is not None:
            namer.used.add(self.chosen_name)
            self.function_name = self.chosen_name
        else:
            self.function_name = namer.identifier(self.info.name, "model")
        # The arrays of the quantities: H, C, ... as they are; a frame's T_<link>, J_<link>.
        self.ident = {q: q if q in _INTERNAL else namer.identifier(q.replace(":", "_"), "F")
                      for q in self.quantities}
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
        mimic = 0  # mimic inputs SM1 = sin(k*q[i]), CM1 = cos(k*q[i]) (robosym.mimic)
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
        prefix = {"sin": "S", "cos": "C", "q": "q", "qd": "qd", "qdd": "qdd", "sigma": "sigma"}
        if kind not in prefix or index is None:
            raise InputError(f"graph input of unknown kind {kind!r}; it cannot be printed")
        return f"{prefix[kind]}{index + 1}"

    def nominal(self, v: Any) -> float | None:
        """The nominal value of parameter variable ``v`` (the header's, else the stored)."""
        val = self.info.parameters.get(v.name, v.value)
        return None if val is None else float(val)

    def note(self, code: int) -> str:
        v = self.by_code[code]
        return f"{comment_safe(v.name, 40)} (code {code})"

    @staticmethod
    def _constant(x: float) -> str:
        s = format_constant(x)
        return f"({s})" if s.startswith("-") else s

    # -- expressions -----------------------------------------------------------------------

    def expression(self, code: int) -> str:
        """Σ k·Πx of a computed variable with exactly its counted operators."""
        terms = self.addends.get(code, [])
        if not terms:
            return "0.0"
        out = []
        for pos, (k, fs) in enumerate(terms):
            names = [self.names[f] for f in fs]
            neg = math.copysign(1.0, k) < 0
            mag = abs(k)
            if not names:
                body = format_constant(mag)
            elif mag == 1.0:
                body = "*".join(names)
            else:
                body = "*".join([format_constant(mag), *names])
            if pos == 0:
                out.append(("-" if neg else "") + body)
            else:
                out.append((" - " if neg else " + ") + body)
        return "".join(out)

    def unused_inputs(self) -> list[str]:
        """The inputs of the fixed signature this model does not read."""
        used = set(self.used_kinds)
        if used & {"sin", "cos", "msin", "mcos"}:
            used.add("q")
        out = [a for a in ("q", "qd", "qdd", "sigma") if a not in used]
        if not self.parameters:
            out.append("param")
        return out

    # -- language hooks --------------------------------------------------------------------

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        raise NotImplementedError

    def input_read(self, kind: str, index: int) -> str:
        return self.inputs[kind].format(i=index, i1=index + 1)

    def frame(self, header: list[str], body: list[str]) -> str:
        raise NotImplementedError

    # -- the body --------------------------------------------------------------------------

    def statements(self) -> list[Statement]:
        out: list[Statement] = []
        for c in self.order:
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
                arg = self.q_input.format(i=v.input_index, i1=v.input_index + 1)
                out.append(Statement("fn", self.names[c], f"{fn}({arg})"))
            elif v.input_kind in ("msin", "mcos") and v.input_index is not None:
                fn = self.sin if v.input_kind == "msin" else self.cos
                arg = self.q_input.format(i=v.input_index, i1=v.input_index + 1)
                k = self._constant(float(v.value if v.value is not None else 1.0))
                out.append(Statement("fn", self.names[c], f"{fn}({k}*{arg})"))
            elif v.type not in (CONSTANT, PARAMETER) and self.inputs:
                assert v.input_kind is not None and v.input_index is not None
                out.append(Statement("input", self.names[c],
                                     self.input_read(v.input_kind, v.input_index)))
            if c in self.per_code and c not in self.element_of:
                for e in self.per_code[c]:
                    out.append(Statement("element", self.element_target(
                        e.quantity, e.i, e.j, e.k), self.names[c]))
                    out.extend(self._mirror_statements(e))
        if self.print_zeros:
            written = {(e.quantity, *m) for e in self.elements for m in _mirrors(e)}
            for q in self.quantities:
                if q in self.partial:  # only the chosen elements (zero: not in the graph)
                    positions = sorted({m for i, j, k in self.partial[q]
                                        for m in _mirrors(Element(q, i, j, k, 0))})
                else:
                    positions = _positions(q, self.n, self.nc, self.frames.get(
                        qty.link_of(q) or "", 0))
                for pos in positions:
                    if (q, *pos) not in written:
                        out.append(Statement("zero", self.element_target(q, *pos), "0.0"))
        return out

    def _mirror_statements(self, e: Element) -> list[Statement]:
        if not self.print_mirrors:
            return []
        first = (e.i, e.j, e.k)
        src = self.element_target(e.quantity, *first)
        return [Statement("copy", self.element_target(e.quantity, *m), src)
                for m in _mirrors(e) if m != first]

    def body_lines(self) -> list[str]:
        lines = []
        for s in self.statements():
            tmpl = self.temp_statement if s.kind in ("temp", "fn", "input") else self.statement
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
        lines += ["quantities: " + ", ".join(comment_safe(q, 60) for q in self.quantities)]
        for q in self.partial:
            lines.append(f"{comment_safe(q, 60)}: only " + ", ".join(
                comment_safe(_element_name(q, *key), 80) for key in
                                                    sorted(self.partial[q]))
                         + " (and mirrors) are computed; the other entries are not written")
        lines += [
            f"operations: mul {c.mul}, add {c.add}, fn {c.fn}, total {c.total}",
            "(S1 = sin q1, C1 = cos q1, qd1 = dq1/dt, qdd1 = d2q1/dt2, sigma1 = reaction 1)",
            "each computed line names its database variable: graph_variable.name (code)",
        ]
        return lines

    def print(self) -> str:
        return self.frame(self.header_lines(), self.body_lines())

    def commented(self, lines: Sequence[str]) -> list[str]:
        return [self.comment.format(line) for line in lines]


class TextPrinter(Printer):
    """The model as the paper prints it: assignments in level order, 1-based elements."""

    lang = "text"
    print_mirrors = False

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        return _element_name(q, i, j, k) if ":" not in q else comment_safe(
            _element_name(q, i, j, k), 260)

    def header_lines(self) -> list[str]:
        lines = super().header_lines()
        if self.parameters:
            lines.append("parameters: " + ", ".join(
                f"{self.param_names[v.code]} = "
                + ("(no value)" if self.nominal(v) is None
                   else format_constant(self.nominal(v)))  # type: ignore[arg-type]
                for v in self.parameters))
        lines.append("H[i,j] = H[j,i] and C[i][j][k] = C[i][k][j]; elements not listed are 0")
        return lines

    def frame(self, header: list[str], body: list[str]) -> str:
        out = [*self.commented(header), "", "# begin computation", *body]
        out += ["# end computation", ""]
        return "\n".join(out)


class PythonPrinter(Printer):
    """A module that needs only NumPy; the function is vectorised over leading batch axes."""

    lang = "python"
    indent = "    "
    sin, cos = "np.sin", "np.cos"
    q_input = "q[..., {i}]"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q[..., {i}]", "qd": "qd[..., {i}]", "qdd": "qdd[..., {i}]",
        "sigma": "sigma[..., {i}]"}

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        idx = qty.index(q, i, j, k)
        return f"{self.ident[q]}[..., {', '.join(str(x) for x in idx)}]"

    def frame(self, header: list[str], body: list[str]) -> str:
        f, n, nc = self.function_name, self.n, self.nc
        unused = self.unused_inputs()
        out = [*self.commented(header), "", "import numpy as np", ""]
        out.append(f"N_JOINTS = {n}")
        out.append(f"N_CONSTRAINTS = {nc}")
        out.append("PARAMETERS = {")
        for v in self.parameters:
            nom = self.nominal(v)
            out.append(f"    {v.name!r}: {'None' if nom is None else format_constant(nom)},")
        out.append("}")
        out += ["", "", f"def {f}(q, qd=None, qdd=None, sigma=None, params=None):"]
        example = (f"{f}(q, qd=qd, qdd=qdd" + (", sigma=sigma" if nc else "")
                   + (", params={name: value}" if self.parameters else "") + ")")
        ignored = [a if a != "param" else "params" for a in unused]
        out += [
            f'    """Quantities {", ".join(comment_safe(q, 60) for q in self.quantities)} of the '
            "model; call as",
            "",
            f"        out = {example}",
            "",
            "    q, qd, qdd have shape (..., N_JOINTS), sigma (..., N_CONSTRAINTS); qd, qdd and",
            "    sigma default to zeros; params (keys as in PARAMETERS) overrides the nominal",
            "    PARAMETERS.  The signature is the same for every model"
            + (f"; this one ignores {', '.join(ignored)}." if ignored else "."),
            "    Returns a dict of arrays with the leading shape of q.",
            '    """',
            "    q = np.asarray(q, dtype=float)",
        ]
        for a, width in (("qd", "N_JOINTS"), ("qdd", "N_JOINTS"), ("sigma", "N_CONSTRAINTS")):
            if a not in unused:
                out.append(f"    {a} = np.zeros(q.shape[:-1] + ({width},)) if {a} is None "
                           f"else np.asarray({a}, dtype=float)")
        out += [
            "    given = dict(params or {})",
            "    unknown = sorted(set(given) - set(PARAMETERS))",
            "    if unknown:",
            "        raise ValueError('unknown parameter ' + repr(unknown[0]))",
        ]
        if self.parameters:
            out += [
                "    value = {**PARAMETERS, **given}",
                "    missing = sorted(k for k, v in value.items() if v is None)",
                "    if missing:",
                "        raise ValueError('parameter ' + repr(missing[0]) + ' has no value')",
            ]
            for v in self.parameters:
                out.append(f"    {self.param_names[v.code]} = np.asarray(value[{v.name!r}], "
                           "dtype=float)")
        for q in self.quantities:
            shape = "".join(f"{d}, " for d in _shape(q, n, nc))
            out.append(f"    {self.ident[q]} = np.zeros(q.shape[:-1] + ({shape.rstrip()}))")
        out += ["    # begin computation", *body, "    # end computation"]
        out.append("    return {" + ", ".join(f"{q!r}: {self.ident[q]}"
                                          for q in self.quantities) + "}")
        return "\n".join(out) + "\n"


class CPrinter(Printer):
    """One self-contained C99 function; arrays row-major, outputs filled entirely."""

    lang = "c"
    comment = " * {}"
    line_comment = "/* {} */"
    statement = "{target} = {expr};"
    temp_statement = "const double {target} = {expr};"
    indent = "    "
    q_input = "q[{i}]"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q[{i}]", "qd": "qd[{i}]", "qdd": "qdd[{i}]", "sigma": "sigma[{i}]"}
    print_zeros = True

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        return f"{self.ident[q]}[{_flat(q, i, j, k, self.n, self.nc)}]"

    def _arguments(self) -> list[tuple[str, str]]:
        """The one signature of every printed model: all inputs, then the chosen outputs."""
        args = [("const double *", a) for a in ("q", "qd", "qdd", "sigma", "param")]
        args += [("double *", self.ident[q]) for q in self.quantities]
        return args

    def signature(self) -> str:
        return (f"void {self.function_name}("
                + ", ".join(f"{t}{a}" for t, a in self._arguments()) + ")")

    def header_lines(self) -> list[str]:
        n, nc = self.n, self.nc
        sizes = {"q": n, "qd": n, "qdd": n, "sigma": nc, "param": len(self.parameters)}
        sizes.update({self.ident[q]: qty.size(q, n, nc) for q in self.quantities})
        lines = [*super().header_lines(), "", self.signature() + ";", ""]
        lines.append("array lengths: " + ", ".join(
            f"{a}[{sizes[a]}]" for _, a in self._arguments()))
        unused = self.unused_inputs()
        if unused:
            lines.append("not read by this model (may be NULL): " + ", ".join(unused))
        lines.append("row-major: H[i*n+j], C[(i*n+j)*n+k], B[i*k+j] (0-based, n = "
                     f"{n}{f', k = {nc}' if nc else ''}); H symmetric, C[i][j][k] = C[i][k][j]")
        for pos, v in enumerate(self.parameters):
            nom = self.nominal(v)
            nominal = "no nominal value" if nom is None else f"nominal {format_constant(nom)}"
            ident = self.param_names[v.code]
            if comment_safe(v.name, 40) != ident:
                nominal += f"; named {comment_safe(v.name, 40)} in the model"
            lines.append(f"param[{pos}] = {ident} ({nominal})")
        return lines

    def frame(self, header: list[str], body: list[str]) -> str:
        out = ["/*", *self.commented(header), " */", "", "#include <math.h>", ""]
        out += [self.signature(), "{"]
        for a in self.unused_inputs():
            out.append(f"    (void){a};")
        for pos, v in enumerate(self.parameters):
            out.append(f"    const double {self.param_names[v.code]} = param[{pos}];")
        out += ["    /* begin computation */", *body, "    /* end computation */", "}", ""]
        return "\n".join(out)


class SympyPrinter(Printer):
    """A Python module that builds the quantities as SymPy matrices of the symbols q1..qn
    (sin/cos of them), qd1.., qdd1.., sigma1.. and the parameters (by their names)."""

    lang = "sympy"
    indent = "    "
    sin, cos = "sympy.sin", "sympy.cos"

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        if q == "C":
            return f"C[{i}][{j}, {k}]"
        return f"{q}[{i}, {j if q in ('H', 'B') else 0}]"

    def symbol_names(self) -> list[str]:
        """The inputs the chosen quantities read, as symbol names (q1, qd2, sigma1, ...)."""
        kinds = {"sin": "q", "cos": "q", "q": "q", "qd": "qd", "qdd": "qdd", "sigma": "sigma"}
        used = {(kinds[self.by_code[c].input_kind], self.by_code[c].input_index)
                for c in self.live if self.by_code[c].type not in (CONSTANT, PARAMETER,
                                                                   COMPUTED)}
        order = ("q", "qd", "qdd", "sigma")
        return [f"{kind}{i + 1}" for kind, i in sorted(used, key=lambda u: (order.index(u[0]),
                                                                             u[1]))]

    def parameter_symbols(self) -> dict[int, str]:
        """The symbol name of each parameter: its name in the model, unless that is the name
        of an input symbol (q1, qd2, ...) or two names would clash; then the identifiers."""
        raw = {v.code: str(v.name) for v in self.parameters}
        inputs = re.compile(r"(q|qd|qdd|sigma)[0-9]+", re.ASCII)
        if (len(set(raw.values())) == len(raw)
                and not any(inputs.fullmatch(x) for x in raw.values())):
            return raw
        return dict(self.param_names)

    def frame(self, header: list[str], body: list[str]) -> str:
        f, n, nc = self.function_name, self.n, self.nc
        out = [*self.commented(header), "", "import sympy", ""]
        out += [f"N_JOINTS = {n}", f"N_CONSTRAINTS = {nc}", "PARAMETERS = {"]
        symbols = self.parameter_symbols()
        for v in self.parameters:
            nom = self.nominal(v)
            out.append(f"    {symbols[v.code]!r}: "
                       f"{'None' if nom is None else format_constant(nom)},")
        out += ["}", "", "", f"def {f}():"]
        out += [
            f'    """Quantities {", ".join(self.quantities)} of the model as SymPy matrices:',
            "    {'H': n x n, 'C': list of n n x n (C[i][j, k]), 'G': n x 1, 'B': n x k,",
            "    'P': n x 1} (the chosen ones), of the real symbols q1..qn, qd1.., qdd1..,",
            "    sigma1.. and the parameters (symbols named as the keys of PARAMETERS, whose",
            "    values are the nominal ones).  Nothing is expanded; use sympy.diff, .subs,",
            "    sympy.simplify or sympy.lambdify on the result.",
            '    """',
        ]
        for s in self.symbol_names():
            out.append(f"    {s} = sympy.Symbol({s!r}, real=True)")
        for v in self.parameters:
            out.append(f"    {self.param_names[v.code]} = sympy.Symbol({symbols[v.code]!r}, "
                       "real=True)")
        for q in self.quantities:
            if q == "C":
                out.append(f"    C = [sympy.zeros({n}, {n}) for _ in range({n})]")
            else:
                rows, cols = (*_shape(q, n, nc), 1)[:2]
                out.append(f"    {q} = sympy.zeros({rows}, {cols})")
        out += ["    # begin computation", *body, "    # end computation"]
        out.append("    return {" + ", ".join(f"{q!r}: {q}" for q in self.quantities) + "}")
        out += ["", "", 'if __name__ == "__main__":', f"    for key, value in {f}().items():",
                "        print(key, '=', value)"]
        return "\n".join(out) + "\n"


class MatlabPrinter(Printer):
    """One MATLAB / Octave function file NAME.m: vectors in, matrices out, 1-based; C is an
    n x n x n array."""

    lang = "matlab"
    comment = "% {}"
    line_comment = "% {}"
    statement = "{target} = {expr};"
    temp_statement = "{target} = {expr};"
    indent = "  "
    q_input = "q({i1})"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q({i1})", "qd": "qd({i1})", "qdd": "qdd({i1})", "sigma": "sigma({i1})"}

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        idx = {"H": (i, j), "B": (i, j), "C": (i, j, k)}.get(q, (i,))
        return f"{q}({', '.join(str(x + 1) for x in idx)})"

    def signature(self) -> str:
        return (f"function [{', '.join(self.quantities)}] = {self.function_name}"
                "(q, qd, qdd, sigma, param)")

    def header_lines(self) -> list[str]:
        n, nc = self.n, self.nc
        sizes = {"q": n, "qd": n, "qdd": n, "sigma": nc, "param": len(self.parameters)}
        shapes = {"H": f"{n} x {n}", "C": f"{n} x {n} x {n}, C(i, j, k) = C(i, k, j)",
                  "G": f"{n} x 1", "B": f"{n} x {nc}", "P": f"{n} x 1"}
        lines = [*super().header_lines(), "",
                 "inputs (row or column vectors): " + ", ".join(
                     f"{a} ({sizes[a]})" for a in ("q", "qd", "qdd", "sigma", "param")),
                 "outputs: " + "; ".join(f"{q} {shapes[q]}" for q in self.quantities)]
        unused = self.unused_inputs()
        if unused:
            lines.append("not read by this model (may be [] or left out): " + ", ".join(unused))
        for pos, v in enumerate(self.parameters):
            nom = self.nominal(v)
            nominal = "no nominal value" if nom is None else f"nominal {format_constant(nom)}"
            ident = self.param_names[v.code]
            if comment_safe(v.name, 40) != ident:
                nominal += f"; named {comment_safe(v.name, 40)} in the model"
            lines.append(f"param({pos + 1}) = {ident} ({nominal})")
        if self.parameters and self._nominals() is not None:
            lines.append("param may be left out or []: the nominal values are used")
        return lines

    def _nominals(self) -> list[float] | None:
        values = [self.nominal(v) for v in self.parameters]
        return None if any(x is None for x in values) else values  # type: ignore[return-value]

    def frame(self, header: list[str], body: list[str]) -> str:
        n, nc = self.n, self.nc
        out = [self.signature(), *self.commented(header), ""]
        nominals = self._nominals()
        if self.parameters and nominals is not None:
            out.append("  if nargin < 5 || isempty(param)")
            out.append("    param = [" + ", ".join(format_constant(x) for x in nominals) + "];")
            out.append("  end")
        for pos, v in enumerate(self.parameters):
            out.append(f"  {self.param_names[v.code]} = param({pos + 1});")
        for q in self.quantities:
            dims = _shape(q, n, nc)
            dims = (*dims, 1) if len(dims) == 1 else dims
            out.append(f"  {q} = zeros({', '.join(str(d) for d in dims)});")
        out += ["  % begin computation", *body, "  % end computation", "end", ""]
        return "\n".join(out)


class CppPrinter(CPrinter):
    """A C++ header with one inline function over fixed-size Eigen matrices; C is a
    std::array of n matrices (C[i](j, k))."""

    lang = "cpp"
    comment = "// {}"
    line_comment = "// {}"
    sin, cos = "std::sin", "std::cos"
    q_input = "q({i})"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q({i})", "qd": "qd({i})", "qdd": "qdd({i})", "sigma": "sigma({i})"}
    print_zeros = False  # the outputs are set to zero first

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        if q == "C":
            return f"C[{i}]({j}, {k})"
        return f"{q}({i}, {j if q in ('H', 'B') else 0})"

    def _arguments(self) -> list[tuple[str, str]]:
        n, nc, m = self.n, self.nc, len(self.parameters)
        vec = "Eigen::Matrix<double, {}, 1>"
        mat = f"Eigen::Matrix<double, {n}, {n}>"
        types = {"q": vec.format(n), "qd": vec.format(n), "qdd": vec.format(n),
                 "sigma": vec.format(nc), "param": vec.format(m), "H": mat,
                 "C": f"std::array<{mat}, {n}>", "G": vec.format(n),
                 "B": f"Eigen::Matrix<double, {n}, {nc}>", "P": vec.format(n)}
        args = [(f"const {types[a]}& ", a) for a in ("q", "qd", "qdd", "sigma", "param")]
        args += [(f"{types[q]}& ", q) for q in self.quantities]
        return args

    def signature(self) -> str:
        return (f"inline void {self.function_name}("
                + ", ".join(f"{t}{a}" for t, a in self._arguments()) + ")")

    def header_lines(self) -> list[str]:
        n, nc = self.n, self.nc
        lines = [*Printer.header_lines(self), "", self.signature() + ";", ""]
        unused = self.unused_inputs()
        if unused:
            lines.append("not read by this model (pass any value): " + ", ".join(unused))
        lines.append(f"0-based, n = {n}{f', k = {nc}' if nc else ''}: H(i, j), C[i](j, k), "
                     "G(i), B(i, j), P(i); H symmetric, C[i](j, k) = C[i](k, j); every "
                     "output is overwritten")
        for pos, v in enumerate(self.parameters):
            nom = self.nominal(v)
            nominal = "no nominal value" if nom is None else f"nominal {format_constant(nom)}"
            ident = self.param_names[v.code]
            if comment_safe(v.name, 40) != ident:
                nominal += f"; named {comment_safe(v.name, 40)} in the model"
            lines.append(f"param({pos}) = {ident} ({nominal})")
        return lines

    def frame(self, header: list[str], body: list[str]) -> str:
        guard = f"ROBOSYM_{self.function_name.upper()}_HPP"
        out = [*self.commented(header), "", f"#ifndef {guard}", f"#define {guard}", "",
               "#include <array>", "#include <cmath>", "", "#include <Eigen/Core>", ""]
        out += [self.signature(), "{"]
        for a in self.unused_inputs():
            out.append(f"    (void){a};")
        for pos, v in enumerate(self.parameters):
            out.append(f"    const double {self.param_names[v.code]} = param({pos});")
        for q in self.quantities:
            if q == "C":
                out.append("    for (auto& Ci : C) Ci.setZero();")
            else:
                out.append(f"    {q}.setZero();")
        out += ["    // begin computation", *body, "    // end computation", "}", "",
                f"#endif  // {guard}", ""]
        return "\n".join(out)


PRINTERS: dict[str, type[Printer]] = {"text": TextPrinter, "python": PythonPrinter,
                                      "c": CPrinter, "sympy": SympyPrinter,
                                      "matlab": MatlabPrinter, "cpp": CppPrinter}


def print_graph(graph: CalculatingGraph, header: PrintHeader | store.ModelInfo, lang: str,
                quantities: Sequence[str] = (), name: str | None = None) -> str:
    """The in-memory graph printed in ``lang`` (text, python, c, sympy, matlab or cpp); no
    database.

    ``quantities``: H, C, G, B, P and/or single elements such as ``H[1,2]`` (empty: all the
    model has); ``name``: the printed function's name (default: the model's name)."""
    if lang not in PRINTERS:
        raise InputError(f"unknown language {comment_safe(lang)!r}; choose from "
                         + ", ".join(LANGUAGES))
    if not isinstance(header, PrintHeader):
        header = PrintHeader.from_info(header)
    return PRINTERS[lang](graph, header, quantities, name).print()


def print_model(session: Session, info: store.ModelInfo, lang: str,
                quantities: Sequence[str], name: str | None = None) -> str:
    """model_print: the stored model's chosen quantities (empty: all it has) in ``lang``."""
    return print_graph(store.load_graph(session, info.graph_id), PrintHeader.from_info(info),
                       lang, quantities, name)


def split_selection(values: Sequence[str]) -> list[str]:
    """Command-line values split on the commas outside brackets: ``'G,H[1,2]'`` ->
    ``['G', 'H[1,2]']``."""
    out = []
    for v in values:
        out += [p.strip() for p in re.split(r",(?![^\[]*\])", v) if p.strip()]
    return out
