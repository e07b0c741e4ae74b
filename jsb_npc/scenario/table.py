"""The scenario's keys: one declarative table per section (type, default, unit, range, plant models, help).

Parsing, the plant-model rules, `--set`'s exclusive pairs, `Scenario.to_dict` and the scenario reference page
(`jsb_npc.scenario.reference`) all read these tables. Keys that are nested tables or lists have their parse
function here; rules across sections (timing caps, Q/R/gain forms) are in `schema`.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Mapping

from ..aircraft.airframe import load_airframe
from ..aircraft.data import SHIPPED_CONDITIONS
from ..aircraft.flight_condition import DERIVATIVE_NAMES, UNSCALED, FlightConditionError, load_flight_condition, shipped_name
from ..aircraft.names import CONTROL_NAMES, OUTPUT_NAMES, STATE_NAMES
from ..control.rules import LAWS, LIMIT_MODES
from ..control.plugins import unknown_law
from ..plants.aircraft_files import ControlChannel, check_property_name, resolve_aircraft
from ..plants.base import PlantError
from ..plants.options import INPUT_DELAYS, KINEMATICS, PLANT_MODELS, THROTTLE_POLICIES
from ..timing import MAX_HISTORY_MB, MAX_PLANT_STEPS
from ..units import export_name
from .fields import ScenarioError, boolean, choice, number, per_output, table, text, whole
from .keys import JSBSIM_PLANTS, Key, Reading, Section

__all__ = [
    "TOP", "PLANT", "CONTROLLER", "COMMAND", "INITIAL", "TIMING", "TRACKING", "REFERENCE", "SENSORS", "ANALYSIS",
    "SECTION_TABLES",
    "SECTIONS", "TOP_KEYS", "EXCLUSIVE", "INITIAL_KEYS", "REFERENCE_GROUPS", "MAX_SEED", "SCALABLE_DERIVATIVES",
    "TURBULENCE_SEVERITIES", "TURBULENCE_MODELS", "GUST_FRAMES", "WIND_STARTS", "INERTIA_AXES", "CG_AXES",
    "MASS_SCALE_RANGE", "MAX_CG_OFFSET_IN", "SENSOR_SIGNALS", "MAX_SENSOR_DELAY", "sensor_unit", "check_name",
]

#: [initial] keys: each state with its unit (deg, deg/s), in state order
INITIAL_KEYS = tuple(export_name(s) for s in STATE_NAMES)
#: [reference] group: how the report groups the paper's cases (nominal: plant and design model at one condition, q0 = 100)
REFERENCE_GROUPS = ("nominal", "off-nominal", "low-weight", "slow-command", "initial-error", "remark-1", "zero-dynamics")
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
#: the largest noise or bias per sensor unit
_SENSOR_LIMITS = {"deg": 90.0, "dps": 360.0, "fps": 1000.0, "psf": 2000.0}
_CONTROL_KEYS = ("property", "scale", "min", "max")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")
_FULL = ("jsbsim-full",)
_AIRCRAFT = ("jsbsim-aircraft",)
_CONTROLS = ", ".join(CONTROL_NAMES)


def check_name(key: str, value: Any) -> str:
    """A name that can name a folder: 1-100 letters, digits, '.', '+', '-', '_', starting with a letter or digit."""
    name = text(key, value, max_length=100)
    if not _NAME.fullmatch(name):
        raise ScenarioError(f"{key}: {name!r} cannot name a folder; use 1-100 letters, digits, '.', '+', '-' or '_', "
                            "starting with a letter or digit")
    return name


def sensor_unit(signal: str) -> str:
    """The unit suffix of a [sensors] signal's noise and bias keys: deg, dps, fps or psf."""
    return {"V": "fps", "qbar": "psf"}.get(signal) or export_name(signal).rsplit("_", 1)[1]


def _name(where: str, value: Any, reading: Reading) -> str:
    return check_name(where, value)


