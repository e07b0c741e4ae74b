"""The drivers of the closed loop: they sequence the compiled steps of `sim.steps` on one run's arrays; the
arithmetic is all in those steps, so every driver gives the same history bit for bit.

- engine "compiled": the paper plant's whole loop in one compiled call; a JSBSim plant read and written from the
  compiled steps through its nodes' native addresses (`plants.native_nodes`), where they can be verified;
- engine "python": the paper plant's loop as Python (`paper_run.py_func`) calling the same compiled steps; a
  JSBSim plant read and written through the Python handles;
- a law the compiled step does not cover (`PredictiveController.uncompiled_reason`, a user's own controller)
  flies `run_python_law`: the same plant steps, departure rule and sensor models, the law called from Python.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from ..aircraft.model import STATE_NAMES, parameters, state_index
from ..control.law import ControllerFailure
from ..jit import DISABLED, compiled_count
from ..plants.jsbsim_aircraft import JSBSimAircraftPlant
from ..plants.jsbsim_full import FullJSBSimPlant
from ..plants.jsbsim_plant import JSBSimPlant, LoopIO, refresh_derivatives
from ..plants.native_nodes import FIRST_NODE, node_addresses
from ..plants.native_run import OwnedWriter, method_table, raised
from ..plants.paper import PaperPlant
from . import steps as S
from .layout import F_SIZE, N_SIGNALS, N_SURFACES

if TYPE_CHECKING:
    from .loop import Simulation

__all__ = ["RunArrays", "run_compiled_law", "run_python_law", "input_delay_flown", "uncompiled_plant"]

#: the plants whose steps sim.steps and the drivers fly (a subclass that changes step() is flown as it says)
_STEPS = {PaperPlant: PaperPlant.step, JSBSimPlant: JSBSimPlant.step, FullJSBSimPlant: FullJSBSimPlant.step,
          JSBSimAircraftPlant: JSBSimAircraftPlant.step}


def uncompiled_plant(plant) -> str:
    """'' where the compiled steps fly this plant, else why its own step() is called from Python."""
    known = next((base for base in type(plant).__mro__ if base in _STEPS), None)  # the nearest one
    if known is None or getattr(type(plant), "step", None) is not _STEPS[known]:
        return f"plant {type(plant).__name__} with a step() of its own"
    return ""


class RunArrays:
    """Every array of one run of the compiled law: the float state F and the int state J (`sim.layout`), with
    the law's settings, the design model, the departure limits and the sensor draws in place."""

    def __init__(self, simulation: "Simulation") -> None:
        controller = simulation.controller
        law, settings, model = controller.compiled, controller.settings, controller.output_map.model
        fc = model.fc
        sensors = simulation.sensors
        rows = simulation.n_periods + 1
        starts, values = law.zd_starts, law.zd_values
        schedule_at = F_SIZE + (2 * rows * N_SIGNALS if sensors is not None else 0)
        F = np.zeros(schedule_at + starts.size + values.size)
        if sensors is not None:
            sensors.reset(rows)  # the draws of the run's seed
            F[F_SIZE:F_SIZE + rows * N_SIGNALS] = sensors.draws.ravel()
            F[F_SIZE + rows * N_SIGNALS:schedule_at] = np.nan
            sensed = [len(sensors.measured), *sensors.delay, *sensors.logged_index]
        else:
            sensed = [-1]
        F[schedule_at:schedule_at + starts.size], F[schedule_at + starts.size:] = starts, values.ravel()
        F[S.ZQ:S.ZQ + law.zd_q.size] = law.zd_q
        departure = simulation.departure
        F[S.PERIOD], F[S.HORIZON] = controller.period_s, settings.h
        F[S.QDIAG:S.QDIAG + 3], F[S.K0:S.K0 + 3], F[S.K1:S.K1 + 3] = law.q, law.k0, law.k1
        F[S.LO:S.LO + 3], F[S.HI:S.HI + 3] = law.lo, law.hi
        F[S.LIM:S.LIM + 3] = departure.alpha_rad, departure.beta_rad, departure.theta_rad
        F[S.SCHED:S.SCHED + 4] = (1.0 if simulation.scheduled else 0.0, fc.qbar_psf, fc.V_fps, fc.g_fps2)
        F[S.DES:S.DES + S.N_DES] = model.parameters
        F[S.BASE:S.BASE + S.N_BASE] = parameters(fc)[:S.N_BASE]  # the design condition's own, which the schedule rescales
        F[S.MATRICES:S.MATRICES + 36].reshape(4, 3, 3)[S.M_R] = law.R
        self.F = F
        logs = bool(getattr(simulation.plant, "logs_surfaces", False))
        zd_index = [*law.zd_index, *[0] * (7 - law.zd_index.size)]
        self.head = np.array([*law.index, 0, law.decoupling, law.limit_mode, logs, len(law.combos),
                              law.zd_index.size, starts.size, schedule_at, *zd_index,
                              *law.combos.ravel(), *sensed], dtype=np.int64)
        self.J = self.head

    def with_nodes(self, table: np.ndarray | None) -> None:
        """J with the node table after its head (none: the driver reads and writes through the handles)."""
        self.J = np.concatenate([self.head, table if table is not None else np.zeros(0, dtype=np.int64)])


