"""The fixed-step closed loop: controller at period T_c (zero-order hold), plant at step dt.

One history row per controller step, from t = 0 to t = duration inclusive: the state read at
t_k, the command at t_k, and the control computed at t_k and held over [t_k, t_k + T_c).
A departure (non-finite state, |alpha| or |beta| past its limit, |theta| near 90 deg) or a
controller failure ends the run with a status, keeping the history up to that row.
"""

from __future__ import annotations

import time
from typing import Any, Mapping, Protocol, Sequence

import numpy as np

from ..aircraft.model import STATE_NAMES
from ..control.command import CommandGenerator
from ..control.law import ControllerFailure, ControllerSettings, OutputMap, ScheduledOutputMap
from ..plants.base import Plant
from ..runs.result import RunResult, history_columns
from ..timing import periods_in, steps_per_period
from .departure import DepartureLimits, TrackingRule

__all__ = ["Simulation", "Controller"]


class Controller(Protocol):
    """What the loop needs of a control law."""

    output_map: OutputMap
    settings: ControllerSettings
    period_s: float
    relative_degrees: tuple[int, ...]

    def reset(self) -> None:
        """Zero the internal (integral) states."""

    def update(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> tuple[list[float], list[float]]:
        """(u, e) at state x and command derivatives; advances the internal states one period."""


class Simulation:
    """Closed loop of `plant`, `controller` and `command` over `duration_s`."""

    def __init__(self, plant: Plant, controller: Controller, command: CommandGenerator, duration_s: float,
                 departure: DepartureLimits, tracking: TrackingRule | None = None) -> None:
        self.plant = plant
        self.controller = controller
        self.command = command
        self.n_sub = steps_per_period(controller.period_s, plant.dt_s)
        self.n_periods = periods_in(duration_s, controller.period_s)
        self.departure = departure
        self.tracking = tracking
        #: a scheduled design model is told the measured V and qbar before each update
        self.scheduled = isinstance(controller.output_map, ScheduledOutputMap)

    def columns(self) -> tuple[str, ...]:
        return history_columns(self.controller.output_map.names)

    def run(self, x0: Sequence[float], name: str = "run", scenario: Mapping[str, Any] | None = None) -> RunResult:
        """Fly from state `x0` and return the logged result (status 'ok' or why it stopped)."""
        started = time.perf_counter()
        plant, controller = self.plant, self.controller
        controller.reset()
        plant.reset(x0)
        period = controller.period_s
        times = np.arange(self.n_periods + 1) * period
        commands = self.command.evaluate(times, max(controller.relative_degrees)).tolist()
        columns = self.columns()
        history = np.full((self.n_periods + 1, len(columns)), np.nan)
        status, detail, rows = "ok", "", 0
        n_sub, departure = self.n_sub, self.departure
        update_air_data = controller.output_map.update_air_data if self.scheduled else None
        n_x = len(STATE_NAMES)
        for k in range(self.n_periods + 1):
            x = plant.state()
            reason = departure.violation(x)
            if reason:
                history[k, : 1 + n_x] = (k * period, *x)
                status, detail, rows = "diverged", f"t = {k * period:.3f} s: {reason}", k + 1
                break
            command = commands[k]
            air = plant.air_data()
            if update_air_data is not None:
                update_air_data(air.V_fps, air.qbar_psf)
            try:
                u, e = controller.update(x, command)
            except (ControllerFailure, ArithmeticError) as exc:  # singular D, or an overflow in the law
                history[k, : 1 + n_x] = (k * period, *x)
                status, detail, rows = "controller_failed", f"t = {k * period:.3f} s: {exc}", k + 1
                break
            history[k] = (k * period, *x, *air, *u, *[c[0] for c in command], *e)
            rows = k + 1
            if k < self.n_periods:
                try:
                    plant.step(u, n_sub)
                except ArithmeticError as exc:  # the plant's arithmetic blew up: the next state is not finite
                    status, detail = "diverged", f"t = {(k + 1) * period:.3f} s: {type(exc).__name__} in the plant"
                    break
        if status == "ok" and self.tracking is not None:
            m = len(controller.output_map.names)
            reason = self.tracking.verdict(history[:rows, 0], history[:rows, -m:], controller.output_map.names)
            if reason:
                status, detail = "tracking_lost", reason
        return RunResult(
            columns=columns,
            data=history[:rows],
            output_names=tuple(controller.output_map.names),
            plant_model=plant.model_name,
            status=status,
            detail=detail,
            wall_s=time.perf_counter() - started,
            name=name,
            scenario=dict(scenario or {}),
            control_limits=controller.settings.limits,
        )
