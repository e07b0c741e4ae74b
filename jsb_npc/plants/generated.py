"""Aircraft files generated at run time into temporary folders of this process (removed at its exit, also where it
is a worker process of a pool or a Dask cluster), one per distinct content: the paper-matching aircraft of a user's
own flight condition, and jsbsim-full with other mass properties."""

from __future__ import annotations

import atexit
import multiprocessing.util
import os
import shutil
import tempfile
from collections import OrderedDict
from pathlib import Path
from typing import Callable, Hashable

from ..aircraft.airframe import load_airframe
from ..atomic import write_utf8
from ..aircraft.data import aircraft_models_dir
from ..aircraft.flight_condition import load_flight_condition
from ..aircraft.full_xml import FULL_AIRCRAFT, MassOffsets, full_xml

__all__ = ["generated_aircraft", "full_aircraft", "remove_generated", "MAX_GENERATED"]

#: key -> (model name, directory, id of the process that wrote it)
_GENERATED: OrderedDict[Hashable, tuple[str, Path, int]] = OrderedDict()
#: variants kept at once (26 KB each): a Monte Carlo over the mass of thousands of runs would otherwise leave a folder
#: per run in the temporary directory until the worker exits. The oldest is removed (and written again if it is asked
#: for again); a plant built from it earlier and reset after 256 newer variants would no longer find its file.
MAX_GENERATED = 256
#: the processes whose exit removes their folders (multiprocessing's exit hook, run by its workers too)
_CLEANED_AT_EXIT: set[int] = set()


def generated_aircraft(key: Hashable, name: str, text: Callable[[], str]) -> tuple[str, Path]:
    """(JSBSim model name, aircraft directory) of aircraft `name` whose file is `text()`, written once per `key` (the
    content's identity) into a temporary folder of this process (the MAX_GENERATED most recent kept)."""
    if key in _GENERATED:
        _GENERATED.move_to_end(key)
        return _GENERATED[key][:2]
    if os.getpid() not in _CLEANED_AT_EXIT:  # a worker process ends through os._exit, which skips atexit
        _CLEANED_AT_EXIT.add(os.getpid())
        multiprocessing.util.Finalize(None, remove_generated, exitpriority=0)
    directory = Path(tempfile.mkdtemp(prefix="jsb-npc-aircraft-"))
    (directory / name).mkdir()
    write_utf8(directory / name / f"{name}.xml", text())
    _GENERATED[key] = (name, directory, os.getpid())
    while len(_GENERATED) > MAX_GENERATED:
        _, (_, oldest, owner) = _GENERATED.popitem(last=False)
        if owner == os.getpid():  # a forked worker leaves its parent's folders alone (the parent still uses them)
            shutil.rmtree(oldest, ignore_errors=True)  # JSBSim read its file when the plant using it was built
    return _GENERATED[key][:2]


@atexit.register
def remove_generated() -> None:
    """The folders this process wrote (at its exit, or where a signal ends it)."""
    for _, directory, owner in _GENERATED.values():
        if owner == os.getpid():
            shutil.rmtree(directory, ignore_errors=True)


def full_aircraft(mass: MassOffsets) -> tuple[str, Path]:
    """jsbsim-full with mass properties `mass`: the shipped file when nominal, else a generated variant (exact: the
    file states the mass, inertias and CG, which JSBSim reads as it reads the shipped ones)."""
    if mass.nominal:
        return FULL_AIRCRAFT, aircraft_models_dir()
    return generated_aircraft(("npc_full", mass), FULL_AIRCRAFT,
                              lambda: full_xml(load_flight_condition("FC1"), load_airframe(), mass))
