"""The scenario schema: dataclasses for each table, strict parsing with defaults, and the resolved form.

Every key is checked when the scenario is read, before anything is built: an unknown key, a wrong
type, a bad value, a flight condition that does not load, a timing rule broken or a run past its size
cap raises ScenarioError with a one-line message naming the key and what is allowed.
`Scenario.to_dict()` is the resolved scenario (every default filled in, Q, R and gains in their general
form); parsing it again gives the same Scenario, so a saved `scenario.toml` reproduces its run bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..aircraft.names import CONTROL_NAMES, STATE_NAMES
from ..control.rules import ControllerError, check_hurwitz
from ..plants.aircraft_files import ControlChannel
from ..plants.base import AIR_DATA_FIELDS
from ..timing import TimingError, count_text, periods_in, steps_per_period
from ..toml_io import read_toml_file
from .fields import ScenarioError, number, per_output
from .keys import check_models, to_toml
from .overrides import apply_overrides
from .table import (ANALYSIS, CG_AXES, COMMAND, CONTROLLER, GUST_FRAMES, INERTIA_AXES, INITIAL, INITIAL_KEYS, MAX_SEED, PLANT,
                    REFERENCE, REFERENCE_GROUPS, SCALABLE_DERIVATIVES, SECTIONS, SENSOR_SIGNALS, SENSORS, TIMING, TOP,
                    TOP_KEYS, TRACKING, TURBULENCE_MODELS, TURBULENCE_SEVERITIES, WIND_STARTS, check_name, sensor_unit)

__all__ = [
    "Scenario", "PlantSpec", "ControllerSpec", "CommandSpec", "TimingSpec", "TrackingSpec", "AnalysisSpec",
    "ScenarioError",
    "INITIAL_KEYS", "TOP_KEYS", "SECTIONS", "parse_scenario", "load_scenario", "REFERENCE_GROUPS", "check_name",
    "history_row_bytes", "SCALABLE_DERIVATIVES", "TURBULENCE_SEVERITIES", "TURBULENCE_MODELS", "MAX_SEED",
    "SENSOR_SIGNALS", "sensor_unit", "measured_columns", "GUST_FRAMES", "WIND_STARTS", "INERTIA_AXES", "CG_AXES",
]


@dataclass(frozen=True)
class PlantSpec:
    """[plant]: which plant, at which flight condition, with which departure limits (deg); every key and its
    default as in `table.PLANT`."""

    model: str = PLANT.default("model")
    flight_condition: str = PLANT.default("flight_condition")
    kinematics: str = PLANT.default("kinematics")
    input_delay: str = PLANT.default("input_delay")
    departure_alpha_deg: float = PLANT.default("departure_alpha_deg")
    departure_beta_deg: float = PLANT.default("departure_beta_deg")
    departure_theta_deg: float = PLANT.default("departure_theta_deg")
    throttle: str = PLANT.default("throttle")
    speed_offset_pct: float = PLANT.default("speed_offset_pct")
    stall: bool = PLANT.default("stall")
    aircraft: str = PLANT.default("aircraft")
    aircraft_path: str = PLANT.default("aircraft_path")
    controls: Mapping[str, Mapping[str, Any]] = PLANT.default("controls")
    settings: Mapping[str, float] = PLANT.default("settings")
    actuator_limits_deg: Mapping[str, tuple[float, float]] = PLANT.default("actuator_limits_deg")
    actuator_rates_dps: Mapping[str, float] = PLANT.default("actuator_rates_dps")
    actuator_lag_s: Mapping[str, float] = PLANT.default("actuator_lag_s")
    derivative_scale: Mapping[str, float] = PLANT.default("derivative_scale")
    turbulence: Mapping[str, Any] = PLANT.default("turbulence")
    wind_fps: tuple[float, float, float] = PLANT.default("wind_fps")
    wind_start: str = PLANT.default("wind_start")
    mass_scale: float = PLANT.default("mass_scale")
    inertia_scale: Mapping[str, float] = PLANT.default("inertia_scale")
    cg_offset_in: Mapping[str, float] = PLANT.default("cg_offset_in")
    gust: Mapping[str, Any] = PLANT.default("gust")

    def control_channels(self) -> dict[str, ControlChannel]:
        """The [plant.controls] table as ControlChannel per control."""
        return {c: ControlChannel(d["property"], d.get("scale", 1.0), d.get("min", -math.inf), d.get("max", math.inf))
                for c, d in self.controls.items()}


@dataclass(frozen=True)
class ControllerSpec:
    """[controller]: design flight condition and the law's settings (Q, R diagonal; gains [k_0, k_1] per output)."""

    flight_condition: str = CONTROLLER.default("flight_condition")
    law: str = CONTROLLER.default("law")
    h: float = CONTROLLER.default("h")
    q: tuple[float, ...] = (CONTROLLER["q0"].default,) * len(CONTROL_NAMES)
    r: tuple[float, ...] = (CONTROLLER["r0"].default,) * len(CONTROL_NAMES)
    k: tuple[tuple[float, ...], ...] = ((CONTROLLER["k0"].default, CONTROLLER["k1"].default),) * len(CONTROL_NAMES)
    limits_deg: Mapping[str, tuple[float, float]] = CONTROLLER.default("limits_deg")
    limit_mode: str = CONTROLLER.default("limit_mode")
    scheduled: bool = CONTROLLER.default("scheduled")
    #: {states, q, reference}: the zero-dynamics cost (any q > 0)
    zero_dynamics: Mapping[str, Any] = CONTROLLER.default("zero_dynamics")
    #: law = indi: {filter_hz, synchronised}
    indi: Mapping[str, Any] = CONTROLLER.default("indi")


