"""The control law (Eq. 12 and the Eq. 19 baseline), its small dense algebra, and the command generator."""

from .command import CommandGenerator
from .law import (LAWS, LIMIT_MODES, ControllerError, ControllerFailure, ControllerSettings, OutputMap,
                  PredictiveController, ScheduledOutputMap, check_hurwitz)

__all__ = ["CommandGenerator", "PredictiveController", "ControllerSettings", "ControllerError", "ControllerFailure",
           "OutputMap", "ScheduledOutputMap", "check_hurwitz", "LAWS", "LIMIT_MODES"]
