"""A small report document rendered both as Markdown and as self-contained HTML.

Figures are PNG files next to ``report.md``; the HTML embeds them (base64) so it stands alone.
A report folder is written by :mod:`wing_env.report.io` (built in a temporary folder, then moved
into place; only the project's own files are ever replaced).
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Document", "write_report_folder"]


@dataclass
class Document:
    """Ordered blocks: headings, paragraphs, tables and figures."""

    title: str
    blocks: list[tuple[str, object]] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        """Add a section heading."""
        self.blocks.append(("heading", (level, text)))

    def paragraph(self, text: str) -> None:
        """Add a paragraph (inline Markdown: only `code` and **bold** are rendered in HTML)."""
        self.blocks.append(("paragraph", text))

    def table(self, headers: list[str], rows: list[list[object]]) -> None:
        """Add a table; floats are shown with 4 significant digits unless pre-formatted."""
        self.blocks.append(("table", (headers, rows)))

    def figure(self, filename: str, caption: str) -> None:
        """Add a figure (a PNG in the report folder)."""
        self.blocks.append(("figure", (filename, caption)))

    # ------------------------------------------------------------------ rendering
    @staticmethod
    def _cell(value: object) -> str:
        if value is None:
            return "–"
        if isinstance(value, float):
            return f"{value:.4g}"
        return str(value)

    def to_markdown(self) -> str:
        """Markdown text (figures linked by file name)."""
        out = [f"# {self.title}", ""]
        for kind, data in self.blocks:
            if kind == "heading":
                level, text = data
                out += ["#" * level + " " + text, ""]
            elif kind == "paragraph":
                out += [str(data), ""]
            elif kind == "table":
                headers, rows = data
                out.append("| " + " | ".join(headers) + " |")
                out.append("|" + "---|" * len(headers))
                for row in rows:
                    out.append("| " + " | ".join(self._cell(v) for v in row) + " |")
                out.append("")
            elif kind == "figure":
                name, caption = data
                out += [f"![{caption}]({name})", "", f"*{caption}*", ""]
        return "\n".join(out)

    @staticmethod
    def _inline(text: str) -> str:
        parts = html.escape(text).split("`")
        for k in range(1, len(parts), 2):
            parts[k] = f"<code>{parts[k]}</code>"
        joined = "".join(parts)
        bold = joined.split("**")
        for k in range(1, len(bold), 2):
            bold[k] = f"<b>{bold[k]}</b>"
        return "".join(bold)

    def to_html(self, folder: Path) -> str:
        """Self-contained HTML; figures read from ``folder`` and embedded."""
        body = [f"<h1>{html.escape(self.title)}</h1>"]
        for kind, data in self.blocks:
            if kind == "heading":
                level, text = data
                body.append(f"<h{level}>{html.escape(text)}</h{level}>")
            elif kind == "paragraph":
                body.append(f"<p>{self._inline(str(data))}</p>")
            elif kind == "table":
                headers, rows = data
                head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
                trs = "".join(
                    "<tr>" + "".join(f"<td>{self._inline(self._cell(v))}</td>" for v in r) + "</tr>"
                    for r in rows
                )
                body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{trs}</tbody></table>")
            elif kind == "figure":
                name, caption = data
                b64 = base64.b64encode((folder / name).read_bytes()).decode("ascii")
                body.append(
                    f'<figure><img src="data:image/png;base64,{b64}" alt="{html.escape(caption)}">'
                    f"<figcaption>{html.escape(caption)}</figcaption></figure>"
                )
        style = (
            "body{font-family:sans-serif;max-width:1000px;margin:2em auto;line-height:1.4}"
            "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;"
            "padding:3px 8px;text-align:right}th{background:#eee}img{max-width:100%}"
            "figcaption{font-style:italic;color:#444}code{background:#f3f3f3}"
        )
        return (
            "<!DOCTYPE html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(self.title)}</title><style>{style}</style></head><body>"
            + "\n".join(body)
            + "</body></html>"
        )


def write_report_folder(out, build, *, overwrite: bool = False) -> Path:
    """Write a report folder (``report.md``, ``report.html``, its PNGs) without data loss.

    Parameters
    ----------
    out : str, Path or wing_env.report.io.OutputFolder
        Final folder, preferably checked at argument time with
        :func:`wing_env.report.io.prepare_output_folder`; the rules of that module apply (only
        the project's own files are ever replaced).
    build : callable
        ``build(tmp_folder) -> Document``: writes its PNGs into ``tmp_folder``.
    overwrite : bool
        Used when ``out`` is a path: allow an existing user's folder (files are added only).

    Returns
    -------
    Path
        Path of ``report.md`` in the final folder.
    """
    from wing_env.report.io import (
        OutputFolder,
        atomic_write_text,
        prepare_output_folder,
        write_output_folder,
    )

    if not isinstance(out, OutputFolder):
        out = prepare_output_folder(out, overwrite=overwrite)

    def files(tmp: Path) -> None:
        doc = build(tmp)
        atomic_write_text(tmp / "report.md", doc.to_markdown())
        atomic_write_text(tmp / "report.html", doc.to_html(tmp))

    return write_output_folder(out, files, kind="report") / "report.md"
