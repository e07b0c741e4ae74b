"""User text in reports is escaped: no markup, no link but to a relative path, in Markdown and in HTML."""

from __future__ import annotations

import html
from pathlib import Path

from jsb_npc.report.document import Heading, Paragraph, Table, literal, to_html, to_markdown

HOSTILE = ["[x](javascript:alert(1))", "<script>alert(1)</script>", "[x](//evil.example/a)", "[x](../../etc/passwd)",
           "[x](data:text/html,hi)", "**[x](JAVASCRIPT:alert(1))**", "`<b>`", "\\[x](javascript:1)"]


def test_no_link_but_to_a_relative_path(tmp_path: Path):
    blocks = [Paragraph(text) for text in HOSTILE] + [Table(["h"], [[t] for t in HOSTILE]), Heading(2, HOSTILE[0])]
    page = to_html(blocks, tmp_path, "t")
    assert "<script>" not in page and "<b>" not in page and "href=" not in page.lower()
    ok = to_html([Paragraph("see [the run](A1.2-paper/) and [fig](figures/a.png)")], tmp_path, "t")
    assert '<a href="A1.2-paper/">the run</a>' in ok and '<a href="figures/a.png">fig</a>' in ok


def test_literal_text_shows_as_written_in_both_renderings(tmp_path: Path):
    for text in HOSTILE + ["a_b *c* | d (e) #f"]:
        page = to_html([Paragraph(literal(text))], tmp_path, "t")
        assert "<a " not in page and "<strong>" not in page and "<code>" not in page
        body = page.split("<p>")[1].split("</p>")[0]
        assert html.unescape(body) == text
        line = to_markdown([Paragraph(literal(text))]).splitlines()[0]
        unescaped = [i for i, ch in enumerate(line) if ch in "[]()`*<>|" and (i == 0 or line[i - 1] != "\\")]
        assert unescaped == [], (text, line)
