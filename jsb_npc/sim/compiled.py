"""The fast path of `Simulation.run`: the compiled step kernel (`control.kernel`) on every plant.

The paper plant runs the whole loop in one compiled call; a JSBSim plant makes one compiled call per
controller step between reading its 13 properties through bound node getters and writing its 3 controls.
`supports` says why a configuration is left to the reference loop (the readable oracle).
"""

from __future__ import annotations

import gc
import itertools
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from ..aircraft.flight_condition import DERIVATIVE_NAMES
from ..aircraft.full_xml import THROTTLE_PROPERTIES
from ..aircraft.outputs import AircraftOutputs, ScheduledAircraftOutputs
from ..control.law import PredictiveController
from ..plants.jsbsim_aircraft import JSBSimAircraftPlant
from ..plants.jsbsim_full import SPEED_HOLD_KI, SPEED_HOLD_KP, FullJSBSimPlant
from ..plants.jsbsim_plant import GUST_START, JSBSimPlant, refresh_derivatives
from ..plants.native_nodes import node_addresses
from ..plants.paper import PaperPlant
from .build import WIND_PROPERTIES

if TYPE_CHECKING:
    from .loop import Simulation

__all__ = ["supports", "run_kernel", "warm_kernel"]

def supports(simulation: "Simulation") -> str:
    """'' if the compiled kernel flies this loop, else why the reference loop does."""
    controller, plant = simulation.controller, simulation.plant
    if not isinstance(controller, PredictiveController):
        return "a controller other than PredictiveController"
    output_map = controller.output_map
    if type(output_map) not in (AircraftOutputs, ScheduledAircraftOutputs) or len(output_map.names) != 3:
        return "an output map other than three aircraft outputs"
    if not controller._diagonal or (controller._R is not None and np.count_nonzero(
            np.array(controller._R) - np.diag(np.diag(controller._R)))):
        return "a full Q or R"
    if type(plant) not in (PaperPlant, JSBSimPlant, FullJSBSimPlant, JSBSimAircraftPlant):  # it knows their steps
        return f"plant {type(plant).__name__}"
    if getattr(simulation, "sensors", None) is not None and getattr(plant, "input_delay", "") == "predict":
        return "sensor models with input_delay = predict"
    gust = getattr(plant, "gust_start_frame", None)
    if gust is not None and getattr(plant, "input_delay", "") == "predict":
        return "a 1-cosine gust with input_delay = predict"
    if gust is not None and gust % simulation.n_sub:
        return "a 1-cosine gust off a controller period"  # the loop starts it at a period's first frame
    if getattr(plant, "input_delay", "") == "predict" and any(getattr(plant, "atmosphere", {}).get(w)
                                                              for w in WIND_PROPERTIES):
        # the predicted path's zero-length step at t = 0 lets the wind act one frame earlier than the reference
        return "a wind stepping in at t = 0 with input_delay = predict"
    return ""


def warm_kernel() -> float:
    """Load (or compile, the first time) every entry point of the kernel in this process, so that the runs of a
    batch, and the worker processes forked from it, use it from their first step. Returns seconds compiling."""
    from ..control import kernel
    from ..scenario.shipped import load_case
    from .build import build_simulation

    before, started = kernel.compiled_count(), time.perf_counter()
    base = load_case("A1.2").with_overrides(["duration_s=0.003"])
    collecting = gc.isenabled()
    gc.disable()  # numba's first load makes some 10^5 objects and no garbage: its collections took a quarter of it
    try:
        for overrides in (["plant.model=paper"], ["plant.model=jsbsim"], ["plant.model=jsbsim", "plant.input_delay=refresh"],
                          ["plant.model=jsbsim", "timing.control_dt_s=0.003"]):
            simulation, x0 = build_simulation(base.with_overrides(overrides))
            try:
                simulation.run(x0, engine="kernel")
            finally:
                simulation.plant.close()
    finally:
        if collecting:
            gc.enable()
    return time.perf_counter() - started if kernel.compiled_count() > before else 0.0


def _combos(lo, hi) -> np.ndarray:
    """The active sets of box_qp.solve_box_qp, in its order."""
    choices = [[0] + ([-1] if math.isfinite(lo[i]) else []) + ([1] if math.isfinite(hi[i]) else []) for i in range(3)]
    combos = sorted(itertools.product(*choices), key=lambda c: sum(1 for s in c if s))
    return np.array(combos, dtype=np.int64).reshape(-1, 3)


