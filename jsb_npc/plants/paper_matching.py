"""The paper-matching JSBSim aircraft of a flight condition: the shipped file for FC1 and FC2, or one
generated for a user's own condition into a temporary folder of this process (removed at exit)."""

from __future__ import annotations

from pathlib import Path

from ..aircraft.airframe import load_airframe
from ..aircraft.data import SHIPPED_CONDITIONS, aircraft_models_dir
from ..aircraft.flight_condition import FlightCondition, load_flight_condition
from ..aircraft.paper_xml import aircraft_name, paper_matching_xml
from .generated import generated_aircraft

__all__ = ["paper_matching_aircraft"]


def paper_matching_aircraft(fc: FlightCondition) -> tuple[str, Path]:
    """(JSBSim model name, aircraft directory) of the paper-matching aircraft at `fc`."""
    shipped = aircraft_models_dir() / aircraft_name(fc) / f"{aircraft_name(fc)}.xml"
    if fc.name in SHIPPED_CONDITIONS and shipped.is_file() and load_flight_condition(fc.name).key == fc.key:
        return aircraft_name(fc), aircraft_models_dir()
    return generated_aircraft(("paper-matching", fc.key), aircraft_name(fc),
                              lambda: paper_matching_xml(fc, load_airframe()))
