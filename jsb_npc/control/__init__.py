"""The control law (Eq. 12 and the Eq. 19 baseline): compiled for the aircraft outputs, in numpy for any output map;
the command generator."""

from .rules import LAWS, LIMIT_MODES, ControllerError, check_hurwitz

#: imported on first use: the compiled law (numba) is not needed to read a scenario
_LAZY = {"CommandGenerator": "command", "ControllerFailure": "law", "ControllerSettings": "law", "OutputMap": "law",
         "PredictiveController": "law", "ScheduledOutputMap": "law"}


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["CommandGenerator", "PredictiveController", "ControllerSettings", "ControllerError", "ControllerFailure",
           "OutputMap", "ScheduledOutputMap", "check_hurwitz", "LAWS", "LIMIT_MODES"]