def _parameters(model) -> np.ndarray:
    from ..control.kernel import design_parameters

    return design_parameters(model)


class _Arrays:
    """Every array of one compiled run: the float state F, the int state I, the matrices M (layouts in
    control.kernel), the active sets of the exact limits, and the law's settings for the paper plant's call."""

    def __init__(self, simulation: "Simulation") -> None:
        from ..control import kernel as K

        controller = simulation.controller
        settings = controller.settings
        output_map = controller.output_map
        model = output_map.model
        fc = model.fc
        limits = settings.limits
        self.lo = np.array([b[0] for b in limits] if limits else [-np.inf] * 3)
        self.hi = np.array([b[1] for b in limits] if limits else [np.inf] * 3)
        self.combos = _combos(self.lo, self.hi)
        self.limit_mode = 0 if limits is None else (1 if settings.limit_mode == "clip" else 2)
        self.decoupling = 1 if settings.law == "decoupling" else 0
        self.R = np.array(controller._R_or_zero, dtype=float)
        self.base = np.array([fc.derivatives[n] for n in DERIVATIVE_NAMES])
        self.sched = np.array([1.0 if isinstance(output_map, ScheduledAircraftOutputs) else 0.0, fc.qbar_psf, fc.V_fps,
                               fc.g_fps2])
        self.design = _parameters(model)
        self.index = np.array(output_map.index, dtype=np.int64)
        self.k0 = np.array([row[0] for row in settings.gains])
        self.k1 = np.array([row[1] for row in settings.gains])
        self.q = np.array(controller._q_diag, dtype=float)
        departure = simulation.departure
        self.limits3 = np.array([departure.alpha_rad, departure.beta_rad, departure.theta_rad])
        sensors = getattr(simulation, "sensors", None)
        rows = simulation.n_periods + 1
        # past F_SIZE, with sensor models: their draws (noise and bias) and the true signals, rows x 9 each
        F = np.zeros(K.F_SIZE + (2 * rows * K.N_SIGNALS if sensors is not None else 0))
        if sensors is not None:
            sensors.reset(rows)  # the same draws as the reference loop's for the same seed
            F[K.F_SIZE:K.F_SIZE + rows * K.N_SIGNALS] = sensors.draws.ravel()
            F[K.F_SIZE + rows * K.N_SIGNALS:] = np.nan
            self.sensed = np.array([len(sensors.measured), *sensors.delay, *sensors.logged_index], dtype=np.int64)
            self.draws = np.ascontiguousarray(sensors.draws)
        else:
            self.sensed = np.array([-1], dtype=np.int64)
            self.draws = np.zeros((0, K.N_SIGNALS))
        F[K.PERIOD], F[K.H_] = controller.period_s, settings.h
        F[K.Q_:K.Q_ + 3], F[K.K0:K.K0 + 3], F[K.K1:K.K1 + 3] = self.q, self.k0, self.k1
        F[K.LO:K.LO + 3], F[K.HI:K.HI + 3], F[K.LIM:K.LIM + 3] = self.lo, self.hi, self.limits3
        F[K.SCHED:K.SCHED + 4], F[K.DES:K.BASE], F[K.BASE:K.VEC] = self.sched, self.design, self.base
        self.F = F
        self.I = np.array([*self.index, 0, self.decoupling, self.limit_mode], dtype=np.int64)
        self.M = F[K.MATRICES:K.MATRICES + 36].reshape(4, 3, 3)  # a view: the kernel finds it in F
        self.M[K.M_R] = self.R


def run_kernel(simulation: "Simulation", x0, commands: np.ndarray, history: np.ndarray) -> tuple[int, int, float]:
    """Fly the loop with the kernel into `history`: (rows, stop code, seconds spent compiling)."""
    from ..control import kernel

    compiled_before = kernel.compiled_count()
    started = time.perf_counter()
    a = _Arrays(simulation)
    plant = simulation.plant
    n, n_sub = simulation.n_periods, simulation.n_sub
    if isinstance(plant, PaperPlant):
        fc = plant.fc
        rows, code = kernel.paper_run(n, n_sub, plant.dt_s, simulation.controller.period_s, np.array(x0, dtype=float),
                                      _parameters(plant.model), np.array([fc.V_fps, fc.qbar_psf, fc.mach, fc.altitude_ft]),
                                      commands, a.design, a.base, a.sched, a.index, a.k0, a.k1,
                                      simulation.controller.settings.h, a.q, a.R, a.decoupling, a.limit_mode, a.lo, a.hi,
                                      a.combos, a.limits3, history, a.draws, a.sensed)
    elif getattr(plant, "input_delay", "refresh") == "predict":
        rows, code = _run_jsbsim_predicted(plant, x0, n, n_sub, a, commands, history)
    else:
        rows, code = _run_jsbsim(plant, x0, n, n_sub, a, commands, history)
    compiling = time.perf_counter() - started if kernel.compiled_count() > compiled_before else 0.0
    return rows, code, compiling


