"""The paper's cases, shipped as scenario files inside the package (`jsb_npc/scenario/cases/`)."""

from __future__ import annotations

from importlib.resources import as_file, files
from pathlib import Path

from ..toml_io import regular_file_size
from .fields import ScenarioError
from .schema import Scenario, load_scenario

__all__ = ["PAPER_CASES", "AIRCRAFT_CASES", "THEORY_CASES", "REPRODUCED_CASES", "case_names", "load_case",
           "shipped_case_name"]

#: the cases `jsb-npc reproduce` runs, in the paper's order
PAPER_CASES = ("A1.1", "A1.2", "A1.3", "A1.3b", "A1.4", "A2.1", "A2.2", "R1")
#: cases on a JSBSim aircraft with a design model identified from it (`jsb-npc reproduce` runs them after)
AIRCRAFT_CASES = ("F16.1",)
#: cases of the paper's theory that are not its maneuvers (`jsb-npc reproduce` gives each a section of its own)
THEORY_CASES = ("Z1",)
#: what `jsb-npc reproduce` runs by default
REPRODUCED_CASES = PAPER_CASES + AIRCRAFT_CASES + THEORY_CASES
_CASES = files("jsb_npc.scenario") / "cases"


def case_names() -> list[str]:
    """Every shipped case, paper order first."""
    shipped = sorted(p.name[:-5] for p in _CASES.iterdir() if p.name.endswith(".toml"))
    ordered = REPRODUCED_CASES
    return [c for c in ordered if c in shipped] + [c for c in shipped if c not in ordered]


def shipped_case_name(name: str) -> str | None:
    """The shipped case `name` names, as it is spelled ('A1.2' for 'a1.2'), or None."""
    return next((c for c in case_names() if c.lower() == name.lower()), None)


def load_case(case_or_file: str | Path) -> Scenario:
    """The Scenario of a shipped case name (case-insensitive), or of a scenario file."""
    shipped = shipped_case_name(str(case_or_file))
    if shipped is not None:
        with as_file(_CASES / f"{shipped}.toml") as path:
            return load_scenario(path)
    path = Path(case_or_file)
    if regular_file_size(path)[0] is None:  # a folder, a device, a pipe: never opened
        raise ScenarioError(f"{str(case_or_file)[:200]!r} is neither a shipped case ({', '.join(case_names())}) "
                            "nor a scenario file")
    return load_scenario(path)
