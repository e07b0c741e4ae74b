"""The scenario schema: dataclasses for each table, strict parsing with defaults, and the resolved form.

Every key is checked when the scenario is read, before anything is built: an unknown key, a wrong
type, a bad value, a flight condition that does not load, a timing rule broken or a run past its size
cap raises ScenarioError with a one-line message naming the key and what is allowed.
`Scenario.to_dict()` is the resolved scenario (every default filled in, Q, R and gains in their general
form); parsing it again gives the same Scenario, so a saved `scenario.toml` reproduces its run bit for bit.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..aircraft.airframe import load_airframe
from ..aircraft.flight_condition import DERIVATIVE_NAMES, UNSCALED, FlightConditionError, load_flight_condition, shipped_name
from ..aircraft.model import CONTROL_NAMES, OUTPUT_NAMES, STATE_NAMES
from ..control.law import LAWS, LIMIT_MODES, ControllerError, check_hurwitz
from ..plants.aircraft_files import ControlChannel, check_property_name, resolve_aircraft
from ..plants.base import AIR_DATA_FIELDS, PlantError
from ..plants.options import INPUT_DELAYS, KINEMATICS, PLANT_MODELS, THROTTLE_POLICIES
from ..timing import MAX_HISTORY_MB, MAX_PLANT_STEPS, TimingError, periods_in, steps_per_period
from ..toml_io import read_toml_file
from ..units import export_name
from .fields import SECTIONS, TOP_KEYS, ScenarioError, boolean, choice, number, per_output, table, text, whole
from .overrides import apply_overrides

__all__ = [
    "Scenario", "PlantSpec", "ControllerSpec", "CommandSpec", "TimingSpec", "TrackingSpec", "ScenarioError",
    "INITIAL_KEYS", "TOP_KEYS", "SECTIONS", "parse_scenario", "load_scenario", "REFERENCE_GROUPS", "check_name",
    "history_row_bytes", "SCALABLE_DERIVATIVES", "TURBULENCE_SEVERITIES", "TURBULENCE_MODELS", "MAX_SEED",
    "SENSOR_SIGNALS", "sensor_unit", "measured_columns", "GUST_FRAMES", "WIND_STARTS", "INERTIA_AXES", "CG_AXES",
]

#: [initial] keys: each state with its unit (deg, deg/s), in state order
INITIAL_KEYS = tuple(export_name(s) for s in STATE_NAMES)
#: [reference] group: how the report groups the paper's cases (nominal: plant and design model at one condition, q0 = 100)
REFERENCE_GROUPS = ("nominal", "off-nominal", "low-weight", "slow-command", "initial-error", "remark-1")
#: the run's random seed (JSBSim's atmosphere/randomseed for turbulence): 0..2^31 - 1
MAX_SEED = 2**31 - 1
#: derivatives `plant.derivative_scale` may scale (the aerodynamic ones; not the inertia ratios i1-i3)
SCALABLE_DERIVATIVES = tuple(n for n in DERIVATIVE_NAMES if n not in UNSCALED)
#: MIL-F-8785C turbulence: severity -> (JSBSim's probability-of-exceedance index, wind speed at 20 ft in ft/s):
#: light 1e-2 and 15 kt, moderate 1e-3 and 30 kt, severe 1e-5 and 45 kt
TURBULENCE_SEVERITIES = {"none": (0, 0.0), "light": (3, 15 * 1.6878099), "moderate": (4, 30 * 1.6878099),
                         "severe": (6, 45 * 1.6878099)}
#: JSBSim's MIL-F-8785C turbulence (atmosphere/turb-type), both a Dryden spectrum: dryden = ttMilspec (3),
#: tustin = ttTustin (4, the same filters discretised by the bilinear transform)
TURBULENCE_MODELS = {"dryden": 3, "tustin": 4}
_TURBULENCE_KEYS = ("severity", "model", "windspeed_20ft_fps")
#: JSBSim's 1-cosine gust frames (atmosphere/cosine-gust/frame)
GUST_FRAMES = {"body": 1, "wind": 2, "local": 3}
_GUST_KEYS = ("start_s", "startup_s", "steady_s", "end_s", "magnitude_fps", "direction", "frame")
#: plant.wind_start: the wind steps in at t = 0 on an aircraft trimmed in calm air, or the aircraft starts trimmed in it
WIND_STARTS = ("step", "steady")
#: plant.inertia_scale keys and plant.cg_offset_in keys (each the positive direction: JSBSim's structural x, y, z)
INERTIA_AXES = ("ixx", "iyy", "izz")
CG_AXES = ("aft", "right", "up")
#: the allowed ranges of plant.mass_scale and each plant.inertia_scale, and of each CG offset (in: a quarter chord)
MASS_SCALE_RANGE = (0.5, 2.0)
MAX_CG_OFFSET_IN = 48.0
#: [sensors] signals: the seven states the law reads, and the air data V and qbar a scheduled law reads
SENSOR_SIGNALS = STATE_NAMES + ("V", "qbar")
#: the most whole controller periods a sensor may delay its signal
MAX_SENSOR_DELAY = 10_000
_PLANT_KEYS = ("model", "flight_condition", "kinematics", "input_delay", "departure_alpha_deg", "departure_beta_deg",
               "departure_theta_deg", "throttle", "speed_offset_pct", "stall", "actuator_limits_deg",
               "actuator_rates_dps", "aircraft", "aircraft_path", "controls", "settings", "derivative_scale", "turbulence",
               "actuator_lag_s", "wind_fps", "gust", "wind_start", "mass_scale", "inertia_scale", "cg_offset_in")
#: [plant] keys that only the full-nonlinear aircraft uses
_FULL_ONLY = ("throttle", "stall", "actuator_limits_deg", "actuator_rates_dps", "actuator_lag_s", "mass_scale",
              "inertia_scale", "cg_offset_in")
#: [plant] keys that only the variable-speed plants use
_VARIABLE_SPEED_ONLY = ("speed_offset_pct",)
#: [plant] keys that only jsbsim-aircraft uses
_AIRCRAFT_ONLY = ("aircraft", "aircraft_path", "controls", "settings")
_CONTROL_KEYS = ("property", "scale", "min", "max")
_CONTROLLER_KEYS = ("flight_condition", "law", "h", "q0", "q", "r0", "r", "k1", "k0", "k", "limits_deg",
                    "limit_mode", "scheduled")
_COMMAND_KEYS = ("lambda_c", "schedule", "order")
_TIMING_KEYS = ("plant_dt_s", "control_dt_s", "max_plant_steps", "max_history_mb")
_TRACKING_KEYS = ("lost_error_deg", "from_s")
_REFERENCE_KEYS = ("e_max_deg", "u_max_deg", "source", "figure", "group")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")


@dataclass(frozen=True)
class PlantSpec:
    """[plant]: which plant, at which flight condition, with which departure limits (deg)."""

    model: str = "paper"
    #: a shipped name (FC1, FC2) or the absolute path of a flight-condition file
    flight_condition: str = "FC2"
    kinematics: str = "jsbsim"
    #: jsbsim only: how run()'s one-frame input delay is removed (predict, refresh, none)
    input_delay: str = "predict"
    departure_alpha_deg: float = 60.0
    departure_beta_deg: float = 30.0
    departure_theta_deg: float = 85.0
    throttle: str = "trim"
    speed_offset_pct: float = 0.0
    stall: bool = False
    actuator_limits_deg: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    actuator_rates_dps: Mapping[str, float] = field(default_factory=dict)
    #: jsbsim-full: a first-order lag time constant (s) per control before its actuator; absent or 0 = none
    actuator_lag_s: Mapping[str, float] = field(default_factory=dict)
    #: jsbsim-aircraft: a JSBSim aircraft name (aircraft_path, the project's aircraft_models/, the jsbsim package)
    #: or the absolute path of an aircraft folder
    aircraft: str = ""
    #: jsbsim-aircraft: a folder holding aircraft folders NAME/NAME.xml (absolute), searched first
    aircraft_path: str = ""
    #: jsbsim-aircraft: per control {property, scale, min, max}: property = trim + scale u within [min, max]
    controls: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    #: jsbsim-aircraft: properties set before the trim (e.g. an FCS mode switch)
    settings: Mapping[str, float] = field(default_factory=dict)
    #: paper, jsbsim and jsbsim-full: a multiplier per derivative of the truth plant (the design model stays nominal)
    derivative_scale: Mapping[str, float] = field(default_factory=dict)
    #: jsbsim-full: the total weight (38,000 lbf) x mass_scale, the empty weight taking the change
    mass_scale: float = 1.0
    #: jsbsim-full: {ixx, iyy, izz} multipliers of the principal inertias, only those != 1
    inertia_scale: Mapping[str, float] = field(default_factory=dict)
    #: jsbsim-full: the CG moved {aft, right, up} (in) from the aerodynamic reference point, only those != 0
    cg_offset_in: Mapping[str, float] = field(default_factory=dict)
    #: JSBSim plants: MIL-spec turbulence {severity, model, windspeed_20ft_fps}; empty = none
    turbulence: Mapping[str, Any] = field(default_factory=dict)
    #: JSBSim plants: a steady wind [north, east, down] (ft/s, where the air moves to), from t = 0 on
    wind_fps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: JSBSim plants: "step" (the wind starts at t = 0, the aircraft trimmed in calm air) or "steady" (trimmed in the
    #: moving air mass; horizontal winds); "step" whenever there is no wind
    wind_start: str = "step"
    #: JSBSim plants: a 1-cosine gust {start_s, startup_s, steady_s, end_s, magnitude_fps, direction, frame}; empty = none
    gust: Mapping[str, Any] = field(default_factory=dict)

    def control_channels(self) -> dict[str, ControlChannel]:
        """The [plant.controls] table as ControlChannel per control."""
        return {c: ControlChannel(d["property"], d.get("scale", 1.0), d.get("min", -math.inf), d.get("max", math.inf))
                for c, d in self.controls.items()}


@dataclass(frozen=True)
class ControllerSpec:
    """[controller]: design flight condition and the law's settings (Q, R diagonal)."""

    flight_condition: str = "FC2"
    law: str = "predictive"
    h: float = 0.1
    q: tuple[float, ...] = (100.0, 100.0, 100.0)
    r: tuple[float, ...] = (1.0, 1.0, 1.0)
    k: tuple[tuple[float, ...], ...] = ((5.0, 10.0),) * 3
    limits_deg: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    limit_mode: str = "clip"
    scheduled: bool = False


