"""Every figure of the project, in one style (matplotlib's non-interactive Agg backend): the paper's Fig. 2
panels for one run or an overlay, the tracking errors in the layout of Figs. 1 and 3-6, and the overlay
of saved runs (`jsb-npc compare`). All take `RunResult`s."""

from __future__ import annotations

import io
from collections import Counter
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..atomic import write_bytes_atomic  # noqa: E402
from ..errors import UserError  # noqa: E402
from ..runs.result import RunResult  # noqa: E402
from ..units import unit_of  # noqa: E402

__all__ = ["plot_history", "plot_errors", "compare_runs", "compare_figure", "default_signals", "CompareError", "PLANT_COLORS",
           "plant_color", "FIGURE_SUFFIXES", "plt"]

#: one colour per plant in every figure
PLANT_COLORS = {"paper": "#1f77b4", "jsbsim": "#d62728", "jsbsim-full": "#2ca02c", "jsbsim-aircraft": "#9467bd"}
_STYLES = ("-", "--", ":")
_SIGNAL_COLORS = ("#1f77b4", "#d62728", "#2ca02c")

# (panel title, y label, exported columns)
_FIG2_PANELS = (
    ("a) body rates", "deg/s", ("p_dps", "q_dps", "r_dps")),
    ("b) attitude and angle of attack", "deg", ("phi_deg", "theta_deg", "alpha_deg")),
    ("c) controls", "deg", ("aileron_deg", "rudder_deg", "elevator_deg")),
    ("d) sideslip", "deg", ("beta_deg",)),
    ("e) tracking errors", "deg", None),
    ("f) angle of attack", "deg", ("alpha_deg",)),
)


def plant_color(model: str) -> str:
    """The colour of a plant in every figure."""
    return PLANT_COLORS.get(model, "#7f7f7f")


_MAX_POINTS = 2000  # lines are decimated to about this many points (1 kHz logs are smooth at 200 Hz)


