"""`jsb-npc compare`: overlay saved runs (from their history.csv, no re-simulation)."""

from __future__ import annotations

import io
from collections import Counter
from pathlib import Path
from typing import Sequence

from .atomic import write_bytes_atomic
from .plotting import plant_color, plt
from .saved_run import SavedRun
from .units import unit_of

__all__ = ["CompareError", "default_signals", "compare_runs", "FIGURE_SUFFIXES"]

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
_STYLES = ("-", "--", ":", "-.")


class CompareError(ValueError):
    """Bad signals or output file for a comparison."""


def default_signals(runs: Sequence[SavedRun]) -> list[str]:
    """Outputs (with their commands), their errors, the controls, alpha and airspeed."""
    outputs = list(dict.fromkeys(o for run in runs for o in run.outputs))
    return ([f"{o}_deg" for o in outputs] + [f"{o}_err_deg" for o in outputs]
            + ["aileron_deg", "rudder_deg", "elevator_deg", "alpha_deg", "V_fps"])


def _check_signals(runs: Sequence[SavedRun], signals: Sequence[str]) -> None:
    available = set.intersection(*(set(run.history.columns) for run in runs))
    bad = [s for s in signals if s not in available]
    if bad:
        raise CompareError(f"--signals: unknown {', '.join(bad)}; every run has: {', '.join(sorted(available))}")


def compare_runs(runs: Sequence[SavedRun], out: str | Path, signals: Sequence[str] | None = None) -> Path:
    """Overlay `signals` of `runs` (one panel each, shared time axis) and save the figure to `out`."""
    out = Path(out)
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        raise CompareError(f"--out {str(out)!r}: the figure must end in {', '.join(FIGURE_SUFFIXES)}")
    signals = list(signals or default_signals(runs))
    _check_signals(runs, signals)
    columns = 2 if len(signals) > 3 else 1
    rows = -(-len(signals) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(6.5 * columns, 2.3 * rows + 0.8), sharex=True, squeeze=False,
                             constrained_layout=True)
    seen: Counter[str] = Counter()
    styles = []
    for run in runs:  # the plant's colour; runs of the same plant differ in line style
        styles.append((plant_color(run.plant_model), _STYLES[seen[run.plant_model] % len(_STYLES)]))
        seen[run.plant_model] += 1
    for ax, signal in zip(axes.flat, signals):
        for run, (color, style) in zip(runs, styles):
            ax.plot(run.history["t_s"], run.history[signal], style, color=color, lw=1.3, label=run.label)
            command = signal.replace("_deg", "_cmd_deg")
            if command != signal and command in run.history and run is runs[0]:
                ax.plot(run.history["t_s"], run.history[command], color="0.35", lw=0.9, ls=(0, (4, 3)),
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
    buffer = io.BytesIO()
    fig.savefig(buffer, format=out.suffix.lower()[1:], dpi=100)
    plt.close(fig)
    write_bytes_atomic(out, buffer.getvalue())
    return out
