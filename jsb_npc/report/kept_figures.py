"""Figures kept by a process between the figures it saves, emptied and drawn again for the next one of the same
layout. Building a 19-panel figure (its axes and their tick objects) costs about as much as drawing it, and
`reproduce` saves the same two layouts once per case; a kept figure gives the same image byte for byte as a
new one (tests/test_figures.py).

A layout's key must name everything a figure's build fixes (the panels, which of them are split, the figure's
size, the legend's rows and columns, the title's lines); what a draw sets (the lines, the split panels' titles,
the legend's entries, the title's text) is emptied by `empty`. A kept figure is taken out while it is drawn,
so two threads never draw into one.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any, Hashable

__all__ = ["take", "keep", "empty", "clear", "MAX_KEPT"]

#: layouts kept per process (reproduce draws 2, a study's report 1 or 2)
MAX_KEPT = 4
_KEPT: OrderedDict[Hashable, Any] = OrderedDict()
_LOCK = threading.Lock()


def take(key: Hashable) -> Any | None:
    """The figure kept for `key` (with what its builder returned beside it), taken out of the store, or None."""
    with _LOCK:
        return _KEPT.pop(key, None)


def keep(key: Hashable, built: Any) -> None:
    """Keep `built` (a figure and its parts) for the next figure of layout `key`; the oldest layout goes past
    MAX_KEPT."""
    with _LOCK:
        _KEPT[key] = built
        while len(_KEPT) > MAX_KEPT:
            _KEPT.popitem(last=False)


def clear() -> None:
    """Drop every kept figure (a process done drawing; a test that wants new figures)."""
    with _LOCK:
        _KEPT.clear()


def empty(fig) -> None:
    """Remove what a draw added to `fig`: every line, the axes' titles, the figure's legends; each axes' data
    limits reset, as in a new axes."""
    for ax in fig.axes:
        for line in list(ax.lines):
            line.remove()
        for loc in ("left", "center", "right"):
            ax.set_title("", loc=loc)
        ax.relim()
    for legend in list(fig.legends):
        legend.remove()
