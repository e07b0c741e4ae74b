"""The one table of a compiled run's arrays: the float state F and the int state J are consecutive named fields,
their offsets computed here (never counted by hand). `sim.steps` compiles these offsets in as constants."""

from __future__ import annotations

from ..aircraft.model import PARAMETER_NAMES
from ..aircraft.flight_condition import DERIVATIVE_NAMES
from ..control.step import WORK_SIZE
from ..runs.columns import AIR_COLUMNS, COMMAND_COLUMNS, CONTROL_COLUMNS, STATE_COLUMNS
from .sensors import SIGNALS

__all__ = ["FLOAT_FIELDS", "INT_FIELDS", "offsets", "N_READINGS", "N_SURFACES", "N_SIGNALS", "F_SIZE", "J_SIZE",
           "HISTORY"]

#: readings of a JSBSim plant per step: the 7 states (phi not unwrapped), then V, qbar, Mach, h, fz, weight
N_READINGS = 13
#: then the 3 surface positions (read where the plant logs them: `JSBSimPlant.surface_readout`)
N_SURFACES = 3
N_SIGNALS = len(SIGNALS)

#: the float state F: (name, size, what); past F_SIZE, with sensor models, the run's noise-plus-bias draws and its
#: true signals, each (rows x N_SIGNALS), then with a zero-dynamics cost its reference schedule
FLOAT_FIELDS = (
    ("X", 7, "the state read at this step (rad, rad/s), phi unwrapped"),
    ("AIR", 5, "air data: V (ft/s), qbar (lbf/ft^2), Mach, h (ft), n_z (g)"),
    ("U", 3, "the control in force (rad)"),
    ("U_PREV", 3, "the control of the step before"),
    ("PHI", 2, "phi unwrapping: last raw phi, last unwrapped phi"),
    ("PERIOD", 1, "the controller period (s)"),
    ("HORIZON", 1, "the law's prediction horizon h (s)"),
    ("XS", 3, "the integral states"),
    ("QDIAG", 3, "diagonal of Q"),
    ("K0", 3, "k_0 per output"),
    ("K1", 3, "k_1 per output"),
    ("LO", 3, "low limit per control (rad; -inf: none)"),
    ("HI", 3, "high limit per control"),
    ("LIM", 3, "departure limits |alpha|, |beta|, |theta| (rad)"),
    ("SCHED", 4, "scheduled design model: on (> 0), qbar0, V0, g of its condition"),
    ("DES", len(PARAMETER_NAMES), "the design model's parameter vector in use"),
    ("BASE", len(DERIVATIVE_NAMES), "the design condition's derivatives (the schedule rescales them)"),
    ("VEC", WORK_SIZE, "the law's work vector"),
    ("E", 3, "the law's errors"),
    ("BIAS", 7, "input-delay predictor: what the design model's step missed last time"),
    ("XHAT", 7, "predictor: the predicted state"),
    ("XMODEL", 7, "predictor: the design model's step alone"),
    ("XNOW", 7, "predictor: the state it predicts from"),
    ("PF", 7, "predictor: xdot work space"),
    ("UNEW", 3, "predictor: the next control"),
    ("EMEAS", 3, "predictor: the logged errors"),
    ("RAW", N_READINGS + N_SURFACES, "a JSBSim plant's readings, then its surface positions"),
    ("SURFACE", 6, "surface positions: zero (3), gain (3); position = gain (reading - zero)"),
    ("TRIM", 3, "trim surface positions (rad): jsbsim-full commands trim + u"),
    ("HOLD", 5, "speed hold: reference speed, trim throttle, KP, KI, integral"),
    ("MATRICES", 36, "the law's matrices chain, D, H, R (4 x 3 x 3)"),
    ("DT", 1, "the plant step (s)"),
    ("SENSED", N_SIGNALS, "the measured signals (sim.sensors.SIGNALS)"),
    ("ZQ", 7, "the zero-dynamics cost's weights (J's ZD: how many; its schedule lies past the sensors' part)"),
    ("ZREF", 7, "the zero-dynamics reference in use (rad)"),
)
#: the int state J: then the active sets (n x 3), the sensors' part and the node table follow
INT_FIELDS = (
    ("IDX", 3, "the outputs' state indices"),
    ("FLAGS", 4, "u changed this step, decoupling law, limit mode (control.step.LIMIT_CODES), surfaces logged"),
    ("N_COMBOS", 1, "the number of active sets of the exact limits"),
    ("ZD", 3, "zero-dynamics cost: its states n0 (0: none), its reference's entries, where in F they start (their "
              "start times, then n0 values each)"),
    ("ZIDX", 7, "the zero-dynamics states' indices"),
)
#: the history's column groups (runs.result.history_columns)
HISTORY = {"STATE": STATE_COLUMNS, "AIR": AIR_COLUMNS, "U": CONTROL_COLUMNS, "CMD": COMMAND_COLUMNS}


def offsets(fields) -> tuple[dict[str, int], int]:
    """({name: first index}, total size) of consecutive fields."""
    starts, at = {}, 0
    for name, size, _ in fields:
        starts[name] = at
        at += size
    return starts, at


F_OFFSETS, F_SIZE = offsets(FLOAT_FIELDS)
J_OFFSETS, J_SIZE = offsets(INT_FIELDS)
