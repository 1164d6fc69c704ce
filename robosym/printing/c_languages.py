"""The C family of printed languages: C99 (:class:`CPrinter`, with its batch function from
:class:`~robosym.printing.c_batch.CBatch`) and the C++/Eigen header (:class:`CppPrinter`,
the C body with Eigen types at its edges)."""

from __future__ import annotations

from typing import ClassVar

from robosym.core import quantities as qty
from robosym.formation import fd_program as fdp
from robosym.printing.base import Printer
from robosym.printing.c_batch import CBatch
from robosym.printing.names import comment_safe, format_constant


def fma_lines(fn: str) -> list[str]:
    """The definition of ROBOSYM_FMA(a, b, c) = a·b + c that the printed C and C++ call:
    the library's fma ``fn`` where the target has a fast one (FP_FAST_FMA), else a
    multiplication and an addition."""
    return ["/* ROBOSYM_FMA(a, b, c) = a*b + c: fused (one instruction, one rounding) where the",
            "   target has a fast fma (FP_FAST_FMA, e.g. -march=native on x86-64 with FMA),",
            "   else a multiplication and an addition */",
            "#ifndef ROBOSYM_FMA", "#ifdef FP_FAST_FMA",
            f"#define ROBOSYM_FMA(a, b, c) {fn}(a, b, c)", "#else",
            "#define ROBOSYM_FMA(a, b, c) ((a)*(b) + (c))", "#endif", "#endif"]


