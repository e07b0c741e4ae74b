"""The closed loop: the fixed-step co-simulation, departure rules, and the factory from a scenario."""

#: imported on first use: the loop loads the compiled core (numba), which checking a setting does not need
_LAZY = {"build_simulation": "build", "make_plant": "build", "run_scenario": "build", "DepartureLimits": "departure",
         "TrackingRule": "departure", "Controller": "loop", "Simulation": "loop"}


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["Simulation", "Controller", "DepartureLimits", "TrackingRule", "build_simulation", "make_plant",
           "run_scenario"]
