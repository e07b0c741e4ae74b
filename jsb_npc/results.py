"""A run's result: the logged history, its metrics, export to files, and plots."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from .atomic import atomic_directory
from .meta import run_metadata
from .model import CONTROL_NAMES
from .toml_io import dumps_toml
from .units import export_factor, export_name

__all__ = ["SimulationResult", "EXPORT_ORDER_HEAD", "run_directory_name"]

#: the leading exported columns, in order; per-output command/error pairs and air data follow
EXPORT_ORDER_HEAD = ("t", "p", "q", "r", "alpha", "beta", "phi", "theta", "V_fps", "aileron", "rudder", "elevator")


def run_directory_name(name: str, plant_model: str) -> str:
    """`<name>-<model>`, the folder a run writes to."""
    return f"{name}-{plant_model}"


@dataclass
class SimulationResult:
    """History (internal units: s, rad, rad/s) plus status of one closed-loop run."""

    columns: list[str]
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

    def column(self, name: str) -> np.ndarray:
        """One internal column (internal units)."""
        return self.data[:, self.columns.index(name)]

    def export_columns(self) -> list[str]:
        """Internal names in export order."""
        order = list(EXPORT_ORDER_HEAD)
        for o in self.output_names:
            order += [f"{o}_cmd", f"{o}_err"]
        order += [c for c in self.columns if c not in order]
        return order

    def to_pandas(self) -> pd.DataFrame:
        """History with unit-suffixed columns, angles in degrees, one row per controller step."""
        order = self.export_columns()
        return pd.DataFrame({export_name(c): self.column(c) * export_factor(c) for c in order})

    @property
    def metrics(self) -> dict[str, Any]:
        """Peak |error| per output and |deflection| per control (deg) over the whole run, and status."""
        deg = math.degrees(1.0)

        def peak(name: str) -> float:
            values = self.column(name)
            values = values[np.isfinite(values)]
            return float(np.max(np.abs(values)) * deg) if values.size else math.nan

        def rms(name: str) -> float:
            values = self.column(name)
            values = values[np.isfinite(values)]
            return float(np.sqrt(np.mean(values**2)) * deg) if values.size else math.nan

        return {
            "e_max_deg": {o: peak(f"{o}_err") for o in self.output_names},
            "u_max_deg": {c: peak(c) for c in CONTROL_NAMES},
            "e_rms_deg": {o: rms(f"{o}_err") for o in self.output_names},
            "status": self.status,
            "detail": self.detail,
            "steps": int(self.data.shape[0] - 1),
            "t_end_s": float(self.data[-1, 0]) if self.data.size else 0.0,
            "wall_s": self.wall_s,
        }

    def summary_line(self, where: str | Path | None = None) -> str:
        """One line: name, plant, e_max, u_max, status (and where written)."""
        m = self.metrics
        e = ", ".join(f"{k} {v:.3g}" for k, v in m["e_max_deg"].items())
        u = ", ".join(f"{k} {v:.3g}" for k, v in m["u_max_deg"].items())
        status = m["status"] + (f" ({m['detail']})" if m["detail"] else "")
        line = f"{self.name} [{self.plant_model}]: e_max_deg {e}; u_max_deg {u}; status {status}"
        return line + (f"; wrote {where}" if where else "")

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """The panels of the paper's Fig. 2; saved to `path` if given. Returns the figure."""
        from .plotting import plot_history

        return plot_history([self], path=path, title=title or f"{self.name} [{self.plant_model}]")

    def save(self, out_dir: str | Path, figure: bool = True) -> Path:
        """Write `out_dir/<name>-<model>/` atomically: history.csv, metrics.json, scenario.toml, meta.json, history.png."""
        target = Path(out_dir) / run_directory_name(self.name, self.plant_model)
        with atomic_directory(target) as tmp:
            self.to_pandas().to_csv(tmp / "history.csv", index=False)
            (tmp / "metrics.json").write_text(json.dumps(self.metrics, indent=2) + "\n")
            (tmp / "scenario.toml").write_text(dumps_toml(self.scenario, header=f"Resolved scenario of run {self.name}"))
            (tmp / "meta.json").write_text(json.dumps(run_metadata(), indent=2) + "\n")
            if figure:
                self.plot(tmp / "history.png")
        return target
