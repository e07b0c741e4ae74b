"""Numbers as the reports print them: measured values to a few significant digits, the paper's printed values
verbatim, an empty cell where there is no value, and never a negative zero."""

from __future__ import annotations

import math

import pandas as pd

__all__ = ["fmt", "fixed", "verbatim", "no_negative_zero"]


def _missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _clean(text: str) -> str:
    """'-0', '-0.0', '-0.00' -> without the sign."""
    return text[1:] if text.startswith("-") and text.strip("-0.") == "" else text


def fmt(value, digits: int = 3) -> str:
    """A measured value to `digits` significant digits ('' for none, no '-0')."""
    if _missing(value):
        return ""
    if isinstance(value, str):
        return value
    return _clean(f"{value:.{digits}g}")


def fixed(value, decimals: int = 1) -> str:
    """A measured value to `decimals` decimals ('' for none, no '-0.0')."""
    return "" if _missing(value) else _clean(f"{value:.{decimals}f}")


def verbatim(value) -> str:
    """A printed value as the paper prints it: 20.97 stays 20.97, 1.229 stays 1.229, 3.0 is '3' ('' for none)."""
    if _missing(value):
        return ""
    if isinstance(value, int) or float(value).is_integer():
        return str(int(value))
    return repr(float(value))


def no_negative_zero(frame: pd.DataFrame) -> pd.DataFrame:
    """The frame with -0.0 turned into 0.0 in every float column (x + 0.0 changes no other value)."""
    out = frame.copy()
    for column in out.columns:
        if pd.api.types.is_float_dtype(out[column]):
            out[column] = out[column] + 0.0
    return out
