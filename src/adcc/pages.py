"""Self-contained HTML report pages (``report.html``) for a run, a comparison, a sweep, a study.

A page is one file that opens offline in any browser: its figures are embedded (PNG as
``data:`` URIs), its style and its few lines of script are inline, and it links only to the
files beside it (the raw data, the replay). Every number of a table is shown rounded and
carried exactly in the cell's ``data-value`` attribute (``repr`` of the float; a long text is
shown cut, and carried whole in ``data-text`` and its tooltip), so that a
reader (or a test) can check the page against ``metrics.json``, ``comparison.csv`` or
``results.parquet`` digit for digit. Tables sort by a chosen column (the ``sort by`` list
above each, or a click on a header).

:func:`build_page` composes a page from :class:`Block` values; the writers (``adcc.run``,
``adcc.compare``, ``adcc.sweep``, ``adcc.studies``) choose the blocks.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "REPORT",
    "Block",
    "Table",
    "build_page",
    "figures_block",
    "frame_table",
    "table_block",
    "text_block",
    "write_folder_page",
]

#: The file name of every report page.
REPORT = "report.html"
_SHORT = 90  # characters of a long text cell shown in a table (the whole in its title)


@dataclass(frozen=True)
class Table:
    """A table of a page.

    Attributes:
        columns: Column names (shown with their unit where ``units`` has one).
        rows: The rows (numbers, strings, None), each as long as ``columns``.
        units: Unit of a column, by name (shown as ``name [unit]``).
        sort_by: The column the table is first sorted by (None: as given).
        descending: Sort ``sort_by`` from the largest down.
        name: The table's id in the page (``data-table`` attribute).
    """

    columns: Sequence[str]
    rows: Sequence[Sequence[Any]]
    units: dict[str, str] = field(default_factory=dict)
    sort_by: str | None = None
    descending: bool = False
    name: str = "table"


@dataclass(frozen=True)
class Block:
    """One section of a page: a heading and its HTML."""

    heading: str
    html: str


def _fmt(value: Any) -> tuple[str, str | None]:
    """(text shown, exact value or None) of a cell."""
    if value is None:
        return "", None
    if isinstance(value, bool):
        return str(value).lower(), None
    if isinstance(value, int | float) and not isinstance(value, bool):
        x = float(value)
        if math.isnan(x):
            return "NaN", "nan"
        if math.isinf(x):
            return ("∞" if x > 0 else "-∞"), repr(x)
        if isinstance(value, int) or (x.is_integer() and abs(x) < 1e15):
            return (f"{int(x):d}" if abs(x) < 1e15 else f"{x:.4g}"), repr(x)
        return f"{x:.4g}", repr(x)
    if hasattr(value, "item"):  # a numpy scalar
        return _fmt(value.item())
    return str(value), None


def table_block(heading: str, table: Table, note: str = "") -> Block:
    """A table with a ``sort by`` list above it."""
    cols = list(table.columns)
    head = "".join(
        f'<th data-col="{html.escape(c)}">{html.escape(c)}'
        + (f" [{html.escape(table.units[c])}]" if table.units.get(c) else "")
        + "</th>"
        for c in cols
    )
    body = []
    for row in table.rows:
        cells = []
        for value in row:
            text, exact = _fmt(value)
            if exact is not None:
                attr = f' data-value="{html.escape(exact)}"'
            elif len(text) > _SHORT:  # long text: its start shown, the whole on hover
                attr = (
                    f' class="s long" data-text="{html.escape(text)}" title="{html.escape(text)}"'
                )
                text = text[: _SHORT - 1].rstrip() + "…"
            else:
                attr = ' class="s"'
            cells.append(f"<td{attr}>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    options = "".join(
        f'<option value="{k}"{" selected" if c == table.sort_by else ""}>{html.escape(c)}</option>'
        for k, c in enumerate(cols)
    )
    order = ' data-descending="1"' if table.descending else ""
    start = cols.index(table.sort_by) if table.sort_by in cols else -1
    controls = (
        f'<div class="sort">sort by <select data-for="{html.escape(table.name)}">'
        f'<option value="-1">(as written)</option>{options}</select> '
        f'<label><input type="checkbox" data-desc-for="{html.escape(table.name)}"'
        f"{' checked' if table.descending else ''}> largest first</label></div>"
    )
    note_html = f"<p>{note}</p>" if note else ""
    return Block(heading, (
        f"{note_html}{controls}<div class='scroll'><table data-table="
        f'"{html.escape(table.name)}" data-sort="{start}"{order}><thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(body)}</tbody></table></div>"
    ))  # fmt: skip


def figures_block(heading: str, paths: Iterable[Path]) -> Block:
    """The PNG figures at ``paths``, embedded (a missing file is skipped)."""
    parts = []
    for p in paths:
        p = Path(p)
        if not p.is_file():
            continue
        data = base64.b64encode(p.read_bytes()).decode("ascii")
        name = html.escape(p.name)
        parts.append(
            f'<figure><img alt="{name}" src="data:image/png;base64,{data}">'
            f"<figcaption>{name}</figcaption></figure>"
        )
    return Block(heading, "".join(parts) or "<p>(no figures: written with --no-plots)</p>")


def text_block(heading: str, lines: Iterable[str] = (), pre: str | None = None,
               links: Iterable[tuple[str, str]] = ()) -> Block:  # fmt: skip
    """Paragraph lines, a preformatted text and links to files beside the page."""
    out = "".join(f"<p>{html.escape(line)}</p>" for line in lines)
    link_list = [f'<a href="{html.escape(href)}">{html.escape(label)}</a>' for href, label in links]
    if link_list:
        out += "<p class='links'>" + " · ".join(link_list) + "</p>"
    if pre is not None:
        out += f"<pre>{html.escape(pre)}</pre>"
    return Block(heading, out)


def build_page(title: str, status: str | None, blocks: Iterable[Block], subtitle: str = "") -> str:
    """The whole page: a title, the status (coloured: ok, diverged, stalled, implausible...),
    then the blocks in order."""
    cls = "ok" if status == "ok" else "bad"
    badge = f'<span class="status {cls}" id="status">{html.escape(status)}</span>' if status else ""
    sections = "".join(
        f"<section><h2>{html.escape(b.heading)}</h2>{b.html}</section>" for b in blocks
    )
    return (
        _HEAD.replace("__TITLE__", html.escape(title))
        + f"<header><h1>{html.escape(title)} {badge}</h1>"
        + (f"<p class='sub'>{html.escape(subtitle)}</p>" if subtitle else "")
        + f"</header><main>{sections}</main>{_SCRIPT}</body></html>\n"
    )


_HEAD = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>__TITLE__ · adcc report</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{margin:0;font:14px/1.4 system-ui,sans-serif;color:#222;background:#fff}
header{padding:12px 20px;border-bottom:1px solid #ddd;background:#f6f8fa}
h1{font-size:20px;margin:0}h2{font-size:16px;margin:18px 0 6px}
main{padding:0 20px 30px}.sub{margin:4px 0 0;color:#555}
.status{font-size:13px;padding:2px 8px;border-radius:10px;vertical-align:middle}
.status.ok{background:#d7f5dd;color:#125c24}.status.bad{background:#fde2e1;color:#8a1410}
table{border-collapse:collapse;font-variant-numeric:tabular-nums}
th,td{border:1px solid #ddd;padding:3px 8px;text-align:right;white-space:nowrap}
th{background:#f0f2f4;cursor:pointer}td:first-child,th:first-child,td.s{text-align:left}
td.long{max-width:40em;overflow:hidden;text-overflow:ellipsis}
.scroll{overflow-x:auto}.sort{margin:4px 0}
figure{display:inline-block;margin:6px 10px 6px 0}figure img{max-width:100%;height:auto;
border:1px solid #eee}figcaption{font-size:12px;color:#666}
pre{background:#f6f8fa;padding:8px;overflow:auto;max-height:420px;font-size:12px}
</style></head><body>
"""

