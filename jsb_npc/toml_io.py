"""TOML in (the standard library's tomllib) and out (tomli-w, which escapes every control character),
with a comment header and an atomic write."""

from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path
from typing import Any, Mapping

import tomli_w

from .atomic import write_text_atomic

__all__ = ["read_toml", "read_toml_file", "dumps_toml", "write_toml", "MAX_TOML_BYTES", "regular_file_size"]

#: the largest TOML file a user may give (a scenario, a study): far above any real one, far below memory
MAX_TOML_BYTES = 16 * 2**20
_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket"))


def regular_file_size(path: str | Path) -> tuple[int | None, str]:
    """(size in bytes, "") of a regular file (symbolic links followed), else (None, what it is instead: "a folder",
    "a character device", ..., or "missing"); never opens it (a named pipe would block, /dev/zero never ends)."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        return None, "missing"
    except (OSError, ValueError) as exc:
        return None, f"unreadable ({type(exc).__name__})"
    if stat.S_ISREG(info.st_mode):
        return info.st_size, ""
    return None, next((name for test, name in _KINDS if test(info.st_mode)), "not a regular file")


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file into a dict."""
    with open(path, "rb") as handle:
        return tomllib.load(handle)


def read_toml_file(path: str | Path, what: str, error: type[Exception]) -> dict[str, Any]:
    """Parse a user's TOML file; a missing, unreadable or malformed one raises `error` in one line naming it as
    `what` (e.g. "scenario file")."""
    shown = str(path)[:200]
    size, kind = regular_file_size(path)
    if kind == "missing":
        raise error(f"{what} {shown!r} does not exist")
    if size is None:
        raise error(f"{what} {shown!r}: {kind}, not a regular file; give a TOML file")
    if size > MAX_TOML_BYTES:
        raise error(f"{what} {shown!r}: {size / 2**20:.1f} MiB; allowed at most {MAX_TOML_BYTES // 2**20} MiB")
    try:
        with open(path, "rb") as handle:  # at most the cap, should it grow meanwhile
            data = handle.read(MAX_TOML_BYTES + 1)
        if len(data) <= MAX_TOML_BYTES:
            return tomllib.loads(data.decode("utf-8"))
    except FileNotFoundError:
        raise error(f"{what} {shown!r} does not exist") from None
    except (OSError, ValueError) as exc:
        raise error(f"{what} {shown!r}: cannot read it ({type(exc).__name__}: {str(exc)[:120]})") from None
    except RecursionError:
        raise error(f"{what} {shown!r}: nested too deeply to be a {what.split()[0]}") from None
    raise error(f"{what} {shown!r}: grew past {MAX_TOML_BYTES // 2**20} MiB while read; allowed at most that")


def dumps_toml(data: Mapping[str, Any], header: str = "") -> str:
    """`data` as TOML (floats by repr, so values round-trip bit for bit), after `header` as # comments."""
    lines = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return lines + ("\n" if lines else "") + tomli_w.dumps(dict(data))


def write_toml(path: str | Path, data: Mapping[str, Any], header: str = "") -> None:
    """Write `data` as TOML to `path` through a temporary file and a rename."""
    write_text_atomic(path, dumps_toml(data, header))
