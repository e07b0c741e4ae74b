"""Measured agreement between runs of the same case on different plants."""

from __future__ import annotations

import math

import numpy as np

from ..aircraft.flight_condition import load_flight_condition
from ..aircraft.kinematics import kinematic_gap
from ..aircraft.names import STATE_NAMES
from ..runs.result import RunResult

__all__ = ["max_state_difference", "max_kinematic_gap"]


def max_state_difference(a: RunResult, b: RunResult) -> dict[str, float]:
    """max |a - b| per state over the common time span, in deg (angles) and deg/s (rates)."""
    n = min(a.data.shape[0], b.data.shape[0])
    return {s: float(np.max(np.abs(a.column(s)[:n] - b.column(s)[:n])) * math.degrees(1.0)) for s in STATE_NAMES}


def max_kinematic_gap(result: RunResult) -> dict[str, float]:
    """Largest exact-minus-paper alpha' and beta' terms along a run (deg/s), by cause."""
    fc = load_flight_condition(result.scenario["plant"]["flight_condition"])
    x = np.column_stack([result.column(s) for s in STATE_NAMES])
    gap = kinematic_gap(fc, x, result.column("elevator"))
    return {k: float(np.max(np.abs(v)) * math.degrees(1.0)) for k, v in gap.items()}
