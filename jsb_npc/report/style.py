"""How every figure of the project looks: axis labels (symbol and unit), colour per plant, line style per
run, the shared legend strip, the per-plant scale split, and saving in raster or vector formats.

Only matplotlib's non-interactive Agg backend is used.
"""

from __future__ import annotations

import io
import math
import os
import re
from collections import Counter
from pathlib import Path
from typing import Any, Iterable, Sequence

import matplotlib

matplotlib.use("Agg")
from . import MATPLOTLIB_DEFAULTS  # noqa: E402

if MATPLOTLIB_DEFAULTS:
    matplotlib.rcdefaults()  # the command's figures: matplotlib's style, whatever matplotlibrc is found
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator, ScalarFormatter  # noqa: E402
from matplotlib.transforms import offset_copy  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402
from PIL.PngImagePlugin import PngInfo  # noqa: E402

from ..atomic import write_bytes_atomic  # noqa: E402
from ..units import unit_of  # noqa: E402

__all__ = ["MAX_POINTS", "extremes_kept", "plt", "PLANT_COLORS", "COMMAND_COLOR", "COMMAND_STYLE", "SURFACE_COMMAND_STYLE", "LIMIT_STYLE", "SHARED_LIMIT_COLOR", "Y_MARGIN",
           "FIGURE_SUFFIXES", "plant_color", "run_styles", "symbol", "axis_label",
           "legend_strip", "needs_own_scale", "save_figure", "SPLIT_RATIO", "LINE_WIDTH", "FixedGrid", "compact_ticks",
           "fixed_labels", "stacked_panels", "TITLE_Y", "MARKERS_PER_LINE",
           "MAX_TICK_CHARS", "figure_path"]

#: one colour per plant in every figure (state signals are told apart by panel, not by colour)
PLANT_COLORS = {"paper": "#1f77b4", "jsbsim": "#d62728", "jsbsim-full": "#2ca02c", "jsbsim-aircraft": "#9467bd"}
#: commands: thin, black, dashed, drawn above the runs (no run is dashed: dashes mark reference lines)
COMMAND_COLOR = "k"
COMMAND_STYLE = dict(color=COMMAND_COLOR, lw=0.9, ls=(0, (4, 2.5)), zorder=5)
#: a surface's command (jsbsim-full logs the surface and what the law commanded it): thin, black, dotted
SURFACE_COMMAND_STYLE = dict(color=COMMAND_COLOR, lw=0.9, ls=(0, (1.0, 1.5)), zorder=5)
#: control limits: thin long dashes in the colour of the plant whose limits they are (grey when shared)
LIMIT_STYLE = dict(lw=0.9, ls=(0, (10, 3)), zorder=4)
SHARED_LIMIT_COLOR = "0.45"
LINE_WIDTH = 1.4
#: lines are decimated to about this many points (1-kHz logs are smooth at 200 Hz), their extremes kept
MAX_POINTS = 2000
#: runs of the same plant: solid, dotted, dash-dot, dash-dot-dot (patterns long enough to show between points;
#: none a plain dash like the commands' and the limits')
_RUN_STYLES = ("-", (0, (1.2, 1.8)), (0, (7, 2, 1.5, 2)), (0, (7, 2, 1.5, 2, 1.5, 2)))
#: further runs of the same plant: the line styles again with markers, about MARKERS_PER_LINE along each line
_RUN_MARKERS = (None, "o", "s", "^", "D", "v", "x", "+")
MARKERS_PER_LINE = 10
#: the room between the data and the panel's frame, a fraction of the data's range above and below
Y_MARGIN = 0.1
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
#: panel titles at a fixed height (matplotlib would otherwise measure the panel's tick labels at every draw to lift a
#: title above an offset text; FixedGrid leaves a row gap for either, the title on the right, the offset on the left)
TITLE_Y = 1.0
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