_ENTRY_POINTS: dict[tuple, object] = {}


def _direct(function, *args):
    """`function`'s compiled entry point for these arguments' types: calls skip numba's type dispatch (the types
    of every later call are the same). Kept per function and argument kinds (numba's typeof is slow)."""
    if DISABLED:
        return function
    kinds = tuple((a.dtype.str, a.ndim, a.flags.c_contiguous, a.flags.f_contiguous, a.flags.writeable, a.flags.aligned)
                  if isinstance(a, np.ndarray) else type(a) for a in args)  # what numba's signature tells apart
    entry = _ENTRY_POINTS.get((function, kinds))
    if entry is None:
        signature = tuple(function.typeof_pyval(value) for value in args)
        function.compile(signature)  # loaded from the cache where it is there
        entry = _ENTRY_POINTS[(function, kinds)] = function.overloads[signature].entry_point
    return entry


#: the gust node table of a run without a gust
_NO_GUST = np.zeros(FIRST_NODE + 1, dtype=np.int64)
#: jsbsim_loop's owned-control table and mapping of a plant that owns none
_NO_OWNED = (np.zeros(0, dtype=np.int64), np.zeros(15))


def _native(loop, *args) -> tuple[int, int]:
    """A JSBSim plant's compiled loop; an exception JSBSim's run() raised in it is raised here."""
    try:
        return loop(*args)
    except SystemError as error:
        raise raised(error) from None


def run_compiled_law(simulation: "Simulation", x0, commands: np.ndarray, history: np.ndarray,
                     engine: str) -> tuple[int, int, dict]:
    """Fly the loop of the compiled law into `history`: (rows, stop code, what the record says of how)."""
    compiled_before, started = compiled_count(), time.perf_counter()
    a = RunArrays(simulation)
    plant = simulation.plant
    n, n_sub = simulation.n_periods, simulation.n_sub
    if isinstance(plant, PaperPlant):
        a.with_nodes(None)
        a.F[S.X:S.X + 7], a.F[S.DT] = x0, plant.dt_s
        fc = plant.fc
        run = S.paper_run if engine == "compiled" else S.paper_run.py_func
        rows, code = run(n, n_sub, a.F, a.J, commands, history, plant.model.parameters,
                         np.array([fc.V_fps, fc.qbar_psf, fc.mach, fc.altitude_ft]))
        how = {"node_access": "none", "plant_steps": engine}
        plant.resume_after_loop(a.F[S.X:S.X + 7], a.F[S.U:S.U + 3])  # state() and air_data() go on from there
    else:
        plant.reset(x0)
        io = plant.loop_io()
        delay, why = input_delay_flown(io, simulation.sensors is not None)
        jsbsim = _JSBSimRun(io, a, engine, float(x0[5]), plant.dt_s)
        try:
            rows, code = (jsbsim.predicted if delay == "predict" else jsbsim.stepped)(n, n_sub, commands, history)
        finally:  # the plant goes on from where the loop left it: unwrapped phi, speed hold, frames flown
            io.resume(a.F[S.PHI:S.PHI + 2], a.F[S.HOLD:S.HOLD + 5] if jsbsim.held else None, jsbsim.frames())
        how = {"node_access": "native" if jsbsim.native else "handles",
               "plant_steps": "compiled" if jsbsim.native_loop else "python", "input_delay": delay}
        if why:
            how["input_delay_reason"] = why
    if compiled_count() > compiled_before:
        how["compiled_s"] = round(time.perf_counter() - started, 2)
    return rows, int(code), how


