"""A report table: a title, columns, rows of cells and notes, written as Markdown, CSV or LaTeX.

Cells are strings already formatted for people (numbers with their units or intervals); the
CSV also carries ``raw`` values where a table keeps them (``Table.raw``: one dict per row of
machine-readable numbers), so a spreadsheet need not parse "0.41 [0.37, 0.45]".
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Table"]


@dataclass
class Table:
    """``key`` names the files (``table_6_1`` -> ``table_6_1.md``, ``.csv``, ``.tex``)."""

    key: str
    title: str
    columns: list[str]
    rows: list[list[str]]
    notes: list[str] = field(default_factory=list)
    raw: list[dict[str, Any]] = field(default_factory=list)
    numbers: list[tuple[str, str, Any, str, float]] = field(default_factory=list)
    """(row, quantity, leaf, unit, scale) of every rate, spread and mean the table shows (the
    numbers a comparison of two stores reads), where the table was made from columns."""

    def to_markdown(self) -> str:
        def esc(s: str) -> str:
            return s.replace("|", "\\|")

        lines = [f"### {self.title}", "", "| " + " | ".join(esc(c) for c in self.columns) + " |",
                 "|" + "|".join("---" for _ in self.columns) + "|"]
        lines += ["| " + " | ".join(esc(c) for c in row) + " |" for row in self.rows]
        if self.notes:
            lines.append("")
            lines += [f"- {n}" for n in self.notes]
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        if self.raw:
            keys = list(dict.fromkeys(k for r in self.raw for k in r))
            w.writerow(keys)
            for r in self.raw:
                w.writerow(["" if r.get(k) is None else r.get(k) for k in keys])
        else:
            w.writerow(self.columns)
            w.writerows(self.rows)
        return buf.getvalue()

    def to_latex(self) -> str:
        """A booktabs ``table``; every cell escaped in one pass (so the braces of
        ``\\textbackslash{}`` are not escaped again), ±, × and – as LaTeX."""

        def esc(s: str) -> str:
            return _LATEX_SPECIAL.sub(lambda m: _LATEX[m.group(0)], s)

        spec = "l" + "r" * (len(self.columns) - 1)
        lines = [r"\begin{table}[t]", r"\centering", rf"\caption{{{esc(self.title)}}}",
                 rf"\begin{{tabular}}{{{spec}}}", r"\toprule",
                 " & ".join(esc(c) for c in self.columns) + r" \\", r"\midrule"]
        lines += [" & ".join(esc(c) for c in row) + r" \\" for row in self.rows]
        lines += [r"\bottomrule", r"\end{tabular}"]
        if self.notes:
            lines += [r"\par\smallskip\footnotesize"] + [esc(n) + r"\par" for n in self.notes]
        lines += [r"\end{table}"]
        return "\n".join(lines) + "\n"


_LATEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
          "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\^{}",
          "±": r"$\pm$", "×": r"$\times$", "–": "--", "—": "---", "≤": r"$\le$",
          "≥": r"$\ge$", "∩": r"$\cap$", "…": r"\dots{}", "−": r"$-$"}
_LATEX_SPECIAL = re.compile("|".join(re.escape(k) for k in _LATEX))
