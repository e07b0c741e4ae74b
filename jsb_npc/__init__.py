"""jsb-npc: the nonlinear predictive flight controller of Eq. (12), flown against the paper model and JSBSim.

Typical use::

    from jsb_npc import load_case, run_scenario
    result = run_scenario(load_case("A1.2").with_overrides(["controller.q0=10"]))
    result.to_pandas(); result.metrics; result.plot("a12.png")
"""

from __future__ import annotations

from .command import CommandGenerator
from .controller import ControllerError, ControllerSettings, PredictiveController
from .flight_condition import FlightCondition, derive_fc2, load_flight_condition
from .model import PaperAircraftModel
from .plants import PaperPlant, Plant, PlantError
from .results import SimulationResult
from .runner import build_simulation, run_scenario
from .scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from .simulation import DepartureLimits, Simulation, TimingError

__all__ = [
    "CommandGenerator", "ControllerError", "ControllerSettings", "PredictiveController", "FlightCondition",
    "derive_fc2", "load_flight_condition", "PaperAircraftModel", "PaperPlant", "Plant", "PlantError",
    "SimulationResult", "build_simulation", "run_scenario", "Scenario", "ScenarioError", "load_scenario",
    "parse_scenario", "load_case", "DepartureLimits", "Simulation", "TimingError",
]


def load_case(name: str) -> Scenario:
    """A shipped paper case by name (A1.1 ... A2.2, A1.3b, R1), or a scenario file."""
    from .cases import load_case_or_file

    return load_case_or_file(name)
