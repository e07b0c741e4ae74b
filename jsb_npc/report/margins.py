"""The margins folder of `jsb-npc margins`: margins.csv, margins.md, a self-contained margins.html, the resolved
scenario.toml, and per operating point a Nichols and a Bode figure with a panel per broken loop and the MIL-F-9490D
requirement drawn."""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import control as ct
from matplotlib.ticker import LogLocator
import numpy as np
import pandas as pd

from ..analysis.margins import (MARGIN_COLUMNS, REQUIRED_GAIN_DB, REQUIRED_PHASE_DEG, MarginsResult, requirement_holds,
                                smallest_margins)
from ..atomic import atomic_directory, write_utf8
from ..toml_io import dumps_toml
from .document import Block, Bullets, Heading, Image, Paragraph, Table, to_html, to_markdown
from .numbers import fmt
from .style import plt, save_figure

if TYPE_CHECKING:
    from ..scenario.schema import Scenario

__all__ = ["write_margins", "summary_line", "plot_nichols", "plot_bode", "MARGIN_FILES"]

#: the files the margins folder is written with, its figures among them (one pair per operating point: a rerun at
#: other points drops the old ones; any other file in the folder is the user's and is kept)
MARGIN_FILES = ("margins.csv", "margins.md", "margins.html", "scenario.toml", "nichols-*.png", "bode-*.png")
_REQUIREMENT = dict(color="#d62728", lw=2.0, zorder=6)
#: the figures' frequency grid (rad/s)
_OMEGA = np.logspace(-2, 3, 800)


def summary_line(result: MarginsResult, where: Path | None = None) -> str:
    """One line: the smallest margins over the stable operating points, whether MIL-F-9490D's 6 dB / 45 deg holds
    in every loop (it does not where a closed loop is unstable), and the points where it is."""
    stable_rows = [row for label, rows in result.point_rows.items() if result.stable[label] for row in rows]
    unstable = [label for label, ok in result.stable.items() if not ok]  # 'trim', 't = 3 s'
    if stable_rows:
        small = smallest_margins(stable_rows)
        gain = min(small["gain_margin_low_db"], small["gain_margin_high_db"], key=lambda v: v[0])
        phase, delay = small["phase_margin_deg"], small["delay_margin_s"]
        found = (f"smallest gain margin {fmt(gain[0])} dB ({gain[1]}), phase margin {fmt(phase[0])} deg "
                 f"({phase[1]}), delay margin {fmt(delay[0])} s ({delay[1]})")
    else:
        found = "no margins (no operating point has a stable closed loop)"
    text = (f"margins {result.name}: {found}; MIL-F-9490D {REQUIRED_GAIN_DB:g} dB / {REQUIRED_PHASE_DEG:g} deg "
            + ("holds" if requirement_holds(result.rows) else "does not hold")
            + (f"; closed loop unstable at {', '.join(unstable)}" if unstable else ""))
    return text + (f"; wrote {where}" if where is not None else "")