@dataclass(frozen=True)
class CommandSpec:
    """[command]: the (D + lambda_c)^order generator and the y* schedule (deg)."""

    lambda_c: float = 3.5
    schedule: tuple[tuple[float, tuple[float, ...]], ...] = ()
    order: int = 3


@dataclass(frozen=True)
class TimingSpec:
    """[timing]: plant step and controller period (s), and the cap on plant steps per run."""

    plant_dt_s: float = 0.001
    control_dt_s: float = 0.001
    max_plant_steps: int = MAX_PLANT_STEPS
    max_history_mb: int = MAX_HISTORY_MB


@dataclass(frozen=True)
class TrackingSpec:
    """[tracking]: a run is `ok` only if every output error stays within lost_error_deg from from_s on."""

    lost_error_deg: float = 5.0
    from_s: float = 1.0


@dataclass(frozen=True)
class Scenario:
    """One validated, resolved scenario."""

    name: str
    description: str
    duration_s: float
    outputs: tuple[str, ...]
    plant: PlantSpec
    controller: ControllerSpec
    command: CommandSpec
    initial: Mapping[str, float]
    timing: TimingSpec
    tracking: TrackingSpec = TrackingSpec()
    reference: Mapping[str, Any] = field(default_factory=dict)
    #: the run's random seed (turbulence, sensor noise); written by to_dict only when not 0
    seed: int = 0
    #: [sensors]: per signal {noise_<unit>, bias_<unit>, delay_periods}, only the non-zero ones; empty = perfect sensors
    sensors: Mapping[str, Mapping[str, float]] = field(default_factory=dict)

    @property
    def plant_steps_per_period(self) -> int:
        return steps_per_period(self.timing.control_dt_s, self.timing.plant_dt_s)

    @property
    def periods(self) -> int:
        """Controller periods in the run."""
        return periods_in(self.duration_s, self.timing.control_dt_s)

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario as TOML-ready data (parse_scenario(to_dict()) == self)."""
        c = self.controller
        controller: dict[str, Any] = {
            "flight_condition": c.flight_condition, "law": c.law, "h": c.h, "q": list(c.q), "r": list(c.r),
            "k": [list(row) for row in c.k], "limit_mode": c.limit_mode, "scheduled": c.scheduled,
        }
        if c.limits_deg:
            controller["limits_deg"] = {name: list(pair) for name, pair in c.limits_deg.items()}
        data: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "duration_s": self.duration_s,
            "outputs": list(self.outputs),
            "plant": self._plant_dict(),
            "controller": controller,
            "command": {"lambda_c": self.command.lambda_c, "order": self.command.order,
                        "schedule": [[t, list(v)] for t, v in self.command.schedule]},
            "initial": dict(self.initial),
            "timing": dict(vars(self.timing)),
            "tracking": dict(vars(self.tracking)),
        }
        if self.seed:
            data["seed"] = self.seed
        if self.sensors:
            data["sensors"] = {k: dict(v) for k, v in self.sensors.items()}
        if self.reference:
            data["reference"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.reference.items()}
        return data

    def _plant_dict(self) -> dict[str, Any]:
        skip = ("actuator_limits_deg", "actuator_rates_dps", "actuator_lag_s", "derivative_scale", "turbulence",
                "wind_fps", "gust", "wind_start", "mass_scale", "inertia_scale", "cg_offset_in") + (
                    _AIRCRAFT_ONLY if self.plant.model != "jsbsim-aircraft" else ())
        plant = {k: v for k, v in vars(self.plant).items() if k not in skip}
        if self.plant.model == "jsbsim-aircraft":
            plant["controls"] = {k: dict(v) for k, v in self.plant.controls.items()}
            plant["settings"] = dict(self.plant.settings)
        if self.plant.actuator_limits_deg:
            plant["actuator_limits_deg"] = {k: list(v) for k, v in self.plant.actuator_limits_deg.items()}
        if self.plant.actuator_rates_dps:
            plant["actuator_rates_dps"] = dict(self.plant.actuator_rates_dps)
        if self.plant.actuator_lag_s:
            plant["actuator_lag_s"] = dict(self.plant.actuator_lag_s)
        if self.plant.derivative_scale:
            plant["derivative_scale"] = dict(self.plant.derivative_scale)
        if self.plant.turbulence:
            plant["turbulence"] = dict(self.plant.turbulence)
        if any(self.plant.wind_fps):
            plant["wind_fps"] = list(self.plant.wind_fps)
        if self.plant.wind_start != "step":
            plant["wind_start"] = self.plant.wind_start
        if self.plant.mass_scale != 1.0:
            plant["mass_scale"] = self.plant.mass_scale
        for key in ("inertia_scale", "cg_offset_in"):
            if getattr(self.plant, key):
                plant[key] = dict(getattr(self.plant, key))
        if self.plant.gust:
            plant["gust"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.plant.gust.items()}
        return plant

    def for_plant(self, model: str) -> "Scenario":
        """The same scenario on plant `model`; leaving jsbsim-aircraft drops its aircraft keys (so F16.1 can fly
        its identified model on the paper plant)."""
        data = self.to_dict()
        if model != "jsbsim-aircraft":
            for key in _AIRCRAFT_ONLY:
                data["plant"].pop(key, None)
        data["plant"]["model"] = model
        return parse_scenario(data)

    def with_overrides(self, assignments) -> "Scenario":
        """A new scenario with `section.key=value` assignments applied (values parsed as TOML)."""
        return parse_scenario(apply_overrides(self.to_dict(), assignments))


def _flight_condition(key: str, value: Any) -> str:
    """A shipped name (returned canonical) or an existing flight-condition file (returned as an absolute path)."""
    name = text(key, value, max_length=4096)
    try:
        load_flight_condition(name, where=key)
    except FlightConditionError as exc:
        raise ScenarioError(str(exc)) from None
    shipped = shipped_name(name)
    return shipped if shipped is not None else str(Path(name).resolve())


def _limits(value: Any, where: str) -> dict[str, tuple[float, float]]:
    raw = table(where, value, CONTROL_NAMES)
    limits = {}
    for name, bound in raw.items():
        key = f"{where}.{name}"
        if isinstance(bound, list):
            if len(bound) != 2:
                raise ScenarioError(f"{key}: expected [low, high] in deg, got {len(bound)} values")
            low, high = (number(f"{key}[{i}]", v, magnitude=180.0) for i, v in enumerate(bound))
            if not low < high:
                raise ScenarioError(f"{key}: low {low} must be below high {high}")
            limits[name] = (low, high)
        else:
            limit = number(key, bound, positive=True, magnitude=180.0)
            limits[name] = (-limit, limit)
    return {name: limits[name] for name in CONTROL_NAMES if name in limits}


def _rates(value: Any) -> dict[str, float]:
    raw = table("plant.actuator_rates_dps", value, CONTROL_NAMES)
    return {name: number(f"plant.actuator_rates_dps.{name}", raw[name], positive=True)
            for name in CONTROL_NAMES if name in raw}


def _lags(value: Any) -> dict[str, float]:
    """plant.actuator_lag_s: tau per control (s), 0 dropped (no lag is nominal: the same run, the same id)."""
    raw = table("plant.actuator_lag_s", value, CONTROL_NAMES)
    lags = {name: number(f"plant.actuator_lag_s.{name}", raw[name], nonnegative=True, magnitude=10.0)
            for name in CONTROL_NAMES if name in raw}
    return {name: tau for name, tau in lags.items() if tau != 0.0}


def _controls(value: Any) -> dict[str, dict[str, Any]]:
    raw = table("plant.controls", value, CONTROL_NAMES)
    controls = {}
    for name in CONTROL_NAMES:
        if name not in raw:
            continue
        where = f"plant.controls.{name}"
        entry = table(where, raw[name], _CONTROL_KEYS)
        if "property" not in entry:
            raise ScenarioError(f"{where}.property: missing; give the JSBSim property the law's {name} drives")
        channel = {"property": text(f"{where}.property", entry["property"], max_length=200),
                   "scale": number(f"{where}.scale", entry.get("scale", 1.0))}
        for key in ("min", "max"):
            if key in entry:
                channel[key] = number(f"{where}.{key}", entry[key])
        try:
            ControlChannel(channel["property"], channel["scale"], channel.get("min", -math.inf), channel.get("max", math.inf))
        except PlantError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        controls[name] = channel
    return controls


def _settings(value: Any) -> dict[str, float]:
    if not isinstance(value, Mapping):
        raise ScenarioError("plant.settings: expected a table of property = number")
    settings = {}
    for name, v in value.items():
        try:
            check_property_name("plant.settings", name)
        except PlantError as exc:
            raise ScenarioError(str(exc)) from None
        settings[name] = number(f"plant.settings.{name!r}", v)
    return settings


def _derivative_scale(value: Any, model: str) -> dict[str, float]:
    raw = table("plant.derivative_scale", value, SCALABLE_DERIVATIVES)
    scale = {n: number(f"plant.derivative_scale.{n}", raw[n], nonnegative=True, magnitude=100.0)
             for n in SCALABLE_DERIVATIVES if n in raw}
    if scale and model not in ("paper", "jsbsim", "jsbsim-full"):
        raise ScenarioError(f"plant.derivative_scale: applies to models 'paper', 'jsbsim' and 'jsbsim-full' only "
                            f"(model is {model!r})")
    return {n: v for n, v in scale.items() if v != 1.0}  # 1.0 is nominal: the same run, the same id


def _turbulence(value: Any, model: str) -> dict[str, Any]:
    """{severity, model, windspeed_20ft_fps} resolved, or {} for none."""
    raw = table("plant.turbulence", value, _TURBULENCE_KEYS)
    if not raw:
        return {}
    severity = choice("plant.turbulence.severity", raw.get("severity", "none"), tuple(TURBULENCE_SEVERITIES))
    kind = choice("plant.turbulence.model", raw.get("model", "dryden"), tuple(TURBULENCE_MODELS))
    wind = number("plant.turbulence.windspeed_20ft_fps", raw.get("windspeed_20ft_fps", TURBULENCE_SEVERITIES[severity][1]),
                  nonnegative=True, magnitude=300.0)
    if severity == "none" and wind == 0.0:
        return {}
    if model == "paper":
        raise ScenarioError("plant.turbulence: applies to the JSBSim plants only (model is 'paper')")
    return {"severity": severity, "model": kind, "windspeed_20ft_fps": wind}


def _wind(value: Any, model: str) -> tuple[float, float, float]:
    """plant.wind_fps = [north, east, down] in ft/s; [0, 0, 0] is no wind."""
    if not isinstance(value, list) or len(value) != 3:
        raise ScenarioError("plant.wind_fps: expected [north, east, down] in ft/s (where the air moves to)")
    wind = tuple(number(f"plant.wind_fps[{i}]", v, magnitude=300.0) for i, v in enumerate(value))
    if any(wind) and model == "paper":
        raise ScenarioError("plant.wind_fps: applies to the JSBSim plants only (model is 'paper')")
    return wind


def _wind_start(value: Any, wind: tuple[float, float, float]) -> str:
    """plant.wind_start resolved: "step" without wind (the same run); "steady" only for a horizontal wind."""
    start = choice("plant.wind_start", value, WIND_STARTS)
    if start == "steady" and wind[2] != 0.0:
        raise ScenarioError(f"plant.wind_start: 'steady' takes a horizontal wind (JSBSim's initial condition has no "
                            f"vertical wind); plant.wind_fps[2] is {wind[2]:g}, allowed 0 (or wind_start = 'step')")
    return start if any(wind) else "step"


def _mass_scale(value: Any) -> float:
    lo, hi = MASS_SCALE_RANGE
    scale = number("plant.mass_scale", value)
    if not lo <= scale <= hi:
        raise ScenarioError(f"plant.mass_scale: {scale:g} is out of range; allowed {lo:g}..{hi:g} (x the total weight)")
    return scale


def _inertia_scale(value: Any) -> dict[str, float]:
    """plant.inertia_scale: {ixx, iyy, izz} multipliers, 1.0 dropped; the scaled inertias must be a rigid body's."""
    lo, hi = MASS_SCALE_RANGE
    raw = table("plant.inertia_scale", value, INERTIA_AXES)
    scale = {}
    for axis in INERTIA_AXES:
        if axis in raw:
            scale[axis] = number(f"plant.inertia_scale.{axis}", raw[axis])
            if not lo <= scale[axis] <= hi:
                raise ScenarioError(f"plant.inertia_scale.{axis}: {scale[axis]:g} is out of range; allowed {lo:g}..{hi:g}")
    airframe = load_airframe()
    inertia = [airframe[f"{axis}_slug_ft2"] * scale.get(axis, 1.0) for axis in INERTIA_AXES]
    if any(2.0 * i > sum(inertia) for i in inertia):
        shown = ", ".join(f"{i:,.0f}" for i in inertia)
        raise ScenarioError(f"plant.inertia_scale: Ixx, Iyy, Izz = {shown} slug ft^2 is no rigid body's; each must be at "
                            "most the sum of the other two")
    return {axis: v for axis, v in scale.items() if v != 1.0}


