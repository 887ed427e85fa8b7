"""Render the leaderboard: a terminal table, a Markdown page and a self-contained HTML page.

The HTML page has no external resource at all (inline CSS and JS, inline SVG charts, a
Content-Security-Policy that forbids any fetch), so it works offline and from ``file://``.
Every text from an entry is escaped. Output is deterministic: same entries, same bytes.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path

from ivos_bench.atomic import write_text
from ivos_bench.leaderboard.ranking import Row, Table, rank
from ivos_bench.leaderboard.store import StoredEntry, load_entries
from ivos_bench.vocab import LOWER_IS_BETTER

DERIVED_MARK = "*"
DERIVED_NOTE = "* J&F-Mean derived as (J-Mean + F-Mean) / 2; the source gives J and F only."
KIND_MARK = {"measured": "measured", "reported": "reported"}


def _value(row: Row, table: Table, column: str) -> str:
    value = row.item.entry.score(table.split, column)
    if value is None:
        return ""
    mark = DERIVED_MARK if row.item.entry.derived(table.split, column) else ""
    return f"{value:.1f}{mark}"


def table_title(table: Table) -> str:
    """``ivos / hri / scale`` (+ the dataset fingerprint's start when there is one)."""
    fp = f" (dataset {table.fingerprint[:12]})" if table.fingerprint else ""
    return f"{table.dataset} / {table.protocol} / {table.split}{fp}"


def _cells(table: Table, row: Row) -> list[str]:
    e = row.item.entry
    return ["" if row.rank is None else str(row.rank), e.name, KIND_MARK[e.kind],
            *(_value(row, table, c) for c in table.columns), e.date]


def _header(table: Table) -> list[str]:
    return ["#", "method", "kind", *table.columns, "date"]


def _has_derived(table: Table) -> bool:
    return any(r.item.entry.derived(table.split, c) for r in table.rows for c in table.columns)


def format_terminal(tables: Sequence[Table]) -> str:
    """Plain-text tables, one per ranking, columns aligned."""
    blocks: list[str] = []
    for table in tables:
        rows = [_header(table), *(_cells(table, r) for r in table.rows)]
        widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
        numeric = {0, *range(3, len(widths) - 1)}
        lines = [f"{table_title(table)}  (ranked by {table.metric}, "
                 f"{'lower' if table.metric in LOWER_IS_BETTER else 'higher'} is better)"]
        for n, cells in enumerate(rows):
            lines.append("  ".join(c.rjust(w) if i in numeric else c.ljust(w)
                                   for i, (c, w) in enumerate(zip(cells, widths, strict=True)))
                         .rstrip())
            if n == 0:
                lines.append("  ".join("-" * w for w in widths))
        if _has_derived(table):
            lines.append(DERIVED_NOTE)
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks) + ("\n" if blocks else "")


def _md(text: str) -> str:
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def format_markdown(tables: Sequence[Table]) -> str:
    """A Markdown page: one section and pipe table per ranking."""
    out = ["# ivos-bench leaderboard", "",
           "One ranking per dataset, protocol and split (docs/leaderboard.md). Scores in percent; "
           "`reported` rows are transcribed from publications, `measured` rows were scored by "
           "ivos-bench.", ""]
    for table in tables:
        out += [f"## {_md(table_title(table))}", "",
                f"Ranked by {table.metric} "
                f"({'lower' if table.metric in LOWER_IS_BETTER else 'higher'} is better).", ""]
        header = _header(table)
        out.append("| " + " | ".join(header) + " |")
        out.append("|" + "|".join("---:" if i == 0 or 3 <= i < len(header) - 1 else "---"
                                  for i in range(len(header))) + "|")
        for row in table.rows:
            cells = _cells(table, row)
            link = row.item.entry.link
            cells[1] = f"[{_md(cells[1])}]({link})" if link else _md(cells[1])
            out.append("| " + " | ".join(cells) + " |")
        if _has_derived(table):
            out += ["", _md(DERIVED_NOTE)]
        out.append("")
    return "\n".join(out)


