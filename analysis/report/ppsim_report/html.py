"""The report page: self-contained HTML (inline CSS, no script), the PNGs beside it."""
import html
import math

import numpy as np

CSS = """
body { font-family: sans-serif; max-width: 1200px; margin: 1.5em auto; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; margin-top: 1.8em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; vertical-align: top; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
figure { margin: 1em 0 2em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; max-width: 1100px; }
.banner { background: #fff3cd; border: 2px solid #d39e00; padding: 0.7em 1em; font-weight: bold; margin: 1em 0; }
.warn { background: #fdecea; border: 1px solid #e0a0a0; padding: 0.5em 1em; margin: 0.5em 0; }
.skipped { color: #7a4b00; background: #fff8e6; border-left: 4px solid #d39e00; padding: 0.4em 0.8em; }
.out { background: #fdecea; color: #a00; font-weight: bold; } .in { color: #060; }
code { background: #f4f4f4; padding: 0 3px; } .small { font-size: 0.85em; color: #555; }
"""


def esc(x):
    return html.escape(str(x), quote=True)


def num(x, digits=5):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return esc(x)
    if not math.isfinite(x):
        return "–"
    return f"{x:.{digits}g}"


def table(header, rows, left=1, raw=False):
    """rows: lists of cells; the first `left` columns are left-aligned; raw cells are HTML already."""
    out = ["<table>"]
    if header:
        out.append("<tr>" + "".join(f'<th class="{"l" if i < left else ""}">{esc(h)}</th>' for i, h in enumerate(header))
                   + "</tr>")
    for r in rows:
        cells = []
        for i, c in enumerate(r):
            cls = "l" if i < left else ""
            if isinstance(c, tuple):  # (html, class)
                cells.append(f'<td class="{cls} {c[1]}">{c[0]}</td>')
            else:
                cells.append(f'<td class="{cls}">{c if raw else esc(c)}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def stats_rows(names, stored, values_of, levels, compute):
    rows = []
    for name in names:
        st = stored.get(name)
        if st is None:
            st = compute(values_of(name), levels)
        q = st["quantiles"]
        rows.append([name, num(st["n"]), num(st["mean"], 6), num(st["std"], 4), num(st["se_mean"], 3)]
                    + [num(v, 6) for v in q] + [num(st["min"], 6), num(st["max"], 6)])
    return rows


def page(title, parts):
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{esc(title)}</title><style>{CSS}</style></head><body>\n" + "\n".join(parts) + "\n</body></html>\n")