def _cg_offset(value: Any) -> dict[str, float]:
    """plant.cg_offset_in: {aft, right, up} in inches, 0 dropped."""
    raw = table("plant.cg_offset_in", value, CG_AXES)
    offset = {axis: number(f"plant.cg_offset_in.{axis}", raw[axis], magnitude=MAX_CG_OFFSET_IN)
              for axis in CG_AXES if axis in raw}
    return {axis: v for axis, v in offset.items() if v != 0.0}


def _gust(value: Any, model: str) -> dict[str, Any]:
    """plant.gust resolved (every key filled in), or {} for none (no table, or magnitude 0)."""
    raw = table("plant.gust", value, _GUST_KEYS)
    if not raw or raw.get("magnitude_fps", 0.0) == 0.0:
        return {}
    gust: dict[str, Any] = {"start_s": number("plant.gust.start_s", raw.get("start_s", 0.0), nonnegative=True)}
    for key, default in (("startup_s", 0.5), ("steady_s", 1.0), ("end_s", 0.5)):
        gust[key] = number(f"plant.gust.{key}", raw.get(key, default), nonnegative=True, magnitude=3600.0)
    gust["magnitude_fps"] = number("plant.gust.magnitude_fps", raw["magnitude_fps"], positive=True, magnitude=300.0)
    direction = raw.get("direction")
    if not isinstance(direction, list) or len(direction) != 3:
        raise ScenarioError("plant.gust.direction: expected [x, y, z] in the gust's frame (scaled to the magnitude)")
    gust["direction"] = tuple(number(f"plant.gust.direction[{i}]", v, magnitude=1e6) for i, v in enumerate(direction))
    if not any(gust["direction"]):
        raise ScenarioError("plant.gust.direction: must not be [0, 0, 0]")
    gust["frame"] = choice("plant.gust.frame", raw.get("frame", "local"), tuple(GUST_FRAMES))
    if model == "paper":
        raise ScenarioError("plant.gust: applies to the JSBSim plants only (model is 'paper')")
    return gust