def _outputs(where: str, value: Any, reading: Reading) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise ScenarioError(f"{where}: expected a list of state names from {', '.join(OUTPUT_NAMES)}")
    outputs = tuple(choice(f"{where}[{i}]", o, OUTPUT_NAMES) for i, o in enumerate(value))
    if len(outputs) != len(CONTROL_NAMES) or len(set(outputs)) != len(outputs):
        raise ScenarioError(f"{where}: need {len(CONTROL_NAMES)} different names from {', '.join(OUTPUT_NAMES)}, "
                            f"got {list(outputs)}")
    return outputs


def _flight_condition(where: str, value: Any, reading: Reading | None = None) -> str:
    """A shipped name (returned canonical) or an existing flight-condition file (returned as an absolute path)."""
    name = text(where, value, max_length=4096)
    try:
        load_flight_condition(name, where=where)
    except FlightConditionError as exc:
        raise ScenarioError(str(exc)) from None
    shipped = shipped_name(name)
    return shipped if shipped is not None else str(Path(name).resolve())


def _limits(where: str, value: Any, reading: Reading) -> dict[str, tuple[float, float]]:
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


def _rates(where: str, value: Any, reading: Reading) -> dict[str, float]:
    raw = table(where, value, CONTROL_NAMES)
    return {name: number(f"{where}.{name}", raw[name], positive=True) for name in CONTROL_NAMES if name in raw}


def _lags(where: str, value: Any, reading: Reading) -> dict[str, float]:
    """plant.actuator_lag_s: tau per control (s), 0 dropped (no lag is nominal: the same run, the same id)."""
    raw = table(where, value, CONTROL_NAMES)
    lags = {name: number(f"{where}.{name}", raw[name], nonnegative=True, magnitude=10.0)
            for name in CONTROL_NAMES if name in raw}
    return {name: tau for name, tau in lags.items() if tau != 0.0}


def _aircraft(where: str, value: Any, reading: Reading) -> str:
    """plant.aircraft resolved on jsbsim-aircraft: a name stays a name, a path becomes absolute."""
    if reading.values["model"] != "jsbsim-aircraft":
        return value
    if "aircraft" not in reading.raw:
        raise ScenarioError(f"{where}: missing; model 'jsbsim-aircraft' needs a JSBSim aircraft name (e.g. \"f16\") "
                            "or an aircraft folder")
    aircraft = text(where, value, max_length=4096)
    path = text("plant.aircraft_path", reading.raw.get("aircraft_path", ""), max_length=4096)
    try:
        name, directory = resolve_aircraft(aircraft, path or None)
    except PlantError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return str(directory / name) if "/" in aircraft or aircraft.startswith(".") else aircraft


def _aircraft_path(where: str, value: Any, reading: Reading) -> str:
    """plant.aircraft_path on jsbsim-aircraft as an absolute path (checked with plant.aircraft), or ""."""
    if reading.values["model"] != "jsbsim-aircraft" or not value:
        return value
    return str(Path(value).expanduser().resolve())


def _controls(where: str, value: Any, reading: Reading) -> dict[str, dict[str, Any]]:
    raw = table(where, value, CONTROL_NAMES)
    controls = {}
    for name in CONTROL_NAMES:
        if name not in raw:
            continue
        key = f"{where}.{name}"
        entry = table(key, raw[name], _CONTROL_KEYS)
        if "property" not in entry:
            raise ScenarioError(f"{key}.property: missing; give the JSBSim property the law's {name} drives")
        channel = {"property": text(f"{key}.property", entry["property"], max_length=200),
                   "scale": number(f"{key}.scale", entry.get("scale", 1.0))}
        for bound in ("min", "max"):
            if bound in entry:
                channel[bound] = number(f"{key}.{bound}", entry[bound])
        try:
            ControlChannel(channel["property"], channel["scale"], channel.get("min", -math.inf), channel.get("max", math.inf))
        except PlantError as exc:
            raise ScenarioError(f"{key}: {exc}") from None
        controls[name] = channel
    return controls


def _settings(where: str, value: Any, reading: Reading) -> dict[str, float]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{where}: expected a table of property = number")
    settings = {}
    for name, v in value.items():
        try:
            check_property_name(where, name)
        except PlantError as exc:
            raise ScenarioError(str(exc)) from None
        settings[name] = number(f"{where}.{name!r}", v)
    return settings


