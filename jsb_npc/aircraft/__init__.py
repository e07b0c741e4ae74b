"""The aircraft: flight conditions, atmosphere, airframe, the paper's model (Eq. 26) and its output maps,
the exact-vs-small-angle kinematics, and the generators of the JSBSim aircraft files."""

from .flight_condition import FlightCondition, FlightConditionError, derive_fc2, load_flight_condition
from .names import CONTROL_NAMES, OUTPUT_NAMES, STATE_INDEX, STATE_NAMES, state_index

#: imported on first use: the compiled model (numba) is not needed to read a scenario or a study's results
_LAZY = {"PaperAircraftModel": "model", "AircraftOutputs": "outputs", "ScheduledAircraftOutputs": "outputs",
         "output_map": "outputs"}


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["FlightCondition", "FlightConditionError", "derive_fc2", "load_flight_condition", "PaperAircraftModel",
           "STATE_NAMES", "STATE_INDEX", "state_index", "CONTROL_NAMES", "OUTPUT_NAMES", "AircraftOutputs",
           "ScheduledAircraftOutputs", "output_map"]
