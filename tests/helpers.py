"""Helpers shared by the tests."""

from __future__ import annotations

import numpy as np


def random_states(n: int, seed: int = 0) -> np.ndarray:
    """States inside the maneuver envelope: rates to 90 deg/s, alpha to 30, beta to 10, phi to 90, theta to 60 deg."""
    rng = np.random.default_rng(seed)
    span = np.radians([90, 90, 90, 30, 10, 90, 60])
    return rng.uniform(-1, 1, size=(n, 7)) * span
