"""Figures kept by a process between the figures it saves, emptied and drawn again for the next one of the same
layout. Building a 19-panel figure (its axes and their tick objects) costs about as much as drawing it, and
`reproduce` saves the same two layouts once per case; a kept figure gives the same image byte for byte as a
new one (tests/test_figures.py).

A layout's key must name everything a figure's build fixes (the grid of panels, the figure's size, the legend's
rows, the title's lines); what a draw sets (the lines, the axis labels, the split panels' titles, the legend, the
title's text) is emptied by `empty` or set again by the draw. A figure is kept with the matplotlib settings
(`rcParams`) of its draw and given out only under the same ones. It is taken out while it is drawn, so
two threads never draw into one.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any, Hashable

import matplotlib
from matplotlib.transforms import Bbox

__all__ = ["take", "keep", "empty", "clear", "MAX_KEPT"]

#: layouts kept per process (a reproduce worker keeps 3: the panels, the errors, the F-16's one-column errors)
MAX_KEPT = 4
_KEPT: OrderedDict[Hashable, tuple[Any, dict]] = OrderedDict()
_LOCK = threading.Lock()


def _settings() -> dict:
    """matplotlib's settings now, as a plain dict (read from its storage: 15 us instead of 90 us through its
    validated lookups)."""
    return dict(dict.items(matplotlib.rcParams))


def take(key: Hashable) -> Any | None:
    """The figure kept for `key` (with what its builder returned beside it), taken out of the store, or None (also
    when matplotlib's settings changed since it was built)."""
    with _LOCK:
        built, settings = _KEPT.pop(key, (None, None))
    return built if built is not None and settings == _settings() else None


def keep(key: Hashable, built: Any) -> None:
    """Keep `built` (a figure and its parts) for the next figure of layout `key`; the oldest layout goes past
    MAX_KEPT."""
    settings = _settings()
    with _LOCK:
        _KEPT[key] = (built, settings)
        while len(_KEPT) > MAX_KEPT:
            _KEPT.popitem(last=False)


def clear() -> None:
    """Drop every kept figure (a process done drawing; a test that wants new figures)."""
    with _LOCK:
        _KEPT.clear()


def empty(fig) -> None:
    """Remove what a draw added to `fig`: every line, the axes' titles, the figure's legends; each axes' data and
    view limits as in a new axes, and autoscaled (a panel whose new data are all NaN would keep the old view)."""
    for ax in fig.axes:
        for line in list(ax.lines):
            line.remove()
        for loc in ("left", "center", "right"):
            ax.set_title("", loc=loc)
        ax.relim()
        ax.viewLim.set(Bbox.unit())
        ax.set_autoscale_on(True)
    for legend in list(fig.legends):
        legend.remove()
