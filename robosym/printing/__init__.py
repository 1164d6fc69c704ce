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
operators are exactly the operation count of :func:`robosym.core.opcount.graph_cost` (docs/DESIGN.md
section 5): one ``*`` per factor beyond the first, one more for a coefficient |k| ≠ 1, one
``+``/``-`` per addend beyond the first (a leading unary minus is free), one ``sin``/``cos``
call per sin/cos input used.  The code between the ``begin computation`` and ``end
computation`` comments holds exactly those operators; the header states the count.

Names that come from the mechanism file (model, joints, parameters) are never printed raw:
:class:`Namer` makes them ASCII identifiers that are no keyword, builtin or generated name of
any printed language, unique after sanitising; comments get :func:`comment_safe` text.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from robosym.core.graph import CalculatingGraph
from robosym.core.model_info import ModelInfo
from robosym.errors import InputError
from robosym.printing.base import Printer, PrintHeader
from robosym.printing.c_languages import CppPrinter, CPrinter
from robosym.printing.languages import (
    MatlabPrinter,
    PythonPrinter,
    SympyPrinter,
    TextPrinter,
)
from robosym.printing.names import (
    Namer,
    comment_safe,
    format_constant,
    function_name,
)

#: THE table of printer languages: name (``Printer.lang``) -> printer class (which carries
#: its file ``suffix``); --lang, the default output names and LANGUAGES come from it.
PRINTERS: dict[str, type[Printer]] = {p.lang: p for p in (
    TextPrinter, PythonPrinter, CPrinter, SympyPrinter, MatlabPrinter, CppPrinter)}
LANGUAGES: tuple[str, ...] = tuple(PRINTERS)


def suffix(lang: str) -> str:
    """The printed file's suffix in ``lang`` (".c", ".py", ...)."""
    return PRINTERS[lang].suffix


def print_graph(graph: CalculatingGraph, header: PrintHeader | ModelInfo, lang: str,
                quantities: Sequence[str] = (), name: str | None = None,
                batch: bool = False) -> str:
    """The in-memory graph printed in ``lang`` (text, python, c, sympy, matlab or cpp); no
    database.

    ``quantities``: H, C, G, B, P and/or single elements such as ``H[1,2]`` (empty: all the
    model has); ``name``: the printed function's name (default: the model's name);
    ``batch``: C also prints ``NAME_batch(int N, ...)`` over a leading axis of N states
    (other languages refuse it)."""
    if lang not in PRINTERS:
        raise InputError(f"unknown language {comment_safe(lang)!r}; choose from "
                         + ", ".join(LANGUAGES))
    if not isinstance(header, PrintHeader):
        header = PrintHeader.from_info(header)
    return PRINTERS[lang](graph, header, quantities, name, batch=batch).print()



def split_selection(values: Sequence[str]) -> list[str]:
    """Command-line values split on the commas outside brackets: ``'G,H[1,2]'`` ->
    ``['G', 'H[1,2]']``."""
    out = []
    for v in values:
        out += [p.strip() for p in re.split(r",(?![^\[]*\])", v) if p.strip()]
    return out


__all__ = [
    "LANGUAGES",
    "PRINTERS",
    "CPrinter",
    "CppPrinter",
    "MatlabPrinter",
    "Namer",
    "PrintHeader",
    "Printer",
    "PythonPrinter",
    "SympyPrinter",
    "TextPrinter",
    "comment_safe",
    "format_constant",
    "function_name",
    "print_graph",
    "split_selection",
    "suffix",
]