def input_delay_flown(io: LoopIO, sensors: bool) -> tuple[str, str]:
    """How the plant's input delay is handled in this run, and why where that is not the one asked for: the
    prediction reads the state one plant step before each period, which sensor models, a 1-cosine gust and a wind
    stepping in at t = 0 do not allow for; those fly refresh."""
    if io.input_delay != "predict":
        return io.input_delay, ""
    why = ("sensor models" if sensors else "a 1-cosine gust" if io.gust_frame is not None
           else "a wind stepping in at t = 0" if io.wind_step else "")
    return ("refresh", f"input_delay = predict with {why} flies refresh") if why else ("predict", "")


class _JSBSimRun:
    """One run of the compiled law on a JSBSim plant through its LoopIO: the readings and controls through the
    native node table (engine compiled, where verified) or the Python handles into F[RAW:] and from F[U:]."""

    def __init__(self, io: LoopIO, a: RunArrays, engine: str, phi0: float, dt_s: float) -> None:
        self.io, self.a = io, a
        F = a.F
        F[S.PHI] = F[S.PHI + 1] = phi0
        F[S.TRIM:S.TRIM + 3] = io.trim_surfaces
        F[S.DT] = dt_s
        if io.hold is not None:
            F[S.HOLD:S.HOLD + 5] = io.hold
        F[S.SURFACE:S.SURFACE + 6] = (*io.surface_zero, *io.surface_gain)
        surfaces = io.surfaces or io.readings[:N_SURFACES]  # none logged: the table reads any three
        handles = [*io.readings, *surfaces, *io.controls, *io.throttles]
        table = node_addresses(handles) if engine == "compiled" else None
        self.native = table is not None
        #: JSBSim's run() called from the compiled loop (plants.native_run), where verified with native nodes
        self.calls = method_table(io.fdm) if self.native else None
        self.gust = _NO_GUST
        if self.calls is not None and io.gust_frame is not None:
            self.gust = node_addresses([io.gust_node])
            if self.gust is None:
                self.calls = None
        #: the native writer of the controls the plant owns (plants.native_run.OwnedWriter), where verified
        self.owned = None
        if self.calls is not None and io.owned is not None:
            self.owned = OwnedWriter.verified(io.owned, node_addresses(list(io.owned.nodes)))
        self.native_loop = False
        self.held = False
        self._frames0 = io.fdm.get_sim_time()
        a.with_nodes(table)
        getters = [h.get_double_value for h in (*io.readings, *io.surfaces)]
        setters = [h.set_double_value for h in io.controls]
        raw, u, trims = F[S.RAW:S.RAW + len(getters)], F[S.U:S.U + 3], F[S.TRIM:S.TRIM + 3]

        def read(count: int = len(getters)) -> None:
            for i in range(count):
                raw[i] = getters[i]()

        def write(offset: bool = False) -> None:
            if io.apply_controls is not None:
                io.apply_controls(u)
                return
            for i in range(3):
                setters[i](trims[i] + u[i] if offset else u[i])

        self.read, self.write = read, write

    def frames(self) -> int:
        """Plant steps flown since the start of the run."""
        return round((self.io.fdm.get_sim_time() - self._frames0) / self.a.F[S.DT])

    def stepped(self, n: int, n_sub: int, commands, history) -> tuple[int, int]:
        """refresh or none: u(k) from x(k), written before the period's runs (a zero-length step after a change)."""
        io, F, J = self.io, self.a.F, self.a.J
        run = io.fdm.run
        handles = not self.native
        hold = io.hold_steps is not None
        held = self.held = hold and n_sub == 1 and self.native and len(io.throttles) == 2  # the compiled step holds it
        gust_k = io.gust_frame // n_sub if io.gust_frame is not None else -1
        offset, refresh, apply = io.offset, io.refresh, io.apply_controls
        python_steps = hold and not held
        owned = self.owned
        if self.calls is not None and (apply is None or owned is not None) and not python_steps:
            self.native_loop = True
            try:
                return _native(S.jsbsim_loop, n, n_sub, F, J, commands, history, offset, held, self.calls, refresh,
                               gust_k, self.gust, *((owned.table, owned.mapping) if owned else _NO_OWNED))
            finally:
                if owned is not None and not np.isnan(owned.mapping[12]):
                    io.owned.written(owned.mapping[12:15].tolist())
        step = _direct(S.jsbsim_step, 0, n, F, J, commands, history, offset, held)
        flags = S.FLAGS
        writes = apply is not None or handles
        for k in range(n + 1):  # the hot loop: locals only
            if handles:
                self.read()
            code = step(k, n, F, J, commands, history, offset, held)
            if code:
                return k + 1, code
            if k == n:
                break
            if writes or refresh:
                changed = J[flags]
                if apply is not None or (handles and (offset or changed)):
                    self.write(offset)
                if refresh and changed:
                    refresh_derivatives(io.fdm)
            if k == gust_k:
                io.gust_node.set_double_value(1.0)
            if python_steps:
                io.hold_steps(n_sub)
            elif n_sub == 1:
                run()
            else:
                for _ in range(n_sub):
                    run()
        return n + 1, 0

    def predicted(self, n: int, n_sub: int, commands, history) -> tuple[int, int]:
        """The input delay removed by prediction instead of a zero-length step per control change: u(k) computed
        from the state predicted one plant step ahead (design model plus the last prediction's miss) and written
        before the last run() of the period before, so JSBSim's derivatives at x(k) already use it. With one plant
        step per period, one compiled call per step logs x(k) and computes and writes u(k+1) from its readings."""
        io, F, J = self.io, self.a.F, self.a.J
        run = io.fdm.run
        handles = not self.native
        if handles:
            self.read()
        code = S.jsbsim_step(0, n + 1, F, J, commands, history, False, False)  # u(0), written (even where n = 0)
        if code:
            return 1, code
        if handles:
            self.write()
        refresh_derivatives(io.fdm)  # once, so that the first period already uses u(0)
        measure = _direct(S.jsbsim_measure, 1, F, J, commands, history, True)
        predict = _direct(S.jsbsim_predict, 1, F, J, commands)

        def failed(k: int) -> tuple[int, int]:
            """The law failed computing u(k): fly the period with the control in force, log x(k) alone, stop."""
            run()
            if handles:
                self.read()
            measure(k, F, J, commands, history, False)
            history[k, 1 + len(STATE_NAMES):] = np.nan
            return k + 1, S.STOP_LAW

        def predicted(k: int) -> bool:
            """u(k) predicted from the readings now, and written (False where the law failed)."""
            if handles:
                self.read(7)
            if not predict(k, F, J, commands):
                return False
            if handles:
                self.write()
            return True

        if n == 0:
            return 1, 0
        next_in_step = n_sub == 1  # one plant step per period: the step that logs x(k) also predicts u(k+1)
        if next_in_step and not predicted(1):
            return failed(1)
        law_next, write_next = S.STOP_LAW_NEXT, handles and next_in_step
        if self.calls is not None:
            self.native_loop = True
            k, code = _native(S.predict_loop, n, n_sub, F, J, commands, history, self.calls)
            return failed(k) if code == S.STOP_LAW else failed(k + 1) if code == law_next else (k + 1, code)
        for k in range(1, n + 1):  # the hot loop: locals only
            if not next_in_step:
                for _ in range(n_sub - 1):
                    run()
                if not predicted(k):
                    return failed(k)
            run()
            if handles:
                self.read()
            code = measure(k, F, J, commands, history, next_in_step)
            if code:
                return failed(k + 1) if code == law_next else (k + 1, code)
            if write_next:
                self.write()
        return n + 1, 0