@dataclass(frozen=True)
class CommandSpec:
    """[command]: the (D + lambda_c)^order generator and the y* schedule (s, deg)."""

    lambda_c: float = COMMAND.default("lambda_c")
    schedule: tuple[tuple[float, tuple[float, ...]], ...] = ()
    order: int = COMMAND.default("order")


@dataclass(frozen=True)
class TimingSpec:
    """[timing]: plant step and controller period (s), and the caps on plant steps and history (MiB) per run."""

    plant_dt_s: float = TIMING.default("plant_dt_s")
    control_dt_s: float = TIMING.default("control_dt_s")
    max_plant_steps: int = TIMING.default("max_plant_steps")
    max_history_mb: int = TIMING.default("max_history_mb")


@dataclass(frozen=True)
class TrackingSpec:
    """[tracking]: a run is `ok` only if every output error stays within lost_error_deg from from_s on."""

    lost_error_deg: float = TRACKING.default("lost_error_deg")
    from_s: float = TRACKING.default("from_s")


@dataclass(frozen=True)
class AnalysisSpec:
    """[analysis]: what is computed along a run beside its history (`sim.certified`)."""

    certificate: bool = ANALYSIS.default("certificate")
    certificate_every: int = ANALYSIS.default("certificate_every")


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
    seed: int = TOP.default("seed")
    #: [sensors]: per signal {noise_<unit>, bias_<unit>, delay_periods}, only the non-zero ones; empty = perfect sensors
    sensors: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    analysis: AnalysisSpec = AnalysisSpec()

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
        if any(v > 0 for v in c.zero_dynamics["q"]):  # written where it has a weight: other runs are unchanged
            controller["zero_dynamics"] = to_toml(c.zero_dynamics)
        if c.law == "indi":  # written for the INDI law only: other runs' scenarios and ids are unchanged
            controller["indi"] = dict(c.indi)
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
        if self.analysis != AnalysisSpec():  # written where set: the resolved scenarios of other runs are unchanged
            data["analysis"] = {k: v for k, v in vars(self.analysis).items() if v != getattr(AnalysisSpec(), k)}
        if self.reference:
            data["reference"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.reference.items()}
        return data

    def _plant_dict(self) -> dict[str, Any]:
        """[plant] as written: `always` keys, `changed` ones away from their default, `model` ones on their model."""
        plant = {}
        for key in PLANT.keys:
            value = getattr(self.plant, key.name)
            if (key.write == "always" or (key.write == "changed" and value != key.default)
                    or (key.write == "model" and self.plant.model in key.models)):
                plant[key.name] = to_toml(value)
        return plant

    def for_plant(self, model: str) -> "Scenario":
        """The same scenario on plant `model`; the keys only some models write (plant.aircraft, ...) are dropped
        where `model` does not take them (so F16.1 can fly its identified model on the paper plant, or on jsbsim as
        its derivatives' paper-matching aircraft). jsbsim-full is refused for an aircraft's scenario: it is the
        paper's own airplane, so its aircraft would be dropped for another one without a word."""
        if model == "jsbsim-full" and self.plant.model == "jsbsim-aircraft":
            raise ScenarioError(f"plant.model = 'jsbsim-full': {self.name} flies the JSBSim aircraft "
                                f"{self.plant.aircraft!r} (jsbsim-aircraft) and jsbsim-full is the paper's airplane, "
                                "not it; its identified model flies on paper or jsbsim")
        data = self.to_dict()
        for key in PLANT.keys:
            if key.write == "model" and model not in key.models:
                data["plant"].pop(key.name, None)
        data["plant"]["model"] = model
        return parse_scenario(data)

    def with_overrides(self, assignments) -> "Scenario":
        """A new scenario with `section.key=value` assignments applied (values parsed as TOML)."""
        return parse_scenario(apply_overrides(self.to_dict(), assignments))


