"""The figures of the speed-robustness study: peak error against initial speed over the grid, and the worst
run's speed, errors and control surfaces with their limits. Same style as every other figure (`report.style`)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ..aircraft.model import CONTROL_NAMES
from ..runs.result import RunResult
from ..units import unit_of
from .figures import signal_grid
from .style import axis_label, legend_strip, plt, save_figure

__all__ = ["plot_speed_grid", "plot_worst_case", "SERIES_STYLES", "plot_ecdf", "plot_sensitivity", "plot_pass_heatmap",
           "grid_axis_label", "PASS_BOUND_LABEL", "plot_pareto"]

#: the legend text of the ECDF's pass-bound lines
PASS_BOUND_LABEL = "pass bound (the study's [pass] e_max_deg)"
_BOUND_STYLE = dict(color="#d62728", ls=(0, (4, 2.5)), lw=1.0)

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
    shared along each row; x marks runs that did not end ok (the legend names their statuses). Saved to `path` (and
    `formats`), or returned."""
    throttles = [t for t in throttles if t in set(table["throttle"])]
    fig, axes = plt.subplots(len(outputs), len(throttles), figsize=(max(6.5, 3.6 * len(throttles) + 0.8), 2.5 * len(outputs) + 1.4),
                             sharex=True, sharey="row", squeeze=False, layout="constrained")
    not_ok: set[str] = set()
    for j, throttle in enumerate(throttles):
        for i, output in enumerate(outputs):
            ax = axes[i][j]
            column = f"e_max_{output}_deg"
            for (variant, fc), group in table[table["throttle"] == throttle].groupby(["variant", "design_fc"]):
                group = group.sort_values("speed_offset_pct")
                ax.plot(group["speed_offset_pct"], group[column], **SERIES_STYLES.get((variant, fc), dict(color="0.5")))
                bad = group[group["status"] != "ok"]
                ax.plot(bad["speed_offset_pct"], bad[column], "x", color="#d62728", ms=9, mew=2, zorder=4)
                not_ok |= set(bad["status"])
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
    if not_ok:
        handles.append(Line2D([], [], color="#d62728", ls="none", marker="x", ms=9, mew=2,
                              label="run ended " + " or ".join(sorted(not_ok))))
    legend_strip(fig, handles)
    fig.suptitle(f"Peak tracking error against initial speed, {title}\n(all runs on jsbsim-full; log scale shared along "
                 "each row)", fontsize=11)
    return fig if path is None else save_figure(fig, path, formats)


def plot_worst_case(result: RunResult, title: str, path: Path | None, formats: Sequence[str] = ()):
    """The worst run: airspeed, dynamic pressure and load factor; each output's error; the control surfaces in
    the order of every table (aileron, rudder, elevator) with the limits the law applied. Saved or returned."""
    rows = [["V_fps", "qbar_psf", "nz_g"], [f"{o}_err_deg" for o in result.output_names],
            [f"{c}_deg" for c in CONTROL_NAMES]]
    fig = signal_grid([result], rows, title, width=12.0, row_height=2.3)
    return fig if path is None else save_figure(fig, path, formats)


def plot_ecdf(table: pd.DataFrame, outputs: Sequence[str], path: Path | None, bounds: Sequence[float] | None = None):
    """The empirical distribution of e_max per output over a study's runs (log x), the pass bound dashed and named
    in the legend. Saved to `path`, or returned."""
    fig, axes = plt.subplots(1, len(outputs), figsize=(3.6 * len(outputs) + 0.6, 3.2), squeeze=False, layout="constrained")
    for j, output in enumerate(outputs):
        ax = axes[0][j]
        column = table.get(f"e_max_{output}_deg", pd.Series(dtype=float))  # a table without it: no curve
        values = np.sort(pd.to_numeric(column, errors="coerce").dropna().to_numpy())
        if values.size:
            ax.step(values, np.arange(1, values.size + 1) / values.size, where="post", color="#333333", lw=1.4)
            if values.min() > 0:
                ax.set_xscale("log")
        if bounds is not None:
            ax.axvline(bounds[j], label=PASS_BOUND_LABEL, **_BOUND_STYLE)
        ax.set_xlabel(axis_label(f"{output}_err_deg", prefix="peak "), fontsize=9)
        ax.set_ylim(0, 1.02)
        ax.grid(True, which="both", alpha=0.25)
        if j == 0:
            ax.set_ylabel("fraction of runs", fontsize=9)
    if bounds is not None:
        legend_strip(fig, [Line2D([], [], label=PASS_BOUND_LABEL, **_BOUND_STYLE)])
    fig.suptitle(f"Distribution of the peak tracking error ({len(table)} runs)", fontsize=11)
    return fig if path is None else save_figure(fig, path)


