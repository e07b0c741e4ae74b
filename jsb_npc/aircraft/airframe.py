"""The assumed physical airframe of the JSBSim variants (`aircraft_models/airframe.toml`)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

from ..toml_io import read_toml
from .data import aircraft_models_dir
from .names import CONTROL_NAMES

__all__ = ["load_airframe", "default_actuators", "Actuators"]

#: (min_deg, max_deg, rate_dps) per control
Actuators = dict[str, tuple[float, float, float]]


@cache
def _airframe(path: Path) -> dict:
    return read_toml(path)


def load_airframe(directory: Path | None = None) -> dict:
    """Weight, areas and inertias; [full] (jsbsim-full only) and [actuators]. A fresh copy each call."""
    data = _airframe((directory or aircraft_models_dir()) / "airframe.toml")
    return {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}


def default_actuators(directory: Path | None = None) -> Actuators:
    """(min_deg, max_deg, rate_dps) per control from airframe.toml [actuators]."""
    a = load_airframe(directory)["actuators"]
    return {c: (a[f"{c}_min_deg"], a[f"{c}_max_deg"], a[f"{c}_rate_dps"]) for c in CONTROL_NAMES}
