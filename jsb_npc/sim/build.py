"""The one factory from a Scenario to a finished run: flight conditions, plant, design model, controller,
command and loop. Plants take explicit arguments; this module is the only place that maps the scenario
to them."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Mapping, Sequence

from ..aircraft.airframe import default_actuators
from ..aircraft.flight_condition import FlightCondition, load_flight_condition
from ..aircraft.full_xml import MassOffsets
from ..aircraft.model import CONTROL_NAMES, PaperAircraftModel, state_index
from ..aircraft.outputs import output_map
from ..control.command import CommandGenerator
from ..control.indi import INDI_AXES, IndiController, IndiSettings
from ..control.law import ControllerSettings, PredictiveController
from ..control.plugins import law_class
from ..control.rules import ControllerError
from ..control.zero_dynamics import ZeroDynamicsCost
from ..plants.base import ControlLimits, Plant, PlantError
from ..plants.jsbsim_plant import WIND_PROPERTIES
from ..plants.paper import PaperPlant
from ..runs.result import RunResult
from ..aircraft.paper_xml import scale_property
from ..analysis.certificate import ProbedTruth, Truth
from ..scenario.schema import (CG_AXES, GUST_FRAMES, INERTIA_AXES, INITIAL_KEYS, TURBULENCE_MODELS, TURBULENCE_SEVERITIES,
                               Scenario, measured_columns, sensor_unit)
from .departure import DepartureLimits, TrackingRule
from .loop import Simulation
from .certified import CertificateError, certify
from .sensors import SIGNALS, Sensors

__all__ = ["plant_condition", "design_condition", "make_plant", "scaled_condition", "atmosphere_properties",
           "mass_offsets", "steady_wind", "controller_settings", "initial_state", "make_sensors", "build_simulation",
           "run_scenario", "truth_of"]


def plant_condition(scenario: Scenario) -> FlightCondition:
    """The truth plant's flight condition."""
    return load_flight_condition(scenario.plant.flight_condition, where="plant.flight_condition")


def design_condition(scenario: Scenario) -> FlightCondition:
    """The controller's design-model flight condition."""
    return load_flight_condition(scenario.controller.flight_condition, where="controller.flight_condition")


def _actuators(scenario: Scenario) -> dict[str, tuple[float, float, float]]:
    """(min_deg, max_deg, rate_dps) per control: airframe.toml, with the scenario's overrides."""
    p = scenario.plant
    actuators = default_actuators()
    for control, (lo, hi) in p.actuator_limits_deg.items():
        actuators[control] = (lo, hi, actuators[control][2])
    for control, rate in p.actuator_rates_dps.items():
        actuators[control] = (actuators[control][0], actuators[control][1], rate)
    return actuators


def scaled_condition(fc: FlightCondition, scale: Mapping[str, float]) -> FlightCondition:
    """`fc` with each derivative in `scale` multiplied by its factor (plant.derivative_scale)."""
    if not scale:
        return fc
    derivatives = {k: v * scale.get(k, 1.0) for k, v in fc.derivatives.items()}
    return replace(fc, name=f"{fc.name}-scaled", derivatives=derivatives)


def mass_offsets(scenario: Scenario) -> MassOffsets:
    """jsbsim-full's plant.mass_scale, plant.inertia_scale and plant.cg_offset_in (in)."""
    p = scenario.plant
    return MassOffsets(p.mass_scale, tuple(p.inertia_scale.get(a, 1.0) for a in INERTIA_AXES),
                       tuple(p.cg_offset_in.get(a, 0.0) for a in CG_AXES))


def steady_wind(scenario: Scenario) -> tuple[float, float] | None:
    """[north, east] (ft/s) of a wind the aircraft starts trimmed in (plant.wind_start = "steady"), else None."""
    p = scenario.plant
    return (p.wind_fps[0], p.wind_fps[1]) if p.wind_start == "steady" else None


def atmosphere_properties(scenario: Scenario) -> dict[str, float]:
    """JSBSim atmosphere/ properties of plant.turbulence (with the run's seed) and of a plant.wind_fps that steps in at
    t = 0 ({} for calm air; a steady wind goes into the initial condition instead, `steady_wind`)."""
    t, wind = scenario.plant.turbulence, scenario.plant.wind_fps
    properties = {}
    if t:
        properties.update({"atmosphere/turb-type": float(TURBULENCE_MODELS[t["model"]]),
                           "atmosphere/turbulence/milspec/severity": float(TURBULENCE_SEVERITIES[t["severity"]][0]),
                           "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps": float(t["windspeed_20ft_fps"]),
                           "atmosphere/randomseed": float(scenario.seed)})
    if any(wind) and scenario.plant.wind_start == "step":
        properties.update(zip(WIND_PROPERTIES, map(float, wind)))
    if scenario.plant.gust:
        g, gust = scenario.plant.gust, "atmosphere/cosine-gust/"
        properties.update({gust + "startup-duration-sec": g["startup_s"], gust + "steady-duration-sec": g["steady_s"],
                           gust + "end-duration-sec": g["end_s"], gust + "magnitude-ft_sec": g["magnitude_fps"],
                           gust + "frame": float(GUST_FRAMES[g["frame"]]),
                           **{gust + f"{axis}-velocity-ft_sec": float(v) for axis, v in zip("XYZ", g["direction"])}})
    return properties


