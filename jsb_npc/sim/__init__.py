"""The closed loop: the fixed-step co-simulation, departure rules, and the factory from a scenario."""

from .build import build_simulation, make_plant, run_scenario
from .departure import DepartureLimits
from .loop import Controller, Simulation

__all__ = ["Simulation", "Controller", "DepartureLimits", "build_simulation", "make_plant",
           "run_scenario"]
