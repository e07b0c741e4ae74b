"""`--set key=value` overrides: the value is TOML (a bare word is a string), applied to a scenario's raw data."""

from __future__ import annotations

import tomllib
from typing import Any, Mapping, Sequence

from .fields import ScenarioError
from .table import EXCLUSIVE, SECTIONS, TOP_KEYS

__all__ = ["apply_overrides", "parse_value", "set_key", "assign"]

_MAX_VALUE = 100_000


def parse_value(text: str) -> Any:
    """The TOML value of `text`, or `text` itself when it is not TOML (a bare word is a string)."""
    if len(text) > _MAX_VALUE:
        raise ScenarioError(f"--set value of {len(text)} characters; allowed at most {_MAX_VALUE}")
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise ScenarioError("--set value nested too deeply") from None


def apply_overrides(raw: Mapping[str, Any], assignments: Sequence[str], what: str = "--set") -> dict[str, Any]:
    """Apply `section.key=value` (or top-level `key=value`) assignments to a copy of `raw`; `what` starts the error
    messages (set_key's).

    An assignment to one of an exclusive pair (q0/q, r0/r, k1,k0/k: `Key.excludes`) removes the other.
    """
    if isinstance(assignments, str):  # one assignment, not a list of its characters
        raise ScenarioError(f"overrides {assignments[:80]!r}: expected a list of key=value strings, e.g. "
                            "['controller.q0=10']")
    data = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in raw.items()}
    for assignment in assignments:
        if not isinstance(assignment, str):
            raise ScenarioError(f"override {assignment!r:.80}: expected a key=value string, e.g. controller.q0=10")
        if "=" not in assignment:
            raise ScenarioError(f"{what} {assignment[:80]!r}: expected key=value, e.g. controller.q0=10")
        path, value_text = assignment.split("=", 1)
        set_key(data, path.strip(), parse_value(value_text), what)
    return data


def set_key(data: dict[str, Any], key: str, value: Any, what: str = "--set") -> None:
    """data[key] = value in place for a key of the --set syntax: `key`, `section.key`, `section.table.key`
    (e.g. plant.derivative_scale.l_beta) or `section.table.name.key`; `what` starts the error messages."""
    parts = key.split(".")
    shown = key[:80]
    if len(parts) == 1:
        if parts[0] not in TOP_KEYS or parts[0] in SECTIONS:
            raise ScenarioError(f"{what} {shown!r}: unknown key; allowed: {', '.join(k for k in TOP_KEYS if k not in SECTIONS)} "
                                f"or section.key with a section of {', '.join(SECTIONS)}")
        data[parts[0]] = value
        return
    if len(parts) > 4 or not all(parts):
        raise ScenarioError(f"{what} {shown!r}: key must be 'key', 'section.key' or 'section.table.key'")
    section, name = parts[0], parts[1]
    if section not in SECTIONS:
        raise ScenarioError(f"{what} {shown!r}: unknown section {section[:40]!r}; allowed: {', '.join(SECTIONS)}")
    table = data.get(section, {})
    if not isinstance(table, Mapping):
        raise ScenarioError(f"{what} {shown!r}: {section} is not a table")
    if len(parts) == 2:
        table = {k: v for k, v in table.items() if k not in EXCLUSIVE[section].get(name, ())}
    data[section] = dict(table)
    assign(data, parts, value, shown, what)


def assign(data: dict[str, Any], parts: Sequence[str], value: Any, shown: str | None = None, what: str = "--set") -> None:
    """Set data[parts[0]][parts[1]]... = value in place, copying each nested table on the way (so `data`'s tables
    may be shared with the caller's), creating missing ones. `shown` names the key in errors."""
    shown = shown or ".".join(parts)[:80]
    table = data
    for i, part in enumerate(parts[:-1]):
        inner = table.get(part, {})
        if not isinstance(inner, Mapping):
            raise ScenarioError(f"{what} {shown!r}: {'.'.join(parts[:i + 1])} is not a table")
        table[part] = dict(inner)
        table = table[part]
    table[parts[-1]] = value