def _aircraft(pt: dict, model: str) -> tuple[str, str]:
    """(aircraft, aircraft_path) resolved: a name stays a name, paths become absolute."""
    if model != "jsbsim-aircraft":
        return pt.get("aircraft", ""), pt.get("aircraft_path", "")
    if "aircraft" not in pt:
        raise ScenarioError("plant.aircraft: missing; model 'jsbsim-aircraft' needs a JSBSim aircraft name (e.g. \"f16\") "
                            "or an aircraft folder")
    aircraft = text("plant.aircraft", pt["aircraft"], max_length=4096)
    path = text("plant.aircraft_path", pt.get("aircraft_path", ""), max_length=4096)
    try:
        name, directory = resolve_aircraft(aircraft, path or None)
    except PlantError as exc:
        raise ScenarioError(f"plant.aircraft: {exc}") from None
    if "/" in aircraft or aircraft.startswith("."):
        aircraft = str(directory / name)
    return aircraft, str(Path(path).expanduser().resolve()) if path else ""


def _plant(pt: dict) -> PlantSpec:
    default = PlantSpec()
    model = choice("plant.model", pt.get("model", default.model), PLANT_MODELS)
    aircraft, aircraft_path = _aircraft(pt, model)
    wind = _wind(pt.get("wind_fps", [0.0, 0.0, 0.0]), model)
    plant = PlantSpec(
        model=model,
        flight_condition=_flight_condition("plant.flight_condition", pt.get("flight_condition", default.flight_condition)),
        kinematics=choice("plant.kinematics", pt.get("kinematics", default.kinematics), KINEMATICS),
        input_delay=choice("plant.input_delay", pt.get("input_delay", default.input_delay), INPUT_DELAYS),
        departure_alpha_deg=number("plant.departure_alpha_deg", pt.get("departure_alpha_deg", default.departure_alpha_deg),
                                   positive=True, magnitude=180.0),
        departure_beta_deg=number("plant.departure_beta_deg", pt.get("departure_beta_deg", default.departure_beta_deg),
                                  positive=True, magnitude=90.0),
        departure_theta_deg=number("plant.departure_theta_deg", pt.get("departure_theta_deg", default.departure_theta_deg),
                                   positive=True, magnitude=90.0),
        throttle=choice("plant.throttle", pt.get("throttle", default.throttle), THROTTLE_POLICIES),
        speed_offset_pct=number("plant.speed_offset_pct", pt.get("speed_offset_pct", 0.0)),
        stall=boolean("plant.stall", pt.get("stall", False)),
        actuator_limits_deg=_limits(pt.get("actuator_limits_deg", {}), "plant.actuator_limits_deg"),
        actuator_rates_dps=_rates(pt.get("actuator_rates_dps", {})),
        actuator_lag_s=_lags(pt.get("actuator_lag_s", {})),
        aircraft=aircraft,
        aircraft_path=aircraft_path,
        controls=_controls(pt.get("controls", {})),
        settings=_settings(pt.get("settings", {})),
        derivative_scale=_derivative_scale(pt.get("derivative_scale", {}), model),
        turbulence=_turbulence(pt.get("turbulence", {}), model),
        wind_fps=wind,
        wind_start=_wind_start(pt.get("wind_start", default.wind_start), wind),
        gust=_gust(pt.get("gust", {}), model),
        mass_scale=_mass_scale(pt.get("mass_scale", default.mass_scale)),
        inertia_scale=_inertia_scale(pt.get("inertia_scale", {})),
        cg_offset_in=_cg_offset(pt.get("cg_offset_in", {})),
    )
    if not -50.0 < plant.speed_offset_pct < 100.0:
        raise ScenarioError(f"plant.speed_offset_pct: {plant.speed_offset_pct} outside -50..100 %")
    if plant.model != "jsbsim-full":
        used = [k for k in _FULL_ONLY if getattr(plant, k) != getattr(default, k)]
        if used:
            raise ScenarioError(f"plant.{used[0]}: applies to model 'jsbsim-full' only (model is {plant.model!r})")
    if plant.model not in ("jsbsim-full", "jsbsim-aircraft") and plant.speed_offset_pct != default.speed_offset_pct:
        raise ScenarioError(f"plant.speed_offset_pct: applies to models 'jsbsim-full' and 'jsbsim-aircraft' only "
                            f"(model is {plant.model!r})")
    if plant.model != "jsbsim-aircraft":
        used = [k for k in _AIRCRAFT_ONLY if k in pt]
        if used:
            raise ScenarioError(f"plant.{used[0]}: applies to model 'jsbsim-aircraft' only (model is {plant.model!r})")
    for key in ("kinematics", "input_delay"):
        if plant.model in ("jsbsim-full", "jsbsim-aircraft") and getattr(plant, key) != getattr(default, key):
            raise ScenarioError(f"plant.{key}: applies to model 'jsbsim' only (model is {plant.model!r})")
    return plant


