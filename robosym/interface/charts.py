"""The chart page of ``robosym serve`` (``/-/robosym``): inline SVG drawn here, no network
asset — the operation count after each pass (stacked mul, add, sin/cos) and the number of
computed variables per level.  Pure module: it takes the rows the canned queries of
:mod:`robosym.interface.serve` return.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import Any

from robosym.core.graph import VariableType

COLOURS = {"mul": "#4c72b0", "add": "#dd8452", "fn": "#55a868", "level": "#8172b3"}


def pass_chart(rows: Sequence[dict[str, Any]]) -> str:
    """Horizontal stacked bars: mul, add, sin/cos calls after each pass (inline SVG)."""
    if not rows:
        return "<p>The pass log is empty.</p>"
    label_w, bar_w, row_h = 300, 520, 26
    top = max((r["mul_after"] + r["add_after"] + r["fn_after"]) for r in rows) or 1
    height = 40 + row_h * len(rows)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{label_w + bar_w + 80}" '
             f'height="{height}" role="img" aria-label="operations per pass">']
    for n, r in enumerate(rows):
        y = 10 + n * row_h
        total = r["mul_after"] + r["add_after"] + r["fn_after"]
        parts.append(f'<text x="{label_w - 8}" y="{y + 16}" text-anchor="end">'
                     f'{n + 1}. {html.escape(r["pass_name"])}</text>')
        x = float(label_w)
        for key in ("mul", "add", "fn"):
            w = bar_w * r[f"{key}_after"] / top
            parts.append(f'<rect x="{x:.1f}" y="{y + 3}" width="{w:.1f}" height="{row_h - 6}" '
                         f'fill="{COLOURS[key]}"><title>{key} {r[key + "_after"]}</title></rect>')
            x += w
        parts.append(f'<text x="{x + 6:.1f}" y="{y + 16}" class="total">{total}</text>')
    y = 10 + len(rows) * row_h + 18
    for n, key in enumerate(("mul", "add", "fn")):
        lx = label_w + n * 120
        parts.append(f'<rect x="{lx}" y="{y - 11}" width="12" height="12" '
                     f'fill="{COLOURS[key]}"/><text x="{lx + 18}" y="{y}">'
                     f'{ {"mul": "multiplications", "add": "additions", "fn": "sin/cos"}[key]}'
                     '</text>')
    parts.append("</svg>")
    return "".join(parts)


def level_chart(rows: Sequence[dict[str, Any]]) -> str:
    """Vertical bars: number of computed (type 3) variables per level (inline SVG)."""
    levels = {int(r["level"]): int(r["variables"]) for r in rows
              if int(r["type"]) == VariableType.COMPUTED}
    if not levels:
        return "<p>The graph has no computed variables.</p>"
    last = max(levels)
    plot_w, plot_h, left, bottom = 820, 220, 50, 40
    w = plot_w / last
    top = max(levels.values())
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{left + plot_w + 20}" '
             f'height="{plot_h + bottom + 20}" role="img" aria-label="variables per level">',
             f'<line x1="{left}" y1="{plot_h + 10}" x2="{left + plot_w}" y2="{plot_h + 10}" '
             'stroke="#444"/>',
             f'<text x="{left - 6}" y="20" text-anchor="end">{top}</text>',
             f'<text x="{left - 6}" y="{plot_h + 10}" text-anchor="end">0</text>']
    step = max(1, round(last / 20))
    for lvl in range(1, last + 1):
        cnt = levels.get(lvl, 0)
        h = plot_h * cnt / top
        x = left + (lvl - 1) * w
        parts.append(f'<rect x="{x + 1:.1f}" y="{plot_h + 10 - h:.1f}" width="{max(w - 2, 1):.1f}"'
                     f' height="{h:.1f}" fill="{COLOURS["level"]}"><title>level {lvl}: {cnt} '
                     'variables</title></rect>')
        if lvl % step == 0 or lvl == 1:
            parts.append(f'<text x="{x + w / 2:.1f}" y="{plot_h + 28}" text-anchor="middle">'
                         f'{lvl}</text>')
    parts.append(f'<text x="{left + plot_w / 2}" y="{plot_h + 50}" text-anchor="middle">'
                 'level</text></svg>')
    return "".join(parts)


def chart_page(title: str, db_name: str, passes: Sequence[dict[str, Any]],
               levels: Sequence[dict[str, Any]]) -> str:
    """The whole page: two inline SVG charts and a table of the figures; no network asset."""
    computed = sum(int(r["variables"]) for r in levels if int(r["type"]) == VariableType.COMPUTED)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}: charts</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em 2em; color: #222; }}
svg text {{ font-size: 13px; font-family: sans-serif; fill: #222; }}
svg text.total {{ font-weight: bold; }}
h2 {{ font-size: 1.1em; margin-top: 1.6em; }}
</style></head><body>
<p><a href="/">{html.escape(title)}</a> · <a href="/{html.escape(db_name)}/pass_log">pass log</a> ·
<a href="/{html.escape(db_name)}/variables_by_level">variables by level</a></p>
<h1>{html.escape(title)}</h1>
<h2>Operations after each pass (mul + add + sin/cos)</h2>
{pass_chart(passes)}
<h2>Computed variables per level ({computed} in all)</h2>
{level_chart(levels)}
</body></html>
"""