_SCRIPT = """<script>
"use strict";
function cellKey(td){const v=td.dataset.value;if(v!==undefined){const x=parseFloat(v);
 if(!isNaN(x))return [0,x];}return [1,td.textContent];}
function sortTable(t,col,desc){const b=t.tBodies[0],rows=[...b.rows];
 if(!t._orig)t._orig=rows.slice();
 if(col<0){t._orig.forEach(r=>b.appendChild(r));return;}
 rows.sort((r,s)=>{const a=cellKey(r.cells[col]),c=cellKey(s.cells[col]);
  if(a[0]!==c[0])return a[0]-c[0];const d=a[1]<c[1]?-1:a[1]>c[1]?1:0;return desc?-d:d;});
 rows.forEach(r=>b.appendChild(r));}
for(const t of document.querySelectorAll("table[data-table]")){
 const name=t.dataset.table,sel=document.querySelector(`select[data-for="${name}"]`),
  box=document.querySelector(`input[data-desc-for="${name}"]`);
 const go=()=>sortTable(t,+sel.value,box.checked);
 sel.addEventListener("change",go);box.addEventListener("change",go);
 t.querySelectorAll("th").forEach((th,k)=>th.addEventListener("click",()=>{
  if(+sel.value===k)box.checked=!box.checked;sel.value=k;go();}));
 if(+t.dataset.sort>=0)go();}
</script>"""


def frame_table(df: Any, name: str, sort_by: str | None = None, descending: bool = False,
                units: dict[str, str] | None = None) -> Table:  # fmt: skip
    """A :class:`Table` of a pandas DataFrame (its columns and rows as they are)."""
    columns = [str(c) for c in df.columns]
    # an empty text cell (a CSV's empty message: NaN, or a column of them) is empty, not NaN
    import pandas as pd

    text = [c for c in df.columns if df[c].dtype == object or df[c].isna().all()
            or pd.api.types.is_string_dtype(df[c])]  # fmt: skip
    if text:
        df = df.copy()
        df[text] = df[text].astype(object).fillna("")
    rows = [list(r) for r in df.itertuples(index=False, name=None)]
    return Table(columns, rows, units or {}, sort_by if sort_by in columns else None,
                 descending, name)  # fmt: skip


def write_folder_page(
    folder: Path,
    title: str,
    status: str,
    blocks: Sequence[Block],
    figures: Iterable[str] = (),
    links: Iterable[str] = (),
    subtitle: str = "",
) -> str:
    """Write ``report.html`` into ``folder``: ``blocks``, then the figures of ``folder`` named
    in ``figures``, then links to the files ``links`` names; returns :data:`REPORT`."""
    all_blocks = [*blocks, figures_block("Figures", [folder / f for f in figures]),
                  text_block("Files", links=[(n, n) for n in links])]  # fmt: skip
    (folder / REPORT).write_text(build_page(title, status, all_blocks, subtitle), "utf-8")
    return REPORT