def _frequency_response(L, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(gain dB, phase deg unwrapped, shifted so that it starts within (-360, 0]) of L over omega."""
    response = np.asarray(ct.tf(L)(1j * omega)).reshape(-1)  # polynomials: far faster than the state space here
    gain = 20.0 * np.log10(np.maximum(np.abs(response), 1e-300))
    phase = np.degrees(np.unwrap(np.angle(response)))
    phase -= 360.0 * np.ceil(phase[0] / 360.0)
    return gain, phase


def _below(ax, gain: np.ndarray, floor_db: float) -> None:
    """Say so in `ax` where the loop's gain stays below `floor_db` (a loop the law does not close, such as the
    alpha sensor under INDI): its curve is off the chart."""
    if np.max(gain) < floor_db:
        ax.text(0.5, 0.5, f"gain below {floor_db:g} dB\nat every frequency", transform=ax.transAxes, ha="center",
                va="center", fontsize=8, color="0.35")


def _panels(n: int, title: str, width_in: float = 12.0):
    cols = min(n, 5)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width_in, 2.7 * rows + 0.6), squeeze=False)
    fig.suptitle(title, fontsize=10)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def plot_nichols(loops: dict, title: str, path: Path) -> Path:
    """Nichols chart (gain dB against phase deg) of each broken loop, with the requirement: the curve must cross
    -180 deg outside +-6 dB (red vertical bar) and 0 dB outside -180 +- 45 deg (red horizontal bar)."""
    fig, axes = _panels(len(loops), title)
    for ax, (name, L) in zip(axes, loops.items()):
        gain, phase = _frequency_response(L, _OMEGA)
        for k in range(-1, 2):  # the curve wrapped into the window -360 .. 0 deg
            ax.plot(phase + 360.0 * k, gain, lw=1.2, color="#1f77b4")
        ax.plot([-180.0, -180.0], [-REQUIRED_GAIN_DB, REQUIRED_GAIN_DB], **_REQUIREMENT)
        ax.plot([-180.0 - REQUIRED_PHASE_DEG, -180.0 + REQUIRED_PHASE_DEG], [0.0, 0.0], **_REQUIREMENT)
        ax.add_patch(plt.Rectangle((-180.0 - REQUIRED_PHASE_DEG, -REQUIRED_GAIN_DB), 2 * REQUIRED_PHASE_DEG,
                                   2 * REQUIRED_GAIN_DB, color="#d62728", alpha=0.12, lw=0))
        ax.set_xlim(-360.0, 0.0)
        ax.set_ylim(-40.0, 40.0)
        _below(ax, gain, -40.0)
        ax.set_xticks([-360, -270, -180, -90, 0])
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("phase (deg)", fontsize=8)
        ax.set_ylabel("gain (dB)", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.08, top=0.9, wspace=0.35, hspace=0.45)
    return save_figure(fig, path)


def plot_bode(loops: dict, title: str, path: Path) -> Path:
    """Bode diagram of each broken loop: gain with 0 and +-6 dB, phase with -180 and -180 +- 45 deg."""
    n = len(loops)
    cols = min(n, 5)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(2 * rows, cols, figsize=(12.0, 4.4 * rows + 0.6), squeeze=False, sharex=True)
    fig.suptitle(title, fontsize=10)
    axes[0, 0].xaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))  # shared by every panel
    for index, (name, L) in enumerate(loops.items()):
        top, bottom = axes[2 * (index // cols), index % cols], axes[2 * (index // cols) + 1, index % cols]
        gain, phase = _frequency_response(L, _OMEGA)
        top.semilogx(_OMEGA, gain, lw=1.2, color="#1f77b4")
        bottom.semilogx(_OMEGA, phase, lw=1.2, color="#1f77b4")
        for level, style in ((0.0, dict(color="k", lw=0.7)), (REQUIRED_GAIN_DB, dict(_REQUIREMENT, lw=1.0, ls="--")),
                             (-REQUIRED_GAIN_DB, dict(_REQUIREMENT, lw=1.0, ls="--"))):
            top.axhline(level, **style)
        for offset in range(-1, 1):
            centre = -180.0 + 360.0 * offset
            bottom.axhline(centre, color="k", lw=0.7)
            for side in (-1.0, 1.0):
                bottom.axhline(centre + side * REQUIRED_PHASE_DEG, **dict(_REQUIREMENT, lw=1.0, ls="--"))
        low, high = np.min(phase), np.max(phase)
        bottom.set_ylim(min(low, -225.0) - 10.0, max(high, -135.0) + 10.0)
        shown = np.clip(gain, -80.0, 80.0)  # a gain below -80 dB everywhere: the panel at -80 dB, not upside down
        top.set_ylim(np.min(shown) - 5.0, np.max(shown) + 5.0)
        _below(top, gain, -80.0)
        top.set_title(name, fontsize=9)
        top.set_ylabel("gain (dB)", fontsize=8)
        bottom.set_ylabel("phase (deg)", fontsize=8)
        if index + cols >= n:  # no panel below: the frequency axis is read here
            bottom.set_xlabel("frequency (rad/s)", fontsize=8)
            bottom.tick_params(labelbottom=True)
        for ax in (top, bottom):
            ax.grid(True, lw=0.3, alpha=0.5)
            ax.tick_params(labelsize=7)
    for index in range(n, rows * cols):
        axes[2 * (index // cols), index % cols].set_visible(False)
        axes[2 * (index // cols) + 1, index % cols].set_visible(False)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.06, top=0.92, wspace=0.35, hspace=0.3)
    return save_figure(fig, path)


def _table(frame: pd.DataFrame) -> Table:
    header = ["loop", "GM low (dB)", "GM high (dB)", "PM (deg)", "crossover (rad/s)", "delay margin (s)",
              "disk GM (dB)", "disk PM (deg)"]
    rows = [[r.loop, fmt(r.gain_margin_low_db), fmt(r.gain_margin_high_db), fmt(r.phase_margin_deg),
             fmt(r.crossover_rad_s), fmt(r.delay_margin_s), fmt(r.disk_gain_margin_db), fmt(r.disk_phase_margin_deg)]
            for r in frame.itertuples()]
    return Table(header, rows)


def _blocks(result: MarginsResult, figures: dict[float, tuple[str, str]]) -> list[Block]:
    blocks: list[Block] = [Heading(1, f"Stability margins: {result.name}"), Paragraph(summary_line(result)),
                           Bullets([f"law: `{result.notes.get('law', '')}`",
                                    f"plant linearised from its {result.notes.get('plant', '')}",
                                    f"sample-and-hold: {result.notes.get('hold', '')}",
                                    *(f"{what}: {note}" for what, note in result.notes.items()  # actuator lags, INDI's
                                      if what not in ("law", "plant", "hold")),
                                    "each loop broken at one actuator input or one sensor output (a state the law reads), "
                                    "every other loop closed; negative-feedback convention, L/(1+L)",
                                    "gain margins: how far (dB) the loop gain may be lowered (low) or raised (high) "
                                    "before instability, `inf` where no limit; MIL-F-9490D asks 6 dB both ways and "
                                    "45 deg"])]
    for label, rows in result.point_rows.items():
        blocks += [Heading(2, f"Operating point: {label}"), _table(pd.DataFrame(rows, columns=MARGIN_COLUMNS))]
        if not result.stable[label]:
            blocks.append(Paragraph("The closed loop is unstable at this point: no margins (NaN)."))
        multi = result.multi_loop.get(label)
        blocks.append(Paragraph(
            "Multi-loop disk margins (every input, or every output, perturbed at once): "
            + ("; ".join(f"{kind} {fmt(g)} dB, {fmt(p)} deg" for kind, (g, p) in multi.items()) if multi else
               "not computed (needs slycot: pip install slycot)" if result.stable[label] else "none")))
        nichols, bode = figures[label]
        blocks += [Image(nichols, f"Nichols charts of the broken loops, {label} (red: the requirement)"),
                   Image(bode, f"Bode diagrams of the broken loops, {label} (red dashed: 6 dB, 45 deg)")]
    return blocks


def write_margins(result: MarginsResult, scenario: Scenario, target: str | Path) -> Path:
    """Write the folder `target` (margins.csv, .md, .html, the figures, and scenario.toml: `scenario`, the
    resolved scenario whose margins `result` holds); returns it."""
    target = Path(target)
    frame = pd.DataFrame(result.rows, columns=MARGIN_COLUMNS)
    with atomic_directory(target, owned=MARGIN_FILES) as folder:
        header = f"Resolved scenario of the margins of {result.name}: jsb-npc margins on this file"
        write_utf8(folder / "scenario.toml", dumps_toml(scenario.to_dict(), header=header))
        figures = {}
        for label, loop in result.loops.items():
            tag = label.replace("t = ", "t").replace(" s", "s")
            loops = loop.broken_loops()
            title = f"{result.name} on {scenario.plant.model} ({result.notes.get('law', '')}), {label}"
            figures[label] = (plot_nichols(loops, title, folder / f"nichols-{tag}.png").name,
                              plot_bode(loops, title, folder / f"bode-{tag}.png").name)
        buffer = io.StringIO()
        frame.to_csv(buffer, index=False, na_rep="nan")
        write_utf8(folder / "margins.csv", buffer.getvalue())
        blocks = _blocks(result, figures)
        write_utf8(folder / "margins.md", to_markdown(blocks))
        write_utf8(folder / "margins.html", to_html(blocks, folder, f"Stability margins: {result.name}"))
    return target
