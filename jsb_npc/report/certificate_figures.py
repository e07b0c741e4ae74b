"""The Sec. IV certificate of runs (`analysis.certificate`): ||s|| against its bound, and ||beta_0|| against 1."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..runs.result import RunResult
from .style import LINE_WIDTH, extremes_kept, plant_color, save_figure, stacked_panels

__all__ = ["plot_certificate"]

_DEG = math.degrees(1.0)


def plot_certificate(results: Sequence[RunResult], path: str | Path | None = None, title: str = "",
                     formats: Sequence[str] = (), plant_names: Mapping[str, str] | None = None):
    """Per run (its plant's colour): top, ||s|| solid and the bound mu (h sup||eta_1|| + sup||eta_2||) dashed
    (deg/s, log scale); bottom, ||beta_0(x(t))|| with the condition gamma_0 < 1 drawn at 1. Saved to `path`
    (and `formats`), or returned."""
    fig, top, bottom = stacked_panels(title)
    names = plant_names or {}
    for result in results:
        t, color = result.column("t"), plant_color(result.plant_model)  # thinned as the history figures are
        name = names.get(result.plant_model, result.plant_model)
        s, bound = result.column("s_norm") * _DEG, result.column("s_bound") * _DEG
        top.semilogy(*extremes_kept(t, np.where(s > 0, s, np.nan)), color=color, lw=LINE_WIDTH, label=f"||s||, {name}")
        top.semilogy(*extremes_kept(t, np.where(np.isfinite(bound) & (bound > 0), bound, np.nan)), color=color, lw=0.9,
                     ls=(0, (4, 2.5)), label=f"bound, {name}")
        bottom.plot(*extremes_kept(t, result.column("beta0_norm")), color=color, lw=LINE_WIDTH, label=name)
    peaks = [np.nanmax(r.column("s_norm")) * _DEG for r in results if np.isfinite(r.column("s_norm")).any()]
    if peaks and max(peaks) > 0:
        top.set_ylim(bottom=1e-4 * max(peaks))  # four decades below the largest ||s||: s(0) = 0 is not drawn
    bottom.axhline(1.0, color="0.3", lw=0.9, ls=(0, (10, 3)), label="gamma_0 = 1 (Eq. 22)")
    top.set_ylabel("||s|| and its bound (deg/s)", fontsize=9)
    bottom.set_ylabel(r"$\|\beta_0(x(t))\|$ (-)", fontsize=9)
    bottom.set_xlabel("time $t$ (s)", fontsize=9)
    top.legend(fontsize=8, ncols=2)
    bottom.legend(fontsize=8)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.4)
    return fig if path is None else save_figure(fig, path, formats)