# --------------------------------------------------------------------------- HTML

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:2rem auto;max-width:72rem;
padding:0 1rem;color:#1d2430;background:#fff}
h1{font-size:1.6rem}h2{font-size:1.15rem;margin-top:2.2rem}
table.lb{border-collapse:collapse;width:100%;font-size:.92rem}
.lb th,.lb td{padding:.3rem .55rem;border-bottom:1px solid #dde2ea;text-align:left}
.lb td.num,.lb th.num{text-align:right;font-variant-numeric:tabular-nums}
.lb th{cursor:pointer;user-select:none;background:#f3f5f9;position:relative}
.lb th[aria-sort=ascending]::after{content:" \\25B2";font-size:.7em}
.lb th[aria-sort=descending]::after{content:" \\25BC";font-size:.7em}
.kind-reported td{color:#57606f;font-style:italic}
.badge{font-size:.75em;padding:.05rem .35rem;border-radius:.3rem;background:#e8edf5}
.kind-measured .badge{background:#d6f0dc}
.meta{color:#57606f;font-size:.85rem}
svg.chart{display:block;margin:.8rem 0 0 0}
svg .bar-measured{fill:#3a7d44}svg .bar-reported{fill:#8a96a8}
svg text{font-size:11px;fill:#1d2430}
"""

_JS = """
(function(){
  "use strict";
  function key(cell, numeric){
    var v = cell.getAttribute("data-sort");
    if (numeric) { return v === "" ? null : parseFloat(v); }
    return v.toLowerCase();
  }
  function sortTable(th){
    var table = th.closest("table"), body = table.tBodies[0];
    var col = Array.prototype.indexOf.call(th.parentNode.children, th);
    var numeric = th.getAttribute("data-type") === "num";
    var current = th.getAttribute("aria-sort");
    var dir = current === "ascending" ? -1 : current === "descending" ? 1
            : (numeric && th.getAttribute("data-better") !== "lower" ? -1 : 1);
    var rows = Array.prototype.slice.call(body.rows).map(function(r, i){
      return {row: r, k: key(r.cells[col], numeric), i: parseInt(r.getAttribute("data-order"), 10)};
    });
    rows.sort(function(a, b){
      if (a.k === b.k) { return a.i - b.i; }
      if (a.k === null) { return 1; }
      if (b.k === null) { return -1; }
      return (a.k < b.k ? -1 : 1) * dir;
    });
    rows.forEach(function(r){ body.appendChild(r.row); });
    Array.prototype.forEach.call(th.parentNode.children, function(h){
      h.removeAttribute("aria-sort");
    });
    th.setAttribute("aria-sort", dir === 1 ? "ascending" : "descending");
  }
  document.querySelectorAll("table.lb th").forEach(function(th){
    th.addEventListener("click", function(){ sortTable(th); });
  });
})();
"""

_CSP = ("default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'; "
        "img-src data:; base-uri 'none'; form-action 'none'")


def _e(text: str) -> str:
    return html.escape(text, quote=True)


def _svg_chart(table: Table) -> str:
    """Horizontal bars of the ranking metric, one per ranked entry (0-100 % scale)."""
    rows = [r for r in table.rows if r.value is not None]
    if not rows:
        return ""
    bar_h, gap, label_w, plot_w = 16, 5, 190, 420
    height = len(rows) * (bar_h + gap) + 24
    low = min(0.0, *(r.value for r in rows if r.value is not None))
    span = 100.0 - low
    zero = label_w + plot_w * (0.0 - low) / span
    parts = [f'<svg class="chart" role="img" width="{label_w + plot_w + 60}" height="{height}" '
             f'viewBox="0 0 {label_w + plot_w + 60} {height}" xmlns="http://www.w3.org/2000/svg">',
             f"<title>{_e(table.metric)} on {_e(table_title(table))}</title>"]
    for i, row in enumerate(rows):
        assert row.value is not None
        y = i * (bar_h + gap) + 4
        x0 = label_w + plot_w * (min(row.value, 0.0) - low) / span
        width = plot_w * abs(row.value) / span
        name = row.item.entry.name if len(row.item.entry.name) <= 28 else \
            row.item.entry.name[:27] + "\u2026"
        parts.append(f'<text x="{label_w - 6}" y="{y + bar_h - 4}" text-anchor="end">'
                     f"{_e(name)}</text>")
        parts.append(f'<rect class="bar-{row.item.entry.kind}" x="{x0:.1f}" y="{y}" '
                     f'width="{width:.1f}" height="{bar_h}"><title>{_e(row.item.entry.name)}: '
                     f"{row.value:.1f} ({row.item.entry.kind})</title></rect>")
        parts.append(f'<text x="{x0 + width + 4:.1f}" y="{y + bar_h - 4}">{row.value:.1f}</text>')
    axis_y = height - 14
    parts.append(f'<line x1="{zero:.1f}" y1="0" x2="{zero:.1f}" y2="{axis_y}" stroke="#57606f"/>')
    parts.append(f'<text x="{label_w + plot_w:.1f}" y="{height - 2}" text-anchor="end">'
                 f"{_e(table.metric)} (%)</text>")
    parts.append("</svg>")
    return "\n".join(parts)


def _html_table(table: Table, index: int) -> str:
    better = "lower" if table.metric in LOWER_IS_BETTER else "higher"
    heads = ['<th class="num" data-type="num" data-better="lower">#</th>',
             '<th data-type="text">method</th>', '<th data-type="text">kind</th>']
    heads += [f'<th class="num" data-type="num" data-better='
              f'"{"lower" if c in LOWER_IS_BETTER else "higher"}">{_e(c)}</th>'
              for c in table.columns]
    heads.append('<th data-type="text">date</th>')
    body: list[str] = []
    for order, row in enumerate(table.rows):
        e = row.item.entry
        name = _e(e.name)
        if e.link:
            name = f'<a href="{_e(e.link)}" rel="noopener noreferrer">{name}</a>'
        title = _e(e.description) if e.description else ""
        cells = [f'<td class="num" data-sort="{"" if row.rank is None else row.rank}">'
                 f'{"" if row.rank is None else row.rank}</td>',
                 f'<td data-sort="{_e(e.name)}" title="{title}">{name}</td>',
                 f'<td data-sort="{e.kind}"><span class="badge">{e.kind}</span></td>']
        for c in table.columns:
            value = e.score(table.split, c)
            cells.append(f'<td class="num" data-sort="{"" if value is None else repr(value)}">'
                         f"{_e(_value(row, table, c))}</td>")
        cells.append(f'<td data-sort="{_e(e.date)}">{_e(e.date)}</td>')
        body.append(f'<tr class="kind-{e.kind}" data-order="{order}" '
                    f'data-entry="{_e(row.item.id)}">' + "".join(cells) + "</tr>")
    note = f'<p class="meta">{_e(DERIVED_NOTE)}</p>' if _has_derived(table) else ""
    return (f'<section id="t{index}" data-table="{_e(table.key)}">\n'
            f"<h2>{_e(table_title(table))}</h2>\n"
            f'<p class="meta">Ranked by {_e(table.metric)} ({better} is better). '
            "Click a column to sort.</p>\n"
            f'<table class="lb"><thead><tr>{"".join(heads)}</tr></thead>\n<tbody>\n'
            + "\n".join(body) + f"\n</tbody></table>\n{note}\n{_svg_chart(table)}\n</section>")


def format_html(tables: Sequence[Table]) -> str:
    """The self-contained static page (see the module docstring)."""
    toc = "".join(f'<li><a href="#t{i}">{_e(table_title(t))}</a></li>'
                  for i, t in enumerate(tables))
    sections = "\n".join(_html_table(t, i) for i, t in enumerate(tables))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">\n'
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            "<title>ivos-bench leaderboard</title>\n"
            f"<style>{_CSS}</style>\n</head>\n<body>\n<h1>ivos-bench leaderboard</h1>\n"
            '<p class="meta">One ranking per dataset, protocol and split; scores in percent. '
            "<em>reported</em>: transcribed from a publication; <em>measured</em>: scored by "
            "ivos-bench.</p>\n"
            f"<nav><ul>{toc}</ul></nav>\n{sections}\n"
            f"<script>{_JS}</script>\n</body>\n</html>\n")


def render(leaderboard_dir: str | Path, out_dir: str | Path, *,
           dataset: str | Sequence[str] | None = None, protocol: str | Sequence[str] | None = None,
           split: str | Sequence[str] | None = None) -> list[Path]:
    """Write ``out_dir/leaderboard.md`` and ``out_dir/index.html`` for the entries of
    ``leaderboard_dir`` (optionally filtered) and return the two paths."""
    return render_entries(load_entries(leaderboard_dir), out_dir, dataset=dataset,
                          protocol=protocol, split=split)


def render_entries(entries: Sequence[StoredEntry], out_dir: str | Path, *,
                   dataset: str | Sequence[str] | None = None,
                   protocol: str | Sequence[str] | None = None,
                   split: str | Sequence[str] | None = None) -> list[Path]:
    """:func:`render` for entries already loaded (e.g. the merged shipped and user
    entries of :func:`ivos_bench.leaderboard.folders.load_board`)."""
    tables = rank(list(entries), dataset=dataset, protocol=protocol, split=split)
    out = Path(out_dir)
    md, page = out / "leaderboard.md", out / "index.html"
    write_text(md, format_markdown(tables))
    write_text(page, format_html(tables))
    return [md, page]
