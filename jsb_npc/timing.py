"""The timing rules of a run: a controller period of whole plant steps, a duration of whole periods,
and a cap on the size of a run (checked when a scenario is read, before anything is built)."""

from __future__ import annotations

import math

from .errors import UserError

__all__ = ["TimingError", "steps_per_period", "periods_in", "count_text", "MAX_PLANT_STEPS", "MAX_HISTORY_MB"]

#: default cap on plant steps per run (10 million: 2.8 h of flight at 1 kHz); raise with timing.max_plant_steps
MAX_PLANT_STEPS = 10_000_000
#: default cap on the history a run keeps in memory (1 GiB: 6 million rows of 3 outputs); timing.max_history_mb
MAX_HISTORY_MB = 1024


class TimingError(UserError):
    """Controller period not a whole multiple of the plant step, a bad duration, or a run past its size cap."""


def count_text(n: int) -> str:
    """A count of steps or rows for a message: with thousands separators up to 10^15, in scientific notation past
    it (a plant step of 1e-300 s made a count of 300 digits)."""
    return f"{n:,}" if n < 10**15 else f"{float(n):.3g}"


def steps_per_period(control_dt_s: float, plant_dt_s: float) -> int:
    """Plant steps per controller period; TimingError unless it is a whole number >= 1."""
    if not (plant_dt_s > 0.0 and control_dt_s > 0.0):
        raise TimingError(f"timing: plant_dt_s={plant_dt_s} and control_dt_s={control_dt_s} must be positive")
    ratio = control_dt_s / plant_dt_s
    if not math.isfinite(ratio):  # a plant step so small that the ratio is past every float (round: OverflowError)
        raise TimingError(f"timing.plant_dt_s={plant_dt_s}: more plant steps per controller period "
                          f"(timing.control_dt_s={control_dt_s}) than a number can hold; allowed: control_dt_s = "
                          "n * plant_dt_s, n = 1, 2, ...")
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise TimingError(
            f"timing.control_dt_s={control_dt_s} is not a whole multiple of timing.plant_dt_s={plant_dt_s} "
            f"(ratio {ratio:.6g}); allowed: control_dt_s = n * plant_dt_s, n = 1, 2, ..."
        )
    return n


def periods_in(duration_s: float, control_dt_s: float) -> int:
    """Controller periods in `duration_s`; TimingError unless a whole number >= 1."""
    n = duration_s / control_dt_s
    if not math.isfinite(n):
        raise TimingError(f"duration_s={duration_s} at timing.control_dt_s={control_dt_s}: more controller periods "
                          "than a number can hold; give a longer period or a shorter duration")
    periods = round(n)
    if periods < 1 or abs(n - periods) > 1e-9 * max(1.0, n):
        raise TimingError(f"duration_s={duration_s} must be a positive whole multiple of timing.control_dt_s={control_dt_s}")
    return periods
