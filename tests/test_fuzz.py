"""Property-based fuzzing of the command line: hostile scenario files, --set values and damaged run folders
(tests/fuzzing.py) never break a promise. Bounded to 80 inputs here; `scripts/fuzz.py N` runs long
campaigns."""

from __future__ import annotations

import pytest

import importlib.util
from pathlib import Path

from hypothesis import HealthCheck, given, settings

_spec = importlib.util.spec_from_file_location("fuzzing", Path(__file__).with_name("fuzzing.py"))
fuzzing = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzzing)


@settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(fuzzing.command_line())
@pytest.mark.slow
def test_every_promise_holds_for_hostile_input(recipe):
    assert fuzzing.check(recipe) == "", recipe
