"""Checks of single scenario values: each raises ScenarioError naming the key and what is allowed."""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from ..errors import UserError

__all__ = ["ScenarioError", "number", "whole", "text", "choice", "boolean", "table", "per_output", "MAX_MAGNITUDE"]

#: numbers in a scenario are finite and within +-1e9 (gains, weights, angles, times)
MAX_MAGNITUDE = 1e9
_MAX_TEXT = 2000


class ScenarioError(UserError):
    """A scenario that cannot be run; the message names the key and what is allowed."""


def number(key: str, value: Any, positive: bool = False, nonnegative: bool = False,
           magnitude: float = MAX_MAGNITUDE) -> float:
    """A finite int or float (not a bool) within +-magnitude."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{key}: expected a number, got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x) or abs(x) > magnitude:
        raise ScenarioError(f"{key}: {_show(value)} is out of range; allowed: finite numbers within +-{magnitude:g}")
    if positive and not x > 0:
        raise ScenarioError(f"{key}: must be positive, got {_show(value)}")
    if nonnegative and x < 0:
        raise ScenarioError(f"{key}: must be >= 0, got {_show(value)}")
    return x


def whole(key: str, value: Any, low: int, high: int) -> int:
    """An int (not a bool) in low..high."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ScenarioError(f"{key}: expected a whole number {low}..{high}, got {_show(value)}")
    return value


def text(key: str, value: Any, max_length: int = _MAX_TEXT) -> str:
    """A string of printable characters (tab allowed), at most `max_length` long."""
    if not isinstance(value, str):
        raise ScenarioError(f"{key}: expected a string, got {_show(value)}")
    bad = next((ch for ch in value if (ord(ch) < 32 and ch != "\t") or 127 <= ord(ch) < 160), None)
    if bad is not None:
        raise ScenarioError(f"{key}: control character {bad!r} is not allowed; use printable text")
    if len(value) > max_length:
        raise ScenarioError(f"{key}: {len(value)} characters; allowed at most {max_length}")
    return value


def choice(key: str, value: Any, allowed: Sequence[str]) -> str:
    """One of `allowed`."""
    if not isinstance(value, str) or value not in allowed:
        raise ScenarioError(f"{key}: {_show(value)} is not allowed; allowed: {', '.join(allowed)}")
    return value


def boolean(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(f"{key}: expected true or false, got {_show(value)}")
    return value


def table(key: str, value: Any, allowed: Sequence[str]) -> dict:
    """A mapping whose keys are all in `allowed`."""
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{key or 'scenario'}: expected a table, got {_show(value)}")
    for k in value:
        if k not in allowed:
            where = f"{key}.{k}" if key else k
            raise ScenarioError(f"unknown key {_show(where)}; allowed here: {', '.join(allowed)}")
    return dict(value)


def per_output(key: str, value: Any, m: int, positive: bool = True) -> tuple[float, ...]:
    """A scalar (the same for every output) or a list of m numbers."""
    if isinstance(value, list):
        if len(value) != m:
            raise ScenarioError(f"{key}: expected {m} values (one per output), got {len(value)}")
        return tuple(number(f"{key}[{i}]", v, positive=positive) for i, v in enumerate(value))
    return (number(key, value, positive=positive),) * m


def _show(value: Any) -> str:
    """A value for an error message: repr, one line, at most 80 characters."""
    try:
        shown = repr(value)
    except (RecursionError, ValueError):
        shown = f"<{type(value).__name__}>"
    return shown if len(shown) <= 80 else shown[:77] + "..."
