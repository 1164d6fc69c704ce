"""The operation counts after each pass as a PNG chart (``robosym run --plot FILE.png``).

matplotlib is an optional dependency (``pip install 'robosym[plot]'``); it is imported only
when a chart is drawn, through the object-oriented API (no pyplot, no global state, no
display needed).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robosym.core.opcount import OpCount
from robosym.errors import InputError

MISSING = "--plot needs matplotlib: pip install 'robosym[plot]'"


def _step(item: Any, position: int) -> tuple[str, OpCount]:
    """(label, count) of one entry: a PassResult (``.method``, ``.after``), a FormResult
    (``.cost``, shown as graph_form), a ``(label, OpCount)`` pair or a bare OpCount."""
    if isinstance(item, tuple) and len(item) == 2:
        return str(item[0]), item[1]
    if isinstance(item, OpCount):
        return ("graph_form" if position == 0 else f"step {position}"), item
    if hasattr(item, "after"):
        return str(getattr(item, "method", None) or getattr(item, "command", "?")), item.after
    if hasattr(item, "cost"):
        return "graph_form", item.cost
    raise TypeError(f"cannot plot {type(item).__name__}")


def _label(name: str) -> str:
    return name.replace(" + ", "\n+ ")


def plot_passes(results: Sequence[Any], path: str | Path, title: str | None = None) -> Path:
    """Write a PNG of mul / add / fn (bars) and total (line) after each step to ``path``.

    ``results`` is the form count first, then the :class:`robosym.app.model.StepResult` of each
    pass in order.  The y axis is logarithmic when the counts span more than a factor of 20
    (exp_form's expansion would flatten everything else)."""
    try:
        from matplotlib.figure import Figure
        from matplotlib.ticker import FuncFormatter
    except ImportError:
        raise InputError(MISSING) from None
    steps = [_step(r, i) for i, r in enumerate(results)]
    if not steps:
        raise InputError("--plot: there are no passes to plot")
    labels = [_label(s[0]) for s in steps]
    mul = [s[1].mul for s in steps]
    add = [s[1].add for s in steps]
    fn = [s[1].fn for s in steps]
    total = [s[1].total for s in steps]
    x = list(range(len(steps)))

    fig = Figure(figsize=(max(7.0, 1.25 * len(steps) + 2.0), 5.2), dpi=110,
                 layout="constrained")
    ax = fig.add_subplot()
    w = 0.26
    ax.bar([i - w for i in x], mul, w, label="mul", color="#4c72b0")
    ax.bar(x, add, w, label="add", color="#55a868")
    ax.bar([i + w for i in x], fn, w, label="fn (sin/cos)", color="#c44e52")
    ax.plot(x, total, "o-", color="black", lw=1.6, label="total", zorder=3)
    for i, t in enumerate(total):
        ax.annotate(f"{t:,}", (i, t), textcoords="offset points", xytext=(0, 7),
                    ha="center", fontsize=8, zorder=4,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})
    positive = [v for v in mul + add + fn + total if v > 0]
    if positive and max(positive) > 20 * min(positive):
        ax.set_yscale("log")
        ax.set_ylim(bottom=max(0.5, min(positive) / 2), top=max(positive) * 3)
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:,.0f}"))
    else:
        ax.set_ylim(0, max([*total, 1]) * 1.15)
    ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("operations (docs/DESIGN.md §5 count)")
    ax.set_title(title or "Operations after each step")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    out = Path(path)
    try:
        fig.savefig(out, format="png")
    except OSError as exc:
        raise InputError(f"--plot: cannot write {out}: {exc.strerror or exc}") from None
    return out