def _derivative_scale(where: str, value: Any, reading: Reading) -> dict[str, float]:
    """plant.derivative_scale: a multiplier per derivative, 1.0 dropped (nominal: the same run, the same id)."""
    raw = table(where, value, SCALABLE_DERIVATIVES)
    scale = {n: number(f"{where}.{n}", raw[n], nonnegative=True, magnitude=100.0) for n in SCALABLE_DERIVATIVES if n in raw}
    return {n: v for n, v in scale.items() if v != 1.0}


def _turbulence(where: str, value: Any, reading: Reading) -> dict[str, Any]:
    """{severity, model, windspeed_20ft_fps} resolved, or {} for none."""
    raw = table(where, value, _TURBULENCE_KEYS)
    if not raw:
        return {}
    severity = choice(f"{where}.severity", raw.get("severity", "none"), tuple(TURBULENCE_SEVERITIES))
    kind = choice(f"{where}.model", raw.get("model", "dryden"), tuple(TURBULENCE_MODELS))
    wind = number(f"{where}.windspeed_20ft_fps", raw.get("windspeed_20ft_fps", TURBULENCE_SEVERITIES[severity][1]),
                  nonnegative=True, magnitude=300.0)
    if severity == "none" and wind == 0.0:
        return {}
    return {"severity": severity, "model": kind, "windspeed_20ft_fps": wind}


def _wind(where: str, value: Any, reading: Reading) -> tuple[float, float, float]:
    """plant.wind_fps = [north, east, down] in ft/s; [0, 0, 0] is no wind."""
    if not isinstance(value, list) or len(value) != 3:
        raise ScenarioError(f"{where}: expected [north, east, down] in ft/s (where the air moves to)")
    return tuple(number(f"{where}[{i}]", v, magnitude=300.0) for i, v in enumerate(value))


def _wind_start(where: str, value: Any, reading: Reading) -> str:
    """plant.wind_start resolved: "step" without wind (the same run); "steady" only for a horizontal wind."""
    start = choice(where, value, WIND_STARTS)
    wind = reading.values["wind_fps"]
    if start == "steady" and wind[2] != 0.0:
        raise ScenarioError(f"{where}: 'steady' takes a horizontal wind (JSBSim's initial condition has no "
                            f"vertical wind); plant.wind_fps[2] is {wind[2]:g}, allowed 0 (or wind_start = 'step')")
    return start if any(wind) else "step"


def _inertia_scale(where: str, value: Any, reading: Reading) -> dict[str, float]:
    """plant.inertia_scale: {ixx, iyy, izz} multipliers, 1.0 dropped; the scaled inertias must be a rigid body's."""
    lo, hi = MASS_SCALE_RANGE
    raw = table(where, value, INERTIA_AXES)
    scale = {}
    for axis in INERTIA_AXES:
        if axis in raw:
            scale[axis] = number(f"{where}.{axis}", raw[axis])
            if not lo <= scale[axis] <= hi:
                raise ScenarioError(f"{where}.{axis}: {scale[axis]:g} is out of range; allowed {lo:g}..{hi:g}")
    airframe = load_airframe()
    inertia = [airframe[f"{axis}_slug_ft2"] * scale.get(axis, 1.0) for axis in INERTIA_AXES]
    if any(2.0 * i > sum(inertia) for i in inertia):
        shown = ", ".join(f"{i:,.0f}" for i in inertia)
        raise ScenarioError(f"{where}: Ixx, Iyy, Izz = {shown} slug ft^2 is no rigid body's; each must be at "
                            "most the sum of the other two")
    return {axis: v for axis, v in scale.items() if v != 1.0}


def _cg_offset(where: str, value: Any, reading: Reading) -> dict[str, float]:
    """plant.cg_offset_in: {aft, right, up} in inches, 0 dropped."""
    raw = table(where, value, CG_AXES)
    offset = {axis: number(f"{where}.{axis}", raw[axis], magnitude=MAX_CG_OFFSET_IN) for axis in CG_AXES if axis in raw}
    return {axis: v for axis, v in offset.items() if v != 0.0}


