"""Where the shipped aircraft data live: the `jsb_npc.aircraft_models` package, found with importlib.resources.

JSBSim needs a real directory. An installed package on a file system is one already; a package inside
a zip archive is extracted once per process to a temporary directory that is removed at exit.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
from functools import cache
from importlib.resources.abc import Traversable
from pathlib import Path

from ..package_data import aircraft_models_root

__all__ = ["aircraft_models_dir", "SHIPPED_CONDITIONS"]

#: flight conditions shipped as aircraft_models/<name>.toml: FC1 and FC2 each with its paper-matching JSBSim
#: aircraft; F16 identified from the jsbsim package's F-16 (`jsb-npc identify`)
SHIPPED_CONDITIONS = ("FC1", "FC2", "F16")


def _copy_tree(source: Traversable, target: Path) -> None:
    for item in source.iterdir():
        if item.is_dir():
            (target / item.name).mkdir()
            _copy_tree(item, target / item.name)
        else:
            (target / item.name).write_bytes(item.read_bytes())


@cache
def aircraft_models_dir() -> Path:
    """A real directory holding fc1.toml, fc2.toml, airframe.toml and the JSBSim aircraft folders."""
    root = aircraft_models_root()
    if isinstance(root, Path):
        return root
    extracted = Path(tempfile.mkdtemp(prefix="jsb-npc-aircraft-"))
    atexit.register(shutil.rmtree, extracted, True)
    _copy_tree(root, extracted)
    return extracted