def run_styles(plants: Sequence[str]) -> list[dict[str, Any]]:
    """One look per run (Line2D keywords): the first run of each plant solid, further runs of that plant dotted,
    dash-dot, dash-dot-dot, then these with circles, squares, ...: 32 looks per plant before they repeat."""
    seen: Counter[str] = Counter()
    styles = []
    for plant in plants:
        look = seen[plant] % (len(_RUN_STYLES) * len(_RUN_MARKERS))
        marker = _RUN_MARKERS[look // len(_RUN_STYLES)]
        styles.append(dict(ls=_RUN_STYLES[look % len(_RUN_STYLES)]) | (dict(marker=marker, ms=4.5) if marker else {}))
        seen[plant] += 1
    return styles


def extremes_kept(t: np.ndarray, y: np.ndarray, points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) thinned to about `points` rows for drawing: per bucket of rows, the row of its least and the row of its
    greatest y, in time order, and the first and last rows, so that the line reaches every peak of the data (every
    5th row missed a noisy rudder's peak by 4 deg). A NaN counts as neither; a bucket with a NaN keeps its first one,
    so that a gap shorter than a bucket still breaks the line."""
    n = len(y)
    size = -(-2 * n // points)  # rows per bucket, two of them kept
    if size <= 2:
        return t, y
    buckets = -(-n // size)
    values = np.full(buckets * size, np.nan)
    values[:n] = y
    values = values.reshape(buckets, size)
    nan = np.isnan(values)
    least = np.argmin(np.where(nan, np.inf, values), axis=1)
    greatest = np.argmax(np.where(nan, -np.inf, values), axis=1)
    real = nan.copy()
    real.flat[n:] = False  # the padding of the last bucket is no gap
    gap = np.where(real.any(axis=1), np.argmax(real, axis=1), least)  # its first NaN, or the least again
    chosen = np.sort(np.stack((least, greatest, gap), axis=1), axis=1) + size * np.arange(buckets)[:, None]
    rows = np.concatenate(([0], chosen.ravel(), [n - 1]))
    rows = rows[np.concatenate(([True], np.diff(rows) > 0))]  # each row once (np.unique sorts: 6 times slower)
    return t[rows], y[rows]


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


def _legend_columns(fig, handles: Sequence[Line2D]) -> int:
    """Legend columns: one row when the labels fit the figure's width, else as many columns as fit."""
    return _columns_for(fig.get_figwidth(), [h.get_label() for h in handles])


#: a legend entry's line and sample, in characters of its 9-pt text (about 0.6 em each)
_CHARS_PER_IN = 72 / 9 * 1.6
_SAMPLE_CHARS = 6


def _columns_for(width_in: float, labels: Sequence[str]) -> int:
    width_chars = width_in * _CHARS_PER_IN
    lengths = [max(len(line) for line in label.split("\n")) + _SAMPLE_CHARS for label in labels]
    fits = sum(lengths) <= width_chars
    return min(len(labels) if fits else max(1, int(width_chars // max(lengths))), len(labels))


def _wrapped(label: str, width_in: float) -> str:
    """`label` broken after its ': ' and ', ' into lines that a legend entry across a figure `width_in` wide
    holds, the lines after the first indented: 'A1.2 [paper]: q0 = 1, ...' keeps its run's name in view."""
    most = int(width_in * _CHARS_PER_IN) - _SAMPLE_CHARS
    lines, line = [], ""
    for piece in re.split(r"(?<=: )|(?<=, )", label):
        if line.strip() and len(line) + len(piece.rstrip()) > most:
            lines.append(line.rstrip())
            line = "    "
        line += piece
    return "\n".join(lines + [line])


def _legend_height(width_in: float, labels: Sequence[str]) -> float:
    """The height (inches) of the legend strip of `labels`: its tallest column (matplotlib splits the entries
    into columns in order, the first columns one entry longer)."""
    columns = np.array_split(np.array([label.count("\n") for label in labels]), _columns_for(width_in, labels))
    return max(len(extra) * LEGEND_ROW_IN + extra.sum() * LEGEND_LINE_IN for extra in columns)


def legend_strip(fig, handles: Iterable[Line2D]) -> None:
    """One legend for the figure, in a strip below the panels (outside every data area; constrained layout)."""
    handles = list(handles)
    fig.legend(handles=handles, loc="outside lower center", ncols=_legend_columns(fig, handles), fontsize=9,
               frameon=False)


# -- the fixed layout of the signal grids: margins in inches instead of a layout engine ----------------------------
#: left of every panel: its y tick labels (at most about 6 characters, `compact_ticks`) and its axis label
Y_GUTTER_IN = 0.85
#: above every panel: room for an offset text (x 10^-3) or a split panel's title
ROW_GAP_IN = 0.3
RIGHT_IN = 0.2
#: below the lowest panels: their tick labels and the time label
X_AXIS_IN = 0.5
LEGEND_ROW_IN = 0.24
#: each further line of a legend entry (9-pt text)
LEGEND_LINE_IN = 0.15
TITLE_IN = 0.3  # per line of the title
#: the least height of a panel: a figure whose legend or title would squeeze its panels below it grows instead
MIN_PANEL_IN = 1.2
#: the axis labels' places, fixed like the margins: the y label's edge this far left of its panel (tick labels of
#: MAX_TICK_CHARS with their ticks and pads take up to 0.5 in), the time label's top this far below it (0.21 in)
Y_LABEL_IN = 0.56
X_LABEL_IN = 0.26


class FixedGrid:
    """A figure's grid of panels placed by fixed margins (no layout engine: a constrained layout measures every
    text of the figure twice before drawing it, which took 60 % of drawing a 19-panel figure), with the legend
    strip below and the title above. `compact_ticks` keeps the tick labels within the gutter."""

    def __init__(self, fig, n_rows: int, n_cols: int, geometry: tuple[float, float, float, float], title: str = "") -> None:
        """The grid of `fig`, whose size and margins are `geometry` (`FixedGrid.geometry`)."""
        self.fig = fig
        width, height, top, bottom = geometry
        fig.set_size_inches(width, height)
        axes_w = (width - Y_GUTTER_IN - RIGHT_IN - (n_cols - 1) * Y_GUTTER_IN) / n_cols
        axes_h = (height - top - bottom - (n_rows - 1) * ROW_GAP_IN) / n_rows
        self.grid = fig.add_gridspec(n_rows, n_cols, left=Y_GUTTER_IN / width, right=1 - RIGHT_IN / width,
                                     bottom=bottom / height, top=1 - top / height, wspace=Y_GUTTER_IN / axes_w,
                                     hspace=ROW_GAP_IN / axes_h)
        self.axes_w = axes_w
        self.set_title(title)

    def set_title(self, title: str) -> None:
        """The figure's title, above the panels (the room for it was left by its number of lines)."""
        if title:
            self.fig.suptitle(title, fontsize=11, y=1 - 0.08 / self.fig.get_figheight(), va="top")

    @staticmethod
    def geometry(size_in: tuple[float, float], n_rows: int, labels: Sequence[str], title: str
                 ) -> tuple[float, float, float, float]:
        """(width, height, top margin, bottom margin), inches, of a grid of `n_rows` in a figure of `size_in` with
        the legend `labels` and `title`: everything of the layout that is not the panels'. A long legend or title
        makes the figure taller, so that the panels keep at least MIN_PANEL_IN."""
        width, height = size_in
        legend = _legend_height(width, [_wrapped(label, width) for label in labels]) if labels else 0.0
        top = TITLE_IN * (title.count("\n") + 1 if title else 0) + ROW_GAP_IN
        bottom = X_AXIS_IN + legend + 0.1
        needed = top + bottom + n_rows * MIN_PANEL_IN + (n_rows - 1) * ROW_GAP_IN
        return float(width), float(max(height, needed)), top, bottom

    def split(self, spec) -> list:
        """A cell as two panels side by side, each with room for its own y tick labels."""
        half = (self.axes_w - Y_GUTTER_IN) / 2
        return list(spec.subgridspec(1, 2, wspace=Y_GUTTER_IN / half))

    def legend(self, handles: Sequence[Line2D]) -> None:
        """The legend strip of `handles` (those the layout was made for, or fewer or shorter ones: they take no
        more rows), each label `_wrapped` to the figure's width."""
        if handles:
            width = self.fig.get_figwidth()
            labels = [_wrapped(h.get_label(), width) for h in handles]
            self.fig.legend(handles=handles, labels=labels, loc="lower center",
                            bbox_to_anchor=(0.5, 0.05 / self.fig.get_figheight()), ncols=_columns_for(width, labels),
                            fontsize=9, frameon=False)


def fixed_labels(ax) -> None:
    """Put `ax`'s axis labels at the fixed distances Y_LABEL_IN and X_LABEL_IN from the panel (matplotlib would
    otherwise measure the tick labels of every panel at every draw to place them: a fifth of a 19-panel figure),
    so that the labels of a column line up."""
    fig = ax.get_figure()
    ax.yaxis.set_label_coords(0.0, 0.5, transform=offset_copy(ax.transAxes, fig, x=-Y_LABEL_IN, y=0.0, units="inches"))
    ax.xaxis.set_label_coords(0.5, 0.0, transform=offset_copy(ax.transAxes, fig, x=0.0, y=-X_LABEL_IN, units="inches"))


def stacked_panels(title: str = "", size_in: tuple[float, float] = (8.5, 5.6)):
    """(figure, top, bottom): two panels sharing their x axis on a FixedGrid (no layout engine: a constrained
    layout took 0.5 s of a 0.8-s figure), their axis labels at the fixed distances, `title` above."""
    fig = plt.figure()
    grid = FixedGrid(fig, 2, 1, FixedGrid.geometry(size_in, 2, [], title), title)
    top, bottom = grid.grid.subplots(sharex=True)
    for ax in (top, bottom):
        fixed_labels(ax)
    return fig, top, bottom


_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


#: the longest y tick label (sign and point included) that fits the gutter beside the fixed axis label
MAX_TICK_CHARS = 6


class _CompactFormatter(ScalarFormatter):
    """Plain tick labels (mathtext would parse every label: a fifth of drawing a figure) with the power of ten
    written as ×10⁻² in plain Unicode; labels longer than MAX_TICK_CHARS (−12.525: a narrow range away from zero)
    move their common part into the offset text."""

    def set_locs(self, locs) -> None:
        self._ticks = list(locs)
        super().set_locs(locs)
        low, high = sorted(self.axis.get_view_interval()) if self.axis is not None else (-math.inf, math.inf)
        if self.get_useOffset() and any(len(self(x)) > MAX_TICK_CHARS for x in locs if low <= x <= high):
            threshold, self._offset_threshold = self._offset_threshold, 1  # an offset that saves any digit
            try:
                super().set_locs(locs)
            finally:
                self._offset_threshold = threshold

    def get_offset(self) -> str:
        """The axis's factor and offset as a reader writes them: ×10⁻³, −12, ×10⁻⁴ +0.5 (label x factor + offset)."""
        if not getattr(self, "_ticks", None):
            return ""
        # the power of ten: a private attribute from matplotlib 3.11, public before
        power = vars(self).get("_orderOfMagnitude", vars(self).get("orderOfMagnitude", 0))
        parts = ["×10" + str(power).translate(_SUPERSCRIPT)] if power else []
        if self.offset:
            parts.append(f"{self.offset:+.12g}" if parts else f"{self.offset:.12g}")
        return self.fix_minus(" ".join(parts))


def compact_ticks(ax) -> None:
    """At most 6 y ticks with short labels: a power of ten moves into the axis's offset text below 1e-2 and from
    1e4 up, so that the labels fit the fixed gutter."""
    ax.yaxis.set_major_locator(MaxNLocator(nbins=5))
    formatter = _CompactFormatter()
    formatter.set_powerlimits((-2, 4))
    ax.yaxis.set_major_formatter(formatter)


#: zlib level of the PNGs: 2 instead of Pillow's 6 halves the encoding (a fifth of saving a figure), and the
#: RGB image (the figures are opaque) is still smaller than the RGBA one at 6 (measured: 236 against 246 KB)
PNG_COMPRESS_LEVEL = 2


def _png(fig, dpi: int) -> bytes:
    """The figure as a PNG at `dpi`, as savefig's but RGB where every pixel is opaque (the alpha channel adds
    nothing there). The image is read where savefig drew it; the RGB one is its only copy."""
    if not hasattr(fig.canvas, "buffer_rgba"):  # a canvas that is not Agg's: savefig's own PNG
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=dpi)
        return buffer.getvalue()
    fig.savefig(os.devnull, format="rgba", dpi=dpi)  # drawn into the canvas, which is what is read
    rgba = np.asarray(fig.canvas.buffer_rgba())  # the image savefig just drew, (height, width, 4)
    size = (rgba.shape[1], rgba.shape[0])
    if rgba[..., 3].min() == 255:
        image = Image.frombytes("RGB", size, memoryview(rgba).cast("B"), "raw", "RGBX")
    else:  # see-through where savefig.transparent (a user's matplotlibrc) leaves it so
        image = Image.frombuffer("RGBA", size, rgba, "raw", "RGBA", 0, 1)
    info = PngInfo()
    info.add_text("Software", f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/")
    buffer = io.BytesIO()
    image.save(buffer, format="png", compress_level=PNG_COMPRESS_LEVEL, dpi=(dpi, dpi), pnginfo=info)
    return buffer.getvalue()


def figure_path(path: str | Path, what: str, error: type[Exception] = ValueError) -> Path:
    """`path` as a Path; `error` naming `what` and the path unless it ends in one of FIGURE_SUFFIXES."""
    path = Path(path)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise error(f"{what} {str(path)[:200]!r}: the figure must end in {', '.join(FIGURE_SUFFIXES)}")
    return path


def save_figure(fig, path: str | Path, formats: Sequence[str] = (), dpi: int = 90) -> Path:
    """Save `fig` to `path` (its suffix picks the format) and to the same name in each extra format
    (e.g. ('svg', 'pdf')); closes it if pyplot made it; returns `path`."""
    path = Path(path)
    for target in [path] + [path.with_suffix(f".{f.lstrip('.')}") for f in formats if f".{f.lstrip('.')}" != path.suffix]:
        kind = target.suffix.lstrip(".").lower()
        if kind == "png":
            data = _png(fig, dpi)
        else:
            buffer = io.BytesIO()
            fig.savefig(buffer, format=kind, dpi=dpi)
            data = buffer.getvalue()
        write_bytes_atomic(target, data)
    plt.close(fig)
    return path
