"""The fixed-step closed loop: controller at period T_c (zero-order hold), plant at step dt.

One history row per controller step, from t = 0 to t = duration inclusive: the state read at
t_k, the command at t_k, and the control computed at t_k and held over [t_k, t_k + T_c).
A departure (non-finite state, |alpha| or |beta| past its limit, |theta| near 90 deg) or a
controller failure ends the run with a status, keeping the history up to that row.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any, Mapping, Protocol, Sequence

import numpy as np

from ..aircraft.model import STATE_NAMES, state_index
from ..control.command import CommandGenerator
from ..control.law import ControllerFailure, ControllerSettings, OutputMap, ScheduledOutputMap
from ..plants.base import Plant
from ..runs.result import RunResult, history_columns
from ..timing import periods_in, steps_per_period
from .departure import DepartureLimits, TrackingRule
from .sensors import Sensors

__all__ = ["Simulation", "Controller", "KERNEL_MIN_STEPS"]

#: a run of fewer plant steps, in a process that has not loaded the compiled kernel, flies the reference loop:
#: loading the kernel costs about 1 s, and it saves about 15 us per step against the reference
KERNEL_MIN_STEPS = 100_000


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
                 departure: DepartureLimits, tracking: TrackingRule | None = None, sensors: Sensors | None = None) -> None:
        self.plant = plant
        self.controller = controller
        self.command = command
        self.n_sub = steps_per_period(controller.period_s, plant.dt_s)
        self.n_periods = periods_in(duration_s, controller.period_s)
        self.departure = departure
        self.tracking = tracking
        #: sensor models between the plant and the law (None: the law reads the true state)
        self.sensors = sensors
        #: a scheduled design model is told the measured V and qbar before each update
        self.scheduled = isinstance(controller.output_map, ScheduledOutputMap)

    def columns(self) -> tuple[str, ...]:
        return history_columns(self.controller.output_map.names, self.sensors.measured if self.sensors else ())

    def run(self, x0: Sequence[float], name: str = "run", scenario: Mapping[str, Any] | None = None,
            engine: str = "auto") -> RunResult:
        """Fly from state `x0` and return the logged result (status 'ok' or why it stopped).

        engine: "auto" (the compiled kernel where it covers the configuration, else the reference), "kernel",
        or "reference" (the readable loop below, the oracle of the kernel's tests). The environment variable
        JSB_NPC_ENGINE=reference makes "auto" mean "reference" (for a user who wants the readable path).
        """
        from .compiled import run_kernel, supports

        if engine == "auto":
            engine = os.environ.get("JSB_NPC_ENGINE", "auto")
        if engine not in ("auto", "kernel", "reference"):
            raise ValueError(f"engine {engine!r}: allowed auto, kernel, reference")
        reason = "asked for" if engine == "reference" else ""
        if (engine == "auto" and "jsb_npc.control.kernel" not in sys.modules
                and self.n_periods * self.n_sub < KERNEL_MIN_STEPS):
            # loading the compiled kernel (about 1 s) would cost this run more than it saves
            engine, reason = "reference", f"a run of under {KERNEL_MIN_STEPS:,} steps, the kernel not loaded"

        started = time.perf_counter()
        reason = reason or supports(self)
        if engine == "kernel" and reason:
            raise ValueError(f"the compiled kernel does not cover {reason}")
        self.controller.reset()
        period = self.controller.period_s
        times = np.arange(self.n_periods + 1) * period
        commands = self.command.evaluate(times, max(self.controller.relative_degrees))
        history = np.full((self.n_periods + 1, len(self.columns())), np.nan)
        if reason:
            rows, status, detail = self._run_reference(x0, commands.tolist(), history)
            meta = {"engine": "reference", "engine_reason": reason}
        else:
            rows, code, compiling = run_kernel(self, x0, commands, history)
            status, detail = self._status(code, rows, history)
            meta = {"engine": "kernel"}
            if compiling:
                from ..control.kernel import kernel_cache_dir

                meta.update(kernel_compiled_s=round(compiling, 2), kernel_cache=str(kernel_cache_dir()))
        m = len(self.controller.output_map.names)
        if status == "ok" and self.tracking is not None:
            first = self.columns().index(f"{self.controller.output_map.names[0]}_err")
            verdict = self.tracking.verdict(history[:rows, 0], history[:rows, first: first + m],
                                            self.controller.output_map.names)
            if verdict:
                status, detail = "tracking_lost", verdict
        return RunResult(
            columns=self.columns(),
            data=history[:rows],
            output_names=tuple(self.controller.output_map.names),
            plant_model=self.plant.model_name,
            status=status,
            detail=detail,
            wall_s=time.perf_counter() - started,
            name=name,
            scenario=dict(scenario or {}),
            control_limits=self.controller.settings.limits,
            meta=meta,
        )

    def _status(self, code: int, rows: int, history: np.ndarray) -> tuple[str, str]:
        """Status and detail of the kernel's stop code, in the reference loop's words."""
        if code == 0:
            return "ok", ""
        t = (rows - 1) * self.controller.period_s
        if code == 2:
            return "controller_failed", f"t = {t:.3f} s: {self.controller.settings.law} law: D(x) is singular at this state"
        x = tuple(history[rows - 1, 1: 1 + len(STATE_NAMES)])
        return "diverged", f"t = {t:.3f} s: {self.departure.violation(x)}"

    def _run_reference(self, x0: Sequence[float], commands: list, history: np.ndarray) -> tuple[int, str, str]:
        """The readable loop: (rows, status, detail)."""
        plant, controller = self.plant, self.controller
        plant.reset(x0)
        period = controller.period_s
        status, detail, rows = "ok", "", 0
        n_sub, departure = self.n_sub, self.departure
        update_air_data = controller.output_map.update_air_data if self.scheduled else None
        n_x = len(STATE_NAMES)
        sensors = self.sensors
        if sensors is not None:
            sensors.reset(self.n_periods + 1)
            outputs = [state_index(o) for o in controller.output_map.names]
        for k in range(self.n_periods + 1):
            x = plant.state()
            reason = departure.violation(x)
            if reason:
                history[k, : 1 + n_x] = (k * period, *x)
                status, detail, rows = "diverged", f"t = {k * period:.3f} s: {reason}", k + 1
                break
            command = commands[k]
            air = plant.air_data()
            read_x, read_V, read_qbar = x, air.V_fps, air.qbar_psf
            if sensors is not None:  # the law reads the measured signals; the history keeps the true ones too
                measured = sensors.measure(k, x, air.V_fps, air.qbar_psf)
                read_x, (read_V, read_qbar) = tuple(measured[:n_x].tolist()), measured[n_x:].tolist()
            if update_air_data is not None:
                update_air_data(read_V, read_qbar)
            try:
                u, e = controller.update(read_x, command)
            except (ControllerFailure, ArithmeticError) as exc:  # singular D, or an overflow in the law
                history[k, : 1 + n_x] = (k * period, *x)
                status, detail, rows = "controller_failed", f"t = {k * period:.3f} s: {exc}", k + 1
                break
            if sensors is None:
                history[k] = (k * period, *x, *air, *u, *[c[0] for c in command], *e)
            else:  # the logged error is the true one (the law's e is of the measured outputs)
                true_e = [x[i] - c[0] for i, c in zip(outputs, command)]
                history[k] = (k * period, *x, *air, *u, *[c[0] for c in command], *true_e,
                              *sensors.logged(measured))
            rows = k + 1
            if k < self.n_periods:
                try:
                    plant.step(u, n_sub)
                except (ArithmeticError, ValueError) as exc:  # the plant's arithmetic blew up (math domain)
                    status, detail = "diverged", f"t = {(k + 1) * period:.3f} s: {type(exc).__name__} in the plant"
                    break
        return rows, status, detail
