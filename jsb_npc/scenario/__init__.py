"""Scenarios: the TOML schema, strict validation, `--set` overrides, and the shipped paper cases."""

from .fields import ScenarioError
from .overrides import apply_overrides
from .schema import INITIAL_KEYS, CommandSpec, ControllerSpec, PlantSpec, Scenario, TimingSpec, load_scenario, parse_scenario
from .shipped import AIRCRAFT_CASES, PAPER_CASES, REPRODUCED_CASES, THEORY_CASES, case_names, load_case

__all__ = ["Scenario", "PlantSpec", "ControllerSpec", "CommandSpec", "TimingSpec", "ScenarioError", "INITIAL_KEYS",
           "parse_scenario", "load_scenario", "apply_overrides", "PAPER_CASES", "AIRCRAFT_CASES", "THEORY_CASES",
           "REPRODUCED_CASES", "case_names", "load_case"]
