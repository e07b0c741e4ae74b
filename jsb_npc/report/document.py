"""A small document model for reports: headings, paragraphs, tables, images; rendered to Markdown and to
self-contained HTML (images embedded as base64), so both files carry the same content."""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence, Union

__all__ = ["Heading", "Paragraph", "Bullets", "Table", "Image", "Block", "anchor", "contents", "to_markdown", "to_html",
           "literal"]


@dataclass(frozen=True)
class Heading:
    level: int
    text: str


@dataclass(frozen=True)
class Paragraph:
    text: str  # **bold** and `code` allowed


@dataclass(frozen=True)
class Bullets:
    items: Sequence[str]  # inline markup as in Paragraph


@dataclass(frozen=True)
class Table:
    header: Sequence[str]
    rows: Sequence[Sequence[str]]
    #: rows that start a group (a rule above them in HTML)
    group_starts: Sequence[int] = ()


@dataclass(frozen=True)
class Image:
    path: str  # relative to the report's folder
    caption: str


Block = Union[Heading, Paragraph, Bullets, Table, Image]


def anchor(text: str) -> str:
    """The id GitHub gives a heading (lower case, punctuation dropped, spaces to '-'); the HTML uses the same."""
    text = re.sub(r"[`*]", "", text).strip().lower()
    return re.sub(r"\s", "-", re.sub(r"[^\w\- ]", "", text))


def contents(blocks: Sequence[Block], level: int = 2) -> Bullets:
    """A table of contents: a link to every heading of `level`."""
    return Bullets([f"[{b.text}](#{anchor(b.text)})" for b in blocks if isinstance(b, Heading) and b.level == level])


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|")


def to_markdown(blocks: Sequence[Block]) -> str:
    """GitHub-flavoured Markdown."""
    out: list[str] = []
    for block in blocks:
        if isinstance(block, Heading):
            out += ["#" * block.level + " " + block.text, ""]
        elif isinstance(block, Paragraph):
            out += [block.text, ""]
        elif isinstance(block, Bullets):
            out += [f"- {item}" for item in block.items] + [""]
        elif isinstance(block, Table):
            out.append("| " + " | ".join(_md_cell(h) for h in block.header) + " |")
            out.append("|" + "---|" * len(block.header))
            out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in block.rows]
            out.append("")
        elif isinstance(block, Image):
            out += [f"![{block.caption}]({block.path})", ""]
    return "\n".join(out)


#: Markdown punctuation that `literal` escapes
_MARKUP = "\\`*_[]()#|<>!"
#: a link target the report may make: a relative path (no scheme, no leading slash)
_RELATIVE = re.compile(r"[A-Za-z0-9._~/-]*(#[A-Za-z0-9._-]*)?")
_TOKEN = re.compile(r"\\(.)|\*\*(.+?)\*\*|`(.+?)`|\[(.+?)\]\((.+?)\)", re.S)


def literal(text: str) -> str:
    """User text (a description, a source) for a block: every Markdown character escaped, so it shows as
    written and can make no link or markup in either rendering."""
    return "".join(f"\\{ch}" if ch in _MARKUP else ch for ch in str(text))


def _inline(text: str) -> str:
    """HTML of the small Markdown subset the blocks use: \\-escapes, **bold**, `code`, [text](relative/path).
    Everything is HTML-escaped; a link whose target is not a relative path stays text."""
    out, last = [], 0
    for match in _TOKEN.finditer(text):
        out.append(html.escape(text[last:match.start()]))
        escaped, bold, code, label, href = match.groups()
        if escaped is not None:
            out.append(html.escape(escaped))
        elif bold is not None:
            out.append(f"<strong>{_inline(bold)}</strong>")
        elif code is not None:
            out.append(f"<code>{html.escape(code)}</code>")
        elif _RELATIVE.fullmatch(href) and not href.startswith(("/", "//")) and ".." not in href.split("/"):
            out.append(f'<a href="{html.escape(href)}">{_inline(label)}</a>')
        else:
            out.append(html.escape(match.group(0)))
        last = match.end()
    out.append(html.escape(text[last:]))
    return "".join(out)


_CSS = """
body { font-family: system-ui, sans-serif; max-width: 1180px; margin: 2em auto; padding: 0 1em; color: #222;
       line-height: 1.45; }
h1 { border-bottom: 2px solid #ddd; } h2 { border-bottom: 1px solid #eee; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: right; }
th { font-weight: 600; vertical-align: bottom; } td { white-space: nowrap; } tr.group td { border-top: 2px solid #999; }
.table { overflow-x: auto; max-width: 100%; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #555; font-size: 0.9em; } code { background: #f5f5f5; padding: 0 0.2em; }
"""


def to_html(blocks: Sequence[Block], base: Path, title: str) -> str:
    """One self-contained HTML page; images are read from `base` and embedded."""
    body: list[str] = []
    for block in blocks:
        if isinstance(block, Heading):
            body.append(f'<h{block.level} id="{anchor(block.text)}">{_inline(block.text)}</h{block.level}>')
        elif isinstance(block, Paragraph):
            body.append(f"<p>{_inline(block.text)}</p>")
        elif isinstance(block, Bullets):
            body.append("<ul>" + "".join(f"<li>{_inline(item)}</li>" for item in block.items) + "</ul>")
        elif isinstance(block, Table):
            head = "".join(f"<th>{_inline(h)}</th>" for h in block.header)
            rows = "".join(('<tr class="group">' if i in block.group_starts and i else "<tr>")
                           + "".join(f"<td>{_inline(str(c))}</td>" for c in row) + "</tr>" for i, row in enumerate(block.rows))
            body.append(f'<div class="table"><table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table></div>')
        elif isinstance(block, Image):
            data = base64.b64encode((base / block.path).read_bytes()).decode("ascii")
            mime = "image/svg+xml" if block.path.endswith(".svg") else "image/png"
            body.append(f'<figure><img alt="{html.escape(block.caption)}" src="data:{mime};base64,{data}">'
                        f"<figcaption>{html.escape(block.caption)}</figcaption></figure>")
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{_CSS}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
