"""The fixed-step closed loop: controller at period T_c (zero-order hold), plant at step dt (`sim.drivers` fly it).

One history row per controller step, from t = 0 to t = duration inclusive: the state read at
t_k, the command at t_k, and the control computed at t_k and held over [t_k, t_k + T_c).
A departure (non-finite state, |alpha| or |beta| past its limit, |theta| near 90 deg) or a
controller failure ends the run with a status, keeping the history up to that row.
"""

from __future__ import annotations

import time
from typing import Any, Mapping, Protocol, Sequence

import numpy as np

from ..aircraft.names import STATE_NAMES
from ..control.command import CommandGenerator
from ..control.law import ControllerSettings, OutputMap, ScheduledOutputMap
from ..jit import cache_dir
from ..plants.base import Plant
from ..plants.paper import PaperPlant
from ..runs.result import RunResult, history_columns
from ..timing import periods_in, steps_per_period
from ..user_cache import IN_MEMORY
from .departure import DepartureLimits, TrackingRule
from .drivers import run_compiled_law, run_python_law, uncompiled_plant
from .engines import EngineError, engine_setting
from .sensors import Sensors
from .steps import STOP_LAW, STOP_LAW_NEXT

__all__ = ["Simulation", "Controller", "EngineError", "engine_setting"]


class Controller(Protocol):
    """What the loop needs of a control law."""

    output_map: OutputMap
    settings: ControllerSettings
    period_s: float
    relative_degrees: tuple[int, ...]

    def reset(self) -> None:
        """Zero the internal (integral) states."""

    def update(self, x: Sequence[float], command: Sequence[Sequence[float]]) -> tuple[Sequence[float], Sequence[float]]:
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
        return history_columns(self.controller.output_map.names, self.sensors.measured if self.sensors else (),
                               bool(getattr(self.plant, "logs_surfaces", False)))

    def run(self, x0: Sequence[float], name: str = "run", scenario: Mapping[str, Any] | None = None,
            engine: str = "auto") -> RunResult:
        """Fly from state `x0` and return the logged result (status 'ok' or why it stopped).

        engine: "compiled" (the default of "auto"), or "python" (the loop driven from Python: the same compiled
        steps, the same history bit for bit, slower); JSB_NPC_ENGINE sets what "auto" means. A law the compiled
        step does not cover is called from Python whatever the engine (`engine_reason` says why). The result's
        meta records the engine, the reason, the plant's node access and the input-delay handling flown.
        """
        asked = engine_setting(engine)
        started = time.perf_counter()
        self.controller.reset()
        period = self.controller.period_s
        times = np.arange(self.n_periods + 1) * period
        commands = self.command.evaluate(times, max(self.controller.relative_degrees))
        history = np.full((self.n_periods + 1, len(self.columns())), np.nan)
        reason = self._uncompiled()
        if reason:
            rows, status, detail = run_python_law(self, x0, commands.tolist(), history)
            meta = {"engine": "python", "engine_reason": f"the compiled loop does not cover {reason}",
                    "node_access": "none" if isinstance(self.plant, PaperPlant) else "handles", "plant_steps": "python"}
            delay = getattr(self.plant, "input_delay", None)
            if delay is not None:
                meta["input_delay"] = "refresh" if delay == "predict" else delay
            if delay == "predict":
                meta["input_delay_reason"] = "input_delay = predict with a law called from Python flies refresh"
        else:
            rows, code, how = run_compiled_law(self, x0, commands, history, asked)
            status, detail = self._status(code, rows, history)
            meta = {"engine": asked, "engine_reason": "asked for" if engine != "auto" else "the default", **how}
            if "compiled_s" in how:
                meta["cache"] = str(cache_dir()) if cache_dir() else IN_MEMORY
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

    def _uncompiled(self) -> str:
        """'' where the compiled steps fly this loop, else why the law or the plant is called from Python."""
        controller = self.controller
        if not hasattr(controller, "compiled"):
            return f"a law of its own ({type(controller).__name__})"
        if controller.compiled is None:
            return controller.uncompiled_reason or "a controller whose compiled law is switched off"
        return uncompiled_plant(self.plant)

    def _status(self, code: int, rows: int, history: np.ndarray) -> tuple[str, str]:
        """Status and detail of a stop code of `sim.steps`."""
        if code == 0:
            return "ok", ""
        t = (rows - 1) * self.controller.period_s
        if code in (STOP_LAW, STOP_LAW_NEXT):
            return "controller_failed", f"t = {t:.3f} s: {self.controller.settings.law} law: D(x) is singular at this state"
        x = tuple(history[rows - 1, 1: 1 + len(STATE_NAMES)])
        return "diverged", f"t = {t:.3f} s: {self.departure.violation(x)}"