def _gains(ct: dict, m: int) -> tuple[tuple[float, ...], ...]:
    """The gains [k_0, k_1] per output from k (the general table) or k1, k0, each row Hurwitz."""
    if "k" in ct:
        if "k1" in ct or "k0" in ct:
            raise ScenarioError("controller: give k (general table) or k1/k0, not both")
        rows = ct["k"]
        if not isinstance(rows, list) or len(rows) != m or not all(isinstance(r, list) for r in rows):
            raise ScenarioError(f"controller.k: expected {m} lists [k_0, ..., k_(r-1)], one per output")
        gains = tuple(tuple(number(f"controller.k[{i}][{j}]", v) for j, v in enumerate(row)) for i, row in enumerate(rows))
    else:
        k1 = per_output("controller.k1", ct.get("k1", CONTROLLER["k1"].default), m, positive=False)
        k0 = per_output("controller.k0", ct.get("k0", CONTROLLER["k0"].default), m, positive=False)
        gains = tuple((b, a) for a, b in zip(k1, k0))
    for i, row in enumerate(gains):
        if len(row) != 2:
            raise ScenarioError(f"controller.k[{i}]: the aircraft outputs have relative degree 2, so 2 gains [k_0, k_1]; got {len(row)}")
        try:
            check_hurwitz(row, f"controller gains of output {i} [k_0, k_1]")
        except ControllerError as exc:
            raise ScenarioError(str(exc)) from None
    return gains


def _weights(ct: dict, scalar: str, listed: str, m: int) -> tuple[float, ...]:
    """Q or R's diagonal from `scalar` (x I) or `listed` (the diagonal), every entry > 0."""
    if scalar in ct and listed in ct:
        raise ScenarioError(f"controller: give {scalar} or {listed}, not both")
    if listed in ct:
        if not isinstance(ct[listed], list):
            raise ScenarioError(f"controller.{listed}: expected a list of {m} positive numbers (a diagonal)")
        weights = per_output(f"controller.{listed}", ct[listed], m, positive=False)
    else:
        weights = per_output(f"controller.{scalar}", ct.get(scalar, CONTROLLER[scalar].default), m, positive=False)
    for i, w in enumerate(weights):
        if not w > 0:
            raise ScenarioError(f"controller.{listed if listed in ct else scalar}: must be positive definite "
                                f"(every diagonal entry > 0), entry {i} is {w}")
    return weights


def history_row_bytes(m: int, measured: int = 0) -> int:
    """Bytes of one history row (runs.result.history_columns): time, states, air data, controls, the command
    and error of each of m outputs, and `measured` sensor columns, 8 bytes each."""
    return 8 * (1 + len(STATE_NAMES) + len(AIR_DATA_FIELDS) + len(CONTROL_NAMES) + 2 * m + measured)


def measured_columns(sensors: Mapping[str, Any], scheduled: bool) -> tuple[str, ...]:
    """The measured signals a run with [sensors] logs (none with perfect sensors): the seven states, and V and
    qbar when the law is scheduled on them."""
    if not sensors:
        return ()
    return STATE_NAMES + (("V", "qbar") if scheduled else ())


