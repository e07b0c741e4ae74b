"""jsb-npc: the nonlinear predictive flight controller of Eq. (12), flown against the paper model and JSBSim.

Typical use::

    from jsb_npc import load_case, run_scenario, load_run
    result = run_scenario(load_case("A1.2").with_overrides(["controller.q0=10"]))
    result.to_pandas(); result.metrics; result.plot("a12.png"); result.save("results")
    again = load_run("results/A1.2-paper")      # the same RunResult type, read back

The packages follow the data flow: scenario -> aircraft (design model) -> control <-> plants -> sim (loop)
-> runs (result, run folder, export) -> report / studies; `cli` is argument parsing only.
"""

from __future__ import annotations

from .aircraft import FlightCondition, PaperAircraftModel, derive_fc2, load_flight_condition, output_map
from .control import CommandGenerator, ControllerError, ControllerSettings, PredictiveController
from .errors import UserError
from .plants import PaperPlant, Plant, PlantError
from .runs import RunResult, load_run
from .scenario import Scenario, ScenarioError, load_case, load_scenario, parse_scenario
from .sim import DepartureLimits, Simulation, build_simulation, run_scenario
from .studies.store import load_study
from .timing import TimingError

__all__ = [
    "CommandGenerator", "ControllerError", "ControllerSettings", "PredictiveController", "FlightCondition",
    "derive_fc2", "load_flight_condition", "output_map", "PaperAircraftModel", "PaperPlant", "Plant", "PlantError",
    "RunResult", "load_run", "build_simulation", "run_scenario", "Scenario", "ScenarioError", "load_scenario",
    "parse_scenario", "load_case", "load_study", "DepartureLimits", "Simulation", "TimingError", "UserError",
]
