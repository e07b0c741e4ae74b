"""Plants: what the controller flies. All share the small `Plant` interface of `plants.base`.

The JSBSim plants import jsbsim; import them from their modules (`plants.jsbsim_plant`,
`plants.jsbsim_full`, `plants.trim`) so that the paper plant alone stays light.
"""

from .base import AIR_DATA_FIELDS, AirData, ControlLimits, Plant, PlantError
from .options import PLANT_MODELS


def __getattr__(name: str):
    if name == "PaperPlant":  # imported on first use: the compiled model (numba) is not needed to read a scenario
        from .paper import PaperPlant

        return PaperPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["Plant", "PlantError", "AirData", "AIR_DATA_FIELDS", "ControlLimits", "PaperPlant", "PLANT_MODELS"]
