"""The printed languages that are scripts or text, each a thin
:class:`~robosym.printing.base.Printer` subclass: text, Python (NumPy), a SymPy module, a
MATLAB/Octave function file.  The C family (C99, C++/Eigen) is
:mod:`robosym.printing.c_languages`."""

from __future__ import annotations

import re
from typing import ClassVar

from robosym.core import quantities as qty
from robosym.core.graph import (
    COMPUTED,
    CONSTANT,
    PARAMETER,
)
from robosym.printing.base import Printer
from robosym.printing.names import comment_safe, format_constant


class TextPrinter(Printer):
    """The model as the paper prints it: assignments in level order, 1-based elements."""

    lang = "text"
    suffix = ".txt"
    no_batch = "the text form is no function (print --lang c --batch)"
    print_mirrors = False
    prints_fd = True

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        return qty.element_name(q, i, j, k) if ":" not in q else comment_safe(
            qty.element_name(q, i, j, k), 260)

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
    suffix = ".py"
    no_batch = ("the printed Python function already takes a leading axis of states "
                "(q of shape (N, n)); call it with the N states at once")
    indent = "    "
    sin, cos = "np.sin", "np.cos"
    q_input = "q[..., {i}]"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q[..., {i}]", "qd": "qd[..., {i}]", "qdd": "qdd[..., {i}]",
        "sigma": "sigma[..., {i}]", "sgn": "np.sign(qd[..., {i}])", "tau": "tau[..., {i}]"}
    prints_fd = True

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        idx = qty.index(q, i, j, k)
        return f"{self.ident[q]}[..., {', '.join(str(x) for x in idx)}]"

    def local_target(self, name: str, i: int, j: int, cols: int) -> str:
        return f"{name}[..., {i}, {j}]"

    def frame(self, header: list[str], body: list[str]) -> str:
        f, n, nc = self.function_name, self.n, self.nc
        unused = self.unused_inputs()
        out = [*self.commented(header), "", "import numpy as np", ""]
        out.append(f"N_JOINTS = {n}")
        if self.nq != n:
            out.append(f"N_Q = {self.nq}  # q: base position, quaternion x y z w, joints")
        out.append(f"N_CONSTRAINTS = {nc}")
        out.append("PARAMETERS = {")
        for v in self.parameters:
            nom = self.nominal(v)
            out.append(f"    {v.name!r}: {'None' if nom is None else format_constant(nom)},")
        out.append("}")
        ignored = [a if a != "param" else "params" for a in unused]
        if self.fd:
            out += ["", "", f"def {f}(q, qd=None, tau=None, params=None):"]
            example = (f"{f}(q, qd=qd, tau=tau"
                       + (", params={name: value}" if self.parameters else "") + ")['FD']")
            doc = [
                '    """The forward dynamics qdd = H^-1 (tau - qd\'C qd - G); call as',
                "",
                f"        qdd = {example}",
                "",
                ("    q has shape (..., N_Q), qd, tau (..., N_JOINTS); qd and tau default to zeros;"
                 " params" if self.nq != n else
                 "    q, qd, tau have shape (..., N_JOINTS); qd and tau default to zeros; params"),
                "    (keys as in PARAMETERS) overrides the nominal PARAMETERS.  The signature is",
                "    the same for every model's forward dynamics"
                + (f"; this one ignores {', '.join(ignored)}." if ignored else "."),
                "    Returns {'FD': qdd" + (", 'FDsigma': the closure reactions" if nc else "")
                + "} with the leading shape of q.",
            ]
            derivs = [repr(q) for q in self.quantities if q in qty.FD_DERIVATIVES]
            if derivs:
                doc.append(f"    With the derivatives {', '.join(derivs)} (N_JOINTS x N_JOINTS).")
        else:
            out += ["", "", f"def {f}(q, qd=None, qdd=None, sigma=None, params=None):"]
            example = (f"{f}(q, qd=qd, qdd=qdd" + (", sigma=sigma" if nc else "")
                       + (", params={name: value}" if self.parameters else "") + ")")
            doc = [
                f'    """Quantities {", ".join(comment_safe(q, 60) for q in self.quantities)} '
                "of the model; call as",
                "",
                f"        out = {example}",
                "",
                ("    q has shape (..., N_Q), qd, qdd (..., N_JOINTS), sigma (..., N_CONSTRAINTS); "
                 "qd, qdd and" if self.nq != n else
                 "    q, qd, qdd have shape (..., N_JOINTS), sigma (..., N_CONSTRAINTS); qd, qdd "
                 "and"),
                "    sigma default to zeros; params (keys as in PARAMETERS) overrides the nominal",
                "    PARAMETERS.  The signature is the same for every model"
                + (f"; this one ignores {', '.join(ignored)}." if ignored else "."),
                "    Returns a dict of arrays with the leading shape of q.",
            ]
        out += [*doc, '    """', "    q = np.asarray(q, dtype=float)"]
        for a, width in (("qd", "N_JOINTS"), ("qdd", "N_JOINTS"), ("sigma", "N_CONSTRAINTS"),
                         ("tau", "N_JOINTS")):
            if a in self.input_names() and a not in unused:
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
        for q in [*self.quantities, *self.hidden]:
            shape = "".join(f"{d}, " for d in qty.shape(q, n, nc, self.carried.get(q, 0)))
            out.append(f"    {self.ident[q]} = np.zeros(q.shape[:-1] + ({shape.rstrip()}))")
        for name, rows, cols in self.local_arrays():
            out.append(f"    {name} = np.zeros(q.shape[:-1] + ({rows}, {cols}))")
        out += ["    # begin computation", *body, "    # end computation"]
        out.append("    return {" + ", ".join(f"{q!r}: {self.ident[q]}"
                                          for q in self.quantities) + "}")
        return "\n".join(out) + "\n"


