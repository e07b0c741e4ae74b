"""Scenario files (TOML): loading, strict validation, `--set` overrides and the resolved form.

Every key is checked: an unknown key, a wrong type or a bad value raises ScenarioError with a
one-line message naming the key and what is allowed. `Scenario.to_dict()` is the resolved
scenario (every default filled in, Q, R and gains in their general form); loading it again
gives the same Scenario, so a saved `scenario.toml` reproduces its run bit for bit.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from .controller import ControllerError, LAWS, LIMIT_MODES, check_hurwitz
from .model import CONTROL_NAMES, OUTPUT_NAMES

__all__ = [
    "Scenario", "PlantSpec", "ControllerSpec", "CommandSpec", "TimingSpec", "ScenarioError",
    "PLANT_MODELS", "INITIAL_KEYS", "THROTTLE_POLICIES", "parse_scenario", "load_scenario", "apply_overrides",
]

PLANT_MODELS = ("paper", "jsbsim", "jsbsim-full")
KINEMATICS = ("jsbsim", "paper")
INITIAL_KEYS = ("p_dps", "q_dps", "r_dps", "alpha_deg", "beta_deg", "phi_deg", "theta_deg")
_TOP_KEYS = ("name", "description", "duration_s", "outputs", "plant", "controller", "command", "initial",
             "timing", "reference")
_PLANT_KEYS = ("model", "flight_condition", "kinematics", "departure_alpha_deg", "departure_beta_deg",
               "departure_theta_deg", "throttle", "speed_offset_pct", "stall", "actuator_limits_deg",
               "actuator_rates_dps")
THROTTLE_POLICIES = ("trim", "idle", "full", "speed-hold")
#: [plant] keys that only the full-nonlinear aircraft uses
_FULL_ONLY = ("throttle", "speed_offset_pct", "stall", "actuator_limits_deg", "actuator_rates_dps")
_CONTROLLER_KEYS = ("flight_condition", "law", "h", "q0", "q", "r0", "r", "k1", "k0", "k", "limits_deg",
                    "limit_mode", "scheduled")
_COMMAND_KEYS = ("lambda_c", "schedule", "order")
_TIMING_KEYS = ("plant_dt_s", "control_dt_s")
_REFERENCE_KEYS = ("e_max_deg", "u_max_deg", "source")


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the key and what is allowed."""


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _number(key: str, value: Any, positive: bool = False, nonnegative: bool = False) -> float:
    if not _is_number(value):
        raise ScenarioError(f"{key}: expected a number, got {value!r}")
    if positive and not value > 0:
        raise ScenarioError(f"{key}: must be positive, got {value!r}")
    if nonnegative and value < 0:
        raise ScenarioError(f"{key}: must be >= 0, got {value!r}")
    return float(value)


def _string(key: str, value: Any, allowed: Sequence[str] | None = None) -> str:
    if not isinstance(value, str):
        raise ScenarioError(f"{key}: expected a string, got {value!r}")
    if allowed is not None and value not in allowed:
        raise ScenarioError(f"{key}: {value!r} is not allowed; allowed: {', '.join(allowed)}")
    return value


def _table(key: str, value: Any, allowed: Sequence[str]) -> dict:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{key}: expected a table, got {value!r}")
    for k in value:
        if k not in allowed:
            where = f"{key}.{k}" if key else k
            raise ScenarioError(f"unknown key {where!r}; allowed here: {', '.join(allowed)}")
    return dict(value)


def _per_output(key: str, value: Any, m: int, positive: bool = True) -> tuple[float, ...]:
    """A scalar (same for every output) or a list of m numbers."""
    if isinstance(value, list):
        if len(value) != m:
            raise ScenarioError(f"{key}: expected {m} values (one per output), got {len(value)}")
        return tuple(_number(f"{key}[{i}]", v, positive=positive) for i, v in enumerate(value))
    return (_number(key, value, positive=positive),) * m


def _exclusive(table: dict, key: str, a: str, b: str) -> None:
    if a in table and b in table:
        raise ScenarioError(f"{key}: give {a} or {b}, not both")


