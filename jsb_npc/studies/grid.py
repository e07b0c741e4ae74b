"""The speed-robustness grid: which runs the study flies (light: no simulation, no plotting imports)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from ..plants.options import THROTTLE_POLICIES

__all__ = ["GridPoint", "full_grid", "quick_grid", "grid_size", "QUICK_LEVELS", "SPEED_OFFSETS_PCT", "THROTTLES", "DESIGN_FCS", "VARIANTS", "ACTUATORS"]

SPEED_OFFSETS_PCT = (-20.0, -10.0, 0.0, 10.0, 20.0)
THROTTLES = THROTTLE_POLICIES
DESIGN_FCS = ("FC2", "FC1")
VARIANTS = ("fixed", "scheduled")
#: plausible: airframe.toml [actuators]; unlimited: +-90 deg at 10,000 deg/s, which isolates the effect of speed
ACTUATORS = ("plausible", "unlimited")
_UNLIMITED = ["plant.actuator_limits_deg={aileron = [-90.0, 90.0], rudder = [-90.0, 90.0], elevator = [-90.0, 90.0]}",
              "plant.actuator_rates_dps={aileron = 1e4, rudder = 1e4, elevator = 1e4}"]


@dataclass(frozen=True)
class GridPoint:
    """One run of the study."""

    speed_offset_pct: float
    throttle: str
    design_fc: str
    variant: str
    actuators: str = "plausible"

    def overrides(self) -> list[str]:
        return (_UNLIMITED if self.actuators == "unlimited" else []) + ["plant.model=jsbsim-full", f"plant.speed_offset_pct={self.speed_offset_pct!r}",
                f"plant.throttle={self.throttle}", f"controller.flight_condition={self.design_fc}",
                f"controller.scheduled={'true' if self.variant == 'scheduled' else 'false'}"]


def full_grid() -> list[GridPoint]:
    """5 offsets x 4 throttle policies x 2 design conditions x 2 variants x 2 actuator sets = 160 runs."""
    return [GridPoint(*p) for p in itertools.product(SPEED_OFFSETS_PCT, THROTTLES, DESIGN_FCS, VARIANTS, ACTUATORS)]


#: --quick flies this subset of the shipped study's levels: offsets -20 and 0 %, throttle trim and speed-hold, FC2,
#: both variants, ideal actuators (8 runs)
QUICK_LEVELS = {"plant.speed_offset_pct": [-20.0, 0.0], "plant.throttle": ["trim", "speed-hold"], "design_fc": ["FC2"],
                "variant": ["fixed", "scheduled"], "actuators": ["unlimited"]}


def quick_grid() -> list[GridPoint]:
    """The --quick subset as grid points, in the study's order."""
    return [GridPoint(*p) for p in itertools.product(*QUICK_LEVELS.values())]


def grid_size(quick: bool = False) -> int:
    """Runs the shipped study flies (counted from the file's [grid], or from QUICK_LEVELS)."""
    from importlib.resources import files

    from ..toml_io import read_toml

    levels = QUICK_LEVELS if quick else read_toml(files("jsb_npc.studies.shipped") / "robustness.toml")["grid"]
    return math.prod(len(v) for v in levels.values())
