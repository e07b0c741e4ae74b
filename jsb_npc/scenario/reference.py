"""The scenario reference: one Markdown table per section, rendered from `table` (docs/scenarios.md shows it)."""

from __future__ import annotations

import json
from typing import Any

from ..plants.options import PLANT_MODELS
from .keys import JSBSIM_PLANTS, Key, Section
from .table import SECTION_TABLES

__all__ = ["markdown", "section_markdown", "allowed_text"]

_HEAD = ("key", "type", "default", "unit", "allowed", "plant models", "help")


def allowed_text(key: Key) -> str:
    """The allowed values of a key in words, from its kind and range."""
    if key.allowed:
        return key.allowed
    if key.choices:
        return ", ".join(key.choices)
    if key.kind == "boolean":
        return "true, false"
    if key.kind == "whole":
        return f"{key.bounds[0]}..{key.bounds[1]}"
    if key.kind == "number":
        if key.bounds is not None:
            lo, hi = key.bounds
            return f"{lo:g} < x < {hi:g}" if key.open_bounds else f"{lo:g}..{hi:g}"
        sign = "> 0, " if key.positive else ">= 0, " if key.nonnegative else ""
        return f"{sign}within +-{key.magnitude:g}"
    if key.kind == "text":
        return f"text, at most {key.max_length or 2000} characters"
    return ""


def _models(key: Key) -> str:
    if key.models == PLANT_MODELS:
        return "all"
    return "JSBSim plants" if key.models == JSBSIM_PLANTS else ", ".join(key.models)


def _default(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, (tuple, list)):
        return f"`[{', '.join(json.dumps(v) for v in value)}]`"
    if isinstance(value, dict):
        return "`{}`" if not value else f"`{value}`"
    return f"`{json.dumps(value)}`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def section_markdown(section: Section) -> str:
    """One section's table: a row per key; the plant-models column only where a key is model-specific."""
    models = any(k.models != PLANT_MODELS for k in section.keys)
    head = [h for h in _HEAD if models or h != "plant models"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key in section.keys:
        cells = [f"`{key.name}`", key.kind, _default(key.default), key.unit, allowed_text(key)]
        cells += [_models(key)] if models else []
        rows.append("| " + " | ".join(_cell(c) for c in cells + [key.help]) + " |")
    return "\n".join(rows) + "\n"


def markdown() -> str:
    """Every section's table under a heading of its own (`[plant]`, ...; the top level first)."""
    parts = []
    for section in SECTION_TABLES:
        title = f"`[{section.name}]`" if section.name else "Top level"
        parts.append(f"### {title}\n\n{section_markdown(section)}")
    return "\n".join(parts)