class SympyPrinter(Printer):
    """A Python module that builds the quantities as SymPy matrices of the symbols q1..qn
    (sin/cos of them), qd1.., qdd1.., sigma1.. and the parameters (by their names)."""

    lang = "sympy"
    suffix = ".py"
    no_batch = "the SymPy module builds symbolic matrices, no numbers"
    indent = "    "
    sin, cos = "sympy.sin", "sympy.cos"
    prints_fd = True

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        if q == "C":
            return f"C[{i}][{j}, {k}]"
        # the forward dynamics' internal matrices (H, B, gamma) and outputs by their
        # identifiers (gamma_: not sympy's gamma)
        name = self.ident[q] if self.fd and q in (*qty.FD_FAMILY, *self.hidden) else q
        return f"{name}[{i}, {j if qty.spec(q).ndim == 2 else 0}]"

    def local_target(self, name: str, i: int, j: int, cols: int) -> str:
        return f"{name}[{i}, {j}]"

    def symbol_names(self) -> list[str]:
        """The inputs the chosen quantities read, as symbol names (q1, qd2, sigma1, ...)."""
        kinds = {"sin": "q", "cos": "q", "msin": "q", "mcos": "q", "q": "q", "qd": "qd",
                 "qdd": "qdd", "sigma": "sigma", "sgn": "qd", "tau": "tau"}
        used: set[tuple[str, int]] = set()
        for c in self.live:
            v = self.by_code[c]
            if v.type in (CONSTANT, PARAMETER, COMPUTED) or v.input_kind is None \
                    or v.input_index is None:
                continue
            if self.second and v.input_kind in ("qdd", "sigma"):  # the second stage's FD
                continue
            used.add((kinds[v.input_kind], v.input_index))
        order = ("q", "qd", "qdd", "sigma", "tau")
        return [f"{kind}{i + 1}" for kind, i in sorted(used, key=lambda u: (order.index(u[0]),
                                                                             u[1]))]

    def parameter_symbols(self) -> dict[int, str]:
        """The symbol name of each parameter: its name in the model, unless that is the name
        of an input symbol (q1, qd2, tau3, ...) or two names would clash; then the
        identifiers."""
        raw = {v.code: str(v.name) for v in self.parameters}
        inputs = re.compile(r"(q|qd|qdd|sigma|tau)[0-9]+", re.ASCII)
        if (len(set(raw.values())) == len(raw)
                and not any(inputs.fullmatch(x) for x in raw.values())):
            return raw
        return dict(self.param_names)

    def _shape_text(self, q: str) -> str:
        """A returned matrix's shape for the docstring: "3 x 3", "list of 3 3 x 3" (C)."""
        n = self.n
        if q == "C":
            return f"list of {n} {n} x {n}"
        shape = (*qty.shape(q, n, self.nc, self.carried.get(q, 0)), 1)[:2]
        return " x ".join(str(d) for d in shape)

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
        if self.fd:  # the forward dynamics: H^-1 by the unrolled LTDL solve, no expansion
            out += [
                f'    """Quantities {", ".join(self.quantities)} of the model as SymPy '
                "matrices:",
                "    {'FD': n x 1 (qdd), 'FDsigma': k x 1, 'dFD_dq', 'dFD_dqd', 'dFD_dtau':",
                "    n x n} (the chosen ones), of the real symbols q1..qn, qd1.., tau1.. and",
                "    the parameters (symbols named as the keys of PARAMETERS, whose values are",
                "    the nominal ones).  Nothing is expanded (the entries are nested quotients",
                "    of the LTDL solve); use sympy.lambdify or .subs on the result.",
                '    """',
            ]
        else:
            shapes = ["    {'H': n x n, 'C': list of n n x n (C[i][j, k]), 'G': n x 1, 'B': n x k,",
                      "    'P': n x 1}"] if set(self.quantities) <= set(qty.BASE) else [
                "    {" + ", ".join(f"'{q}': {self._shape_text(q)}" for q in self.quantities) + "}"]
            out += [
                f'    """Quantities {", ".join(self.quantities)} of the model as SymPy '
                "matrices:", *shapes[:-1],
                shapes[-1] + " (the chosen ones), of the real symbols q1..qn, qd1.., qdd1..,",
                "    sigma1.. and the parameters (symbols named as the keys of PARAMETERS, "
                "whose",
                "    values are the nominal ones).  Nothing is expanded; use sympy.diff, .subs,",
                "    sympy.simplify or sympy.lambdify on the result.",
                '    """',
            ]
        for s in self.symbol_names():
            out.append(f"    {s} = sympy.Symbol({s!r}, real=True)")
        for c in sorted(self.live):  # sign(qd_i) of the Coulomb friction, sign(0) = 0
            v = self.by_code[c]
            if v.input_kind == "sgn" and v.input_index is not None:
                out.append(f"    {self.names[c]} = sympy.sign(qd{v.input_index + 1})")
        for v in self.parameters:
            out.append(f"    {self.param_names[v.code]} = sympy.Symbol({symbols[v.code]!r}, "
                       "real=True)")
        for q in self.quantities:
            if q == "C":
                out.append(f"    C = [sympy.zeros({n}, {n}) for _ in range({n})]")
            else:
                rows, cols = (*qty.shape(q, n, nc, self.carried.get(q, 0)), 1)[:2]
                out.append(f"    {q} = sympy.zeros({rows}, {cols})")
        for q in self.hidden:  # the forward dynamics' internal matrices
            rows, cols = (*qty.shape(q, n, nc, self.carried.get(q, 0)), 1)[:2]
            out.append(f"    {self.ident[q]} = sympy.zeros({rows}, {cols})")
        out += [f"    {name} = sympy.zeros({rows}, {cols})"
                for name, rows, cols in self.local_arrays()]
        out += ["    # begin computation", *body, "    # end computation"]
        out.append("    return {" + ", ".join(f"{q!r}: {q}" for q in self.quantities) + "}")
        out += ["", "", 'if __name__ == "__main__":', f"    for key, value in {f}().items():",
                "        print(key, '=', value)"]
        return "\n".join(out) + "\n"