def _gust(where: str, value: Any, reading: Reading) -> dict[str, Any]:
    """plant.gust resolved (every key filled in), or {} for none (no table, or magnitude 0)."""
    raw = table(where, value, _GUST_KEYS)
    if not raw or raw.get("magnitude_fps", 0.0) == 0.0:
        return {}
    gust: dict[str, Any] = {"start_s": number(f"{where}.start_s", raw.get("start_s", 0.0), nonnegative=True)}
    for key, default in (("startup_s", 0.5), ("steady_s", 1.0), ("end_s", 0.5)):
        gust[key] = number(f"{where}.{key}", raw.get(key, default), nonnegative=True, magnitude=3600.0)
    gust["magnitude_fps"] = number(f"{where}.magnitude_fps", raw["magnitude_fps"], positive=True, magnitude=300.0)
    direction = raw.get("direction")
    if not isinstance(direction, list) or len(direction) != 3:
        raise ScenarioError(f"{where}.direction: expected [x, y, z] in the gust's frame (scaled to the magnitude)")
    gust["direction"] = tuple(number(f"{where}.direction[{i}]", v, magnitude=1e6) for i, v in enumerate(direction))
    if not any(gust["direction"]):
        raise ScenarioError(f"{where}.direction: must not be [0, 0, 0]")
    gust["frame"] = choice(f"{where}.frame", raw.get("frame", "local"), tuple(GUST_FRAMES))
    return gust


def _schedule(where: str, value: Any, reading: Reading) -> tuple[tuple[float, tuple[float, ...]], ...]:
    m = reading.outer["m"]
    if not isinstance(value, list) or not value:
        raise ScenarioError(f"{where}: expected a non-empty list of [t_start_s, [y*_1_deg, ...]]")
    schedule, last = [], -math.inf
    for i, entry in enumerate(value):
        key = f"{where}[{i}]"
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


def _per_output(where: str, value: Any, reading: Reading) -> list[float]:
    return list(per_output(where, value, reading.outer["m"], positive=False))


def _law(where: str, value: Any, reading: Reading) -> str:
    """A built-in law or one an installed package registers (`control.plugins`)."""
    name = text(where, value, 100)
    unknown = unknown_law(name)
    if unknown:
        raise ScenarioError(f"{where}: {unknown}")
    return name


def _zero_dynamics(where: str, value: Any, reading: Reading) -> dict[str, Any]:
    """[controller.zero_dynamics] resolved: states (state names), q (>= 0 each), reference ("trim" or a schedule
    [[t_start_s, [deg, ...]], ...] of one value per state)."""
    entry = {k: list(v) if isinstance(v, tuple) else v  # the default as given: tuples, as lists
             for k, v in table(where, value, ("states", "q", "reference")).items()}
    states = entry.get("states", list(_ZERO_DYNAMICS_DEFAULT["states"]))
    if (not isinstance(states, list) or not states or len(set(map(str, states))) != len(states)
            or not all(s in STATE_NAMES for s in states)):
        raise ScenarioError(f"{where}.states: expected a list of different state names of {', '.join(STATE_NAMES)}, "
                            f"got {states!r}"[:300])
    q = per_output(f"{where}.q", entry.get("q", 0.0), len(states), positive=False)
    if any(v < 0 for v in q):
        raise ScenarioError(f"{where}.q: each weight must be >= 0 (0: no cost), got {list(q)}")
    reference = entry.get("reference", "trim")
    if reference != "trim":
        reference = _schedule(f"{where}.reference", reference, Reading(entry, {}, {"m": len(states)}))
    return {"states": tuple(states), "q": q, "reference": reference}


_ZERO_DYNAMICS_DEFAULT = {"states": ("alpha",), "q": (0.0,), "reference": "trim"}