class _NodeIO:
    """How a run reads its 13 properties and writes its 3 controls: from the kernel through the nodes' native
    addresses (the node table at the end of `J`; plants.native_nodes), or, where those cannot be verified, through
    the Python handles into F[RAW:] and from F[U:] (`read`, `write`; an empty node table tells the kernel so). The
    same numbers either way."""

    def __init__(self, plant: JSBSimPlant, x0, a: _Arrays) -> None:
        from ..control.kernel import DT, J_COMBOS, N_READINGS, PHI, RAW, TRIM, U

        plant.reset(x0)
        a.F[PHI] = a.F[PHI + 1] = float(x0[5])
        full = isinstance(plant, FullJSBSimPlant)
        a.F[TRIM:TRIM + 3] = plant.trim_surfaces if full else (0.0, 0.0, 0.0)
        readings = [*plant._state_nodes, *plant._air_nodes]
        # an aircraft's mapped controls are written by the plant (trim + scale u, clipped, owned properties)
        controls = [] if isinstance(plant, JSBSimAircraftPlant) else list(plant._control_nodes)
        throttles = [plant._extra_nodes[name] for name in THROTTLE_PROPERTIES] if full else []
        if (len(readings), len(controls), len(throttles)) not in ((N_READINGS, 0, 0), (N_READINGS, 3, 0),
                                                                   (N_READINGS, 3, 2)):
            raise ValueError(f"the kernel's node table: 13 readings, 0 or 3 controls and 0 or 2 throttles, got "
                             f"{len(readings)}, {len(controls)}, {len(throttles)}")  # the kernel indexes it blind
        table = node_addresses(readings + controls + throttles)
        self.native = table is not None
        table = table if table is not None else np.zeros(0, dtype=np.int64)
        #: the kernel's int array: I, the active sets, the node table (control.kernel's J layout); a.I a view of it
        self.J = np.concatenate([a.I, [len(a.combos)], a.combos.ravel(), a.sensed, table]).astype(np.int64)
        a.I = self.J[0:J_COMBOS]
        a.F[DT] = plant.dt_s
        getters = [h.get_double_value for h in readings]
        setters = [h.set_double_value for h in controls]
        raw, u, trims = a.F[RAW:RAW + N_READINGS], a.F[U:U + 3], a.F[TRIM:TRIM + 3]

        def read(count: int = N_READINGS) -> None:
            for i in range(count):
                raw[i] = getters[i]()

        def write(offset: bool = False) -> None:
            for i in range(3):
                setters[i](trims[i] + u[i] if offset else u[i])

        self.read, self.write = read, write


_ENTRY_POINTS: dict[tuple, object] = {}


def _direct(function, *args):
    """`function`'s compiled entry point for these arguments' types: calls skip numba's type dispatch (the types
    of every later call are the same). Kept per function and argument kinds (numba's typeof is slow)."""
    kinds = tuple((a.dtype.str, a.ndim, a.flags.c_contiguous, a.flags.f_contiguous, a.flags.writeable, a.flags.aligned)
                  if isinstance(a, np.ndarray) else type(a) for a in args)  # what numba's signature tells apart
    entry = _ENTRY_POINTS.get((function, kinds))
    if entry is None:
        signature = tuple(function.typeof_pyval(value) for value in args)
        function.compile(signature)  # loaded from the cache where it is there
        entry = _ENTRY_POINTS[(function, kinds)] = function.overloads[signature].entry_point
    return entry


