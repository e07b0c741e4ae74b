"""Shared fixtures: flight conditions and models loaded from the project's data files."""

from __future__ import annotations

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
