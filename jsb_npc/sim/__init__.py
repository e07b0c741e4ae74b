"""The closed loop: the fixed-step co-simulation, departure rules, and the factory from a scenario."""

from .build import build_simulation, make_plant, run_scenario
from .departure import DepartureLimits, TrackingRule
from .loop import Controller, Simulation

__all__ = ["Simulation", "Controller", "DepartureLimits", "TrackingRule", "build_simulation", "make_plant",
           "run_scenario"]