def _timing(timing: TimingSpec, duration_s: float, m: int, measured: int = 0) -> TimingSpec:
    """The timing rules: whole plant steps per period and whole periods, and the caps on plant steps and history."""
    try:
        n_sub = steps_per_period(timing.control_dt_s, timing.plant_dt_s)
        periods = periods_in(duration_s, timing.control_dt_s)
    except TimingError as exc:
        raise ScenarioError(str(exc)) from None
    if periods * n_sub > timing.max_plant_steps:
        raise ScenarioError(f"duration_s={duration_s} at timing.plant_dt_s={timing.plant_dt_s} is {count_text(periods * n_sub)} "
                            f"plant steps, past the cap of {timing.max_plant_steps:,}; raise timing.max_plant_steps to allow it")
    history_mb = (periods + 1) * history_row_bytes(m, measured) / 2**20
    if history_mb > timing.max_history_mb:
        raise ScenarioError(f"duration_s={duration_s} at timing.control_dt_s={timing.control_dt_s} logs {count_text(periods + 1)} rows "
                            f"({history_mb:,.0f} MiB of history), past the cap of {timing.max_history_mb:,} MiB; raise "
                            "timing.max_history_mb to allow it")
    return timing


def parse_scenario(raw: Mapping[str, Any]) -> Scenario:
    """Validate raw TOML data and fill in defaults."""
    top = TOP.read(raw)
    m = len(top["outputs"])
    plant = PLANT.read(raw.get("plant", {}))
    check_models(PLANT, plant, plant["model"])

    ct = raw.get("controller", {})
    controller = ControllerSpec(**CONTROLLER.read(ct), q=_weights(ct, "q0", "q", m), r=_weights(ct, "r0", "r", m),
                                k=_gains(ct, m))
    command = CommandSpec(**COMMAND.read(raw.get("command", {}), {"m": m}))
    initial = INITIAL.read(raw.get("initial", {}))
    given = raw.get("sensors", {})
    sensors = ({} if isinstance(given, Mapping) and not given else  # perfect sensors: nothing to read (a fifth of a parse)
               {k: v for k, v in SENSORS.read(given, {"scheduled": controller.scheduled}).items() if v})
    analysis = _analysis(raw.get("analysis", {}), plant["model"])
    extra = (len(measured_columns(sensors, controller.scheduled)) + 3 * (plant["model"] in SURFACE_PLANTS)
             + 3 * analysis.certificate)  # the measured signals, the surface positions, the certificate
    timing = _timing(TimingSpec(**TIMING.read(raw.get("timing", {}))), top["duration_s"], m, extra)
    if plant["gust"]:
        periods = plant["gust"]["start_s"] / timing.control_dt_s
        if abs(periods - round(periods)) > 1e-9 * max(1.0, periods):
            raise ScenarioError(f"plant.gust.start_s: {plant['gust']['start_s']} s is not a whole number of controller "
                                f"periods (timing.control_dt_s = {timing.control_dt_s})")
    tracking = _tracking(TrackingSpec(**TRACKING.read(raw.get("tracking", {}))), top["duration_s"])
    return Scenario(**top, plant=PlantSpec(**plant), controller=controller, command=command, initial=initial,
                    timing=timing, tracking=tracking,
                    reference=REFERENCE.read(raw.get("reference", {}), {"m": m}), sensors=sensors, analysis=analysis)


def _tracking(tracking: TrackingSpec, duration_s: float) -> TrackingSpec:
    """The tracking rule, refused where a from_s set away from its default is at or past the run's end: the rule
    would never apply (the default 1 s is let be on a shorter run, as the shortest runs of a study or a test)."""
    if tracking.from_s != TRACKING["from_s"].default and tracking.from_s >= duration_s:
        raise ScenarioError(f"tracking.from_s: {tracking.from_s:g} s is at or past the run's end (duration_s = "
                            f"{duration_s:g} s), so the tracking rule would never apply; give a from_s below "
                            f"{duration_s:g} s")
    return tracking


#: the plant models whose histories may log surface positions beside the commands (runs.columns)
SURFACE_PLANTS = ("jsbsim-full", "jsbsim-aircraft")


def _analysis(raw: Any, model: str) -> AnalysisSpec:
    values = ANALYSIS.read(raw)
    check_models(ANALYSIS, values, model)
    return AnalysisSpec(**values)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return parse_scenario(read_toml_file(path, "scenario file", ScenarioError))