def _gains(ct: dict, m: int) -> tuple[tuple[float, ...], ...]:
    if "k" in ct:
        if "k1" in ct or "k0" in ct:
            raise ScenarioError("controller: give k (general table) or k1/k0, not both")
        rows = ct["k"]
        if not isinstance(rows, list) or len(rows) != m or not all(isinstance(r, list) for r in rows):
            raise ScenarioError(f"controller.k: expected {m} lists [k_0, ..., k_(r-1)], one per output")
        gains = tuple(tuple(number(f"controller.k[{i}][{j}]", v) for j, v in enumerate(row)) for i, row in enumerate(rows))
    else:
        k1 = per_output("controller.k1", ct.get("k1", 10.0), m, positive=False)
        k0 = per_output("controller.k0", ct.get("k0", 5.0), m, positive=False)
        gains = tuple((b, a) for a, b in zip(k1, k0))
    for i, row in enumerate(gains):
        if len(row) != 2:
            raise ScenarioError(f"controller.k[{i}]: the aircraft outputs have relative degree 2, so 2 gains [k_0, k_1]; got {len(row)}")
        try:
            check_hurwitz(row, f"controller gains of output {i} [k_0, k_1]")
        except ControllerError as exc:
            raise ScenarioError(str(exc)) from None
    return gains