def make_plant(scenario: Scenario) -> Plant:
    """The plant named by scenario.plant.model, with its gust scheduled."""
    plant = _make_plant(scenario)
    if scenario.plant.gust:
        plant.schedule_gust(scenario.plant.gust["start_s"])
    return plant


def _make_plant(scenario: Scenario) -> Plant:
    fc = plant_condition(scenario)
    dt = scenario.timing.plant_dt_s
    p = scenario.plant
    atmosphere = atmosphere_properties(scenario)
    if p.model == "paper":
        # plant.kinematics: the paper model has the paper's kinematics anyway
        return PaperPlant(scaled_condition(fc, p.derivative_scale), dt)
    if p.model == "jsbsim":
        from ..plants.jsbsim_plant import KINEMATICS_PROPERTY, JSBSimPlant
        from ..plants.paper_matching import paper_matching_aircraft

        aircraft, directory = paper_matching_aircraft(fc)  # nominal: the scales are properties of the aircraft
        settings = {KINEMATICS_PROPERTY: 1.0 if p.kinematics == "paper" else 0.0,
                    **{scale_property(name): value for name, value in p.derivative_scale.items()}}
        return JSBSimPlant(aircraft, fc, dt, aircraft_dir=directory, input_delay=p.input_delay, settings=settings,
                           atmosphere=atmosphere, steady_wind_fps=steady_wind(scenario))
    if p.model == "jsbsim-aircraft":
        return _aircraft_plant(scenario, fc, atmosphere)
    from ..plants.jsbsim_full import FullJSBSimPlant
    from ..plants.trim import trim_level_flight

    actuators, mass = _actuators(scenario), mass_offsets(scenario)
    trim = trim_level_flight(fc, fc.V_fps * (1.0 + p.speed_offset_pct / 100.0), p.stall, actuators, dt,
                             p.derivative_scale, mass)
    return FullJSBSimPlant(fc, trim, dt, throttle=p.throttle, stall=p.stall, actuators=actuators, atmosphere=atmosphere,
                           lags=p.actuator_lag_s, scales=p.derivative_scale, mass=mass, steady_wind_fps=steady_wind(scenario))


def _aircraft_plant(scenario: Scenario, fc: FlightCondition, atmosphere: Mapping[str, float]) -> Plant:
    """jsbsim-aircraft: plant.aircraft with its control map and settings, trimmed in level flight at the plant
    flight condition's Mach and altitude (times 1 + speed_offset_pct / 100)."""
    from ..plants.aircraft_files import control_map_text, default_control_map, resolve_aircraft
    from ..plants.aircraft_trim import trim_aircraft
    from ..plants.jsbsim_aircraft import JSBSimAircraftPlant

    p = scenario.plant
    name, directory = resolve_aircraft(p.aircraft, p.aircraft_path or None)
    channels = default_control_map(name, p.control_channels())
    design = design_condition(scenario)
    recorded, flown = design.provenance.get("controls"), control_map_text(channels)
    if recorded is not None and recorded != flown:  # the design model's D(x) is of another control map
        raise PlantError(f"controller.flight_condition {design.name!r} was identified with the controls {recorded!r}, "
                         f"but the plant maps {flown!r}: identify it with the scenario's map (--case, or the same "
                         "--control), or set [plant.controls] to the recorded one")
    settings = dict(p.settings)
    dt = scenario.timing.plant_dt_s
    trim = trim_aircraft(name, directory, channels, settings, fc.mach, fc.altitude_ft, dt, 1.0 + p.speed_offset_pct / 100.0)
    return JSBSimAircraftPlant(name, directory, trim, dt, controls=channels, settings=settings, atmosphere=atmosphere,
                               steady_wind_fps=steady_wind(scenario))


def controller_settings(scenario: Scenario, plant_limits: ControlLimits = None) -> ControllerSettings:
    """The law's settings from [controller] (angles to rad); without limits_deg, the plant's actuator limits."""
    c = scenario.controller
    m = len(scenario.outputs)
    limits = plant_limits
    if c.limits_deg:
        limits = tuple(tuple(math.radians(v) for v in c.limits_deg.get(name, (-math.inf, math.inf)))
                       for name in CONTROL_NAMES)

    def diagonal(values):
        return tuple(tuple(values[i] if i == j else 0.0 for j in range(m)) for i in range(m))

    return ControllerSettings(h=c.h, Q=diagonal(c.q), R=diagonal(c.r), gains=c.k, limits=limits,
                              limit_mode=c.limit_mode, law=c.law)


def initial_state(scenario: Scenario, plant: Plant) -> tuple[float, ...]:
    """The plant's trim state with the scenario's [initial] overrides (deg, deg/s -> rad, rad/s)."""
    x = list(plant.trim_state())
    for key, value in scenario.initial.items():
        x[INITIAL_KEYS.index(key)] = math.radians(value)
    return tuple(x)


