"""A small report builder: sections of text, tables and figures rendered to Markdown and HTML.

Every number in a report is passed in by the pipeline that computed it; nothing is pasted.
"""

from __future__ import annotations

import dataclasses
import html
import math
import re
from pathlib import Path
from typing import Any, Sequence

from .._atomic import atomic_write_text


def format_value(value: Any, digits: int = 5) -> str:
    """Format a number for a table cell (5 significant digits; text passes through)."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int,)) and not isinstance(value, bool):
        return str(value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(x):
        return "nan"
    if x == 0.0:
        return "0"
    if 1e-3 <= abs(x) < 1e6:
        return f"{x:.{digits}g}"
    return f"{x:.{max(digits - 1, 1)}e}"


def _inline_html(text: str) -> str:
    """Escape text for HTML and render the inline Markdown used in reports: **bold** and `code`."""
    out = html.escape(text)
    out = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", out)
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", out)


@dataclasses.dataclass
class Table:
    """A table: column names and rows (sequences of values), with an optional caption."""

    columns: Sequence[str]
    rows: list[Sequence[Any]]
    caption: str = ""


@dataclasses.dataclass
class Figure:
    """A PNG figure (path relative to the report folder) with its caption."""

    path: str
    caption: str


@dataclasses.dataclass
class Section:
    """A report section: a title and a list of blocks (str paragraphs, Tables, Figures)."""

    title: str
    blocks: list[Any] = dataclasses.field(default_factory=list)

    def text(self, paragraph: str) -> "Section":
        """Append a paragraph (Markdown) and return the section."""
        self.blocks.append(paragraph)
        return self

    def table(self, columns, rows, caption: str = "") -> "Section":
        """Append a table and return the section."""
        self.blocks.append(Table(list(columns), [list(r) for r in rows], caption))
        return self

    def figure(self, path, caption: str) -> "Section":
        """Append a figure and return the section."""
        self.blocks.append(Figure(str(path), caption))
        return self


@dataclasses.dataclass
class Report:
    """A whole report: title, preamble paragraphs and sections."""

    title: str
    sections: list[Section] = dataclasses.field(default_factory=list)
    preamble: list[str] = dataclasses.field(default_factory=list)

    def section(self, title: str) -> Section:
        """Start a new section and return it."""
        s = Section(title)
        self.sections.append(s)
        return s

    # -- rendering ---------------------------------------------------------------------
    def to_markdown(self) -> str:
        """Render the report as GitHub-flavoured Markdown."""
        out = [f"# {self.title}", ""]
        out += [p + "\n" for p in self.preamble]
        for s in self.sections:
            out += [f"## {s.title}", ""]
            for b in s.blocks:
                if isinstance(b, Table):
                    if b.caption:
                        out += [f"**{b.caption}**", ""]
                    out.append("| " + " | ".join(b.columns) + " |")
                    out.append("|" + "|".join("---" for _ in b.columns) + "|")
                    for r in b.rows:
                        out.append("| " + " | ".join(format_value(v).replace("|", "\\|") for v in r) + " |")
                    out.append("")
                elif isinstance(b, Figure):
                    out += [f"![{b.caption}]({b.path})", "", f"*{b.caption}*", ""]
                else:
                    out += [str(b), ""]
        return "\n".join(out)

    def to_html(self) -> str:
        """Render the report as a standalone HTML page."""
        e = html.escape
        out = [
            "<!DOCTYPE html><html><head><meta charset='utf-8'>",
            f"<title>{e(self.title)}</title>",
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
            "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
            "font-size:90%}th{background:#eee}img{max-width:100%}figcaption{font-style:italic}</style>",
            "</head><body>",
            f"<h1>{e(self.title)}</h1>",
        ]
        out += [f"<p>{_inline_html(p)}</p>" for p in self.preamble]
        for s in self.sections:
            out.append(f"<h2>{e(s.title)}</h2>")
            for b in s.blocks:
                if isinstance(b, Table):
                    out.append("<table>")
                    if b.caption:
                        out.append(f"<caption>{e(b.caption)}</caption>")
                    out.append("<tr>" + "".join(f"<th>{e(c)}</th>" for c in b.columns) + "</tr>")
                    for r in b.rows:
                        out.append("<tr>" + "".join(f"<td>{e(format_value(v))}</td>" for v in r) + "</tr>")
                    out.append("</table>")
                elif isinstance(b, Figure):
                    out.append(f"<figure><img src='{e(b.path)}'><figcaption>{e(b.caption)}</figcaption></figure>")
                else:
                    out.append(f"<p>{_inline_html(str(b))}</p>")
        out.append("</body></html>")
        return "\n".join(out)

    def write(self, folder: str | Path) -> tuple[Path, Path]:
        """Write ``report.md`` and ``report.html`` atomically into `folder`; return both paths."""
        folder = Path(folder)
        md = atomic_write_text(folder / "report.md", self.to_markdown())
        ht = atomic_write_text(folder / "report.html", self.to_html())
        return md, ht