class CPrinter(CBatch):
    """One self-contained C99 function; arrays row-major, outputs filled entirely."""

    lang = "c"
    suffix = ".c"
    comment = " * {}"
    line_comment = "/* {} */"
    statement = "{target} = {expr};"
    temp_statement = "const double {target} = {expr};"
    indent = "    "
    q_input = "q[{i}]"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q[{i}]", "qd": "qd[{i}]", "qdd": "qdd[{i}]", "sigma": "sigma[{i}]",
        "sgn": "(double)((qd[{i}] > 0.0) - (qd[{i}] < 0.0))", "tau": "tau[{i}]"}
    print_zeros = True
    param_read = "param[{pos}]"
    prints_fd = True
    row_loops = True
    no_batch = ""
    scalar_kernel = True
    fma = "ROBOSYM_FMA({a}, {b}, {c})"
    linkage = ""  # before the function's signature (C++: inline, a header's function)

    def row_line(self, op: fdp.Op) -> str | None:
        """A row operation of the derivatives' solves as a loop over the columns of the
        row-major array, which gcc vectorises (the batch function: one line per column)."""
        if self._lane is not None:
            return None
        def at(x: tuple[str, int, int]) -> str:
            return (self.fd_ref(x) if x[0] == "H" else
                    f"{self.ident[x[0]]}[{qty.flat(x[0], x[1], 0, 0, self.n, self.nc)} + _c]")
        t, a = at(op.target), [at(x) for x in op.args]
        expr = self.fma.format(a=f"-{a[0]}", b=a[1], c=t) if op.kind == "update" else \
            f"{t} / {a[0]}"
        return f"for (int _c = 0; _c < {op.width}; ++_c) {t} = {expr};"

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        flat = qty.flat(q, i, j, k, self.n, self.nc)
        if self._lane == "block":
            return f"_b{self.ident[q]}[{flat}][_l]"
        if self._lane == "state" and q not in self.hidden:
            size = qty.size(q, self.n, self.nc, self.carried.get(q, 0))
            return f"{self.ident[q]}[{size}L*_s + {flat}]"
        return f"{self.ident[q]}[{flat}]"

    def local_target(self, name: str, i: int, j: int, cols: int) -> str:
        if self._lane == "block":
            return f"{name}[{i * cols + j}][_l]"
        return f"{name}[{i * cols + j}]"

    def q_read(self, index: int) -> str:
        return super().q_read(index) if self._lane is None else self._lane_input("q", index)

    def input_read(self, kind: str, index: int) -> str:
        if self._lane is None or (self.second and kind in ("qdd", "sigma")):
            return super().input_read(kind, index)
        if kind == "sgn":
            x = self._lane_input("qd", index)
            return f"(double)(({x} > 0.0) - ({x} < 0.0))"
        return self._lane_input(kind, index)

    def _arguments(self) -> list[tuple[str, str]]:
        """The one signature of every printed model: all inputs, then the chosen outputs."""
        args = [("const double *", a) for a in (*self.input_names(), "param")]
        args += [("double *", self.ident[q]) for q in self.quantities]
        return args

    def signature(self) -> str:
        return (f"{self.linkage}void {self.function_name}("
                + ", ".join(f"{t}{a}" for t, a in self._arguments()) + ")")

    def header_lines(self) -> list[str]:
        n, nc = self.n, self.nc
        sizes = {"q": self.nq, "qd": n, "qdd": n, "sigma": nc, "tau": n,
                 "param": len(self.parameters)}
        sizes.update({self.ident[q]: qty.size(q, n, nc, self.carried.get(q, 0))
                      for q in self.quantities})
        lines = [*super().header_lines(), "", self.signature() + ";", ""]
        lines.append("array lengths: " + ", ".join(
            f"{a}[{sizes[a]}]" for _, a in self._arguments()))
        unused = self.unused_inputs()
        if unused:
            lines.append("not read by this model (may be NULL): " + ", ".join(unused))
        lines.append(self.layout_line())
        if self.batch:
            lines += ["", *self.batch_lines()]
        return lines + self.parameter_notes()

    def layout_line(self) -> str:
        """How the printed arrays of more than one axis are laid out: row-major, 0-based, with
        their shapes and symmetries (e.g. "H[i*7+j] (7x7, symmetric)")."""
        parts = []
        for q in self.quantities:
            dims = qty.shape(q, self.n, self.nc, self.carried.get(q, 0))
            if len(dims) < 2:
                continue
            idx = "ijk"[:len(dims)]
            flat = idx[0]
            for a, d in zip(idx[1:], dims[1:], strict=True):
                flat = f"({flat}*{d}+{a})" if a != idx[-1] else f"{flat}*{d}+{a}"
            sym = qty.spec(q).symmetric
            a_ = self.ident[q]
            note = {"ij": ", symmetric", "jk": f", {a_}[i][j][k] = {a_}[i][k][j]"}.get(sym, "")
            parts.append(f"{self.ident[q]}[{flat}] ({'x'.join(map(str, dims))}{note})")
        if not parts:
            return "every output is a vector (0-based)"
        return "row-major, 0-based: " + ", ".join(parts)

    def parameter_notes(self) -> list[str]:
        """One header line per parameter: its position in ``param``, name and nominal."""
        out = []
        for pos, v in enumerate(self.parameters):
            nom = self.nominal(v)
            nominal = "no nominal value" if nom is None else f"nominal {format_constant(nom)}"
            ident = self.param_names[v.code]
            if comment_safe(v.name, 40) != ident:
                nominal += f"; named {comment_safe(v.name, 40)} in the model"
            out.append(f"{self.param_read.format(pos=pos)} = {ident} ({nominal})")
        return out

    def prologue(self) -> list[str]:
        """The first lines of the function body: unread inputs (void)-ed, parameters read."""
        out = [f"    (void){a};" for a in self.unused_inputs()]
        out += [f"    double {self.ident[q]}[{qty.size(q, self.n, self.nc)}];"
                for q in self.hidden]
        out += [f"    double {name}[{rows * cols}];" for name, rows, cols in self.local_arrays()]
        out += [f"    const double {self.param_names[v.code]} = "
                f"{self.param_read.format(pos=pos)};" for pos, v in enumerate(self.parameters)]
        return out

    def frame(self, header: list[str], body: list[str]) -> str:
        out = ["/*", *self.commented(header), " */", "", "#include <math.h>",
               *self.kernel_includes(), "", *fma_lines("fma"), "", *self.kernel_lines(),
               self.signature(), "{",
               *self.prologue(), "    /* begin computation */", *body,
               "    /* end computation */", "}", ""]
        if self.batch:
            out += self.batch_function()[1:]
        return "\n".join(out)