@dataclass(frozen=True)
class PlantSpec:
    """[plant]: which plant, at which flight condition, with which departure limits (deg)."""

    model: str = "paper"
    flight_condition: str = "FC2"
    kinematics: str = "jsbsim"
    departure_alpha_deg: float = 60.0
    departure_beta_deg: float = 30.0
    departure_theta_deg: float = 85.0
    throttle: str = "trim"
    speed_offset_pct: float = 0.0
    stall: bool = False
    actuator_limits_deg: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    actuator_rates_dps: Mapping[str, float] = field(default_factory=dict)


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
    """[timing]: plant step and controller period (s)."""

    plant_dt_s: float = 0.001
    control_dt_s: float = 0.001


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
    reference: Mapping[str, Any] = field(default_factory=dict)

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
        }
        if self.reference:
            data["reference"] = dict(self.reference)
        return data

    def _plant_dict(self) -> dict[str, Any]:
        plant = {k: v for k, v in vars(self.plant).items() if k not in ("actuator_limits_deg", "actuator_rates_dps")}
        if self.plant.actuator_limits_deg:
            plant["actuator_limits_deg"] = {k: list(v) for k, v in self.plant.actuator_limits_deg.items()}
        if self.plant.actuator_rates_dps:
            plant["actuator_rates_dps"] = dict(self.plant.actuator_rates_dps)
        return plant

    def with_overrides(self, assignments: Sequence[str]) -> "Scenario":
        """A new scenario with `section.key=value` assignments applied (values parsed as TOML)."""
        return parse_scenario(apply_overrides(self.to_dict(), assignments))


def _parse_limits(value: Any, where: str = "controller.limits_deg") -> dict[str, tuple[float, float]]:
    table = _table(where, value, CONTROL_NAMES)
    limits = {}
    for name, bound in table.items():
        key = f"{where}.{name}"
        if _is_number(bound):
            limits[name] = (-_number(key, bound, positive=True), float(bound))
        elif isinstance(bound, list) and len(bound) == 2:
            low, high = (_number(f"{key}[{i}]", v) for i, v in enumerate(bound))
            if not low < high:
                raise ScenarioError(f"{key}: low {low} must be below high {high}")
            limits[name] = (low, high)
        else:
            raise ScenarioError(f"{key}: expected a positive number (symmetric) or [low, high] in deg, got {bound!r}")
    return {name: limits[name] for name in CONTROL_NAMES if name in limits}