def make_sensors(scenario: Scenario) -> Sensors | None:
    """The [sensors] models in internal units (deg -> rad), seeded from the scenario's seed; None for perfect ones."""
    if not scenario.sensors:
        return None
    noise, bias, delay = [], [], []
    for signal in SIGNALS:
        entry, unit = scenario.sensors.get(signal, {}), sensor_unit(signal)
        factor = math.radians(1.0) if unit in ("deg", "dps") else 1.0
        noise.append(entry.get(f"noise_{unit}", 0.0) * factor)
        bias.append(entry.get(f"bias_{unit}", 0.0) * factor)
        delay.append(entry.get("delay_periods", 0))
    return Sensors(noise, bias, delay, scenario.seed, measured_columns(scenario.sensors, scenario.controller.scheduled))


def _zero_dynamics_cost(scenario: Scenario, trim: Sequence[float]) -> ZeroDynamicsCost:
    """[controller.zero_dynamics] in internal units: the states' indices, Q_eta's diagonal, the reference (rad;
    "trim": the plant's trim values of the states, held)."""
    z = scenario.controller.zero_dynamics
    index = tuple(state_index(n) for n in z["states"])
    schedule = (((0.0, tuple(trim[i] for i in index)),) if z["reference"] == "trim" else
                tuple((t, tuple(math.radians(v) for v in values)) for t, values in z["reference"]))
    return ZeroDynamicsCost(index, tuple(z["q"]), schedule)


def _controller(law: str, outputs, settings: ControllerSettings, scenario: Scenario, trim: Sequence[float]):
    """The law named by controller.law: Eq. (12)/(19), INDI, or an installed package's (`control.plugins`)."""
    period = scenario.timing.control_dt_s
    if law in ("predictive", "decoupling"):
        return PredictiveController(outputs, settings, period, _zero_dynamics_cost(scenario, trim))
    if law == "indi":
        ages = tuple(scenario.sensors.get(INDI_AXES[c], {}).get("delay_periods", 0) for c in CONTROL_NAMES)
        return IndiController(outputs, settings, period, IndiSettings(**scenario.controller.indi), ages)
    built = law_class(law)
    try:
        return built(outputs, settings, period)
    except Exception as exc:  # noqa: BLE001 - a user's law that cannot be built: say which and why, in one line
        raise ControllerError(f"controller.law={law!r}: {built.__name__}(output_map, settings, period_s) failed "
                              f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]})") from None


def build_simulation(scenario: Scenario) -> tuple[Simulation, tuple[float, ...]]:
    """The closed loop of a scenario and its initial state."""
    design = PaperAircraftModel(design_condition(scenario))
    plant = make_plant(scenario)
    outputs = output_map(design, scenario.outputs, scheduled=scenario.controller.scheduled)
    settings = controller_settings(scenario, plant.control_limits_rad())
    controller = _controller(scenario.controller.law, outputs, settings, scenario, plant.trim_state())
    trim = plant.trim_state()
    command = CommandGenerator(
        lambda_c=scenario.command.lambda_c,
        schedule=tuple((t, tuple(math.radians(v) for v in values)) for t, values in scenario.command.schedule),
        initial=tuple(trim[state_index(o)] for o in scenario.outputs),
        order=scenario.command.order,
    )
    p = scenario.plant
    departure = DepartureLimits.from_deg(p.departure_alpha_deg, p.departure_beta_deg, p.departure_theta_deg)
    tracking = TrackingRule(math.radians(scenario.tracking.lost_error_deg), scenario.tracking.from_s)
    return (Simulation(plant, controller, command, scenario.duration_s, departure, tracking, make_sensors(scenario)),
            initial_state(scenario, plant))


def truth_of(scenario: Scenario) -> Truth | ProbedTruth:
    """The truth plant in closed form: the paper model with plant.derivative_scale, or the paper-matching JSBSim
    aircraft with them (its exact kinematics unless plant.kinematics = "paper"); a JSBSim aircraft's, probed every
    analysis.certificate_every periods."""
    p = scenario.plant
    if p.model == "jsbsim-aircraft":
        return ProbedTruth(scenario.analysis.certificate_every)
    if p.model not in ("paper", "jsbsim"):
        raise CertificateError(f"analysis.certificate: plant.model {p.model!r} has neither a closed-form a(x), D(x) "
                               "nor probing; allowed paper, jsbsim and jsbsim-aircraft")
    return Truth(scaled_condition(plant_condition(scenario), p.derivative_scale),
                 exact=p.model == "jsbsim" and p.kinematics != "paper")


def run_scenario(scenario: Scenario) -> RunResult:
    """Fly one scenario and return its result (with [analysis] certificate, its columns and metrics)."""
    truth = truth_of(scenario) if scenario.analysis.certificate else None
    simulation, x0 = build_simulation(scenario)
    try:
        result = simulation.run(x0, name=scenario.name, scenario=scenario.to_dict())
    finally:
        simulation.plant.close()
    return certify(result, simulation, truth) if truth is not None else result