class CppPrinter(CPrinter):
    """A C++ header with one inline function over fixed-size Eigen matrices; C is a
    std::array of n matrices (C[i](j, k))."""

    lang = "cpp"
    suffix = ".hpp"
    no_batch = ("it has no batch form; print --lang c --batch and call NAME_batch from C++ "
                "(extern \"C\")")
    comment = "// {}"
    line_comment = "// {}"
    sin, cos = "std::sin", "std::cos"
    linkage = "inline "
    scalar_kernel = False
    q_input = "q({i})"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q({i})", "qd": "qd({i})", "qdd": "qdd({i})", "sigma": "sigma({i})",
        "sgn": "double((qd({i}) > 0.0) - (qd({i}) < 0.0))", "tau": "tau({i})"}
    print_zeros = False  # the outputs are set to zero first
    param_read = "param({pos})"
    prints_fd = True
    row_loops = False  # Eigen's column-major matrices: one line per column

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        if q == "C":
            return f"C[{i}]({j}, {k})"
        # the forward dynamics' internal arrays (H, B, gamma) and outputs by their
        # identifiers (gamma_: not the C library's gamma)
        name = self.ident[q] if self.fd and q in (*qty.FD_FAMILY, *self.hidden) else q
        return f"{name}({i}, {j if qty.spec(q).ndim == 2 else 0})"

    def _types(self) -> dict[str, str]:
        """The Eigen type of every input, output and internal array."""
        n, nc, m = self.n, self.nc, len(self.parameters)
        vec = "Eigen::Matrix<double, {}, 1>"
        mat = f"Eigen::Matrix<double, {n}, {n}>"
        types = {"q": vec.format(self.nq), "qd": vec.format(n), "qdd": vec.format(n),
                 "sigma": vec.format(nc), "tau": vec.format(n), "param": vec.format(m),
                 "H": mat, "C": f"std::array<{mat}, {n}>", "G": vec.format(n),
                 "B": f"Eigen::Matrix<double, {n}, {nc}>", "P": vec.format(n)}
        for q in (*self.quantities, *self.hidden):
            if q not in types:
                r, c = (*qty.shape(q, n, nc, self.carried.get(q, 0)), 1)[:2]
                types[q] = f"Eigen::Matrix<double, {r}, {c}>"
        return types

    def _arguments(self) -> list[tuple[str, str]]:
        types = self._types()
        args = [(f"const {types[a]}& ", a) for a in (*self.input_names(), "param")]
        args += [(f"{types[q]}& ", q) for q in self.quantities]
        return args

    def prologue(self) -> list[str]:
        if not self.fd:
            return super().prologue()
        # the forward dynamics: H (and B, gamma; FD when only its derivatives are printed)
        # are local Eigen matrices, the constrained solve's E_Y, E_S local double arrays
        types = self._types()
        out = [f"    (void){a};" for a in self.unused_inputs()]
        out += [f"    {types[q]} {self.ident[q]};" for q in self.hidden]
        out += [f"    double {name}[{rows * cols}];" for name, rows, cols in self.local_arrays()]
        out += [f"    const double {self.param_names[v.code]} = "
                f"{self.param_read.format(pos=pos)};" for pos, v in enumerate(self.parameters)]
        return out

    def header_lines(self) -> list[str]:
        n, nc = self.n, self.nc
        lines = [*Printer.header_lines(self), "", self.signature() + ";", ""]
        unused = self.unused_inputs()
        if unused:
            lines.append("not read by this model (pass any value): " + ", ".join(unused))
        parts, notes = [], []
        for q in self.quantities:
            a, sym = self.ident[q], qty.spec(q).symmetric
            parts.append(f"{a}[i](j, k)" if qty.spec(q).ndim == 3 else
                         f"{a}(i, j)" if qty.spec(q).ndim == 2 else f"{a}(i)")
            notes += [f"{a} symmetric"] if sym == "ij" else \
                [f"{a}[i](j, k) = {a}[i](k, j)"] if sym == "jk" else []
        lines.append(f"0-based, n = {n}{f', k = {nc}' if nc else ''}: " + ", ".join(parts)
                     + "".join(f"; {x}" for x in notes) + "; every output is overwritten")
        return lines + self.parameter_notes()

    def frame(self, header: list[str], body: list[str]) -> str:
        guard = f"ROBOSYM_{self.function_name.upper()}_HPP"
        out = [*self.commented(header), "", f"#ifndef {guard}", f"#define {guard}", "",
               "#include <array>", "#include <cmath>", "", "#include <Eigen/Core>", "",
               *fma_lines("std::fma"), ""]
        out += [self.signature(), "{", *self.prologue()]
        for q in self.quantities:
            if q == "C":
                out.append("    for (auto& Ci : C) Ci.setZero();")
            else:
                out.append(f"    {q}.setZero();")
        out += ["    // begin computation", *body, "    // end computation", "}", "",
                f"#endif  // {guard}", ""]
        return "\n".join(out)
