"""TOML in (the standard library's tomllib) and out (tomli-w, which escapes every control character),
with a comment header and an atomic write."""

from __future__ import annotations

import os
import re
import stat
import tomllib
from pathlib import Path
from typing import Any, Mapping

import tomli_w

from .atomic import write_text_atomic

__all__ = ["read_toml", "read_toml_file", "dumps_toml", "write_toml", "MAX_TOML_BYTES", "regular_file_size"]

#: the largest TOML file a user may give (a scenario, a study): far above any real one, far below memory
MAX_TOML_BYTES = 16 * 2**20
#: a TOML key (bare, quoted or dotted), as it is written
_SEGMENT = r'(?:"(?:[^"\\]|\\.)*"|\'[^\']*\'|[A-Za-z0-9_-]+)'
_KEY = rf"{_SEGMENT}(?:[ \t]*\.[ \t]*{_SEGMENT})*"
_KEY_LINE = re.compile(rf"[ \t]*({_KEY})[ \t]*=")
_HEADER = re.compile(rf"[ \t]*(\[\[?)[ \t]*({_KEY})[ \t]*\]")
_AT = re.compile(r"\s*\(at line (\d+), column (\d+)\)$")
#: tomllib's words for a key or table given again
_TWICE = ("Cannot overwrite a value", "Cannot declare", "Cannot mutate immutable namespace")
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
    text = ""
    try:
        with open(path, "rb") as handle:  # at most the cap, should it grow meanwhile
            data = handle.read(MAX_TOML_BYTES + 1)
        if len(data) <= MAX_TOML_BYTES:
            text = data.decode("utf-8")
            # a UTF-8 byte order mark (some editors write one): not TOML's, read past (an "Invalid statement" before)
            return tomllib.loads(text[1:] if text.startswith("\ufeff") else text)
    except FileNotFoundError:
        raise error(f"{what} {shown!r} does not exist") from None
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise error(f"{what} {shown!r}: not UTF-8 text (byte 0x{data[exc.start]:02x} at byte offset {exc.start}, line "
                    f"{line}); TOML is UTF-8: save the file as UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} {shown!r}: cannot read it as TOML{_toml_problem(text, str(exc))}") from None
    except (OSError, ValueError) as exc:
        raise error(f"{what} {shown!r}: cannot read it ({type(exc).__name__}: {str(exc)[:120]})") from None
    except RecursionError:
        raise error(f"{what} {shown!r}: nested too deeply to be a {what.split()[0]}") from None
    raise error(f"{what} {shown!r}: grew past {MAX_TOML_BYTES // 2**20} MiB while read; allowed at most that")


def _toml_problem(text: str, message: str) -> str:
    """tomllib's message of `text`, the key or table given again named (tomllib says "Cannot overwrite a value (at
    line 4, column 17)" without it): the key as written on that line, below the table header in force there."""
    at = _AT.search(message)
    words = " ".join(message.split())[:200]
    if at is None or not message.startswith(_TWICE):
        return f" ({words})"
    lines = text.lstrip("\ufeff").splitlines()
    number = int(at.group(1))
    line = lines[number - 1] if 0 < number <= len(lines) else ""
    where = f"line {number}, column {at.group(2)}; TOML: {words[:at.start()].strip()[:80]}"
    if header := _HEADER.match(line):
        kind = "array of tables" if header.group(1) == "[[" else "table"
        return (f": the {kind} [{header.group(2)[:100]}] is declared twice or over a key set before ({where}); "
                "declare each once")
    if key := _KEY_LINE.match(line):
        table = next((h.group(2) for h in map(_HEADER.match, reversed(lines[:number - 1])) if h), "")
        name = f"{table}.{key.group(1)}" if table else key.group(1)
        return f": the key {name[:200]} is set twice ({where}); set each key once"
    return f" ({words})"


def dumps_toml(data: Mapping[str, Any], header: str = "") -> str:
    """`data` as TOML (floats by repr, so values round-trip bit for bit), after `header` as # comments."""
    lines = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return lines + ("\n" if lines else "") + tomli_w.dumps(dict(data))


def write_toml(path: str | Path, data: Mapping[str, Any], header: str = "") -> None:
    """Write `data` as TOML to `path` through a temporary file and a rename."""
    write_text_atomic(path, dumps_toml(data, header))
