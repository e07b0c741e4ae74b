"""Plants: what the controller flies. All share the small `Plant` interface of `plants.base`."""

from .base import AIR_DATA_NAMES, Plant, PlantError
from .paper import PaperPlant

__all__ = ["Plant", "PlantError", "AIR_DATA_NAMES", "PaperPlant"]
