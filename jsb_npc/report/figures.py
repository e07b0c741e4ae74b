"""The figures of runs, all from `RunResult`s and in one style (`report.style`): the paper's Fig. 2
quantities for one run or an overlay (`plot_history`), the tracking errors in the layout of Figs. 1 and
3-6 (`plot_errors`), and the overlay of saved runs (`jsb-npc compare`).

One signal per panel, each output beside its tracking error, its command drawn over it; colour = plant,
line style = run; one legend in a strip above the panels; a plant whose values in a panel are 20 times
the others' (jsbsim-full's errors) is drawn beside them on its own scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from ..aircraft.model import CONTROL_NAMES
from ..errors import UserError
from ..runs.result import RunResult
from .style import (COMMAND_STYLE, FIGURE_SUFFIXES, LINE_WIDTH, PLANT_COLORS, FixedGrid, axis_label, compact_ticks,
                    needs_own_scale, plant_color, plt, run_styles, save_figure)

__all__ = ["plot_history", "signal_grid", "history_rows", "plot_errors", "compare_runs", "compare_figure", "default_signals", "differing_settings",
           "CompareError", "PLANT_COLORS", "plant_color", "FIGURE_SUFFIXES", "plt", "PRIMARY_CONTROL"]

#: the control that mainly moves each output (the row of the output in the history figure)
PRIMARY_CONTROL = {"theta": "elevator", "alpha": "elevator", "beta": "rudder", "phi": "aileron"}
_MAX_POINTS = 2000  # lines are decimated to about this many points (1 kHz logs are smooth at 200 Hz)
_LIMIT_STYLE = dict(color="0.45", lw=0.9, ls=(0, (6, 2, 1, 2)), zorder=4)


@dataclass
class _Trace:
    """One run as drawn: its history (exported units, decimated), colour, line style and legend text."""

    run: RunResult
    frame: pd.DataFrame
    color: str
    style: Any
    label: str


def _frame(result: RunResult) -> pd.DataFrame:
    frame = result.to_pandas()
    stride = max(1, len(frame) // _MAX_POINTS)
    return frame.iloc[::stride] if stride > 1 else frame


def _traces(runs: Sequence[RunResult], labels: Sequence[str] | None = None) -> list[_Trace]:
    styles = run_styles([r.plant_model for r in runs])
    labels = labels or [r.label for r in runs]
    return [_Trace(r, _frame(r), plant_color(r.plant_model), s, text) for r, s, text in zip(runs, styles, labels)]


def _peak(trace: _Trace, signal: str) -> float:
    values = trace.frame[signal].to_numpy(dtype=float)
    values = values[np.isfinite(values)]
    return float(np.max(np.abs(values))) if values.size else 0.0


def _draw_commands(ax, traces: Sequence[_Trace], signal: str) -> bool:
    """Each distinct command of `signal` (theta_deg -> theta_cmd_deg) once, thin black dashed, above the runs."""
    command = signal[: -len("_deg")] + "_cmd_deg" if signal.endswith("_deg") and "_err" not in signal else None
    drawn: list[tuple[np.ndarray, np.ndarray]] = []
    for trace in traces:
        if command is None or command not in trace.frame:
            continue
        t, y = trace.frame["t_s"].to_numpy(), trace.frame[command].to_numpy()
        if any(len(t) == len(t0) and np.allclose(t, t0) and np.allclose(y, y0, atol=1e-6) for t0, y0 in drawn):
            continue
        ax.plot(t, y, **COMMAND_STYLE)
        drawn.append((t, y))
    return bool(drawn)


def _draw_limits(ax, traces: Sequence[_Trace], signal: str) -> bool:
    """The law's bounds on a control, where they are within 1.5 times the plotted deflections."""
    name = signal.removesuffix("_deg")
    if name not in CONTROL_NAMES:
        return False
    index, drawn = CONTROL_NAMES.index(name), set()
    scale = 1.5 * max((_peak(t, signal) for t in traces), default=0.0)
    for trace in traces:
        for bound in (trace.run.control_limits or ())[index:index + 1]:
            for value in (math.degrees(b) for b in bound):
                if abs(value) <= scale and round(value, 6) not in drawn:
                    ax.axhline(value, **_LIMIT_STYLE)
                    drawn.add(round(value, 6))
    return bool(drawn)


@dataclass
class _Drawn:
    """What a figure drew, for its legend."""

    commands: bool = False
    limits: bool = False