def _indi(where: str, value: Any, reading: Reading) -> dict[str, Any]:
    """[controller.indi] resolved: filter_hz (Hz, 0 = none) and synchronised; only with law = "indi"."""
    entry = table(where, value, ("filter_hz", "synchronised"))
    resolved = {"filter_hz": number(f"{where}.filter_hz", entry.get("filter_hz", 0.0), nonnegative=True, magnitude=1e4),
                "synchronised": boolean(f"{where}.synchronised", entry.get("synchronised", True))}
    if resolved != _INDI_DEFAULT and reading.values.get("law") != "indi":
        raise ScenarioError(f"{where}: applies to controller.law = 'indi' only (law is {reading.values.get('law')!r})")
    return resolved


_INDI_DEFAULT = {"filter_hz": 0.0, "synchronised": True}


def _sensor(where: str, value: Any, reading: Reading) -> dict[str, float]:
    """One [sensors] signal resolved: only its non-zero keys ({} = a perfect sensor)."""
    signal = where.rsplit(".", 1)[1]
    unit = sensor_unit(signal)
    entry = table(where, value, (f"noise_{unit}", f"bias_{unit}", "delay_periods"))
    limit = _SENSOR_LIMITS[unit]
    resolved = {f"noise_{unit}": number(f"{where}.noise_{unit}", entry.get(f"noise_{unit}", 0.0), nonnegative=True,
                                        magnitude=limit),
                f"bias_{unit}": number(f"{where}.bias_{unit}", entry.get(f"bias_{unit}", 0.0), magnitude=limit),
                "delay_periods": whole(f"{where}.delay_periods", entry.get("delay_periods", 0), 0, MAX_SENSOR_DELAY)}
    resolved = {k: v for k, v in resolved.items() if v != 0}
    if resolved and signal in ("V", "qbar") and not reading.outer["scheduled"]:
        raise ScenarioError(f"{where}: only a scheduled law reads {signal}; set controller.scheduled = true or drop it")
    return resolved


_FC = f"a shipped name ({', '.join(SHIPPED_CONDITIONS)}) or the path of a flight-condition file"
_PER_CONTROL = f"per control ({_CONTROLS})"

#: the top level of a scenario file (the sections are tables of their own)
TOP = Section("", (
    Key("name", "text", help="names the output folder", parse=_name, required="every scenario needs a name",
        allowed="1-100 letters, digits, '.', '+', '-', '_'; starting with a letter or digit"),
    Key("description", "text", "", help="one line on what the case flies"),
    Key("duration_s", "number", 10.0, "flight time", "s", positive=True),
    Key("seed", "whole", 0, "the run's random seed: JSBSim's turbulence, the sensor noise", bounds=(0, MAX_SEED)),
    Key("outputs", "list", ("theta", "beta", "phi"), "the controlled outputs, in the order of the command's values",
        parse=_outputs, allowed=f"{len(CONTROL_NAMES)} different of {', '.join(OUTPUT_NAMES)}"),
), tables=("plant", "controller", "command", "initial", "timing", "tracking", "reference", "sensors", "analysis"))

