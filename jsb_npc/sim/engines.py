"""The engines a run can fly on and the one chosen (light: no compiled code is loaded to check a setting)."""

from __future__ import annotations

import os

from ..errors import UserError

__all__ = ["ENGINES", "EngineError", "engine_setting"]

#: "compiled": the loop's steps called from numba's compiled driver; "python": the same steps driven from Python
ENGINES = ("compiled", "python")


class EngineError(UserError):
    """An engine name that is not one of ENGINES."""


def engine_setting(engine: str = "auto") -> str:
    """The engine a run flies: `engine`, or for "auto" JSB_NPC_ENGINE (unset or empty: compiled). UserError naming
    the bad value otherwise."""
    source = "engine"
    if engine == "auto":
        engine, source = os.environ.get("JSB_NPC_ENGINE") or "compiled", "JSB_NPC_ENGINE"
    if engine not in ENGINES:
        raise EngineError(f"{source}={engine!r}: allowed {', '.join(ENGINES)}")
    return engine