def _signal_panel(fig, layout: FixedGrid, spec, traces: Sequence[_Trace], signal: str, drawn: _Drawn,
                  sharex=None) -> list:
    """One signal in the grid cell `spec`: one axes, or two side by side when jsbsim-full needs its own scale."""
    present = [t for t in traces if signal in t.frame]
    peaks: dict[str, float] = {}
    for trace in present:
        peaks[trace.run.plant_model] = max(peaks.get(trace.run.plant_model, 0.0), _peak(trace, signal))
    groups = [present]
    if needs_own_scale(peaks):
        groups = [[t for t in present if t.run.plant_model != "jsbsim-full"],
                  [t for t in present if t.run.plant_model == "jsbsim-full"]]
    specs = [spec] if len(groups) == 1 else layout.split(spec)
    axes = []
    for group, cell in zip(groups, specs):
        ax = fig.add_subplot(cell, sharex=sharex or (axes[0] if axes else None))
        for trace in group:
            ax.plot(trace.frame["t_s"], trace.frame[signal], ls=trace.style, color=trace.color, lw=LINE_WIDTH)
        drawn.commands |= _draw_commands(ax, group, signal)
        drawn.limits |= _draw_limits(ax, group, signal)
        ax.set_ylabel(axis_label(signal), fontsize=9)
        ax.tick_params(labelsize=8)
        compact_ticks(ax)
        ax.grid(True, alpha=0.3)
        if len(groups) > 1:
            ax.set_title(", ".join(dict.fromkeys(t.run.plant_model for t in group)) + (" (own scale)" if axes else ""),
                         fontsize=8, loc="right")
        axes.append(ax)
    return axes


def signal_grid(runs: Sequence[RunResult], rows: Sequence[Sequence[str | None]], title: str = "", width: float = 13.0,
                row_height: float = 2.1, labels: Sequence[str] | None = None):
    """Signals of `runs` laid out as `rows` of exported column names (None leaves a cell empty): commands over
    outputs, control limits on controls, a shared time axis and one legend strip. Returns the figure."""
    return _grid_figure(rows, _traces(runs, labels), title, width, row_height)


def _grid_figure(rows: Sequence[Sequence[str | None]], traces: Sequence[_Trace], title: str, width: float,
                 row_height: float = 2.1):
    columns = max(len(r) for r in rows)
    fig = plt.figure(figsize=(width, row_height * len(rows) + 1.1))
    handles = [Line2D([], [], color=t.color, ls=t.style, lw=LINE_WIDTH, label=t.label) for t in traces]
    layout = FixedGrid(fig, len(rows), columns, handles + [Line2D([], [], label="command"),
                                                           Line2D([], [], label="control limit")], title)
    drawn, first, lowest = _Drawn(), None, {}
    for i, row in enumerate(rows):
        for j, signal in enumerate(row):
            if signal is None:
                continue
            axes = _signal_panel(fig, layout, layout.grid[i, j], traces, signal, drawn, sharex=first)
            first = first or axes[0]
            for ax in axes:
                ax.tick_params(labelbottom=False)
            lowest[j] = axes
    for axes in lowest.values():  # the lowest panel of each column carries the time axis
        for ax in axes:
            ax.tick_params(labelbottom=True)
            ax.set_xlabel("time $t$ (s)", fontsize=9)
    if drawn.commands:
        handles.append(Line2D([], [], label="command", **{k: v for k, v in COMMAND_STYLE.items() if k != "zorder"}))
    if drawn.limits:
        handles.append(Line2D([], [], label="control limit", **{k: v for k, v in _LIMIT_STYLE.items() if k != "zorder"}))
    layout.legend(handles)
    return fig


def history_rows(outputs: Sequence[str]) -> list[list[str]]:
    """The history figure: per output a row (output with its command, its error, its main control), then the
    body rates, then the remaining attitude angle, airspeed and load factor."""
    rows = [[f"{o}_deg", f"{o}_err_deg", f"{PRIMARY_CONTROL.get(o, CONTROL_NAMES[i])}_deg"] for i, o in enumerate(outputs)]
    other = "alpha" if "alpha" not in outputs else "theta"
    return rows + [["p_dps", "q_dps", "r_dps"], [f"{other}_deg", "V_fps", "nz_g"]]


def plot_history(results: Sequence[RunResult], path: str | Path | None = None, title: str = "",
                 formats: Sequence[str] = ()):
    """The quantities of the paper's Fig. 2 (outputs, errors, controls, body rates, alpha) for one run or
    overlaid runs of one case; saved to `path` (and `formats`, e.g. ('svg',)) if given, else returned."""
    fig = _grid_figure(history_rows(results[0].output_names), _traces(results), title, width=13.0)
    if path is not None:
        save_figure(fig, path, formats)
        return None
    return fig


def plot_errors(results: Sequence[RunResult], path: str | Path | None, title: str = "", formats: Sequence[str] = ()):
    """Tracking errors, one row per output (the layout of the paper's Figs. 1 and 3-6).

    The constant-speed plants share the left column; jsbsim-full, whose errors can be a thousand times
    larger, gets a right column on its own scale.
    """
    outputs = results[0].output_names
    traces = _traces(results)
    groups = [[t for t in traces if t.run.plant_model != "jsbsim-full"], [t for t in traces if t.run.plant_model == "jsbsim-full"]]
    groups = [g for g in groups if g]
    fig = plt.figure(figsize=(6.5 * len(groups), 2.0 * len(outputs) + 1.1))
    handles = [Line2D([], [], color=t.color, ls=t.style, lw=LINE_WIDTH, label=t.label) for t in traces]
    layout = FixedGrid(fig, len(outputs), len(groups), handles, title)
    axes = layout.grid.subplots(sharex=True, squeeze=False)
    for j, group in enumerate(groups):
        for i, output in enumerate(outputs):
            ax = axes[i][j]
            for trace in group:
                ax.plot(trace.frame["t_s"], trace.frame[f"{output}_err_deg"], ls=trace.style, color=trace.color, lw=LINE_WIDTH)
            ax.set_ylabel(axis_label(f"{output}_err_deg"), fontsize=9)
            ax.tick_params(labelsize=8)
            compact_ticks(ax)
            ax.grid(True, alpha=0.3)
        if len(groups) > 1:
            axes[0][j].set_title(", ".join(t.run.plant_model for t in group) + (" (own scale)" if j else ""), fontsize=9,
                                 loc="right")
        axes[-1][j].set_xlabel("time $t$ (s)", fontsize=9)
    layout.legend()
    if path is None:
        return fig
    save_figure(fig, path, formats)
    return None


