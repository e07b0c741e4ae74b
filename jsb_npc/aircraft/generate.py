"""Regenerate the derived files of aircraft_models/ from fc1.toml and airframe.toml (the sources of truth).

fc2.toml (FC2 derived from FC1), the paper-matching JSBSim aircraft npc_fc1/ and npc_fc2/, and the
full-nonlinear npc_full/. `scripts/generate_aircraft.py` runs it; a test fails while a committed file
differs from what this writes.
"""

from __future__ import annotations

from pathlib import Path

from ..atomic import write_text_atomic
from ..toml_io import dumps_toml
from .airframe import load_airframe
from .data import aircraft_models_dir
from .flight_condition import FC2_HEADER, derive_fc2, load_flight_condition
from .full_xml import FULL_AIRCRAFT, full_xml
from .paper_xml import aircraft_name, paper_matching_xml

__all__ = ["generated_files", "write_generated"]


def generated_files(directory: Path | None = None) -> dict[Path, str]:
    """{path: text} of every generated file, computed from fc1.toml and airframe.toml in `directory`."""
    directory = directory or aircraft_models_dir()
    fc1 = load_flight_condition("FC1", directory)
    fc2 = derive_fc2(fc1)
    airframe = load_airframe(directory)
    files = {directory / "fc2.toml": dumps_toml(fc2.to_dict(), header=FC2_HEADER)}
    for fc in (fc1, fc2):
        files[directory / aircraft_name(fc) / f"{aircraft_name(fc)}.xml"] = paper_matching_xml(fc, airframe)
    files[directory / FULL_AIRCRAFT / f"{FULL_AIRCRAFT}.xml"] = full_xml(fc1, airframe)
    return files


def write_generated(directory: Path | None = None) -> list[Path]:
    """Write every generated file (atomically); returns their paths."""
    files = generated_files(directory)
    for path, text in files.items():
        write_text_atomic(path, text)
    return list(files)
