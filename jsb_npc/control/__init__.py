"""The control law (Eq. 12 and the Eq. 19 baseline): compiled for the aircraft outputs, in numpy for any output map;
the command generator."""

from .command import CommandGenerator
from .law import (LAWS, LIMIT_MODES, ControllerError, ControllerFailure, ControllerSettings, OutputMap,
                  PredictiveController, ScheduledOutputMap, check_hurwitz)

__all__ = ["CommandGenerator", "PredictiveController", "ControllerSettings", "ControllerError", "ControllerFailure",
           "OutputMap", "ScheduledOutputMap", "check_hurwitz", "LAWS", "LIMIT_MODES"]
