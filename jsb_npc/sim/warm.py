"""Loading the compiled core before a batch of runs (a study's workers, reproduce, the test session)."""

from __future__ import annotations

import gc
import time

from ..jit import compiled_count
from ..scenario.shipped import load_case
from .build import build_simulation

__all__ = ["warm_up"]


def warm_up() -> float:
    """Load (or compile, the first time) every entry point of the core in this process, so that the runs of a
    batch, and the worker processes forked from it, use it from their first step. Returns seconds compiling."""
    before, started = compiled_count(), time.perf_counter()
    base = load_case("A1.2").with_overrides(["duration_s=0.003"])
    collecting = gc.isenabled()
    gc.disable()  # numba's first load makes some 10^5 objects and no garbage: its collections took a quarter of it
    try:
        for overrides in (["plant.model=paper"], ["plant.model=jsbsim"], ["plant.model=jsbsim", "plant.input_delay=refresh"],
                          ["plant.model=jsbsim", "timing.control_dt_s=0.003"]):
            simulation, x0 = build_simulation(base.with_overrides(overrides))
            try:
                simulation.run(x0, engine="compiled")
            finally:
                simulation.plant.close()
    finally:
        if collecting:
            gc.enable()
    return time.perf_counter() - started if compiled_count() > before else 0.0
