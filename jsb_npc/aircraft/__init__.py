"""The aircraft: flight conditions, atmosphere, airframe, the paper's model (Eq. 26) and its output maps,
the exact-vs-small-angle kinematics, and the generators of the JSBSim aircraft files."""

from .flight_condition import FlightCondition, FlightConditionError, derive_fc2, load_flight_condition
from .model import CONTROL_NAMES, OUTPUT_NAMES, STATE_INDEX, STATE_NAMES, PaperAircraftModel, state_index
from .outputs import AircraftOutputs, ScheduledAircraftOutputs, output_map

__all__ = ["FlightCondition", "FlightConditionError", "derive_fc2", "load_flight_condition", "PaperAircraftModel",
           "STATE_NAMES", "STATE_INDEX", "state_index", "CONTROL_NAMES", "OUTPUT_NAMES", "AircraftOutputs",
           "ScheduledAircraftOutputs", "output_map"]