#: [plant]: which plant, at which flight condition, with which departure limits, disturbances and variations
PLANT = Section("plant", (
    Key("model", "choice", "paper", "paper: RK4 of Eq. (26); jsbsim: the paper-matching JSBSim aircraft; jsbsim-full: "
        "full-nonlinear, variable speed; jsbsim-aircraft: any JSBSim aircraft (plant.aircraft)", choices=PLANT_MODELS),
    Key("flight_condition", "text", "FC2", "the truth plant's flight condition", parse=_flight_condition, allowed=_FC),
    Key("kinematics", "choice", "jsbsim", "jsbsim: JSBSim's exact 6-DOF; paper: the verification switch (the paper's "
        "small-angle alpha', beta'); the paper plant has the paper's kinematics anyway",
        models=("paper", "jsbsim"), choices=KINEMATICS),
    Key("input_delay", "choice", "predict", "how run()'s one-frame input delay is removed: predict, refresh (a "
        "zero-length step after each control change) or none (accepted); the paper plant has none",
        models=("paper", "jsbsim"), choices=INPUT_DELAYS),
    Key("departure_alpha_deg", "number", 60.0, "the run stops with status diverged past this |alpha|", "deg",
        positive=True, magnitude=180.0),
    Key("departure_beta_deg", "number", 30.0, "the run stops with status diverged past this |beta|", "deg",
        positive=True, magnitude=90.0),
    Key("departure_theta_deg", "number", 85.0, "the run stops with status diverged past this |theta|", "deg",
        positive=True, magnitude=90.0),
    Key("throttle", "choice", "trim", "held at trim, idle, full, or a PI speed hold", models=_FULL,
        choices=THROTTLE_POLICIES),
    Key("speed_offset_pct", "number", 0.0, "the initial (trimmed) speed away from the condition's", "%",
        models=_FULL + _AIRCRAFT, bounds=(-50.0, 100.0), open_bounds=True),
    Key("stall", "boolean", False, "a saturating lift curve past stall", models=_FULL),
    Key("aircraft", "text", "", "a JSBSim aircraft name (searched in aircraft_path, the project's aircraft_models/, "
        "the jsbsim package) or the path of an aircraft folder", models=_AIRCRAFT, parse=_aircraft,
        allowed="required on jsbsim-aircraft", write="model"),
    Key("aircraft_path", "text", "", "a folder of aircraft folders NAME/NAME.xml, searched first", models=_AIRCRAFT,
        parse=_aircraft_path, allowed="a folder (made absolute)", write="model"),
    Key("controls", "table", {}, "per control {property, scale, min, max}: property = trim + scale u within [min, max]",
        models=_AIRCRAFT, parse=_controls, allowed=_PER_CONTROL, write="model"),
    Key("settings", "table", {}, "JSBSim properties set before the trim (e.g. an FCS mode switch)", models=_AIRCRAFT,
        parse=_settings, allowed="property = number", write="model"),
    Key("actuator_limits_deg", "table", {}, "the actuators' position limits", "deg", models=_FULL, parse=_limits,
        allowed=f"{_PER_CONTROL}: a limit > 0 or [low, high], within +-180", write="changed"),
    Key("actuator_rates_dps", "table", {}, "the actuators' rate limits", "deg/s", models=_FULL, parse=_rates,
        allowed=f"{_PER_CONTROL}: > 0", write="changed"),
    Key("actuator_lag_s", "table", {}, "a first-order lag time constant before the actuator; 0 = none", "s",
        models=_FULL, parse=_lags, allowed=f"{_PER_CONTROL}: 0..10", write="changed"),
    Key("derivative_scale", "table", {}, "a multiplier per derivative of the truth plant (the design model stays "
        "nominal)", models=("paper", "jsbsim", "jsbsim-full"), parse=_derivative_scale,
        allowed=f"per aerodynamic derivative ({SCALABLE_DERIVATIVES[0]}, ...): 0..100", write="changed"),
    Key("turbulence", "table", {}, "MIL-F-8785C turbulence {severity, model, windspeed_20ft_fps}; windspeed defaults to "
        "the severity's (15, 30, 45 kt)", models=JSBSIM_PLANTS, parse=_turbulence,
        allowed=f"severity: {', '.join(TURBULENCE_SEVERITIES)}; model: {', '.join(TURBULENCE_MODELS)}; "
                "windspeed_20ft_fps: 0..300", write="changed"),
    Key("wind_fps", "list", (0.0, 0.0, 0.0), "a steady wind [north, east, down] (where the air moves to), from t = 0",
        "ft/s", models=JSBSIM_PLANTS, parse=_wind, allowed="3 numbers within +-300", write="changed"),
    Key("wind_start", "choice", "step", "step: the wind starts at t = 0 on an aircraft trimmed in calm air; steady: "
        "trimmed in the moving air (horizontal winds); step whenever there is no wind", models=JSBSIM_PLANTS,
        choices=WIND_STARTS, parse=_wind_start, write="changed"),
    Key("mass_scale", "number", 1.0, "the total weight (38,000 lbf) times this, the empty weight taking the change",
        "x the total weight", models=_FULL, bounds=MASS_SCALE_RANGE, write="changed"),
    Key("inertia_scale", "table", {}, "multipliers of the principal inertias; each at most the sum of the other two",
        models=_FULL, parse=_inertia_scale, allowed=f"{', '.join(INERTIA_AXES)}: 0.5..2", write="changed"),
    Key("cg_offset_in", "table", {}, "the CG moved from the aerodynamic reference point", "in", models=_FULL,
        parse=_cg_offset, allowed=f"{', '.join(CG_AXES)}: within +-{MAX_CG_OFFSET_IN:g}", write="changed"),
    Key("gust", "table", {}, "a 1-cosine gust {start_s, startup_s = 0.5, steady_s = 1, end_s = 0.5, magnitude_fps, "
        "direction, frame = local}; start_s a whole number of controller periods", models=JSBSIM_PLANTS, parse=_gust,
        allowed=f"times >= 0 (s), magnitude_fps > 0 within 300, direction [x, y, z] != 0, frame: {', '.join(GUST_FRAMES)}",
        write="changed"),
))

