"""A run's history columns (internal units) and where each group starts: t, then the states, the air data, the
controls, the commands, the errors, the measured signals (the compiled loop writes its rows by these)."""

from __future__ import annotations

from typing import Sequence

from ..aircraft.names import CONTROL_NAMES, STATE_NAMES
from ..plants.base import AIR_DATA_FIELDS

__all__ = ["history_columns", "measured_name", "surface_name", "FLOWN_KEYS", "STATE_COLUMNS", "AIR_COLUMNS", "CONTROL_COLUMNS",
           "COMMAND_COLUMNS"]

STATE_COLUMNS = 1
AIR_COLUMNS = STATE_COLUMNS + len(STATE_NAMES)
CONTROL_COLUMNS = AIR_COLUMNS + len(AIR_DATA_FIELDS)
COMMAND_COLUMNS = CONTROL_COLUMNS + len(CONTROL_NAMES)

#: what a run's meta says of how it was flown (sim.loop), kept in its folder's meta.json
FLOWN_KEYS = ("engine", "engine_reason", "node_access", "plant_steps", "input_delay", "input_delay_reason")


def measured_name(signal: str) -> str:
    """The internal column of a sensor's measured signal: theta -> theta_meas, V -> V_meas_fps, qbar -> qbar_meas_psf."""
    return {"V": "V_meas_fps", "qbar": "qbar_meas_psf"}.get(signal, f"{signal}_meas")


def surface_name(control: str) -> str:
    """The internal column of a control's surface position (beside the law's control): elevator -> elevator_pos."""
    return f"{control}_pos"


def history_columns(outputs: Sequence[str], measured: Sequence[str] = (), surfaces: bool = False) -> tuple[str, ...]:
    """A run's internal columns (s, rad, rad/s), in the order the loop logs them: time, states, air data,
    the law's controls, the command and the error of each output, the measured signals (with [sensors] only),
    then the surface positions (on plants whose surfaces can differ from the controls)."""
    return (("t",) + STATE_NAMES + AIR_DATA_FIELDS + CONTROL_NAMES
            + tuple(f"{o}_cmd" for o in outputs) + tuple(f"{o}_err" for o in outputs)
            + tuple(measured_name(s) for s in measured) + (tuple(map(surface_name, CONTROL_NAMES)) if surfaces else ()))
