"""The figures of runs, all from `RunResult`s and in one style (`report.style`): the paper's Fig. 2
quantities for one run or an overlay (`plot_history`), the tracking errors in the layout of Figs. 1 and
3-6 (`plot_errors`), and the overlay of saved runs (`jsb-npc compare`).

One signal per panel, each output beside its tracking error, its command drawn over it; colour = plant,
line style = run; one legend in a strip below the panels; where jsbsim-full's tracking errors are 20 times
the others' in some error panel, every error panel draws it beside them on its own scale (the outputs,
with their commands, keep one scale). Control limits are drawn in their plant's colour and named by it.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..aircraft.names import CONTROL_NAMES
from ..errors import UserError
from . import kept_figures
if TYPE_CHECKING:
    from ..runs.result import RunResult
from .style import (COMMAND_STYLE, SURFACE_COMMAND_STYLE, FIGURE_SUFFIXES, LIMIT_STYLE, LINE_WIDTH, MARKERS_PER_LINE, PLANT_COLORS,
                    SHARED_LIMIT_COLOR, TITLE_Y, Y_MARGIN, FixedGrid, axis_label, compact_ticks, extremes_kept,
                    fixed_labels, figure_path, needs_own_scale, plant_color, plt, run_styles, save_figure)

__all__ = ["plot_history", "signal_grid", "history_rows", "plot_errors", "compare_runs", "compare_figure", "default_signals", "differing_settings",
           "CompareError", "PLANT_COLORS", "plant_color", "FIGURE_SUFFIXES", "plt", "PRIMARY_CONTROL"]

#: the control that mainly moves each output (the row of the output in the history figure)
PRIMARY_CONTROL = {"theta": "elevator", "alpha": "elevator", "beta": "rudder", "phi": "aileron"}


@dataclass
class _Trace:
    """One run as drawn: its history (exported units, every row), colour, line style and markers (`run_styles`),
    legend text and the name of its plant in the legend (`jsbsim-full`, or what the caller calls it: F16.1's
    'identified F-16 model')."""

    run: RunResult
    frame: pd.DataFrame
    color: str
    style: dict[str, Any]
    label: str
    plant: str


def _frame(result: RunResult) -> pd.DataFrame:
    """The history as drawn: exported units, every row (each line is thinned as it is drawn, `_line`); where the
    surfaces are logged, a control's panel (`elevator_deg`) draws the surface position, and its command
    (`elevator_cmd_deg`) is drawn thin and dotted (the outputs' commands: dashed)."""
    frame = result.to_pandas()
    if result.logs_surfaces:
        frame = frame.assign(**{f"{c}_deg": frame[f"{c}_pos_deg"] for c in CONTROL_NAMES})
    return frame


def _line(trace: _Trace, column: str) -> tuple[np.ndarray, np.ndarray]:
    """(t, values) of `column` as drawn: thinned to MAX_POINTS with every extreme kept (`extremes_kept`)."""
    return extremes_kept(trace.frame["t_s"].to_numpy(dtype=float), trace.frame[column].to_numpy(dtype=float))


def _traces(runs: Sequence[RunResult], labels: Sequence[str] | None = None,
            plant_names: Mapping[str, str] | None = None) -> list[_Trace]:
    """The runs as drawn; `plant_names` renames plants in the legend (plant model -> name), `labels` replaces
    each run's legend text (default: 'name [plant]')."""
    names = [(plant_names or {}).get(r.plant_model, r.plant_model) for r in runs]
    styles = run_styles([r.plant_model for r in runs])
    labels = labels or [f"{r.name} [{name}]" for r, name in zip(runs, names)]
    return [_Trace(r, _frame(r), plant_color(r.plant_model), s, text, name)
            for r, s, text, name in zip(runs, styles, labels, names)]


def _peak(trace: _Trace, signal: str) -> float:
    values = trace.frame[signal].to_numpy(dtype=float)
    values = values[np.isfinite(values)]
    return float(np.max(np.abs(values))) if values.size else 0.0


def _draw_commands(ax, traces: Sequence[_Trace], signal: str) -> str:
    """Each distinct command of `signal` (theta_deg -> theta_cmd_deg) once, thin and black above the runs: an
    output's dashed, a surface's dotted; which of COMMAND_LABELS it drew, or ''."""
    command = signal[: -len("_deg")] + "_cmd_deg" if signal.endswith("_deg") and "_err" not in signal else None
    kind = "surface" if signal[: -len("_deg")] in CONTROL_NAMES else "output"
    drawn: list[tuple[np.ndarray, np.ndarray]] = []
    for trace in traces:
        if command is None or command not in trace.frame:
            continue
        t, y = trace.frame["t_s"].to_numpy(), trace.frame[command].to_numpy()
        if any(len(t) == len(t0) and np.allclose(t, t0) and np.allclose(y, y0, atol=1e-6) for t0, y0 in drawn):
            continue
        ax.plot(*_line(trace, command), **_COMMAND_STYLES[kind])
        drawn.append((t, y))
    return kind if drawn else ""


@dataclass(frozen=True)
class _Limit:
    """A control limit as drawn: its value (deg) and the plants (legend names, colours) whose limit it is."""

    value: float
    plants: tuple[str, ...]
    colors: tuple[str, ...]

    @property
    def color(self) -> str:
        """The plant's colour; grey for a limit several plants share."""
        return self.colors[0] if len(set(self.colors)) == 1 else SHARED_LIMIT_COLOR

    @property
    def label(self) -> str:
        """'control limit (jsbsim-full)'; 'control limit (paper, jsbsim)' for a shared one."""
        return f"control limit ({', '.join(self.plants)})"


def _limits(traces: Sequence[_Trace], signal: str) -> list[_Limit]:
    """The law's bounds on a control (deg), where they are within 1.5 times the plotted deflections, each once
    with the plants whose bound it is."""
    name = signal.removesuffix("_deg")
    if name not in CONTROL_NAMES:
        return []
    index = CONTROL_NAMES.index(name)
    scale = 1.5 * max((_peak(t, signal) for t in traces), default=0.0)
    owners: dict[float, dict[str, str]] = {}
    for trace in traces:
        for bound in (trace.run.control_limits or ())[index:index + 1]:
            for value in (math.degrees(b) for b in bound):
                if abs(value) <= scale:
                    owners.setdefault(round(value, 6), {}).setdefault(trace.plant, trace.color)
    return [_Limit(value, tuple(plants), tuple(plants.values())) for value, plants in owners.items()]


def _limit_handles(limits: Sequence[_Limit]) -> list[Line2D]:
    """One legend entry per set of plants whose limits a figure draws."""
    kinds = {(limit.plants, limit.color): limit for limit in limits}
    style = {k: v for k, v in LIMIT_STYLE.items() if k != "zorder"}
    return [Line2D([], [], color=limit.color, label=limit.label, **style) for limit in kinds.values()]


def _style_panel(ax) -> None:
    ax.tick_params(labelsize=8)
    compact_ticks(ax)
    fixed_labels(ax)
    ax.grid(True, alpha=0.3)
    ax.margins(y=Y_MARGIN)


def _draw_panel(ax, group: Sequence[_Trace], signal: str, limits: Sequence[_Limit] = ()) -> str:
    """The runs of `group`, their commands and `limits` (deg) into `ax`, and its label; the kind of command drawn
    (`_draw_commands`)."""
    ax.set_ylabel(axis_label(signal), fontsize=9)
    for trace in group:
        t, values = _line(trace, signal)
        ax.plot(t, values, color=trace.color, lw=LINE_WIDTH, markevery=max(1, len(t) // MARKERS_PER_LINE),
                **trace.style)
    for limit in limits:
        ax.axhline(limit.value, color=limit.color, label=limit.label, **LIMIT_STYLE)
    return _draw_commands(ax, group, signal)


def _group_title(group: Sequence[_Trace], own: bool) -> str:
    """The title of one of a split panel's halves: its plants, '(own scale)' on jsbsim-full's."""
    return ", ".join(dict.fromkeys(t.plant for t in group)) + (" (own scale)" if own else "")


@dataclass
class _Built:
    """A figure, its fixed layout and its panels (what a kept figure keeps)."""

    fig: Any
    layout: FixedGrid
    panels: Any


def _figure(kind: str, cells, size_in: tuple[float, float], handles: Sequence[Line2D], title: str, panels,
            reuse: bool) -> tuple[_Built, tuple]:
    """(the figure, its layout key) of a grid of `cells` (per row, True where a panel goes): the one kept for the
    key (emptied) when `reuse`, else a new one whose panels are `panels(fig, layout)`."""
    geometry = FixedGrid.geometry(size_in, len(cells), [h.get_label() for h in handles], title)
    key = (kind, cells, geometry)
    kept = kept_figures.take(key) if reuse else None
    if kept is not None:
        kept_figures.empty(kept.fig)
        kept.layout.set_title(title)
        return kept, key
    fig = Figure()
    FigureCanvasAgg(fig)
    layout = FixedGrid(fig, len(cells), max(len(row) for row in cells), geometry, title)
    return _Built(fig, layout, panels(fig, layout)), key


def _saved(key, built: _Built, path, formats) -> None:
    """Save the figure of `built` to `path` (and `formats`) and keep it for the next figure of its layout."""
    save_figure(built.fig, path, formats)
    kept_figures.keep(key, built)


def signal_grid(runs: Sequence[RunResult], rows: Sequence[Sequence[str | None]], title: str = "", width: float = 13.0,
                row_height: float = 2.1, labels: Sequence[str] | None = None):
    """Signals of `runs` laid out as `rows` of exported column names (None leaves a cell empty): commands over
    outputs, control limits on controls, a shared time axis and one legend strip. Returns the figure."""
    return _grid_figure(rows, _traces(runs, labels), title, width, row_height)[0].fig


class _GridPanels:
    """The axes of a signal grid, made when a cell first needs them: one panel per cell, or two side by side
    (`FixedGrid.split`) where a plant needs its own scale. A kept figure keeps both kinds of a cell it has drawn,
    the kind not drawn hidden. Every axes shares the time axis, which the lowest panel of each column labels.
    `cells`: per row, True for a cell with a signal (which signal is the draw's: its label is set there)."""

    def __init__(self, fig, layout: FixedGrid, cells: Sequence[Sequence[bool]]) -> None:
        self.fig, self.layout = fig, layout
        self.lowest = {j: max((i for i, row in enumerate(cells) if j < len(row) and row[j]), default=None)
                       for j in range(max(len(r) for r in cells))}
        self.made: dict[tuple[int, int, int], list] = {}
        self.first = None

    def cell(self, i: int, j: int, n: int) -> list:
        """The `n` axes (1 or 2) of cell (i, j), shown, and the cell's other kind hidden."""
        if (i, j, n) not in self.made:
            specs = [self.layout.grid[i, j]] if n == 1 else self.layout.split(self.layout.grid[i, j])
            axes = []
            for spec in specs:
                ax = self.fig.add_subplot(spec, sharex=self.first)
                self.first = self.first or ax
                _style_panel(ax)
                if i == self.lowest[j]:
                    ax.set_xlabel("time $t$ (s)", fontsize=9)
                else:
                    ax.tick_params(labelbottom=False)
                axes.append(ax)
            self.made[i, j, n] = axes
        for other in (1, 2):
            for ax in self.made.get((i, j, other), ()):
                ax.set_visible(other == n)
        return self.made[i, j, n]


def _splits_errors(traces: Sequence[_Trace], signals: Sequence[str]) -> bool:
    """True when jsbsim-full's tracking errors dwarf the other plants' in any of the error `signals`: then every
    error panel draws it on its own scale, so that the error column reads alike."""
    for signal in (s for s in signals if s.endswith("_err_deg")):
        peaks: dict[str, float] = {}
        for trace in (t for t in traces if signal in t.frame):
            peaks[trace.run.plant_model] = max(peaks.get(trace.run.plant_model, 0.0), _peak(trace, signal))
        if needs_own_scale(peaks):
            return True
    return False


def _groups(traces: Sequence[_Trace], signal: str, split: bool) -> list[list[_Trace]]:
    """The runs of one panel, or, for a tracking error when `split`, two groups side by side: the other plants
    and jsbsim-full on its own scale."""
    present = [t for t in traces if signal in t.frame]
    full = [t for t in present if t.run.plant_model == "jsbsim-full"]
    if split and signal.endswith("_err_deg") and full and len(full) < len(present):
        return [[t for t in present if t.run.plant_model != "jsbsim-full"], full]
    return [present]


#: the legend's words for the commands drawn: an output's, and a surface's (what the law commanded it)
COMMAND_LABELS = {"output": "command", "surface": "commanded surface"}
_COMMAND_STYLES = {"output": COMMAND_STYLE, "surface": SURFACE_COMMAND_STYLE}


def _command_handles(kinds) -> list[Line2D]:
    return [Line2D([], [], label=COMMAND_LABELS[k], **{n: v for n, v in _COMMAND_STYLES[k].items() if n != "zorder"})
            for k in COMMAND_LABELS if k in kinds]


def _grid_figure(rows: Sequence[Sequence[str | None]], traces: Sequence[_Trace], title: str, width: float,
                 row_height: float = 2.1, reuse: bool = False) -> tuple[_Built, tuple]:
    """(the built figure, its layout key): the signal grid of `traces`; with `reuse`, drawn into a kept figure
    of the same layout where there is one."""
    split = _splits_errors(traces, [s for row in rows for s in row if s])
    plan = {(i, j): [(group, _limits(group, signal)) for group in _groups(traces, signal, split)]
            for i, row in enumerate(rows) for j, signal in enumerate(row) if signal is not None}
    handles = [Line2D([], [], color=t.color, lw=LINE_WIDTH, label=t.label, **t.style) for t in traces]
    limits = _limit_handles([limit for cell in plan.values() for _, cell_limits in cell for limit in cell_limits])
    cells = tuple(tuple(signal is not None for signal in row) for row in rows)
    built, key = _figure("grid", cells, (width, row_height * len(rows) + 1.1),
                         handles + _command_handles(COMMAND_LABELS) + limits,
                         title, lambda fig, layout: _GridPanels(fig, layout, cells), reuse)
    commands = set()
    for (i, j), groups in plan.items():
        axes = built.panels.cell(i, j, len(groups))
        for ax, (group, cell_limits) in zip(axes, groups):
            commands.add(_draw_panel(ax, group, rows[i][j], cell_limits))
            if len(groups) > 1:
                ax.set_title(_group_title(group, ax is not axes[0]), fontsize=8, loc="right", y=TITLE_Y)
    built.layout.legend(handles + _command_handles(commands) + limits)
    return built, key


def history_rows(outputs: Sequence[str]) -> list[list[str]]:
    """The history figure: per output a row (output with its command, its error, its main control), then the
    body rates, then the remaining attitude angle, airspeed and load factor."""
    rows = [[f"{o}_deg", f"{o}_err_deg", f"{PRIMARY_CONTROL.get(o, CONTROL_NAMES[i])}_deg"] for i, o in enumerate(outputs)]
    other = "alpha" if "alpha" not in outputs else "theta"
    return rows + [["p_dps", "q_dps", "r_dps"], [f"{other}_deg", "V_fps", "nz_g"]]


def plot_history(results: Sequence[RunResult], path: str | Path | None = None, title: str = "",
                 formats: Sequence[str] = (), plant_names: Mapping[str, str] | None = None):
    """The quantities of the paper's Fig. 2 (outputs, errors, controls, body rates, alpha) for one run or
    overlaid runs of one case; saved to `path` (and `formats`, e.g. ('svg',)) if given, else returned.
    `plant_names` renames plants in the legend (F16.1's `paper` plant flies the identified F-16 model)."""
    built, key = _grid_figure(history_rows(results[0].output_names), _traces(results, plant_names=plant_names), title,
                              width=13.0, reuse=path is not None)
    if path is None:
        return built.fig
    _saved(key, built, path, formats)
    return None


def _error_axes(layout: FixedGrid, n_outputs: int, n_groups: int):
    axes = layout.grid.subplots(sharex=True, squeeze=False)
    for j in range(n_groups):
        for i in range(n_outputs):
            _style_panel(axes[i][j])
        axes[-1][j].set_xlabel("time $t$ (s)", fontsize=9)
    return axes


def plot_errors(results: Sequence[RunResult], path: str | Path | None, title: str = "", formats: Sequence[str] = (),
                plant_names: Mapping[str, str] | None = None):
    """Tracking errors, one row per output (the layout of the paper's Figs. 1 and 3-6).

    The constant-speed plants share the left column; jsbsim-full, whose errors can be a thousand times
    larger, gets a right column on its own scale. `plant_names` renames plants in the legend.
    """
    outputs = results[0].output_names
    traces = _traces(results, plant_names=plant_names)
    groups = [[t for t in traces if t.run.plant_model != "jsbsim-full"], [t for t in traces if t.run.plant_model == "jsbsim-full"]]
    groups = [g for g in groups if g]
    handles = [Line2D([], [], color=t.color, lw=LINE_WIDTH, label=t.label, **t.style) for t in traces]
    cells = ((True,) * len(groups),) * len(outputs)
    built, key = _figure("errors", cells, (6.5 * len(groups), 2.0 * len(outputs) + 1.1), handles, title,
                         lambda fig, layout: _error_axes(layout, len(outputs), len(groups)), path is not None)
    axes = built.panels
    for j, group in enumerate(groups):
        for i, output in enumerate(outputs):
            _draw_panel(axes[i][j], group, f"{output}_err_deg")
        if len(groups) > 1:
            axes[0][j].set_title(_group_title(group, j > 0), fontsize=9, loc="right", y=TITLE_Y)
    built.layout.legend(handles)
    if path is None:
        return built.fig
    _saved(key, built, path, formats)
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


#: the longest value a legend shows whole; a longer one shows the places where the runs' values differ
_MAX_VALUE_CHARS = 24


def _value_text(value) -> str:
    """A setting's value as a legend writes it: 3 for [3.0, 3.0, 3.0], no quotes."""
    if isinstance(value, list) and value and all(v == value[0] for v in value) and not isinstance(value[0], list):
        value = value[0]
    return f"{value:g}" if isinstance(value, float) else str(value).replace("'", "")


def _setting_text(value) -> str:
    text = _value_text(value)
    return text if len(text) <= _MAX_VALUE_CHARS else text[:_MAX_VALUE_CHARS - 3] + "..."


def _leaves(value, place: str = "") -> dict[str, Any]:
    """The values of a nested list or table by their place: [[0, [40]]] -> {'[0][0]': 0, '[0][1][0]': 40}."""
    if isinstance(value, list):
        return {p: v for i, item in enumerate(value) for p, v in _leaves(item, f"{place}[{i}]").items()}
    if isinstance(value, dict):
        return {p: v for k, item in value.items() for p, v in _leaves(item, f"{place}.{k}").items()}
    return {place: value}


def _differences(name: str, values: Sequence[Any], most: int = 2) -> list[str]:
    """Per run, its value of the setting `name` as 'name = value'; where a nested value (a list of lists) is too
    long to show whole, the nested ones as the places where they differ: 'schedule[1][0] = 3' against
    'schedule[1][0] = 4'."""
    leaves = {i: _leaves(v) for i, v in enumerate(values) if isinstance(v, (list, dict))}
    if all(len(_value_text(values[i])) <= _MAX_VALUE_CHARS for i in leaves):
        return [f"{name} = {_setting_text(v)}" for v in values]
    every = [leaves.get(i, {}) for i in range(len(values))]  # a run without the nested value differs at every place
    places = [p for p in dict.fromkeys(p for run in leaves.values() for p in run)
              if len({repr(run.get(p)) for run in every}) > 1]
    more = [f"+{len(places) - most} more"] if len(places) > most else []
    return [", ".join([f"{name}{p} = {_setting_text(leaves[i].get(p, 'unset'))}" for p in places[:most]] + more)
            if i in leaves else f"{name} = {_setting_text(v)}" for i, v in enumerate(values)]


def differing_settings(runs: Sequence[RunResult], most: int = 3) -> list[str]:
    """Per run, the scenario keys whose values differ between the runs (plant and name aside), as
    'q0 = 1, lambda_c = 3'; empty strings when the runs differ in nothing else. The `most` shown are those set
    in the most runs (an INDI run's `filter_hz` is unset in the others), in alphabetical order among equals. A
    key is named by its last part where no other key of the scenarios ends so (`law`), else in full
    (`controller.flight_condition`, as the plant has one too)."""
    flats = [_flat(run.scenario) for run in runs]
    keys = sorted(set().union(*flats))
    differing = [k for k in keys if not k.startswith(("reference.",) + _NOT_SETTINGS) and k not in _NOT_SETTINGS
                 and len({repr(f.get(k)) for f in flats}) > 1]
    differing.sort(key=lambda k: sum(k not in f for f in flats))
    ends = Counter(k.rsplit(".", 1)[-1] for k in keys)
    short = {k: _SHORT.get(k) or (k.rsplit(".", 1)[-1] if ends[k.rsplit(".", 1)[-1]] == 1 else k) for k in differing}
    columns = [_differences(short[k], [f.get(k, "unset") for f in flats]) for k in differing[:most]]
    more = [f"+{len(differing) - most} more"] if len(differing) > most else []
    return [", ".join(list(items) + more) for items in zip(*columns)] if columns else [""] * len(runs)


def _told_apart(labels: Sequence[str], runs: Sequence[RunResult]) -> list[str]:
    """`labels`, each that another run's is too followed by its run's folder (or its place among `runs`)."""
    counts = Counter(labels)
    return [f"{label} ({run.source.name if run.source else f'run {i + 1}'})" if counts[label] > 1 else label
            for i, (label, run) in enumerate(zip(labels, runs))]


def compare_runs(runs: Sequence[RunResult], out: str | Path, signals: Sequence[str] | None = None) -> Path:
    """Overlay `signals` of `runs` (one panel each, shared time axis) and save the figure to `out`."""
    out = figure_path(out, "--out", CompareError)
    return save_figure(compare_figure(runs, signals), out, dpi=100)


def compare_figure(runs: Sequence[RunResult], signals: Sequence[str] | None = None):
    """The figure of `compare_runs`, not saved (the caller closes it). The legend names each run, its plant and
    the scenario keys in which the runs differ."""
    if not runs:
        raise CompareError("compare: give one run or more")
    chosen = list(signals or ())
    settings = differing_settings(runs)
    traces = _traces(runs, _told_apart([f"{run.label}: {s}" if s else run.label for run, s in zip(runs, settings)],
                                       runs))
    outputs = {run.output_names for run in runs}
    if not chosen and len(outputs) > 1:  # the default panels are each run's outputs
        raise CompareError("compare: the runs track different outputs ("
                           + "; ".join(f"{run.label}: {', '.join(run.output_names)}" for run in runs)[:300]
                           + "); give --signals (signals=) from the columns every run has")
    signals = chosen or default_signals(runs)
    _check_signals([trace.frame for trace in traces], signals)  # as drawn: a control is its surface where logged
    rows = _compare_rows(signals)
    return _grid_figure(rows, traces, "", width=6.5 * max(len(r) for r in rows), row_height=2.2)[0].fig