#: [controller]: the design flight condition and the law's settings
CONTROLLER = Section("controller", (
    Key("flight_condition", "text", "FC2", "the design model's flight condition", parse=_flight_condition, allowed=_FC),
    Key("law", "choice", "predictive", "predictive (Eq. 12), decoupling (Eq. 19, R = 0), indi (incremental NDI: "
        "measured accelerations and actuator positions, no a(x)), or a law an installed package registers "
        "(entry points jsb_npc.laws)", choices=LAWS, parse=_law,
        allowed=f"{', '.join(LAWS)} or an installed package's law"),
    Key("h", "number", 0.1, "the prediction horizon", "s", positive=True),
    Key("q0", "number or list", 100.0, "Q = q0 I (a list: one per output)", allowed="> 0", excludes=("q",)),
    Key("q", "list", None, "Q's diagonal, instead of q0", allowed="one number > 0 per output", excludes=("q0",)),
    Key("r0", "number or list", 1.0, "R = r0 I (a list: one per output)", allowed="> 0", excludes=("r",)),
    Key("r", "list", None, "R's diagonal, instead of r0", allowed="one number > 0 per output", excludes=("r0",)),
    Key("k1", "number or list", 10.0, "s = e' + k1 e + k0 x_s (a list: one per output)", allowed="Hurwitz with k0",
        excludes=("k",)),
    Key("k0", "number or list", 5.0, "see k1", allowed="Hurwitz with k1", excludes=("k",)),
    Key("k", "list", None, "the general table [[k0, k1], ...], one row per output, instead of k1, k0",
        allowed="each row Hurwitz", excludes=("k1", "k0")),
    Key("limits_deg", "table", {}, "the law's control limits", "deg", parse=_limits,
        allowed=f"{_PER_CONTROL}: a limit > 0 or [low, high], within +-180"),
    Key("limit_mode", "choice", "clip", "clip the law's controls, or minimise exactly within the limits",
        choices=LIMIT_MODES),
    Key("scheduled", "boolean", False, "rescale the design model to the measured V, qbar every step"),
    Key("zero_dynamics", "table", _ZERO_DYNAMICS_DEFAULT, "a cost on the predicted error of the zero-dynamics "
        "states eta (Sec. III): q > 0 adds 0.5 (eta(t+h) - eta_c)' diag(q) (eta(t+h) - eta_c) to J; q = 0 is Eq. (12)",
        parse=_zero_dynamics, allowed="states: state names (default alpha); q >= 0 per state; reference: "
        "\"trim\" or [[t_start_s, [deg, ...]], ...]"),
    Key("indi", "table", _INDI_DEFAULT, "law = indi: a second-order Butterworth low-pass "
        "of the measured accelerations (filter_hz, 0 = none), and of the actuator positions alike where synchronised",
        "Hz", parse=_indi, allowed="filter_hz >= 0 (below the controller's Nyquist frequency), synchronised true/false"),
))

#: [command]: the (D + lambda_c)^order generator and the y* schedule
COMMAND = Section("command", (
    Key("lambda_c", "number", 3.5, "the command generator's pole", "1/s", positive=True),
    Key("schedule", "list", None, "[t_start_s, [y* per output]] steps, start times increasing", "s, deg",
        parse=_schedule, required="give [[t_start_s, [y*_1_deg, ...]], ...]", allowed="y* within +-360"),
    Key("order", "whole", 3, "the order of (D + lambda_c)^order", bounds=(2, 6)),
))