class MatlabPrinter(Printer):
    """One MATLAB / Octave function file NAME.m: vectors in, matrices out, 1-based; C is an
    n x n x n array."""

    lang = "matlab"
    suffix = ".m"
    no_batch = "it has no batch form (print --lang c --batch for a C function over N states)"
    comment = "% {}"
    line_comment = "% {}"
    statement = "{target} = {expr};"
    temp_statement = "{target} = {expr};"
    indent = "  "
    q_input = "q({i1})"
    inputs: ClassVar[dict[str, str]] = {
        "q": "q({i1})", "qd": "qd({i1})", "qdd": "qdd({i1})", "sigma": "sigma({i1})",
        "sgn": "sign(qd({i1}))", "tau": "tau({i1})"}
    prints_fd = True

    def element_target(self, q: str, i: int, j: int, k: int) -> str:
        idx = qty.index(q, i, j, k)
        # the forward dynamics' internal arrays (H, B, gamma) and outputs by their
        # identifiers (gamma_: not the function gamma)
        name = self.ident[q] if self.fd and q in (*qty.FD_FAMILY, *self.hidden) else q
        return f"{name}({', '.join(str(x + 1) for x in idx)})"

    def local_target(self, name: str, i: int, j: int, cols: int) -> str:
        return f"{name}({i + 1}, {j + 1})"

    def signature(self) -> str:
        return (f"function [{', '.join(self.quantities)}] = {self.function_name}"
                f"({', '.join((*self.input_names(), 'param'))})")

    def header_lines(self) -> list[str]:
        n, nc = self.n, self.nc
        sizes = {"q": self.nq, "qd": n, "qdd": n, "sigma": nc, "tau": n,
                 "param": len(self.parameters)}
        shapes = {q: " x ".join(str(d) for d in (*qty.shape(q, n, nc, self.carried.get(q, 0)),
                                                   1)[:max(2, qty.spec(q).ndim)])
                  for q in self.quantities}
        shapes["C"] = f"{n} x {n} x {n}, C(i, j, k) = C(i, k, j)"
        lines = [*super().header_lines(), "",
                 "inputs (row or column vectors): " + ", ".join(
                     f"{a} ({sizes[a]})" for a in (*self.input_names(), "param")),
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
            out.append(f"  if nargin < {len(self.input_names()) + 1} || isempty(param)")
            out.append("    param = [" + ", ".join(format_constant(x) for x in nominals) + "];")
            out.append("  end")
        for pos, v in enumerate(self.parameters):
            out.append(f"  {self.param_names[v.code]} = param({pos + 1});")
        for q in self.quantities:
            dims = qty.shape(q, n, nc, self.carried.get(q, 0))
            dims = (*dims, 1) if len(dims) == 1 else dims
            out.append(f"  {q} = zeros({', '.join(str(d) for d in dims)});")
        for q in self.hidden:  # the forward dynamics' internal arrays
            dims = qty.shape(q, n, nc, self.carried.get(q, 0))
            dims = (*dims, 1) if len(dims) == 1 else dims
            out.append(f"  {self.ident[q]} = zeros({', '.join(str(d) for d in dims)});")
        out += [f"  {name} = zeros({rows}, {cols});" for name, rows, cols in self.local_arrays()]
        out += ["  % begin computation", *body, "  % end computation", "end", ""]
        return "\n".join(out)
