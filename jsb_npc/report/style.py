"""How every figure of the project looks: axis labels (symbol and unit), colour per plant, line style per
run, the shared legend strip, the per-plant scale split, and saving in raster or vector formats.

Only matplotlib's non-interactive Agg backend is used.
"""

from __future__ import annotations

import io
from collections import Counter
from pathlib import Path
from typing import Iterable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from ..atomic import write_bytes_atomic  # noqa: E402
from ..units import unit_of  # noqa: E402

__all__ = ["plt", "PLANT_COLORS", "COMMAND_COLOR", "FIGURE_SUFFIXES", "plant_color", "run_styles", "symbol", "axis_label",
           "legend_strip", "needs_own_scale", "save_figure", "SPLIT_RATIO", "LINE_WIDTH"]

#: one colour per plant in every figure (state signals are told apart by panel, not by colour)
PLANT_COLORS = {"paper": "#1f77b4", "jsbsim": "#d62728", "jsbsim-full": "#2ca02c", "jsbsim-aircraft": "#9467bd"}
#: commands: thin, black, dashed, drawn above the runs
COMMAND_COLOR = "k"
COMMAND_STYLE = dict(color=COMMAND_COLOR, lw=0.9, ls=(0, (4, 2.5)), zorder=5)
LINE_WIDTH = 1.4
#: runs of the same plant: solid, dashed, dotted, dash-dot (patterns long enough to show between points)
_RUN_STYLES = ("-", (0, (6, 2.5)), (0, (1.2, 1.8)), (0, (7, 2, 1.5, 2)))
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
#: a plant whose peak in a panel is this many times the others' gets its own scale beside them
SPLIT_RATIO = 20.0

_SYMBOLS = {"theta": r"\theta", "beta": r"\beta", "phi": r"\phi", "alpha": r"\alpha"}
_NAMES = {"p": "roll rate $p$", "q": "pitch rate $q$", "r": "yaw rate $r$", "aileron": r"aileron $\delta_a$",
          "rudder": r"rudder $\delta_r$", "elevator": r"elevator $\delta_e$", "V": "airspeed $V$",
          "qbar": r"dynamic pressure $\bar{q}$", "nz": "load factor $n_z$", "mach": "Mach number", "h": "altitude $h$",
          "t": "time $t$"}
_UNIT_TEXT = {"lbf/ft^2": "lbf/ft$^2$", "-": "-"}


def plant_color(model: str) -> str:
    """The colour of a plant in every figure."""
    return PLANT_COLORS.get(model, "#7f7f7f")


def run_styles(plants: Sequence[str]) -> list[str | tuple]:
    """One line style per run: the first run of each plant solid, further runs of that plant dashed, dotted, ..."""
    seen: Counter[str] = Counter()
    styles = []
    for plant in plants:
        styles.append(_RUN_STYLES[seen[plant] % len(_RUN_STYLES)])
        seen[plant] += 1
    return styles


def symbol(name: str) -> str:
    """A signal's symbol in mathtext: theta -> $\\theta$, theta_err -> $e_\\theta$, theta_cmd -> $\\theta_c$."""
    base, _, kind = name.rpartition("_") if name.endswith(("_err", "_cmd")) else (name, "", "")
    greek = _SYMBOLS.get(base)
    if greek is None:
        text = _NAMES.get(base, base)
        return {"err": f"{text} error", "cmd": f"{text} command"}.get(kind, text)
    return {"err": f"$e_{{{greek}}}$", "cmd": f"${greek}_c$"}.get(kind, f"${greek}$")


def axis_label(exported: str, prefix: str = "") -> str:
    """Axis label of an exported column: symbol and unit, e.g. theta_err_deg -> '$e_\\theta$ (deg)'."""
    unit = unit_of(exported)
    base = exported.rsplit("_", 1)[0] if unit != "-" else exported
    text = {"nz_g": "nz", "qbar_psf": "qbar", "V_fps": "V", "h_ft": "h", "t_s": "t"}.get(exported, base)
    return f"{prefix}{symbol(text)} ({_UNIT_TEXT.get(unit, unit)})"


def needs_own_scale(peaks: dict[str, float]) -> bool:
    """True when jsbsim-full's peak |value| in a panel is SPLIT_RATIO times the other plants' (their lines would be flat)."""
    full = peaks.get("jsbsim-full")
    rest = [v for k, v in peaks.items() if k != "jsbsim-full"]
    return full is not None and bool(rest) and max(rest) > 0 and full > SPLIT_RATIO * max(rest)


def legend_strip(fig, handles: Iterable[Line2D]) -> None:
    """One legend for the figure, in a strip below the panels (outside every data area): one row when the
    labels fit the figure's width, else as many columns as fit."""
    handles = list(handles)
    width_chars = fig.get_figwidth() * 72 / 9 * 1.6  # 9-pt text, about 0.6 em per character
    widest = max(len(h.get_label()) for h in handles) + 6
    columns = len(handles) if sum(len(h.get_label()) + 6 for h in handles) <= width_chars else max(1, int(width_chars // widest))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(columns, len(handles)), fontsize=9, frameon=False)


def save_figure(fig, path: str | Path, formats: Sequence[str] = (), dpi: int = 90) -> Path:
    """Save `fig` to `path` (its suffix picks the format) and to the same name in each extra format
    (e.g. ('svg', 'pdf')); closes the figure; returns `path`."""
    path = Path(path)
    for target in [path] + [path.with_suffix(f".{f.lstrip('.')}") for f in formats if f".{f.lstrip('.')}" != path.suffix]:
        buffer = io.BytesIO()
        fig.savefig(buffer, format=target.suffix.lstrip(".").lower(), dpi=dpi)
        write_bytes_atomic(target, buffer.getvalue())
    plt.close(fig)
    return path