#: [initial]: the states at t = 0; an absent state starts at trim (alpha = alpha0, others 0)
INITIAL = Section("initial", tuple(
    Key(k, "number", None, f"{k.rsplit('_', 1)[0]} at t = 0; absent: trim", k.rsplit("_", 1)[1].replace("dps", "deg/s"),
        magnitude=180.0 if k.endswith("_deg") else 3600.0) for k in INITIAL_KEYS))

#: [timing]: the plant step and controller period, and the caps on a run's size
TIMING = Section("timing", (
    Key("plant_dt_s", "number", 0.001, "the plant step", "s", positive=True, magnitude=1.0),
    Key("control_dt_s", "number", 0.001, "the controller period: a whole multiple of plant_dt_s", "s", positive=True,
        magnitude=10.0),
    Key("max_plant_steps", "whole", MAX_PLANT_STEPS, "a run of more plant steps is refused up front",
        bounds=(1, 10**12)),
    Key("max_history_mb", "whole", MAX_HISTORY_MB, "a run logging more history is refused up front", "MiB",
        bounds=(1, 10**7)),
))

#: [tracking]: a run is ok only if every output error stays within lost_error_deg from from_s on
TRACKING = Section("tracking", (
    Key("lost_error_deg", "number", 5.0, "the largest output error of a run that tracks", "deg", positive=True,
        magnitude=360.0),
    Key("from_s", "number", 1.0, "the time from which the error is judged; set, below duration_s",
        "s", nonnegative=True),
))

#: [reference]: published values shown beside ours in the report (every key optional)
REFERENCE = Section("reference", (
    Key("e_max_deg", "number or list", None, "the published largest tracking error per output", "deg",
        parse=_per_output),
    Key("u_max_deg", "number or list", None, "the published largest control per output", "deg", parse=_per_output),
    Key("source", "text", None, "where the values are from"),
    Key("figure", "whole", None, "the paper's figure of the case (names the report's figure files)", bounds=(1, 99)),
    Key("group", "choice", None, "how the report groups the paper's cases", choices=REFERENCE_GROUPS),
))

#: [sensors]: per signal the law reads {noise_<unit>, bias_<unit>, delay_periods}; absent = a perfect sensor
SENSORS = Section("sensors", tuple(
    Key(s, "table", {}, f"{s}'s sensor: white noise (standard deviation), bias, delay in controller periods"
        + ("; only a scheduled law reads it" if s in ("V", "qbar") else ""),
        sensor_unit(s), parse=_sensor,
        allowed=f"noise_{sensor_unit(s)} >= 0, bias_{sensor_unit(s)} within +-{_SENSOR_LIMITS[sensor_unit(s)]:g}, "
                f"delay_periods 0..{MAX_SENSOR_DELAY}")
    for s in SENSOR_SIGNALS))

#: [analysis]: what is computed along a run beside its history
ANALYSIS = Section("analysis", (
    Key("certificate", "boolean", False, "the Sec. IV robustness certificate: history columns beta0_norm, s_norm_dps, "
        "s_bound_dps and metrics certificate.*, from the truth's closed-form a(x), D(x) (paper, jsbsim) or probed "
        "(jsbsim-aircraft)", models=("paper", "jsbsim", "jsbsim-aircraft")),
    Key("certificate_every", "whole", 100, "jsbsim-aircraft: the certificate every N controller periods, the truth "
        "probed there (22 fresh FGFDMExecs each)", bounds=(1, 10**7), models=("jsbsim-aircraft",)),
))

#: every section in file order (TOP first)
SECTION_TABLES = (TOP, PLANT, CONTROLLER, COMMAND, INITIAL, TIMING, TRACKING, REFERENCE, SENSORS, ANALYSIS)
#: the tables of a scenario
SECTIONS = TOP.tables
#: the keys of a scenario file's top level
TOP_KEYS = TOP.names
#: per section, setting one of an exclusive pair removes the other (`--set`)
EXCLUSIVE = {s.name: {k.name: k.excludes for k in s.keys if k.excludes} for s in SECTION_TABLES}
