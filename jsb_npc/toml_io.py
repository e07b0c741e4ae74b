"""TOML in (the standard library's tomllib) and out (tomli-w, which escapes every control character),
with a comment header and an atomic write."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Mapping

import tomli_w

from .atomic import write_text_atomic

__all__ = ["read_toml", "read_toml_file", "dumps_toml", "write_toml"]


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file into a dict."""
    with open(path, "rb") as handle:
        return tomllib.load(handle)


def read_toml_file(path: str | Path, what: str, error: type[Exception]) -> dict[str, Any]:
    """Parse a user's TOML file; a missing, unreadable or malformed one raises `error` in one line naming it as
    `what` (e.g. "scenario file")."""
    shown = str(path)[:200]
    try:
        return read_toml(path)
    except FileNotFoundError:
        raise error(f"{what} {shown!r} does not exist") from None
    except (OSError, ValueError) as exc:
        raise error(f"{what} {shown!r}: cannot read it ({type(exc).__name__}: {str(exc)[:120]})") from None
    except RecursionError:
        raise error(f"{what} {shown!r}: nested too deeply to be a {what.split()[0]}") from None


def dumps_toml(data: Mapping[str, Any], header: str = "") -> str:
    """`data` as TOML (floats by repr, so values round-trip bit for bit), after `header` as # comments."""
    lines = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return lines + ("\n" if lines else "") + tomli_w.dumps(dict(data))


def write_toml(path: str | Path, data: Mapping[str, Any], header: str = "") -> None:
    """Write `data` as TOML to `path` through a temporary file and a rename."""
    write_text_atomic(path, dumps_toml(data, header))