def _boolean(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(f"{key}: expected true or false, got {value!r}")
    return value


def _parse_rates(value: Any) -> dict[str, float]:
    table = _table("plant.actuator_rates_dps", value, CONTROL_NAMES)
    return {name: _number(f"plant.actuator_rates_dps.{name}", table[name], positive=True)
            for name in CONTROL_NAMES if name in table}


def _parse_plant(pt: dict) -> PlantSpec:
    default = PlantSpec()
    plant = PlantSpec(
        model=_string("plant.model", pt.get("model", default.model), PLANT_MODELS),
        flight_condition=_string("plant.flight_condition", pt.get("flight_condition", default.flight_condition)),
        kinematics=_string("plant.kinematics", pt.get("kinematics", default.kinematics), KINEMATICS),
        **{k: _number(f"plant.{k}", pt.get(k, getattr(default, k)), positive=True)
           for k in ("departure_alpha_deg", "departure_beta_deg", "departure_theta_deg")},
        throttle=_string("plant.throttle", pt.get("throttle", default.throttle), THROTTLE_POLICIES),
        speed_offset_pct=_number("plant.speed_offset_pct", pt.get("speed_offset_pct", 0.0)),
        stall=_boolean("plant.stall", pt.get("stall", False)),
        actuator_limits_deg=_parse_limits(pt.get("actuator_limits_deg", {}), "plant.actuator_limits_deg"),
        actuator_rates_dps=_parse_rates(pt.get("actuator_rates_dps", {})),
    )
    if not -50.0 < plant.speed_offset_pct < 100.0:
        raise ScenarioError(f"plant.speed_offset_pct: {plant.speed_offset_pct} outside -50..100 %")
    if plant.model != "jsbsim-full":
        used = [k for k in _FULL_ONLY if getattr(plant, k) != getattr(default, k)]
        if used:
            raise ScenarioError(f"plant.{used[0]}: applies to model 'jsbsim-full' only (model is {plant.model!r})")
    if plant.model == "jsbsim-full" and plant.kinematics != "jsbsim":
        raise ScenarioError(f"plant.kinematics: applies to model 'jsbsim' only (model is {plant.model!r})")
    return plant


def _parse_gains(table: dict, m: int) -> tuple[tuple[float, ...], ...]:
    if "k" in table:
        if "k1" in table or "k0" in table:
            raise ScenarioError("controller: give k (general table) or k1/k0, not both")
        rows = table["k"]
        if not isinstance(rows, list) or len(rows) != m or not all(isinstance(r, list) for r in rows):
            raise ScenarioError(f"controller.k: expected {m} lists [k_0, ..., k_(r-1)], one per output")
        gains = tuple(tuple(_number(f"controller.k[{i}][{j}]", v) for j, v in enumerate(row)) for i, row in enumerate(rows))
    else:
        k1 = _per_output("controller.k1", table.get("k1", 10.0), m, positive=False)
        k0 = _per_output("controller.k0", table.get("k0", 5.0), m, positive=False)
        gains = tuple((b, a) for a, b in zip(k1, k0))
    for i, row in enumerate(gains):
        if len(row) != 2:
            raise ScenarioError(f"controller.k[{i}]: the aircraft outputs have relative degree 2, so 2 gains [k_0, k_1]; got {len(row)}")
        try:
            check_hurwitz(row, f"controller gains of output {i} [k_0, k_1]")
        except ControllerError as exc:
            raise ScenarioError(str(exc)) from None
    return gains


def _parse_weights(table: dict, scalar: str, listed: str, default: float, m: int) -> tuple[float, ...]:
    _exclusive(table, "controller", scalar, listed)
    if listed in table:
        if not isinstance(table[listed], list):
            raise ScenarioError(f"controller.{listed}: expected a list of {m} positive numbers (a diagonal)")
        weights = _per_output(f"controller.{listed}", table[listed], m, positive=False)
    else:
        weights = _per_output(f"controller.{scalar}", table.get(scalar, default), m, positive=False)
    for i, w in enumerate(weights):
        if not w > 0:
            raise ScenarioError(f"controller.{listed if listed in table else scalar}: must be positive definite "
                                f"(every diagonal entry > 0), entry {i} is {w}")
    return weights


def _parse_schedule(value: Any, m: int) -> tuple[tuple[float, tuple[float, ...]], ...]:
    if not isinstance(value, list) or not value:
        raise ScenarioError("command.schedule: expected a non-empty list of [t_start_s, [y*_1_deg, ...]]")
    schedule, last = [], -math.inf
    for i, entry in enumerate(value):
        key = f"command.schedule[{i}]"
        if not (isinstance(entry, list) and len(entry) == 2 and isinstance(entry[1], list)):
            raise ScenarioError(f"{key}: expected [t_start_s, [y*_1_deg, ...]], got {entry!r}")
        t = _number(f"{key} time", entry[0], nonnegative=True)
        if t <= last:
            raise ScenarioError(f"{key}: start times must increase, {t} follows {last}")
        last = t
        if len(entry[1]) != m:
            raise ScenarioError(f"{key}: expected {m} values (one per output), got {len(entry[1])}")
        schedule.append((t, tuple(_number(f"{key} value {j}", v) for j, v in enumerate(entry[1]))))
    return tuple(schedule)


def parse_scenario(raw: Mapping[str, Any]) -> Scenario:
    """Validate raw TOML data and fill in defaults."""
    raw = _table("", raw, _TOP_KEYS)
    if "name" not in raw:
        raise ScenarioError("name: missing; every scenario needs a name")
    name = _string("name", raw["name"])
    if not name or any(ch in name for ch in "/\\") or name.startswith("."):
        raise ScenarioError(f"name: {name!r} cannot name a folder; use letters, digits, '.', '-' or '_'")
    outputs = raw.get("outputs", ["theta", "beta", "phi"])
    if not isinstance(outputs, list):
        raise ScenarioError(f"outputs: expected a list of state names from {', '.join(OUTPUT_NAMES)}")
    outputs = tuple(_string(f"outputs[{i}]", o, OUTPUT_NAMES) for i, o in enumerate(outputs))
    if len(outputs) != len(CONTROL_NAMES) or len(set(outputs)) != len(outputs):
        raise ScenarioError(f"outputs: need {len(CONTROL_NAMES)} different names from {', '.join(OUTPUT_NAMES)}, got {list(outputs)}")
    m = len(outputs)

    plant = _parse_plant(_table("plant", raw.get("plant", {}), _PLANT_KEYS))

    ct = _table("controller", raw.get("controller", {}), _CONTROLLER_KEYS)
    controller = ControllerSpec(
        flight_condition=_string("controller.flight_condition", ct.get("flight_condition", "FC2")),
        law=_string("controller.law", ct.get("law", "predictive"), LAWS),
        h=_number("controller.h", ct.get("h", 0.1), positive=True),
        q=_parse_weights(ct, "q0", "q", 100.0, m),
        r=_parse_weights(ct, "r0", "r", 1.0, m),
        k=_parse_gains(ct, m),
        limits_deg=_parse_limits(ct.get("limits_deg", {})),
        limit_mode=_string("controller.limit_mode", ct.get("limit_mode", "clip"), LIMIT_MODES),
        scheduled=_boolean("controller.scheduled", ct.get("scheduled", False)),
    )

    cm = _table("command", raw.get("command", {}), _COMMAND_KEYS)
    if "schedule" not in cm:
        raise ScenarioError("command.schedule: missing; give [[t_start_s, [y*_1_deg, ...]], ...]")
    order = cm.get("order", 3)
    if not isinstance(order, int) or isinstance(order, bool) or not 2 <= order <= 6:
        raise ScenarioError(f"command.order: expected a whole number 2..6 (relative degree 2 needs >= 2), got {order!r}")
    command = CommandSpec(lambda_c=_number("command.lambda_c", cm.get("lambda_c", 3.5), positive=True),
                          schedule=_parse_schedule(cm["schedule"], m), order=order)

    it = _table("initial", raw.get("initial", {}), INITIAL_KEYS)
    initial = {k: _number(f"initial.{k}", v) for k, v in it.items()}

    tt = _table("timing", raw.get("timing", {}), _TIMING_KEYS)
    timing = TimingSpec(**{k: _number(f"timing.{k}", tt.get(k, 0.001), positive=True) for k in _TIMING_KEYS})

    rt = _table("reference", raw.get("reference", {}), _REFERENCE_KEYS)
    for key in ("e_max_deg", "u_max_deg"):
        if key in rt:
            _per_output(f"reference.{key}", rt[key], m, positive=False)
    return Scenario(
        name=name,
        description=_string("description", raw.get("description", "")),
        duration_s=_number("duration_s", raw.get("duration_s", 10.0), positive=True),
        outputs=outputs,
        plant=plant,
        controller=controller,
        command=command,
        initial=initial,
        timing=timing,
        reference=rt,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    path = Path(path)
    try:
        with open(path, "rb") as handle:
            raw = tomllib.load(handle)
    except FileNotFoundError:
        raise ScenarioError(f"scenario file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from None
    return parse_scenario(raw)


_EXCLUSIVE = {"q0": "q", "q": "q0", "r0": "r", "r": "r0", "k": ("k1", "k0"), "k1": ("k",), "k0": ("k",)}


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word is a string


def apply_overrides(raw: Mapping[str, Any], assignments: Sequence[str]) -> dict[str, Any]:
    """Apply `section.key=value` (or top-level `key=value`) assignments to a copy of `raw`.

    An assignment to one of an exclusive pair (q0/q, r0/r, k1,k0/k) removes the other.
    """
    data = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in raw.items()}
    for assignment in assignments:
        if "=" not in assignment:
            raise ScenarioError(f"--set {assignment!r}: expected key=value, e.g. controller.q0=10")
        path, text = assignment.split("=", 1)
        parts = path.strip().split(".")
        if len(parts) == 1:
            data[parts[0]] = _parse_value(text)
            continue
        if len(parts) != 2:
            raise ScenarioError(f"--set {assignment!r}: key must be 'key' or 'section.key'")
        section, key = parts
        if section not in _TOP_KEYS or section in ("name", "description", "duration_s", "outputs"):
            raise ScenarioError(f"--set {assignment!r}: unknown section {section!r}; allowed: plant, controller, "
                                "command, initial, timing, reference")
        table = data.setdefault(section, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"--set {assignment!r}: {section} is not a table")
        if section == "controller":
            others = _EXCLUSIVE.get(key, ())
            for other in ([others] if isinstance(others, str) else others):
                table.pop(other, None)
        table[key] = _parse_value(text)
    return data
