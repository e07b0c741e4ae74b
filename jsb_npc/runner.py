"""From a Scenario to a finished run: build plant, design model, controller and command."""

from __future__ import annotations

import math
from dataclasses import replace

from .command import CommandGenerator
from .controller import ControllerSettings, PredictiveController
from .flight_condition import FlightCondition, load_flight_condition
from .model import CONTROL_NAMES, PaperAircraftModel
from .plants import Plant, PaperPlant
from .results import SimulationResult
from .scenario import Scenario, ScenarioError
from .simulation import DepartureLimits, Simulation

__all__ = ["build_simulation", "initial_state", "make_plant", "run_scenario", "controller_settings"]

_INITIAL_INDEX = {"p_dps": 0, "q_dps": 1, "r_dps": 2, "alpha_deg": 3, "beta_deg": 4, "phi_deg": 5, "theta_deg": 6}


def _flight_condition(key: str, name: str) -> FlightCondition:
    try:
        return load_flight_condition(name)
    except ValueError as exc:
        raise ScenarioError(f"{key}: {exc}") from None


def initial_state(scenario: Scenario, plant: Plant) -> tuple[float, ...]:
    """The plant's trim state with the scenario's [initial] overrides (deg, deg/s -> rad, rad/s)."""
    x = list(plant.trim_state())
    for key, value in scenario.initial.items():
        x[_INITIAL_INDEX[key]] = math.radians(value)
    return tuple(x)


def make_plant(scenario: Scenario, fc: FlightCondition) -> Plant:
    """The plant named by scenario.plant.model at flight condition `fc`."""
    dt = scenario.timing.plant_dt_s
    model = scenario.plant.model
    if model == "paper":
        return PaperPlant(fc, dt)  # plant.kinematics: the paper model has the paper's kinematics anyway
    from .plants.jsbsim_plant import make_jsbsim_plant

    return make_jsbsim_plant(scenario, fc)


def controller_settings(scenario: Scenario) -> ControllerSettings:
    """The law's settings from [controller] (angles to rad)."""
    c = scenario.controller
    m = len(scenario.outputs)
    limits = None
    if c.limits_deg:
        limits = tuple(tuple(math.radians(v) for v in c.limits_deg.get(name, (-math.inf, math.inf)))
                       for name in CONTROL_NAMES)
    diag = lambda values: tuple(tuple(values[i] if i == j else 0.0 for j in range(m)) for i in range(m))  # noqa: E731
    return ControllerSettings(h=c.h, Q=diag(c.q), R=diag(c.r), gains=c.k, limits=limits,
                              limit_mode=c.limit_mode, law=c.law)


def build_simulation(scenario: Scenario) -> tuple[Simulation, tuple[float, ...]]:
    """The closed loop of a scenario and its initial state."""
    plant_fc = _flight_condition("plant.flight_condition", scenario.plant.flight_condition)
    design_fc = _flight_condition("controller.flight_condition", scenario.controller.flight_condition)
    design = PaperAircraftModel(design_fc)
    plant = make_plant(scenario, plant_fc)
    settings = controller_settings(scenario)
    if settings.limits is None and hasattr(plant, "control_limits_rad"):
        settings = replace(settings, limits=plant.control_limits_rad())  # the actuators' own limits
    controller = PredictiveController(design.outputs(scenario.outputs, scheduled=scenario.controller.scheduled),
                                      settings, scenario.timing.control_dt_s)
    trim = plant.trim_state()
    trim_outputs = tuple(trim[design.state_names.index(o)] for o in scenario.outputs)
    command = CommandGenerator(
        lambda_c=scenario.command.lambda_c,
        schedule=tuple((t, tuple(math.radians(v) for v in values)) for t, values in scenario.command.schedule),
        initial=trim_outputs,
        order=scenario.command.order,
    )
    departure = DepartureLimits(*(math.radians(v) for v in (scenario.plant.departure_alpha_deg,
                                                            scenario.plant.departure_beta_deg,
                                                            scenario.plant.departure_theta_deg)))
    simulation = Simulation(plant, controller, command, scenario.duration_s, departure)
    return simulation, initial_state(scenario, plant)


def run_scenario(scenario: Scenario) -> SimulationResult:
    """Fly one scenario and return its result."""
    simulation, x0 = build_simulation(scenario)
    try:
        return simulation.run(x0, name=scenario.name, scenario=scenario.to_dict())
    finally:
        simulation.plant.close()