def _frame(result):
    frame = result.to_pandas()
    stride = max(1, len(frame) // _MAX_POINTS)
    return frame.iloc[::stride] if stride > 1 else frame


def _label(result, many: bool) -> str:
    return f"[{result.plant_model}]" if many else ""


def _draw(ax, results, frames, columns: Sequence[str]) -> None:
    many = len(results) > 1
    for result, frame in zip(results, frames):
        for j, col in enumerate(columns):
            if col not in frame:
                continue
            color = plant_color(result.plant_model) if many else _SIGNAL_COLORS[j % 3]
            style = _STYLES[j % 3] if many else "-"
            prefix = _label(result, many)
            ax.plot(frame["t_s"], frame[col], style, color=color, lw=1.3,
                    label=f"{prefix} {col}".strip())
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")


def plot_history(results: Sequence, path: str | Path | None = None, title: str = ""):
    """Fig. 2 layout (3 x 2 panels) for one run, or overlaid runs coloured by plant.

    Overlaid errors are drawn on a symmetric-log axis, so that hundredths of a degree and tens of
    degrees both show.
    """
    fig, axes = plt.subplots(3, 2, figsize=(12, 9.5), sharex=True, constrained_layout=True)
    frames = [_frame(r) for r in results]  # once per run, not once per panel
    for ax, (panel, unit, columns) in zip(axes.flat, _FIG2_PANELS):
        if columns is None:
            columns = tuple(f"{o}_err_deg" for o in results[0].output_names)
            if len(results) > 1:
                ax.set_yscale("symlog", linthresh=0.01)
                panel += " (symmetric log scale, linear within +-0.01 deg)"
        _draw(ax, results, frames, columns)
        ax.set_title(panel, fontsize=10, loc="left")
        ax.set_ylabel(unit)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(title)
    if path is not None:
        fig.savefig(path, dpi=90)
        plt.close(fig)
    return fig


def plot_errors(results: Sequence, path: str | Path, title: str = "") -> None:
    """Tracking errors, one row per output (the layout of the paper's Figs. 1 and 3-6).

    The constant-speed plants share the left column; jsbsim-full, whose errors can be a thousand times
    larger, gets a right column on its own scale.
    """
    outputs = results[0].output_names
    groups = [[r for r in results if r.plant_model != "jsbsim-full"], [r for r in results if r.plant_model == "jsbsim-full"]]
    groups = [g for g in groups if g]
    fig, axes = plt.subplots(len(outputs), len(groups), figsize=(7.5 * len(groups), 2.2 * len(outputs) + 0.8),
                             sharex=True, squeeze=False, constrained_layout=True)
    frames = {id(r): _frame(r) for r in results}
    for j, group in enumerate(groups):
        for i, output in enumerate(outputs):
            ax = axes[i][j]
            for result in group:
                frame = frames[id(result)]
                ax.plot(frame["t_s"], frame[f"{output}_err_deg"], color=plant_color(result.plant_model), lw=1.3,
                        label=result.plant_model)
            ax.set_ylabel(f"e_{output} (deg)")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
        axes[-1][j].set_xlabel("t (s)")
    fig.suptitle(title)
    fig.savefig(path, dpi=90)
    plt.close(fig)


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
_RUN_STYLES = ("-", "--", ":", "-.")


class CompareError(UserError):
    """Bad signals or output file for a comparison."""


def default_signals(runs: Sequence[RunResult]) -> list[str]:
    """Outputs (with their commands), their errors, the controls, alpha and airspeed."""
    outputs = list(dict.fromkeys(o for run in runs for o in run.output_names))
    return ([f"{o}_deg" for o in outputs] + [f"{o}_err_deg" for o in outputs]
            + ["aileron_deg", "rudder_deg", "elevator_deg", "alpha_deg", "V_fps"])


def _check_signals(frames: Sequence, signals: Sequence[str]) -> None:
    available = set.intersection(*(set(frame.columns) for frame in frames))
    bad = [s for s in signals if s not in available]
    if bad:
        raise CompareError(f"--signals: unknown {', '.join(bad)}; every run has: {', '.join(sorted(available))}")


def compare_runs(runs: Sequence[RunResult], out: str | Path, signals: Sequence[str] | None = None) -> Path:
    """Overlay `signals` of `runs` (one panel each, shared time axis) and save the figure to `out`."""
    out = Path(out)
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        raise CompareError(f"--out {str(out)!r}: the figure must end in {', '.join(FIGURE_SUFFIXES)}")
    fig = compare_figure(runs, signals)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=out.suffix.lower()[1:], dpi=100)
    plt.close(fig)
    write_bytes_atomic(out, buffer.getvalue())
    return out


def compare_figure(runs: Sequence[RunResult], signals: Sequence[str] | None = None):
    """The figure of `compare_runs`, not saved (the caller closes it)."""
    signals = list(signals or default_signals(runs))
    histories = [run.to_pandas() for run in runs]
    _check_signals(histories, signals)
    columns = 2 if len(signals) > 3 else 1
    rows = -(-len(signals) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(6.5 * columns, 2.3 * rows + 0.8), sharex=True, squeeze=False,
                             constrained_layout=True)
    seen: Counter[str] = Counter()
    styles = []
    for run in runs:  # the plant's colour; runs of the same plant differ in line style
        styles.append((plant_color(run.plant_model), _RUN_STYLES[seen[run.plant_model] % len(_RUN_STYLES)]))
        seen[run.plant_model] += 1
    for ax, signal in zip(axes.flat, signals):
        for run, history, (color, style) in zip(runs, histories, styles):
            ax.plot(history["t_s"], history[signal], style, color=color, lw=1.3, label=run.label)
            command = signal.replace("_deg", "_cmd_deg")
            if command != signal and command in history and run is runs[0]:
                ax.plot(history["t_s"], history[command], color="0.35", lw=0.9, ls=(0, (4, 3)),
                        label=f"command ({run.label})")
        ax.set_title(signal, fontsize=10, loc="left")
        ax.set_ylabel(unit_of(signal))
        ax.grid(True, alpha=0.3)
    for ax in axes.flat[len(signals):]:
        ax.set_visible(False)
    for j in range(columns):  # the lowest panel in use of each column carries the time axis
        lowest = axes[(len(signals) - 1 - j) // columns][j]
        lowest.xaxis.set_tick_params(labelbottom=True)
        lowest.set_xlabel("t (s)")
    axes.flat[0].legend(fontsize=8, loc="best")
    return fig
