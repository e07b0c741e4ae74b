"""The figures of the speed-robustness study: peak error against initial speed over the grid, and the worst
run's speed, errors and control surfaces with their limits. Same style as every other figure (`report.style`)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ..aircraft.model import CONTROL_NAMES
from ..runs.result import RunResult
from .figures import PRIMARY_CONTROL, signal_grid
from .style import axis_label, legend_strip, plt, save_figure

__all__ = ["plot_speed_grid", "plot_worst_case", "SERIES_STYLES"]

#: colour = controller variant (not a plant colour: every run of the study is on jsbsim-full), marker and line
#: = design condition. Design FC1 is drawn under FC2 as a wide translucent line with open squares, so where the
#: two coincide (the scheduled laws are identical) both stay visible.
SERIES_STYLES = {
    ("fixed", "FC2"): dict(color="#333333", ls="-", lw=1.4, marker="o", ms=5, zorder=3),
    ("fixed", "FC1"): dict(color="#333333", ls=(0, (5, 2.5)), lw=3.2, alpha=0.45, marker="s", ms=9, mfc="none", zorder=2),
    ("scheduled", "FC2"): dict(color="#9467bd", ls="-", lw=1.4, marker="o", ms=5, zorder=3),
    ("scheduled", "FC1"): dict(color="#9467bd", ls=(0, (5, 2.5)), lw=3.2, alpha=0.45, marker="s", ms=9, mfc="none",
                               zorder=2),
}


def plot_speed_grid(table: pd.DataFrame, outputs: Sequence[str], throttles: Sequence[str], path: Path | None, title: str,
                    formats: Sequence[str] = ()):
    """e_max per output (rows) against the initial speed offset, one column per throttle policy, log scale
    shared along each row; x marks runs that stopped early. Saved to `path` (and `formats`), or returned."""
    throttles = [t for t in throttles if t in set(table["throttle"])]
    fig, axes = plt.subplots(len(outputs), len(throttles), figsize=(max(6.5, 3.6 * len(throttles) + 0.8), 2.5 * len(outputs) + 1.4),
                             sharex=True, sharey="row", squeeze=False, layout="constrained")
    stopped = False
    for j, throttle in enumerate(throttles):
        for i, output in enumerate(outputs):
            ax = axes[i][j]
            column = f"e_max_{output}_deg"
            for (variant, fc), group in table[table["throttle"] == throttle].groupby(["variant", "design_fc"]):
                group = group.sort_values("speed_offset_pct")
                ax.plot(group["speed_offset_pct"], group[column], **SERIES_STYLES.get((variant, fc), dict(color="0.5")))
                bad = group[group["status"] != "ok"]
                ax.plot(bad["speed_offset_pct"], bad[column], "x", color="#d62728", ms=9, mew=2, zorder=4)
                stopped |= not bad.empty
            ax.set_yscale("log")
            ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.grid(True, which="both", alpha=0.25)
            if i == 0:
                ax.set_title(f"throttle: {throttle}", fontsize=10)
            if j == 0:
                ax.set_ylabel(axis_label(f"{output}_err_deg", prefix="peak "), fontsize=9)
            if i == len(outputs) - 1:
                ax.set_xlabel("initial speed offset (%)", fontsize=9)
    handles = [Line2D([], [], label=f"{variant} law, design {fc}", **style) for (variant, fc), style in SERIES_STYLES.items()
               if ((table["variant"] == variant) & (table["design_fc"] == fc)).any()]
    if stopped:
        handles.append(Line2D([], [], color="#d62728", ls="none", marker="x", ms=9, mew=2, label="run stopped early"))
    legend_strip(fig, handles)
    fig.suptitle(f"Peak tracking error against initial speed, {title}\n(all runs on jsbsim-full; log scale shared along "
                 "each row)", fontsize=11)
    return fig if path is None else save_figure(fig, path, formats)


def plot_worst_case(result: RunResult, title: str, path: Path | None, formats: Sequence[str] = ()):
    """The worst run: airspeed, dynamic pressure and load factor; each output's error; the control surfaces
    (each output's main control below its error) with the limits the law applied. Saved or returned."""
    outputs = result.output_names
    rows = [["V_fps", "qbar_psf", "nz_g"], [f"{o}_err_deg" for o in outputs],
            [f"{PRIMARY_CONTROL.get(o, CONTROL_NAMES[i])}_deg" for i, o in enumerate(outputs)]]
    fig = signal_grid([result], rows, title, width=12.0, row_height=2.3)
    return fig if path is None else save_figure(fig, path, formats)
