"""The fixed-step closed loop: controller at period T_c (zero-order hold), plant at step dt.

One history row per controller step, from t = 0 to t = duration inclusive: the state read at
t_k, the command at t_k, and the control computed at t_k and held over [t_k, t_k + T_c).
A departure (non-finite state, |alpha| or |beta| past its limit, |theta| near 90 deg) or a
controller failure ends the run with a status, keeping the history up to that row.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .command import CommandGenerator
from .controller import ControllerError, PredictiveController
from .plants.base import AIR_DATA_NAMES, Plant
from .model import CONTROL_NAMES, STATE_NAMES
from .results import SimulationResult

__all__ = ["Simulation", "DepartureLimits", "TimingError", "steps_per_period"]


class TimingError(ValueError):
    """Controller period not a whole multiple of the plant step, or a bad duration."""


@dataclass(frozen=True)
class DepartureLimits:
    """A run is declared diverged past these (rad)."""

    alpha_rad: float = math.radians(60.0)
    beta_rad: float = math.radians(30.0)
    theta_rad: float = math.radians(85.0)

    def violation(self, x: Sequence[float]) -> str:
        """'' if x is inside the limits, else a short reason."""
        if not math.isfinite(sum(x)):  # a NaN or an infinity anywhere propagates into the sum
            return "non-finite state"
        if abs(x[3]) > self.alpha_rad:
            return f"|alpha| = {math.degrees(abs(x[3])):.1f} deg beyond {math.degrees(self.alpha_rad):.1f} deg"
        if abs(x[4]) > self.beta_rad:
            return f"|beta| = {math.degrees(abs(x[4])):.1f} deg beyond {math.degrees(self.beta_rad):.1f} deg"
        if abs(x[6]) > self.theta_rad:
            return f"|theta| = {math.degrees(abs(x[6])):.1f} deg beyond {math.degrees(self.theta_rad):.1f} deg"
        return ""


def steps_per_period(control_dt_s: float, plant_dt_s: float) -> int:
    """Plant steps per controller period; TimingError unless it is a whole number >= 1."""
    if not (plant_dt_s > 0.0 and control_dt_s > 0.0):
        raise TimingError(f"timing: plant_dt_s={plant_dt_s} and control_dt_s={control_dt_s} must be positive")
    ratio = control_dt_s / plant_dt_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise TimingError(
            f"timing.control_dt_s={control_dt_s} is not a whole multiple of timing.plant_dt_s={plant_dt_s} "
            f"(ratio {ratio:.6g}); allowed: control_dt_s = n * plant_dt_s, n = 1, 2, ..."
        )
    return n


class Simulation:
    """Closed loop of `plant`, `controller` and `command` over `duration_s`."""

    def __init__(self, plant: Plant, controller: PredictiveController, command: CommandGenerator,
                 duration_s: float, departure: DepartureLimits = DepartureLimits()) -> None:
        self.plant = plant
        self.controller = controller
        self.command = command
        self.n_sub = steps_per_period(controller.period_s, plant.dt_s)
        n = duration_s / controller.period_s
        self.n_periods = round(n)
        if self.n_periods < 1 or abs(n - self.n_periods) > 1e-9 * max(1.0, n):
            raise TimingError(f"duration_s={duration_s} must be a positive whole multiple of control_dt_s={controller.period_s}")
        self.departure = departure

    def columns(self) -> list[str]:
        """Internal column names (SI-like units: rad, rad/s, s)."""
        outputs = self.controller.output_map.names
        return (["t"] + list(STATE_NAMES) + list(AIR_DATA_NAMES) + list(CONTROL_NAMES)
                + [f"{o}_cmd" for o in outputs] + [f"{o}_err" for o in outputs])

    def run(self, x0: Sequence[float], **meta) -> SimulationResult:
        """Fly from state `x0` and return the logged result (status 'ok' or why it stopped)."""
        started = time.perf_counter()
        plant, controller = self.plant, self.controller
        controller.reset()
        plant.reset(x0)
        period = controller.period_s
        times = np.arange(self.n_periods + 1) * period
        commands = self.command.evaluate(times, max(controller.r)).tolist()
        columns = self.columns()
        history = np.full((self.n_periods + 1, len(columns)), np.nan)
        status, detail, rows = "ok", "", 0
        n_sub, departure = self.n_sub, self.departure
        schedule = getattr(controller.output_map, "update_air_data", None)
        for k in range(self.n_periods + 1):
            x = plant.state()
            reason = departure.violation(x)
            if reason:
                history[k, : 1 + len(x)] = (k * period, *x)
                status, detail, rows = "diverged", f"t = {k * period:.3f} s: {reason}", k + 1
                break
            command = commands[k]
            air = plant.air_data()
            if schedule is not None:
                schedule(air[0], air[1])
            try:
                u, e = controller.update(x, command)
            except ControllerError as exc:
                history[k, : 1 + len(x)] = (k * period, *x)
                status, detail, rows = "controller_failed", f"t = {k * period:.3f} s: {exc}", k + 1
                break
            history[k] = (k * period, *x, *air, *u, *[c[0] for c in command], *e)
            rows = k + 1
            if k < self.n_periods:
                plant.step(u, n_sub)
        wall = time.perf_counter() - started
        return SimulationResult(
            columns=columns,
            data=history[:rows],
            output_names=tuple(controller.output_map.names),
            plant_model=plant.model_name,
            status=status,
            detail=detail,
            wall_s=wall,
            control_limits=controller.settings.limits,
            **meta,
        )
