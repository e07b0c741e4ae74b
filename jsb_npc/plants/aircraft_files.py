"""Where a JSBSim aircraft lives, and how the law's controls map onto it (no jsbsim import: the scenario
schema validates against this module).

An aircraft is named `NAME` (a folder `NAME/NAME.xml` in `aircraft_path`, in the project's own
`aircraft_models/` or in the jsbsim package's `aircraft/`, searched in that order) or given as the path of
its folder (`path/to/NAME/` holding `NAME.xml`).
"""

from __future__ import annotations

import importlib.util
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

from ..aircraft.data import aircraft_models_dir
from ..aircraft.names import CONTROL_NAMES
from .base import PlantError

__all__ = ["jsbsim_root", "resolve_aircraft", "ControlChannel", "default_control_map", "control_map_text",
           "check_property_name",
           "aircraft_label", "STANDARD_SURFACES"]

_PROPERTY = re.compile(r"[A-Za-z_/][A-Za-z0-9_/\-.\[\]]{0,199}")
_MODEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")
#: JSBSim's conventional surface positions (rad), the default map for an aircraft of the jsbsim package
STANDARD_SURFACES = ("fcs/aileron-pos-rad", "fcs/rudder-pos-rad", "fcs/elevator-pos-rad")
#: the project's own aircraft: the paper-matching ones read npc/<c>-rad; jsbsim-full's actuators write npc/<c>-pos-rad
_PROJECT_SURFACES = {"npc_full": tuple(f"npc/{c}-pos-rad" for c in CONTROL_NAMES)}
_PAPER_MATCHING_SURFACES = tuple(f"npc/{c}-rad" for c in CONTROL_NAMES)


def jsbsim_root() -> Path:
    """The jsbsim package's data root (aircraft/, engine/, systems/), found without importing jsbsim."""
    spec = importlib.util.find_spec("jsbsim")
    if spec is None or not spec.submodule_search_locations:
        raise PlantError("the jsbsim package is not installed")
    return Path(list(spec.submodule_search_locations)[0])


def check_property_name(where: str, name: str) -> str:
    """A syntactically valid JSBSim property name (the catalogue check happens when the aircraft loads)."""
    if not isinstance(name, str) or not _PROPERTY.fullmatch(name):
        raise PlantError(f"{where}: {str(name)[:80]!r} is not a JSBSim property name (letters, digits, '/', '-', '_', "
                         "'.', '[n]')")
    return name


def _not_a_file(aircraft: str, file: Path) -> PlantError | None:
    """The error of an aircraft file NAME/NAME.xml that is there but not a regular file (a folder, a device, a
    dangling link), None if it is absent: such an entry is refused, never passed over for another aircraft."""
    if not (file.exists() or file.is_symlink()) or file.is_file():
        return None
    kind = "a folder" if file.is_dir() else "a dangling link" if not file.exists() else "not a regular file"
    return PlantError(f"aircraft {aircraft[:100]!r}: {str(file)[:300]} is {kind}; an aircraft is the file NAME/NAME.xml "
                      "in its folder NAME")


def resolve_aircraft(aircraft: str, aircraft_path: str | Path | None = None) -> tuple[str, Path]:
    """(JSBSim model name, directory holding the folder NAME/NAME.xml); PlantError listing where it looked, or
    naming an `aircraft_path` that is not a folder or a NAME.xml that is not a file."""
    text = str(aircraft)
    candidate = Path(text)
    if "/" in text or text.startswith("."):  # the path of an aircraft folder
        folder = candidate.expanduser().resolve()
        if (folder / f"{folder.name}.xml").is_file():
            return folder.name, folder.parent
        raise _not_a_file(text, folder / f"{folder.name}.xml") or PlantError(
            f"aircraft {text[:200]!r}: no {folder.name}.xml in that folder")
    if not _MODEL.fullmatch(text):
        raise PlantError(f"aircraft {text[:100]!r}: a name is letters, digits, '.', '+', '-', '_' (or give a folder path)")
    places = ([Path(aircraft_path).expanduser().resolve()] if aircraft_path else []) + [
        aircraft_models_dir(), jsbsim_root() / "aircraft"]
    if aircraft_path and not places[0].is_dir():  # a typo flew the shipped aircraft of that name instead
        raise PlantError(f"aircraft_path {str(aircraft_path)[:300]!r}: no such folder; it is a folder of aircraft "
                         "folders NAME/NAME.xml")
    for place in places:
        if (place / text / f"{text}.xml").is_file():
            return text, place
        if (refused := _not_a_file(text, place / text / f"{text}.xml")) is not None:
            raise refused
    raise PlantError(f"aircraft {text!r}: no {text}/{text}.xml in " + ", ".join(str(p) for p in places))


def aircraft_label(name: str, directory: Path) -> str:
    """How provenance names an aircraft: 'jsbsim:f16', 'jsb-npc:npc_fc1' or the folder's path."""
    if directory == jsbsim_root() / "aircraft":
        return f"jsbsim:{name}"
    if directory == aircraft_models_dir():
        return f"jsb-npc:{name}"
    return str(directory / name)


@dataclass(frozen=True)
class ControlChannel:
    """One of the law's controls on the aircraft: property = trim value + scale * u (u in rad), clipped to
    [low, high] in the property's units when given."""

    property: str
    scale: float = 1.0
    low: float = -math.inf
    high: float = math.inf

    def __post_init__(self) -> None:
        check_property_name("control property", self.property)
        if not (math.isfinite(self.scale) and self.scale != 0.0):
            raise PlantError(f"control {self.property}: scale must be a finite non-zero number, got {self.scale}")
        if not self.low < self.high:
            raise PlantError(f"control {self.property}: low {self.low} must be below high {self.high}")

    def as_dict(self) -> dict:
        out = {"property": self.property, "scale": self.scale}
        if math.isfinite(self.low):
            out["min"] = self.low
        if math.isfinite(self.high):
            out["max"] = self.high
        return out


def control_map_text(channels) -> str:
    """The control map as `identify` records it in a flight-condition file's provenance (and `run` compares)."""
    return "; ".join(f"{c} = {ch.property} = trim + {ch.scale:g} u" + (
        f" within [{ch.low:g}, {ch.high:g}]" if math.isfinite(ch.low) or math.isfinite(ch.high) else "")
        for c, ch in zip(CONTROL_NAMES, channels))


def default_control_map(name: str, overrides: Mapping[str, ControlChannel] | None = None) -> tuple[ControlChannel, ...]:
    """(aileron, rudder, elevator) channels: the project's own properties for its aircraft, JSBSim's standard
    surface positions otherwise (scale 1), with `overrides` per control."""
    if name in _PROJECT_SURFACES:
        props: Sequence[str] = _PROJECT_SURFACES[name]
    elif name.startswith("npc_"):
        props = _PAPER_MATCHING_SURFACES
    else:
        props = STANDARD_SURFACES
    overrides = dict(overrides or {})
    unknown = [k for k in overrides if k not in CONTROL_NAMES]
    if unknown:
        raise PlantError(f"controls: unknown {unknown}; the law's controls are {', '.join(CONTROL_NAMES)}")
    return tuple(overrides.get(c, ControlChannel(p)) for c, p in zip(CONTROL_NAMES, props))
