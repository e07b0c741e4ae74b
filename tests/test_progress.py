"""The progress bar: redrawn in place on a terminal, one line per 10 % elsewhere."""

from __future__ import annotations

import io

from jsb_npc.progress import Progress


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_pipe_gets_a_line_per_decile():
    stream = io.StringIO()
    bar = Progress(160, "robustness", stream)
    for _ in range(160):
        bar.advance()
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11 and lines[-1].startswith("robustness [" + "#" * 30 + "] 160/160")


def test_terminal_redraws_in_place():
    stream = FakeTerminal()
    bar = Progress(4, "runs", stream)
    for _ in range(4):
        bar.advance()
    bar.close()
    text = stream.getvalue()
    assert text.count("\r") == 4 and text.endswith("\n") and text.count("\n") == 1
