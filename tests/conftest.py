"""Shared fixtures: flight conditions and models loaded from the project's data files, random states."""

from __future__ import annotations

import numpy as np
import pytest

from jsb_npc.aircraft.flight_condition import load_flight_condition
from jsb_npc.aircraft.model import PaperAircraftModel


@pytest.fixture(scope="session")
def fc1():
    return load_flight_condition("FC1")


@pytest.fixture(scope="session")
def fc2():
    return load_flight_condition("FC2")


@pytest.fixture(scope="session")
def model2(fc2):
    return PaperAircraftModel(fc2)


def _random_states(n: int, seed: int = 0) -> np.ndarray:
    """States inside the maneuver envelope: rates to 90 deg/s, alpha to 30, beta to 10, phi to 90, theta to 60 deg."""
    rng = np.random.default_rng(seed)
    span = np.radians([90, 90, 90, 30, 10, 90, 60])
    return rng.uniform(-1, 1, size=(n, 7)) * span


@pytest.fixture(scope="session")
def random_states():
    """random_states(n, seed) -> (n, 7) array of states."""
    return _random_states


@pytest.fixture(scope="session", autouse=True)
def compiled_kernel():
    """Load (in a fresh environment: compile, once) the step kernel before any test, so that the subprocesses and
    Dask workers the tests start find numba's cache warm instead of each compiling it again."""
    from jsb_npc.sim.warm import warm_up

    warm_up()


@pytest.fixture
def in_process_cluster(monkeypatch):
    """The study engine's local cluster as one worker thread in this process (inproc://, no port, fast to start;
    its runs are counted here)."""
    from jsb_npc.studies import engine

    make = engine.local_cluster
    monkeypatch.setattr(engine, "local_cluster", lambda n, **kwargs: make(1, processes=False, **kwargs))
