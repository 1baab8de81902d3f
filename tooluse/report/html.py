"""The report as one self-contained static HTML page: inline CSS, every figure embedded as a
base64 ``data:image/png`` URI, no script and nothing fetched from the network, so the file can
be mailed or opened offline."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass

from tooluse.report.table import Table

__all__ = ["FigureBlock", "render_html", "table_html"]

_CSS = """
:root { color-scheme: light; }
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       margin: 24px 32px; color: #1d1d1f; background: #fff; }
h1 { font-size: 24px; margin: 0 0 4px; }
h2 { font-size: 17px; margin: 28px 0 8px; border-bottom: 1px solid #ddd; padding-bottom: 3px; }
p.sub { color: #555; margin: 0 0 14px; }
.summary { background: #f6f7f9; border: 1px solid #dde1e6; border-radius: 6px;
           padding: 10px 16px; margin: 12px 0 18px; }
.summary li { margin: 2px 0; }
.bad { color: #b00020; font-weight: 600; }
nav ol { columns: 2; margin: 6px 0 0; }
table { border-collapse: collapse; font-size: 12.5px; margin: 6px 0; }
th, td { border: 1px solid #d0d4da; padding: 3px 7px; vertical-align: top; text-align: left; }
th { background: #eef1f5; font-weight: 600; }
tbody tr:nth-child(even) { background: #fafbfc; }
td:first-child { white-space: nowrap; }
ul.notes { color: #555; font-size: 12px; margin: 4px 0 0; padding-left: 18px; }
figure { margin: 10px 0 18px; }
figure img { max-width: 100%; height: auto; border: 1px solid #e3e6ea; }
figcaption { color: #555; font-size: 12px; }
footer { margin-top: 32px; color: #777; font-size: 12px; }
"""


@dataclass(frozen=True)
class FigureBlock:
    """A figure of the page: its key (the element id), title and PNG bytes."""

    key: str
    title: str
    png: bytes


def table_html(t: Table) -> str:
    """One table as a ``<section>``: its title, the table, its notes."""
    esc = html.escape
    head = "".join(f"<th>{esc(c)}</th>" for c in t.columns)
    body = "\n".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>"
                     for row in t.rows)
    if not t.rows:
        body = f'<tr><td colspan="{len(t.columns)}">(no rows)</td></tr>'
    notes = ("<ul class=\"notes\">" + "".join(f"<li>{esc(n)}</li>" for n in t.notes) + "</ul>"
             if t.notes else "")
    return (f'<section id="{esc(t.key)}" class="table">\n<h2>{esc(t.title)}</h2>\n'
            f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody>\n</table>\n"
            f"{notes}\n</section>")


def _figure_html(f: FigureBlock) -> str:
    data = base64.b64encode(f.png).decode("ascii")
    esc = html.escape
    return (f'<section id="{esc(f.key)}" class="figure">\n<h2>{esc(f.title)}</h2>\n'
            f'<figure><img alt="{esc(f.title)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{esc(f.key)}.png</figcaption></figure>\n</section>")


def render_html(title: str, blocks: Sequence[Table | FigureBlock],
                summary: Sequence[tuple[str, bool]] = (), subtitle: str = "") -> str:
    """The page: ``title``, ``subtitle``, the ``summary`` lines (text, whether to show it as a
    problem, in red), a table of contents, then every table and figure in order."""
    esc = html.escape
    items = "".join(f'<li class="bad">{esc(s)}</li>' if bad else f"<li>{esc(s)}</li>"
                    for s, bad in summary)
    toc = "".join(f'<li><a href="#{esc(b.key)}">{esc(b.title)}</a></li>' for b in blocks)
    parts = [table_html(b) if isinstance(b, Table) else _figure_html(b) for b in blocks]
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{esc(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
            f"<h1>{esc(title)}</h1>\n<p class=\"sub\">{esc(subtitle)}</p>\n"
            f"<div class=\"summary\"><ul>{items}</ul></div>\n"
            f"<nav><strong>Contents</strong><ol>{toc}</ol></nav>\n"
            + "\n".join(parts)
            + "\n<footer>Written by tooluse.report from the results store alone; the thesis's "
              "numbers are those of Holladay 2019, Chapter 6.</footer>\n</body>\n</html>\n")
