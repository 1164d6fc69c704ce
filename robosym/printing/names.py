"""Names and numbers in printed code: the identifiers a mechanism's names become
(:class:`Namer`, ASCII, no keyword, builtin or generated name of any printed language),
comment-safe text, function names and constants (:func:`format_constant`)."""

from __future__ import annotations

import builtins
import keyword
import math
import re
import unicodedata

from robosym.errors import InputError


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
_INTERNAL = {"q", "qd", "qdd", "sigma", "tau", "param", "params", "H", "C", "G", "B", "P",
             "Cm", "F", "Y", "Yb", "FD", "np",
             "numpy", "PARAMETERS", "N_JOINTS", "N_CONSTRAINTS", "value", "given", "missing",
             "unknown", "shape", "out", "sin", "cos", "sympy", "Symbol", "Matrix", "Ci",
             "key"}
_RESERVED = (set(_C_KEYWORDS) | _C_LIBRARY | set(keyword.kwlist) | set(keyword.softkwlist)
             | set(dir(builtins)) | set(_CPP_KEYWORDS) | set(_MATLAB_NAMES) | _INTERNAL)
_GENERATED = re.compile(r"(S|C|SM|CM|q|qd|qdd|sigma|tau|t)[0-9]+|(FP|M|E)_.*|_.*|.*__.*",
                        re.ASCII)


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


def message_safe(text: str, limit: int = 200) -> str:
    """Text for a one-line error message: printable ASCII (quotes kept, unlike
    :func:`comment_safe`), no line breaks or control characters."""
    s = unicodedata.normalize("NFKD", str(text)).encode("ascii", "ignore").decode("ascii")
    return re.sub(r"[^\x20-\x7e]", "_", s)[:limit]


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
