"""The paper's cases as scenario files shipped with the package."""

from __future__ import annotations

from pathlib import Path

__all__ = ["CASES_DIR", "PAPER_CASES", "case_names", "case_path", "load_case_or_file"]

CASES_DIR = Path(__file__).resolve().parent
#: the cases `jsb-npc reproduce` runs, in the paper's order
PAPER_CASES = ("A1.1", "A1.2", "A1.3", "A1.3b", "A1.4", "A2.1", "A2.2", "R1")


def case_names() -> list[str]:
    """Every shipped case, paper order first."""
    shipped = sorted(p.stem for p in CASES_DIR.glob("*.toml"))
    return [c for c in PAPER_CASES if c in shipped] + [c for c in shipped if c not in PAPER_CASES]


def case_path(name: str) -> Path | None:
    """The shipped file of case `name` (case-insensitive), or None."""
    for shipped in case_names():
        if shipped.lower() == name.lower():
            return CASES_DIR / f"{shipped}.toml"
    return None


def load_case_or_file(case_or_file: str | Path):
    """The Scenario of a shipped case name, or of a scenario file; ScenarioError naming both otherwise."""
    from ..scenario import ScenarioError, load_scenario

    path = case_path(str(case_or_file))
    if path is None:
        path = Path(case_or_file)
        if not path.is_file():
            raise ScenarioError(f"{str(case_or_file)!r} is neither a shipped case ({', '.join(case_names())}) nor a file")
    return load_scenario(path)
