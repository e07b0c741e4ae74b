"""Aircraft files generated at run time into temporary folders of this process (removed at exit), one per distinct
content: the paper-matching aircraft of a user's own flight condition, and jsbsim-full with other mass properties."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Hashable

from ..aircraft.airframe import load_airframe
from ..aircraft.data import aircraft_models_dir
from ..aircraft.flight_condition import load_flight_condition
from ..aircraft.full_xml import FULL_AIRCRAFT, MassOffsets, full_xml

__all__ = ["generated_aircraft", "full_aircraft"]

_GENERATED: dict[Hashable, tuple[str, Path]] = {}


def generated_aircraft(key: Hashable, name: str, text: Callable[[], str]) -> tuple[str, Path]:
    """(JSBSim model name, aircraft directory) of aircraft `name` whose file is `text()`, written once per `key` (the
    content's identity) into a temporary folder of this process."""
    if key not in _GENERATED:
        directory = Path(tempfile.mkdtemp(prefix="jsb-npc-aircraft-"))
        atexit.register(shutil.rmtree, directory, True)
        (directory / name).mkdir()
        (directory / name / f"{name}.xml").write_text(text())
        _GENERATED[key] = (name, directory)
    return _GENERATED[key]


def full_aircraft(mass: MassOffsets) -> tuple[str, Path]:
    """jsbsim-full with mass properties `mass`: the shipped file when nominal, else a generated variant (exact: the
    file states the mass, inertias and CG, which JSBSim reads as it reads the shipped ones)."""
    if mass.nominal:
        return FULL_AIRCRAFT, aircraft_models_dir()
    return generated_aircraft(("npc_full", mass), FULL_AIRCRAFT,
                              lambda: full_xml(load_flight_condition("FC1"), load_airframe(), mass))
