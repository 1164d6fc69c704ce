"""The C printer's batch function (``print --lang c --batch``): NAME_batch over N states.

The states are taken in blocks of ``batch_width`` lanes; every input and output of a block is a
local array [entry][lane] and the body one loop over the lanes, straight-line code that gcc
vectorises (``-O3 -march=native``).  sin/cos come from a branch-free kernel the vectoriser
handles without -ffast-math (glibc's vector sin/cos, libmvec, are declared only under
-ffast-math; with it they are used instead).  :class:`CBatch` is the part of
:class:`~robosym.printing.c_languages.CPrinter` that prints it.
"""

from __future__ import annotations

import re
from typing import ClassVar

from robosym.core import quantities as qty
from robosym.printing.base import Printer, Statement

#: before each loop over a block's lanes: gcc would unroll a short loop completely before
#: its vectoriser sees it, and then call the scalar sin/cos per lane
UNROLL = "#pragma GCC unroll 1"


class CBatch(Printer):
    """The batch function of the C printer (and so of C++'s, which derives from it)."""

    #: NAME_batch's layout: "block" (states in blocks of ``batch_width`` lanes, every input
    #: and output a local array [entry][lane], the body one loop over the lanes) or "state"
    #: (one loop over the states on the caller's arrays; benchmarks/bench_batch.py)
    batch_layout: ClassVar[str] = "block"
    batch_width: ClassVar[int] = 8
    _lane: str | None = None  # while the batch function's body is printed: its layout
    param_read: ClassVar[str]  # how the printed code reads parameter pos (the C printer's)

    def _input_sizes(self) -> dict[str, int]:
        n = self.n
        return {"q": self.nq, "qd": n, "qdd": n, "sigma": self.nc, "tau": n}

    def _lane_input(self, kind: str, index: int) -> str:
        if self._lane == "block":
            return f"_b{kind}[{index}][_l]"
        return f"{kind}[{self._input_sizes()[kind]}L*_s + {index}]"

    def _arguments(self) -> list[tuple[str, str]]:
        """The printed function's arguments (the C printer's)."""
        raise NotImplementedError

    def batch_count(self) -> str:
        """The name of NAME_batch's count argument: N, unless a parameter took that name."""
        return "_n" if "N" in self.param_names.values() else "N"

    def batch_signature(self) -> str:
        return (f"void {self.function_name}_batch(int {self.batch_count()}, "
                + ", ".join(f"{t}{a}" for t, a in self._arguments()) + ")")

    def batch_lines(self) -> list[str]:
        """The header's account of NAME_batch."""
        n_, w = self.batch_count(), self.batch_width
        q0 = self.quantities[0]
        size = qty.size(q0, self.n, self.nc, self.carried.get(q0, 0))
        lines = [
            self.batch_signature() + ";",
            "",
            f"{n_} states at once: every state array and output has a leading axis of {n_} "
            f"(row-major: q[s*{self.nq} + i], {self.ident[q0]}[s*{size} + ...], s = 0..{n_}-1);"
            " param is one vector shared by all states; the values are the one-state "
            "function's (to round-off).",
        ]
        if self.batch_layout != "block":
            return [*lines[:-1], lines[-1] + " One loop over the states."]
        lines[-1] += (
            f" The states go in blocks of {w}, copied into local arrays [entry][lane] and "
            "computed by loops over the lanes with no loop-carried dependence, which "
            "gcc -O3 -march=native vectorises.")
        if self.used_kinds & {"sin", "cos", "msin", "mcos"}:
            lines[-1] += (
                f" sin and cos: by {self.function_name}__sincos below (vectorised, within 2 "
                "ulp of glibc's, libm's beyond |x| = 1e5), or with -ffast-math by glibc's "
                "vector sin and cos (libmvec, linked by -lm), or by libm per lane under "
                "-fassociative-math without -ffast-math.")
        return lines

    def _angles(self, fns: list[Statement]) -> dict[str, dict[str, int]]:
        """The arguments of the sin/cos lines ``fns``: argument -> {"sin"|"cos": position}."""
        out: dict[str, dict[str, int]] = {}
        for pos, st in enumerate(fns):
            fn = "sin" if st.expr.startswith(self.sin + "(") else "cos"
            out.setdefault(st.expr[len(fn) + 1:-1], {})[fn] = pos
        return out

    def batch_sincos(self, fns: list[Statement]) -> list[str]:
        """The loops that fill _bfn with the sin and cos of a block:
        -ffast-math: sin and cos each in a loop of their own, glibc's vector sin/cos
        (libmvec; in one loop gcc would fuse sin(x), cos(x) into sincos, which has no
        vector form); -fassociative-math without it: libm per lane; otherwise the printed
        kernel NAME__sincos, which gcc vectorises, for |x| <= 1e5, and libm beyond."""
        w = self.batch_width
        out = ["#if defined(__FAST_MATH__)  /* glibc's vector sin, cos (libmvec) */"]
        for fn in (self.sin, self.cos):
            mine = [(pos, st) for pos, st in enumerate(fns) if st.expr.startswith(fn + "(")]
            if mine:
                out += [UNROLL, f"        for (int _l = 0; _l < {w}; ++_l) {{"]
                out += [f"            _bfn[{pos}][_l] = {st.expr};  /* {st.target} */"
                        for pos, st in mine]
                out.append("        }")
        out += ["#elif defined(__ASSOCIATIVE_MATH__)  /* libm (the kernel needs exact "
                "rounding) */", f"        for (int _l = 0; _l < {w}; ++_l) {{"]
        out += [f"            _bfn[{pos}][_l] = {st.expr};  /* {st.target} */"
                for pos, st in enumerate(fns)]
        out += ["        }", f"#else  /* the kernel {self.function_name}__sincos: |x| <= 1e5 "
                "vectorised, libm beyond */"]
        angles = self._angles(fns)
        spare = any(len(where) < 2 for where in angles.values())
        if spare:
            out.append(f"        double _bno[{w}];  /* the sin or cos not used */")
        for arg, where in angles.items():
            m = re.fullmatch(r"_bq\[(\d+)\]\[_l\]", arg)
            if m:
                x = f"_bq[{m.group(1)}]"
            else:  # a mimic joint's k*q
                x = "_bx"
                out += [f"        double _bx[{w}];" if "_bx" not in "".join(out) else "",
                        f"        for (int _l = 0; _l < {w}; ++_l) _bx[_l] = {arg};"]
                out = [o for o in out if o]
            rows = [f"_bfn[{where[fn]}]" if fn in where else "_bno" for fn in ("sin", "cos")]
            out.append(f"        {self.function_name}__sincos({x}, {rows[0]}, {rows[1]});")
        out += ["#endif"]
        return out

    def sincos_kernel(self, name: str | None = None, width: int | None = None) -> list[str]:
        """NAME__sincos: sin and cos of a block of angles, by Cody-Waite reduction modulo
        pi/2 and fdlibm's polynomials (__kernel_sin, __kernel_cos), branch-free so that gcc
        vectorises its loop, for |x| <= 1e5; libm's sin and cos beyond (and for inf, NaN);
        within 2 ulp of glibc's (tests/test_batch_print.py).  ``name``, ``width``: another
        kernel's (the one-state function's, :meth:`body_lines`)."""
        f, w = name or f"{self.function_name}__sincos", width or self.batch_width
        return [
            "#if !defined(__ASSOCIATIVE_MATH__)",
            f"/* sin and cos of the {w} angles x: x - n pi/2 (n = round(x 2/pi), pi/2 in three",
            " * parts), fdlibm's polynomials, no branch; libm's for |x| > 1e5, inf, NaN */",
            f"static void {f}(const double *restrict x, double *restrict s, "
            "double *restrict c)",
            "{",
            UNROLL,
            f"    for (int l = 0; l < {w}; ++l) {{",
            "        const double t = x[l]*0.636619772367581382433 + 6755399441055744.0;",
            "        const double n = t - 6755399441055744.0;",
            "        uint64_t bits;",
            "        memcpy(&bits, &t, sizeof bits);  /* its low bits: the quadrant */",
            "        const uint64_t k = bits & 3;",
            "        const double r = ((x[l] - n*1.57079632673412561417) "
            "- n*6.07710050630396597660e-11) - n*2.02226624871116645580e-21;",
            "        const double z = r*r;",
            "        const double ps = r + r*z*(-1.66666666666666324348e-01 "
            "+ z*(8.33333333332248946124e-03 + z*(-1.98412698298579493134e-04 "
            "+ z*(2.75573137070700676789e-06 + z*(-2.50507602534068634195e-08 "
            "+ z*1.58969099521155010221e-10)))));",
            "        const double hz = 0.5*z, w = 1.0 - hz;",
            "        const double pc = w + (((1.0 - w) - hz) + z*z*(4.16666666666666019037e-02 "
            "+ z*(-1.38888888888741095749e-03 + z*(2.48015872894767294178e-05 "
            "+ z*(-2.75573143513906633035e-07 + z*(2.08757232129817482790e-09 "
            "+ z*(-1.13596475577881948265e-11)))))));",
            "        const double sk = (k & 1) ? pc : ps, ck = (k & 1) ? ps : pc;",
            "        s[l] = (k & 2) ? -sk : sk;",
            "        c[l] = ((k + 1) & 2) ? -ck : ck;",
            "    }",
            f"    for (int l = 0; l < {w}; ++l) {{",
            "        if (!(fabs(x[l]) <= 1e5)) {",
            "            s[l] = sin(x[l]);",
            "            c[l] = cos(x[l]);",
            "        }",
            "    }",
            "}",
            "#endif",
            "",
        ]

    #: the one-state function takes the sin and cos of all its angles at once by the kernel
    #: NAME__sincosK (K angles; :meth:`body_lines`), vectorised: a quarter of the time of
    #: libm's sincos per angle
    scalar_kernel: ClassVar[bool] = False
    _kernel_width = 0  # K of the printed NAME__sincosK (0: none)

    def body_lines(self) -> list[str]:
        """The one-state body; with ``scalar_kernel`` and two angles or more, their sin and
        cos by NAME__sincosK (libm's under -fassociative-math: the kernel needs exact
        rounding)."""
        statements = self.statements()
        fns = [st for st in statements if st.kind == "fn"]
        angles = self._angles(fns)
        if not self.scalar_kernel or len(angles) < 2:
            return self.statement_lines(statements)
        k = self._kernel_width = len(angles)
        index = {arg: a for a, arg in enumerate(angles)}
        mine = []
        for st in fns:
            fn = "sin" if st.expr.startswith(self.sin + "(") else "cos"
            arg = st.expr[len(fn) + 1:-1]
            mine.append(Statement("fn", st.target, f"_f{fn[0]}[{index[arg]}]", st.note))
        return ["#if defined(__ASSOCIATIVE_MATH__)  /* libm */", *self.statement_lines(fns),
                "#else", f"    double _fs[{k}], _fc[{k}];",
                f"    {{ const double _fx[{k}] = {{{', '.join(angles)}}};",
                f"      {self.function_name}__sincos{k}(_fx, _fs, _fc); }}",
                *self.statement_lines(mine), "#endif",
                *self.statement_lines([st for st in statements if st.kind != "fn"])]

    def kernel_includes(self) -> list[str]:
        """What a sin/cos kernel needs (uint64_t, memcpy), if one is printed."""
        kernel = self._kernel_width or (self.batch and self.used_kinds & {"sin", "cos",
                                                                          "msin", "mcos"})
        return ["#include <stdint.h>", "#include <string.h>"] if kernel else []

    def kernel_lines(self) -> list[str]:
        """The one-state function's kernel NAME__sincosK, if :meth:`body_lines` used it."""
        if not self._kernel_width:
            return []
        return self.sincos_kernel(f"{self.function_name}__sincos{self._kernel_width}",
                                  self._kernel_width)

    def batch_function(self) -> list[str]:
        """NAME_batch: the same statements over N states (``batch_layout``)."""
        n_, w = self.batch_count(), self.batch_width
        unused = self.unused_inputs()
        inputs = [a for a in self.input_names() if a not in unused]
        sizes = self._input_sizes()
        outputs = [(q, qty.size(q, self.n, self.nc, self.carried.get(q, 0)))
                   for q in self.quantities]
        fn_used = bool(self.used_kinds & {"sin", "cos", "msin", "mcos"})
        out = [""] + (self.sincos_kernel() if fn_used and self.batch_layout == "block"
                      else []) + [self.batch_signature(), "{"]
        out += [f"    (void){a};" for a in unused]
        out += [f"    const double {self.param_names[v.code]} = "
                f"{self.param_read.format(pos=pos)};" for pos, v in enumerate(self.parameters)]
        self._lane = self.batch_layout
        try:
            statements = self.statements()
        finally:
            self._lane = None
        if self.batch_layout == "state":
            body = self.statement_lines(statements)
            out += [f"    for (long _s = 0; _s < {n_}; ++_s) {{"]
            out += [f"        double {self.ident[q]}[{qty.size(q, self.n, self.nc)}];"
                    for q in self.hidden]
            out += [f"        double {name}[{rows * cols}];"
                    for name, rows, cols in self.local_arrays()]
            out += ["        /* begin computation */", *("    " + b for b in body),
                    "        /* end computation */", "    }", "}", ""]
            return out
        out += [f"    for (long _s0 = 0; _s0 < {n_}; _s0 += {w}) {{",
                f"        const int _w = {n_} - _s0 < {w} ? (int)({n_} - _s0) : {w};"]
        out += [f"        double _b{a}[{sizes[a]}][{w}];" for a in inputs if sizes[a]]
        out += [f"        double _b{self.ident[q]}[{size}][{w}];" for q, size in outputs]
        out += [f"        double _b{self.ident[q]}[{qty.size(q, self.n, self.nc)}][{w}];"
                for q in self.hidden]
        out += [f"        double {name}[{rows * cols}][{w}];"
                for name, rows, cols in self.local_arrays()]
        if any(sizes[a] for a in inputs):
            out += [f"        for (int _l = 0; _l < {w}; ++_l) {{  "
                    "/* a last, short block repeats its last state */",
                    "            const long _s = _s0 + (_l < _w ? _l : _w - 1);"]
            out += [f"            for (int _k = 0; _k < {sizes[a]}; ++_k) _b{a}[_k][_l] = "
                    f"{a}[{sizes[a]}L*_s + _k];" for a in inputs if sizes[a]]
            out += ["        }"]
        # sin and cos first, into _bfn, then the rest in one loop with no call
        fns = [st for st in statements if st.kind == "fn"]
        rest = [st for st in statements if st.kind != "fn"]
        if fns:
            out.append(f"        double _bfn[{len(fns)}][{w}];")
            out += self.batch_sincos(fns)
        body = [f"            const double {st.target} = _bfn[{pos}][_l];"
                for pos, st in enumerate(fns)]
        body += ["    " + b for b in self.statement_lines(rest)]
        out += [UNROLL, f"        for (int _l = 0; _l < {w}; ++_l) {{",
                "            /* begin computation */", *body,
                "            /* end computation */", "        }",
                "        for (int _l = 0; _l < _w; ++_l) {"]
        for q, size in outputs:
            ident = self.ident[q]
            out.append(f"            for (int _k = 0; _k < {size}; ++_k) "
                       f"{ident}[{size}L*(_s0 + _l) + _k] = _b{ident}[_k][_l];")
        out += ["        }", "    }", "}", ""]
        return out