def _weights(ct: dict, scalar: str, listed: str, default: float, m: int) -> tuple[float, ...]:
    if scalar in ct and listed in ct:
        raise ScenarioError(f"controller: give {scalar} or {listed}, not both")
    if listed in ct:
        if not isinstance(ct[listed], list):
            raise ScenarioError(f"controller.{listed}: expected a list of {m} positive numbers (a diagonal)")
        weights = per_output(f"controller.{listed}", ct[listed], m, positive=False)
    else:
        weights = per_output(f"controller.{scalar}", ct.get(scalar, default), m, positive=False)
    for i, w in enumerate(weights):
        if not w > 0:
            raise ScenarioError(f"controller.{listed if listed in ct else scalar}: must be positive definite "
                                f"(every diagonal entry > 0), entry {i} is {w}")
    return weights


def _schedule(value: Any, m: int) -> tuple[tuple[float, tuple[float, ...]], ...]:
    if not isinstance(value, list) or not value:
        raise ScenarioError("command.schedule: expected a non-empty list of [t_start_s, [y*_1_deg, ...]]")
    schedule, last = [], -math.inf
    for i, entry in enumerate(value):
        key = f"command.schedule[{i}]"
        if not (isinstance(entry, list) and len(entry) == 2 and isinstance(entry[1], list)):
            raise ScenarioError(f"{key}: expected [t_start_s, [y*_1_deg, ...]]")
        t = number(f"{key} time", entry[0], nonnegative=True)
        if t <= last:
            raise ScenarioError(f"{key}: start times must increase, {t} follows {last}")
        last = t
        if len(entry[1]) != m:
            raise ScenarioError(f"{key}: expected {m} values (one per output), got {len(entry[1])}")
        schedule.append((t, tuple(number(f"{key} value {j}", v, magnitude=360.0) for j, v in enumerate(entry[1]))))
    return tuple(schedule)


