"""The one result type of a run: its history with names and units, status, scenario and metadata.

A `RunResult` comes from the loop (`sim.Simulation.run`) or from a run folder (`jsb_npc.load_run`);
both are the same data. Internally everything is in s, rad and rad/s; `to_pandas()` is the user's edge
(degrees, and the unit in every column name). Plots and exports take this type.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from ..aircraft.names import CONTROL_NAMES, STATE_NAMES
from ..units import export_factor, export_name, unit_of
from ..user_cache import cache_note
from .columns import FLOWN_KEYS, history_columns, measured_name, surface_name
from .folder import save_run
from .metrics import run_metrics

__all__ = ["RunResult", "history_columns", "measured_name", "FLOWN_KEYS"]

#: the leading exported columns, in order; per-output command/error pairs and air data follow
_EXPORT_HEAD = ("t",) + STATE_NAMES + ("V_fps",) + CONTROL_NAMES


@dataclass
class RunResult:
    """History (internal units: s, rad, rad/s) plus status of one closed-loop run."""

    columns: tuple[str, ...]
    data: np.ndarray
    output_names: tuple[str, ...]
    plant_model: str
    status: str
    detail: str = ""
    wall_s: float = math.nan
    name: str = "run"
    scenario: Mapping[str, Any] = field(default_factory=dict)
    #: the (low, high) bounds on u (rad) the law applied, None without limits
    control_limits: tuple[tuple[float, float], ...] | None = None
    #: package versions, git revision, timestamp (filled in when the run is saved or read back)
    meta: Mapping[str, Any] = field(default_factory=dict)
    #: the run folder this result was read from, if any
    source: Path | None = None
    #: metrics.json of a folder whose history was thinned (the full-rate metrics cannot be recomputed from it)
    saved_metrics: Mapping[str, Any] | None = None

    def column(self, name: str) -> np.ndarray:
        """One internal column (internal units); KeyError naming the columns where `name` is not one of them."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"column {name!r}: not a column of this run (internal names and units; to_pandas() has "
                           f"the exported ones); its columns: {', '.join(self.columns)}") from None

    @property
    def label(self) -> str:
        """Legend text: name [plant]."""
        return f"{self.name} [{self.plant_model}]"

    def export_columns(self) -> list[str]:
        """Internal names in export order."""
        order = list(_EXPORT_HEAD) + ([surface_name(c) for c in CONTROL_NAMES] if self.logs_surfaces else [])
        for o in self.output_names:
            order += [f"{o}_cmd", f"{o}_err"]
        return order + [c for c in self.columns if c not in order]

    @property
    def logs_surfaces(self) -> bool:
        """True where the history has the surface positions beside the law's controls (commands)."""
        return surface_name(CONTROL_NAMES[0]) in self.columns

    def export_name(self, column: str) -> str:
        """An internal column's exported name in this history (a control is `<control>_cmd_deg` beside its
        `<control>_pos_deg` where the surfaces are logged)."""
        return export_name(column, self.logs_surfaces)

    def to_pandas(self) -> pd.DataFrame:
        """History with unit-suffixed columns, angles in degrees, one row per logged step (no negative zeros:
        x * factor + 0.0 changes no other value)."""
        return pd.DataFrame({self.export_name(c): self.column(c) * export_factor(c) + 0.0 for c in self.export_columns()})

    def units(self) -> dict[str, str]:
        """Unit of every exported column."""
        return {self.export_name(c): unit_of(self.export_name(c)) for c in self.export_columns()}

    @property
    def metrics(self) -> dict[str, Any]:
        """Peak |error| per output and |deflection| per control (deg), status and the rest of metrics.json."""
        if self.saved_metrics is not None:
            return copy.deepcopy(dict(self.saved_metrics))
        return run_metrics(self)

    def summary_line(self, where: str | Path | None = None) -> str:
        """One line: name, plant, e_max, u_max, status (and where written)."""
        m = self.metrics
        e = ", ".join(f"{k} {v:.3g}" for k, v in m["e_max_deg"].items())
        u = ", ".join(f"{k} {v:.3g}" for k, v in m["u_max_deg"].items())
        status = m["status"] + (f" ({m['detail']})" if m["detail"] else "")
        at_limit = f"; at a control limit {m['t_at_limit_s']:.2f} s" if m["t_at_limit_s"] > 0 else ""
        if "certificate" in m:
            c = m["certificate"]
            at_limit += (f"; certificate gamma_0 {c['gamma0_max']:.3g} ({'< 1' if c['gamma0_max'] < 1 else 'not < 1'}), "
                         f"||s|| outside its bound {c['t_s_outside_bound']:.3g} s")
        line = f"{self.name} [{self.plant_model}]: e_max_deg {e}; u_max_deg {u}{at_limit}; status {status}"
        if self.meta.get("compiled_s"):
            line += f"; compiled the numeric core in {self.meta['compiled_s']:.1f} s {cache_note(self.meta['cache'])}"
        return line + (f"; wrote {where}" if where else "")

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """The panels of the paper's Fig. 2: saved to `path` (.png, .pdf or .svg) if given, else returned as the
        figure; ValueError for another suffix (before anything is drawn). The title is `title`, else the label and,
        for a law other than the predictive one, the law."""
        from ..report.figures import plot_history
        from ..report.style import figure_path

        law = self.scenario.get("controller", {}).get("law", "predictive") if self.scenario else "predictive"
        shown = title or (self.label if law == "predictive" else f"{self.label}, law {law}")
        return plot_history([self], path=None if path is None else figure_path(path, "plot"), title=shown)

    def save(self, out_dir: str | Path, figure: bool = True, history_every: int = 1, history_format: str = "csv",
             folder: str | None = None) -> Path:
        """Write the run folder `out_dir/<name>-<model>/`, `<name>-<model>-<hash>/` for a variant of its shipped case
        or of the run already there (`runs.output.run_folder_name`), or `folder`; returns its path."""
        return save_run(self, out_dir, figure=figure, history_every=history_every, history_format=history_format,
                        folder=folder)