def _run_jsbsim(plant: JSBSimPlant, x0, n: int, n_sub: int, a: _Arrays, commands, history) -> tuple[int, int]:
    from ..control.kernel import FLAGS, HOLD, U, jsbsim_step

    io = _NodeIO(plant, x0, a)
    fdm = plant.fdm
    run = fdm.run
    F, I, J = a.F, a.I, io.J
    full = isinstance(plant, FullJSBSimPlant)
    slow = not io.native
    refresh = plant.refresh_derivatives
    speed_hold = full and plant.throttle_policy == "speed-hold"
    held = speed_hold and n_sub == 1 and not slow  # the kernel holds the speed: its one plant step per period
    aircraft = plant.apply_controls if isinstance(plant, JSBSimAircraftPlant) else None
    u = F[U:U + 3]
    # the plant's step() starts a 1-cosine gust at its frame; here, before the runs of the period that begins there
    gust_k = plant.gust_start_frame // n_sub if plant.gust_start_frame is not None else -1
    gust = fdm.get_property_manager().get_node(GUST_START) if gust_k >= 0 else None
    if held:
        F[HOLD:HOLD + 5] = (plant._V_ref, plant.trim.throttle, SPEED_HOLD_KP, SPEED_HOLD_KI, plant._integral)
    step = _direct(jsbsim_step, 0, n, F, J, commands, history, full, held)
    try:
        for k in range(n + 1):
            if slow:
                io.read()
            code = step(k, n, F, J, commands, history, full, held)
            if code:
                return k + 1, code
            if k == n:
                break
            if aircraft is not None:
                aircraft(u)  # the plant maps and writes them (the kernel's table has no control nodes)
            elif slow and (full or I[FLAGS]):
                io.write(full)
            if refresh and I[FLAGS]:
                refresh_derivatives(fdm)
            if k == gust_k:
                gust.set_double_value(1.0)
            if speed_hold and not held:
                plant.speed_hold_steps(n_sub)
            else:
                for _ in range(n_sub):
                    run()
        return n + 1, 0
    finally:
        if held:
            plant._integral = float(F[HOLD + 4])  # the plant's speed hold goes on from where the kernel's ended


def _run_jsbsim_predicted(plant: JSBSimPlant, x0, n: int, n_sub: int, a: _Arrays, commands, history) -> tuple[int, int]:
    """The input delay removed by prediction instead of a second, zero-length step per control change: u(k) is
    computed from the state predicted one plant step ahead (design model plus the last prediction error) and
    written before the last run() of the period before, so JSBSim's derivatives at x(k) already use it. With one
    plant step per period, one compiled call per step logs x(k) and computes and writes u(k+1) from the same
    readings."""
    from ..control.kernel import jsbsim_measure, jsbsim_predict, jsbsim_step

    io = _NodeIO(plant, x0, a)
    fdm = plant.fdm
    run = fdm.run
    F, J = a.F, io.J
    slow = not io.native
    if slow:
        io.read()
    code = jsbsim_step(0, n + 1, F, J, commands, history, False, False)  # u(0), written (even where n = 0)
    if code:
        return 1, code
    if slow:
        io.write()
    refresh_derivatives(fdm)  # once, so that the first period already uses u(0)
    measure = _direct(jsbsim_measure, 1, F, J, commands, history, True)
    predict = _direct(jsbsim_predict, 1, F, J, commands)
    n_state = 8  # t and the seven states: what a row keeps when the law fails there

    def failed(k: int) -> tuple[int, int]:
        """The law failed computing u(k): fly the period with the control in force, log x(k) alone, stop."""
        run()
        if slow:
            io.read()
        measure(k, F, J, commands, history, False)
        history[k, n_state:] = np.nan
        return k + 1, 2

    if n == 0:
        return 1, 0

    def predicted(k: int) -> bool:
        """u(k) predicted from the readings now, and written (False where the law failed)."""
        if slow:
            io.read(7)
        if not predict(k, F, J, commands):
            return False
        if slow:
            io.write()
        return True

    next_in_step = n_sub == 1  # one plant step per period: the step that logs x(k) also predicts u(k+1)
    if next_in_step and not predicted(1):
        return failed(1)
    for k in range(1, n + 1):
        if not next_in_step:
            for _ in range(n_sub - 1):
                run()
            if not predicted(k):
                return failed(k)
        run()
        if slow:
            io.read()
        code = measure(k, F, J, commands, history, next_in_step)
        if code == 3:
            return failed(k + 1)
        if code:
            return k + 1, code
        if slow and next_in_step:
            io.write()
    return n + 1, 0