def history_row_bytes(m: int, measured: int = 0) -> int:
    """Bytes of one history row (runs.result.history_columns): time, states, air data, controls, the command
    and error of each of m outputs, and `measured` sensor columns, 8 bytes each."""
    return 8 * (1 + len(STATE_NAMES) + len(AIR_DATA_FIELDS) + len(CONTROL_NAMES) + 2 * m + measured)


def sensor_unit(signal: str) -> str:
    """The unit suffix of a [sensors] signal's noise and bias keys: deg, dps, fps or psf."""
    return {"V": "fps", "qbar": "psf"}.get(signal) or export_name(signal).rsplit("_", 1)[1]


def measured_columns(sensors: Mapping[str, Any], scheduled: bool) -> tuple[str, ...]:
    """The measured signals a run with [sensors] logs (none with perfect sensors): the seven states, and V and
    qbar when the law is scheduled on them."""
    if not sensors:
        return ()
    return STATE_NAMES + (("V", "qbar") if scheduled else ())


def _sensors(value: Any, scheduled: bool) -> dict[str, dict[str, float]]:
    """[sensors] resolved: per signal only the non-zero keys, signals with none dropped (perfect = nominal)."""
    raw = table("sensors", value, SENSOR_SIGNALS)
    sensors = {}
    for signal in SENSOR_SIGNALS:
        if signal not in raw:
            continue
        unit, where = sensor_unit(signal), f"sensors.{signal}"
        entry = table(where, raw[signal], (f"noise_{unit}", f"bias_{unit}", "delay_periods"))
        limit = {"deg": 90.0, "dps": 360.0, "fps": 1000.0, "psf": 2000.0}[unit]
        resolved = {f"noise_{unit}": number(f"{where}.noise_{unit}", entry.get(f"noise_{unit}", 0.0), nonnegative=True,
                                            magnitude=limit),
                    f"bias_{unit}": number(f"{where}.bias_{unit}", entry.get(f"bias_{unit}", 0.0), magnitude=limit),
                    "delay_periods": whole(f"{where}.delay_periods", entry.get("delay_periods", 0), 0, MAX_SENSOR_DELAY)}
        resolved = {k: v for k, v in resolved.items() if v != 0}
        if resolved and signal in ("V", "qbar") and not scheduled:
            raise ScenarioError(f"{where}: only a scheduled law reads {signal}; set controller.scheduled = true or drop it")
        if resolved:
            sensors[signal] = resolved
    return sensors


def _timing(tt: dict, duration_s: float, m: int, measured: int = 0) -> TimingSpec:
    default = TimingSpec()
    timing = TimingSpec(
        plant_dt_s=number("timing.plant_dt_s", tt.get("plant_dt_s", default.plant_dt_s), positive=True, magnitude=1.0),
        control_dt_s=number("timing.control_dt_s", tt.get("control_dt_s", default.control_dt_s), positive=True,
                            magnitude=10.0),
        max_plant_steps=whole("timing.max_plant_steps", tt.get("max_plant_steps", default.max_plant_steps), 1, 10**12),
        max_history_mb=whole("timing.max_history_mb", tt.get("max_history_mb", default.max_history_mb), 1, 10**7),
    )
    try:
        n_sub = steps_per_period(timing.control_dt_s, timing.plant_dt_s)
        periods = periods_in(duration_s, timing.control_dt_s)
    except TimingError as exc:
        raise ScenarioError(str(exc)) from None
    if periods * n_sub > timing.max_plant_steps:
        raise ScenarioError(f"duration_s={duration_s} at timing.plant_dt_s={timing.plant_dt_s} is {periods * n_sub:,} plant "
                            f"steps, past the cap of {timing.max_plant_steps:,}; raise timing.max_plant_steps to allow it")
    history_mb = (periods + 1) * history_row_bytes(m, measured) / 2**20
    if history_mb > timing.max_history_mb:
        raise ScenarioError(f"duration_s={duration_s} at timing.control_dt_s={timing.control_dt_s} logs {periods + 1:,} rows "
                            f"({history_mb:,.0f} MiB of history), past the cap of {timing.max_history_mb:,} MiB; raise "
                            "timing.max_history_mb to allow it")
    return timing


