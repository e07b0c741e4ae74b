"""JSON that every parser reads (RFC 8259 has no NaN or Infinity): a value that is not a finite number is written
as null, and read back as NaN where a number was meant (the metrics of a run)."""

from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["dumps_json", "null_as_nan"]


def _finite_or_null(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_null(v) for v in value]
    return value


def dumps_json(value: Any, indent: int | None = None) -> str:
    """`value` as strict JSON: NaN and +-inf (in any dict or list) as null."""
    return json.dumps(_finite_or_null(value), indent=indent, allow_nan=False)


def null_as_nan(value: Any) -> Any:
    """`value` (parsed JSON of numbers, strings and their dicts and lists) with every null as NaN."""
    if value is None:
        return math.nan
    if isinstance(value, dict):
        return {k: null_as_nan(v) for k, v in value.items()}
    if isinstance(value, list):
        return [null_as_nan(v) for v in value]
    return value