def run_python_law(simulation: "Simulation", x0, commands: list, history: np.ndarray) -> tuple[int, str, str]:
    """A law called from Python (one the compiled step does not cover): the plant's own steps (input delay
    refreshed, predict flown as refresh), the departure rule and the sensor models. (rows, status, detail)."""
    plant, controller = simulation.plant, simulation.controller
    plant.reset(x0)
    period = controller.period_s
    n_x = len(STATE_NAMES)
    sensors = simulation.sensors
    update_air_data = controller.output_map.update_air_data if simulation.scheduled else None
    logs_surfaces = getattr(plant, "logs_surfaces", False)
    surfaces = plant.surface_positions if logs_surfaces else tuple
    observe = getattr(controller, "observe", None)  # a law that measures the plant's rates and actuators (INDI)
    u = np.zeros(len(controller.relative_degrees))  # the control in force: trim at the start
    if sensors is not None:
        sensors.reset(simulation.n_periods + 1)
        outputs = [state_index(o) for o in controller.output_map.names]
    for k in range(simulation.n_periods + 1):
        x = plant.state()
        reason = simulation.departure.violation(x)
        if reason:
            history[k, : 1 + n_x] = (k * period, *x)
            return k + 1, "diverged", f"t = {k * period:.3f} s: {reason}"
        command, air = commands[k], plant.air_data()
        read_x, read_V, read_qbar = x, air.V_fps, air.qbar_psf
        if sensors is not None:  # the law reads the measured signals; the history keeps the true ones too
            measured = sensors.measure(k, x, air.V_fps, air.qbar_psf)
            read_x, (read_V, read_qbar) = tuple(measured[:n_x].tolist()), measured[n_x:].tolist()
        if update_air_data is not None:
            update_air_data(read_V, read_qbar)
        if observe is not None:
            xdot = plant.state_derivative()
            observe(xdot if sensors is None else sensors.rates(k, xdot, period),
                    plant.surface_positions() if logs_surfaces else u)
        try:
            u, e = controller.update(read_x, command)
        except (ControllerFailure, ArithmeticError) as exc:  # singular D, or an overflow in the law
            history[k, : 1 + n_x] = (k * period, *x)
            return k + 1, "controller_failed", f"t = {k * period:.3f} s: {exc}"
        if sensors is not None:  # the logged error is the true one (the law's e is of the measured outputs)
            e = [x[i] - c[0] for i, c in zip(outputs, command)]
        history[k] = (k * period, *x, *air, *u, *[c[0] for c in command], *e,
                      *(sensors.logged(measured) if sensors is not None else ()), *surfaces())
        if k < simulation.n_periods:
            try:
                plant.step(u, simulation.n_sub)
            except (ArithmeticError, ValueError) as exc:  # the plant's arithmetic blew up (math domain)
                return k + 1, "diverged", f"t = {(k + 1) * period:.3f} s: {type(exc).__name__} in the plant"
    return simulation.n_periods + 1, "ok", ""