def _tracking(tr: dict) -> TrackingSpec:
    default = TrackingSpec()
    return TrackingSpec(
        lost_error_deg=number("tracking.lost_error_deg", tr.get("lost_error_deg", default.lost_error_deg), positive=True,
                              magnitude=360.0),
        from_s=number("tracking.from_s", tr.get("from_s", default.from_s), nonnegative=True))


def _reference(rt: dict, m: int) -> dict[str, Any]:
    reference: dict[str, Any] = {}
    for key in ("e_max_deg", "u_max_deg"):
        if key in rt:
            reference[key] = list(per_output(f"reference.{key}", rt[key], m, positive=False))
    if "source" in rt:
        reference["source"] = text("reference.source", rt["source"])
    if "figure" in rt:
        reference["figure"] = whole("reference.figure", rt["figure"], 1, 99)
    if "group" in rt:
        reference["group"] = choice("reference.group", rt["group"], REFERENCE_GROUPS)
    return reference


def check_name(key: str, value: Any) -> str:
    """A name that can name a folder: 1-100 letters, digits, '.', '+', '-', '_', starting with a letter or digit."""
    name = text(key, value, max_length=100)
    if not _NAME.fullmatch(name):
        raise ScenarioError(f"{key}: {name!r} cannot name a folder; use 1-100 letters, digits, '.', '+', '-' or '_', "
                            "starting with a letter or digit")
    return name


def parse_scenario(raw: Mapping[str, Any]) -> Scenario:
    """Validate raw TOML data and fill in defaults."""
    raw = table("", raw, TOP_KEYS)
    if "name" not in raw:
        raise ScenarioError("name: missing; every scenario needs a name")
    name = check_name("name", raw["name"])
    outputs = raw.get("outputs", ["theta", "beta", "phi"])
    if not isinstance(outputs, list):
        raise ScenarioError(f"outputs: expected a list of state names from {', '.join(OUTPUT_NAMES)}")
    outputs = tuple(choice(f"outputs[{i}]", o, OUTPUT_NAMES) for i, o in enumerate(outputs))
    if len(outputs) != len(CONTROL_NAMES) or len(set(outputs)) != len(outputs):
        raise ScenarioError(f"outputs: need {len(CONTROL_NAMES)} different names from {', '.join(OUTPUT_NAMES)}, "
                            f"got {list(outputs)}")
    m = len(outputs)
    duration = number("duration_s", raw.get("duration_s", 10.0), positive=True)

    plant = _plant(table("plant", raw.get("plant", {}), _PLANT_KEYS))

    ct = table("controller", raw.get("controller", {}), _CONTROLLER_KEYS)
    controller = ControllerSpec(
        flight_condition=_flight_condition("controller.flight_condition", ct.get("flight_condition", "FC2")),
        law=choice("controller.law", ct.get("law", "predictive"), LAWS),
        h=number("controller.h", ct.get("h", 0.1), positive=True),
        q=_weights(ct, "q0", "q", 100.0, m),
        r=_weights(ct, "r0", "r", 1.0, m),
        k=_gains(ct, m),
        limits_deg=_limits(ct.get("limits_deg", {}), "controller.limits_deg"),
        limit_mode=choice("controller.limit_mode", ct.get("limit_mode", "clip"), LIMIT_MODES),
        scheduled=boolean("controller.scheduled", ct.get("scheduled", False)),
    )

    cm = table("command", raw.get("command", {}), _COMMAND_KEYS)
    if "schedule" not in cm:
        raise ScenarioError("command.schedule: missing; give [[t_start_s, [y*_1_deg, ...]], ...]")
    command = CommandSpec(lambda_c=number("command.lambda_c", cm.get("lambda_c", 3.5), positive=True),
                          schedule=_schedule(cm["schedule"], m),
                          order=whole("command.order", cm.get("order", 3), 2, 6))

    it = table("initial", raw.get("initial", {}), INITIAL_KEYS)
    initial = {k: number(f"initial.{k}", it[k], magnitude=180.0 if k.endswith("_deg") else 3600.0)
               for k in INITIAL_KEYS if k in it}

    sensors = _sensors(raw.get("sensors", {}), controller.scheduled)
    timing = _timing(table("timing", raw.get("timing", {}), _TIMING_KEYS), duration, m,
                     len(measured_columns(sensors, controller.scheduled)))
    if plant.gust:
        periods = plant.gust["start_s"] / timing.control_dt_s
        if abs(periods - round(periods)) > 1e-9 * max(1.0, periods):
            raise ScenarioError(f"plant.gust.start_s: {plant.gust['start_s']} s is not a whole number of controller "
                                f"periods (timing.control_dt_s = {timing.control_dt_s})")
    return Scenario(
        name=name,
        description=text("description", raw.get("description", "")),
        duration_s=duration,
        outputs=outputs,
        plant=plant,
        controller=controller,
        command=command,
        initial=initial,
        timing=timing,
        tracking=_tracking(table("tracking", raw.get("tracking", {}), _TRACKING_KEYS)),
        reference=_reference(table("reference", raw.get("reference", {}), _REFERENCE_KEYS), m),
        seed=whole("seed", raw.get("seed", 0), 0, MAX_SEED),
        sensors=sensors,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return parse_scenario(read_toml_file(path, "scenario file", ScenarioError))