class CompareError(UserError):
    """Bad signals or output file for a comparison."""


def default_signals(runs: Sequence[RunResult]) -> list[str]:
    """Outputs (with their commands), their errors, the controls, alpha and airspeed."""
    outputs = list(dict.fromkeys(o for run in runs for o in run.output_names))
    signals = []
    for o in outputs:
        signals += [f"{o}_deg", f"{o}_err_deg"]
    return signals + [c for c in ("aileron_deg", "rudder_deg", "elevator_deg", "alpha_deg", "V_fps") if c not in signals]


def _check_signals(frames: Sequence, signals: Sequence[str]) -> None:
    available = set.intersection(*(set(frame.columns) for frame in frames))
    bad = [s for s in signals if s not in available]
    if bad:
        raise CompareError(f"--signals: unknown {', '.join(bad)}; every run has: {', '.join(sorted(available))}")


def _compare_rows(signals: Sequence[str]) -> list[list[str | None]]:
    """Two columns; an output and its error always share a row (output left), the rest fill rows in order.
    Three signals or fewer without such a pair: one column."""
    signals = list(signals)
    pairs = {s for s in signals if s.endswith("_deg") and s.replace("_deg", "_err_deg") in signals}
    if len(signals) <= 3 and not pairs:
        return [[s] for s in signals]
    rows, pending = [], []
    for s in signals:
        if s in pairs:
            rows.append([s, s.replace("_deg", "_err_deg")])
        elif not (s.endswith("_err_deg") and s.replace("_err_deg", "_deg") in pairs):
            pending.append(s)
            if len(pending) == 2:
                rows.append(pending)
                pending = []
    return rows + ([pending + [None]] if pending else [])


def _flat(mapping, prefix: str = "") -> dict[str, Any]:
    out = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


_NOT_SETTINGS = ("name", "description", "plant.model")
_SHORT = {"controller.q": "q0", "controller.r": "r0"}


def _setting_text(value) -> str:
    if isinstance(value, list) and value and all(v == value[0] for v in value) and not isinstance(value[0], list):
        value = value[0]
    if isinstance(value, float):
        return f"{value:g}"
    text = str(value).replace("'", "")
    return text if len(text) <= 24 else text[:21] + "..."


def differing_settings(runs: Sequence[RunResult], most: int = 3) -> list[str]:
    """Per run, the scenario keys whose values differ between the runs (plant and name aside), as
    'q0 = 1, lambda_c = 3'; empty strings when the runs differ in nothing else."""
    flats = [_flat(run.scenario) for run in runs]
    keys = sorted(set().union(*flats))
    differing = [k for k in keys if not k.startswith(("reference.",) + _NOT_SETTINGS) and k not in _NOT_SETTINGS
                 and len({repr(f.get(k)) for f in flats}) > 1]
    short = {k: _SHORT.get(k) or k.rsplit(".", 1)[-1] for k in differing}
    if len(set(short.values())) < len(short):  # two keys with the same last part: spell them out
        short = {k: _SHORT.get(k, k) for k in differing}
    texts = []
    for flat in flats:
        items = [f"{short[k]} = {_setting_text(flat.get(k, 'unset'))}" for k in differing[:most]]
        if len(differing) > most:
            items.append(f"+{len(differing) - most} more")
        texts.append(", ".join(items))
    return texts


def compare_runs(runs: Sequence[RunResult], out: str | Path, signals: Sequence[str] | None = None) -> Path:
    """Overlay `signals` of `runs` (one panel each, shared time axis) and save the figure to `out`."""
    out = Path(out)
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        raise CompareError(f"--out {str(out)!r}: the figure must end in {', '.join(FIGURE_SUFFIXES)}")
    return save_figure(compare_figure(runs, signals), out, dpi=100)


def compare_figure(runs: Sequence[RunResult], signals: Sequence[str] | None = None):
    """The figure of `compare_runs`, not saved (the caller closes it). The legend names each run, its plant and
    the scenario keys in which the runs differ."""
    signals = list(signals or default_signals(runs))
    _check_signals([run.to_pandas() for run in runs], signals)
    settings = differing_settings(runs)
    labels = [f"{run.label}: {s}" if s else run.label for run, s in zip(runs, settings)]
    rows = _compare_rows(signals)
    return _grid_figure(rows, _traces(runs, labels), "", width=6.5 * max(len(r) for r in rows), row_height=2.2)