def plot_sensitivity(table: pd.DataFrame, outputs: Sequence[str], parameters: Sequence[str], path: Path) -> Path | None:
    """e_max per output (columns) against each parameter (rows); runs that did not end ok as red x."""
    fig, axes = plt.subplots(len(parameters), len(outputs), figsize=(3.6 * len(outputs) + 0.6, 2.8 * len(parameters) + 0.8),
                             squeeze=False, layout="constrained")
    drawn = False
    for i, parameter in enumerate(parameters):
        x = table[parameter]
        numeric = pd.to_numeric(x, errors="coerce")
        if numeric.isna().any():  # a choice: its levels in order of appearance
            levels = list(dict.fromkeys(x.astype(str)))
            numeric = x.astype(str).map({v: k for k, v in enumerate(levels)}).astype(float)
        else:
            levels = None
        bad = (table["status"] != "ok").to_numpy()
        for j, output in enumerate(outputs):
            ax = axes[i][j]
            y = pd.to_numeric(table[f"e_max_{output}_deg"], errors="coerce")
            ax.plot(numeric[~bad], y[~bad], "o", ms=3.5, color="#333333", alpha=0.6)
            ax.plot(numeric[bad], y[bad], "x", ms=6, mew=1.5, color="#d62728")
            drawn |= bool(y.notna().any())
            if levels is not None:
                ax.set_xticks(range(len(levels)), levels, fontsize=8)
            if (y > 0).all():
                ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.25)
            ax.set_xlabel(parameter, fontsize=9)
            if j == 0:
                ax.set_ylabel(axis_label(f"{output}_err_deg", prefix="peak "), fontsize=9)
    fig.suptitle("Peak tracking error against the most influential random parameters (x: did not end ok)", fontsize=11)
    if not drawn:
        plt.close(fig)
        return None
    return save_figure(fig, path)


def grid_axis_label(key: str, levels: Sequence) -> str:
    """A grid axis's label with the unit of its numbers: 'plant.speed_offset_pct (%)', 'controller.q0 (-)'
    (a number without a unit suffix); named levels (design_fc: FC1, FC2) keep the key alone."""
    if not all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in levels):
        return key
    name = key.rsplit(".", 1)[-1]
    unit = "%" if name.endswith("_pct") else unit_of(name)
    return f"{key} ({unit.replace('^2', '$^2$')})"


def plot_pass_heatmap(rates: pd.DataFrame, axes_names: Sequence[str], path: Path | None):
    """Pass rate over the first two grid axes (the others pooled), each cell annotated in %, the axes labelled
    with their units. Saved to `path` (None without grid axes), or returned."""
    if not axes_names:
        return None
    rows_axis = axes_names[0]
    cols_axis = axes_names[1] if len(axes_names) > 1 else None
    keys = [rows_axis] + ([cols_axis] if cols_axis else [])
    pooled = rates.groupby(keys, sort=False)[["passed", "runs"]].sum()
    row_levels = list(dict.fromkeys(rates[rows_axis]))
    col_levels = list(dict.fromkeys(rates[cols_axis])) if cols_axis else [""]
    grid = np.full((len(row_levels), len(col_levels)), np.nan)
    for i, r in enumerate(row_levels):
        for j, c in enumerate(col_levels):
            key = (r, c) if cols_axis else r
            if key in pooled.index:
                cell = pooled.loc[key]
                grid[i, j] = 100.0 * cell["passed"] / cell["runs"]
    fig, ax = plt.subplots(figsize=(1.3 * len(col_levels) + 2.6, 0.55 * len(row_levels) + 1.8), layout="constrained")
    image = ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
    for i in range(len(row_levels)):
        for j in range(len(col_levels)):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=9)
    ax.set_yticks(range(len(row_levels)), [str(v) for v in row_levels], fontsize=8)
    ax.set_xticks(range(len(col_levels)), [str(v) for v in col_levels], fontsize=8)
    ax.set_ylabel(grid_axis_label(rows_axis, row_levels), fontsize=9)
    if cols_axis:
        ax.set_xlabel(grid_axis_label(cols_axis, col_levels), fontsize=9)
    fig.colorbar(image, ax=ax, label="pass rate (%)")
    fig.suptitle("Pass rate over the grid" + (" (other axes pooled)" if len(axes_names) > 2 else ""), fontsize=11)
    return fig if path is None else save_figure(fig, path)


def plot_pareto(x: np.ndarray, y: np.ndarray, ok: np.ndarray, front: np.ndarray, labels: Sequence[str], x_name: str,
                y_name: str, path: Path | None):
    """y against x per run: the runs that ended ok as dots, each labelled, the Pareto front joined in x order, the
    others as red x. None (nothing drawn) where no run has finite values."""
    finite = np.isfinite(x) & np.isfinite(y)
    if not finite.any():
        return None
    fig, ax = plt.subplots(figsize=(7.5, 5.0), layout="constrained")
    good, bad = finite & ok, finite & ~ok
    ax.plot(x[good], y[good], "o", ms=5, color="#333333", label="ended ok")
    order = np.flatnonzero(front)[np.argsort(x[front], kind="stable")]
    ax.plot(x[order], y[order], "-", lw=1.2, color="#1f77b4", label="Pareto front")
    ax.plot(x[bad], y[bad], "x", ms=7, mew=1.5, color="#d62728", label="did not end ok")
    for i in np.flatnonzero(finite):
        ax.annotate(labels[i], (x[i], y[i]), textcoords="offset points", xytext=(5, 4), fontsize=7)
    ax.set_xlabel(axis_label(x_name), fontsize=9)
    ax.set_ylabel(axis_label(y_name), fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f"{y_name} against {x_name} ({int(finite.sum())} runs)", fontsize=11)
    return fig if path is None else save_figure(fig, path)
