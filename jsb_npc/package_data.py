"""Where the package's shipped aircraft data are, for every layer that reads them (the aircraft, the code's
fingerprint)."""

from __future__ import annotations

from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

__all__ = ["aircraft_models_root"]


def aircraft_models_root() -> Traversable:
    """The shipped aircraft data: the `jsb_npc.aircraft_models` package (a wheel, an editable install), or the
    top-level aircraft_models/ of a source checkout whose jsb_npc/ is the one imported (`python -m jsb_npc` in
    the checkout, which Python prefers to the installed package; there is no such package in the tree)."""
    try:
        return files("jsb_npc.aircraft_models")
    except ModuleNotFoundError:
        checkout = Path(__file__).resolve().parents[1] / "aircraft_models"
        if (checkout / "fc1.toml").is_file():
            return checkout
        raise
