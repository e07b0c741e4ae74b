"""Users' own laws: a package registers a controller class in the entry-point group `jsb_npc.laws`
(`[project.entry-points."jsb_npc.laws"] mylaw = "mypackage:MyLaw"`), and `controller.law = "mylaw"` flies it on
every plant and in studies. Scenario files name a registered law only: no module path is ever imported from them.

The class is built as `MyLaw(output_map, settings, period_s)` (the design model's output map, the law's
`ControllerSettings`, the controller period in s) and must offer `relative_degrees`, `reset()` and
`update(x, command) -> (u, e)` (`sim.loop.Controller`); an `observe(xdot, positions)` method, if it has one, is
given the plant's measured dx/dt and actuator positions before each update (as the INDI law is). A law that
also offers `x_s` (its integral states, one per output, rad s, settable) and `control(x, command) -> (u, e)` (the
update without advancing them) gets stability margins (`analysis.margins.linearisable`).
"""

from __future__ import annotations

from functools import lru_cache
from importlib.metadata import entry_points

from .rules import LAWS, ControllerError

__all__ = ["ENTRY_POINT_GROUP", "registered_laws", "law_class", "unknown_law"]

ENTRY_POINT_GROUP = "jsb_npc.laws"


@lru_cache(maxsize=1)
def _entry_points() -> dict:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def registered_laws() -> tuple[str, ...]:
    """The names of the installed packages' laws, sorted."""
    return tuple(sorted(_entry_points()))


def unknown_law(name: str) -> str | None:
    """None where `name` is a built-in or an installed law; else the message's tail: what it is not, what is allowed."""
    if name in LAWS or name in registered_laws():
        return None
    installed = registered_laws()
    return (f"{name!r} is not a law; allowed {', '.join(LAWS)}"
            + (f", or an installed one: {', '.join(installed)}" if installed else
               " (no package registers one in the entry points jsb_npc.laws)"))


def law_class(name: str):
    """The registered law `name`'s class; ControllerError (one line) where it is not installed or does not load."""
    entry = _entry_points().get(name)
    if entry is None:
        raise ControllerError(f"controller.law={name!r}: no such law installed (registered: "
                              f"{', '.join(registered_laws()) or 'none'})")
    try:
        return entry.load()
    except Exception as exc:  # a broken plug-in: say which and why, in one line
        raise ControllerError(f"controller.law={name!r}: its package's entry point {entry.value!r} does not load "
                              f"({type(exc).__name__}: {exc})") from None
