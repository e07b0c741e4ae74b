"""`jit`: numba's `njit` for the package's numeric core, with a compile cache scoped to this package.

The compiled code of the functions decorated here is cached in `user_cache_dir()/numba/<version>` (the version a
hash of the core's sources), never inside the installed package and without touching `NUMBA_CACHE_DIR` or any
other library's cache: each function gets a cache of its own whose locator is this package's folder, whatever was
imported first. Where that folder cannot be written, the core compiles in memory (one line on stderr says so). A
cache file that cannot be read (truncated, random bytes) is removed and the function compiled again: never a
traceback. Every decorated function stays callable as plain Python through its `py_func`.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path

from numba import njit
from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator

from .user_cache import user_cache_dir

__all__ = ["jit", "cache_dir", "compiled_count", "JITTED"]

#: modules that compile globals of theirs into the core without jitting anything
CONSTANT_MODULES = ("aircraft/flight_condition.py", "sim/layout.py", "runs/columns.py")
#: every function jitted in this process (compiled_count reads their statistics)
JITTED: list = []


def _version() -> str:
    """A hash of every module that jits (or compiles constants into) the core."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        source = path.read_bytes()
        name = path.relative_to(root).as_posix()
        if b"jit import jit" in source or name in CONSTANT_MODULES:
            digest.update(name.encode())
            digest.update(source)
    return digest.hexdigest()[:16]


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _find_cache_dir() -> Path | None:
    path = user_cache_dir() / "numba" / _version()
    if _writable(path):
        return path
    print(f"jsb-npc: cache folder {path} cannot be written; compiling in memory (about 30 s per process)",
          file=sys.stderr, flush=True)
    return None


_CACHE_DIR = _find_cache_dir()


def cache_dir() -> Path | None:
    """Where the compiled core is cached (None: compiled in memory, the folder could not be written)."""
    return _CACHE_DIR


class _Locator(_CacheLocator):
    """Every function of the core cached in the one folder of this version (the version already keys the
    sources, so the source stamp is the version)."""

    def __init__(self, py_func) -> None:
        #: the module and line: functions of the same name in two modules never share a file
        self._where = f"{py_func.__module__.replace('.', '_')}-{py_func.__code__.co_firstlineno}"

    def get_cache_path(self) -> str:
        return str(_CACHE_DIR)

    def get_source_stamp(self):
        return _CACHE_DIR.name

    def get_disambiguator(self) -> str:
        return self._where

    @classmethod
    def from_function(cls, py_func, py_file):
        return cls(py_func)


class _Impl(CompileResultCacheImpl):
    _locator_classes = [_Locator]


class _Cache(FunctionCache):
    """numba's function cache in this package's folder; a file it cannot read is removed (a miss, compiled again)."""

    _impl_class = _Impl

    def load_overload(self, sig, target_context):
        try:
            loaded = super().load_overload(sig, target_context)
        except Exception:  # noqa: BLE001 - any unreadable index or data file: drop it and compile
            self._remove_files()
            loaded = None
        if loaded is None:
            _say_compiling()
        return loaded

    def save_overload(self, sig, data):
        try:
            super().save_overload(sig, data)
        except Exception:  # noqa: BLE001 - a corrupted index met while saving, or a full disk: keep it in memory
            self._remove_files()

    def _remove_files(self) -> None:
        prefix = self._cache_file._index_name.removesuffix(".nbi")
        for name in os.listdir(self._cache_path):
            if name.startswith(prefix):
                try:
                    os.remove(os.path.join(self._cache_path, name))
                except OSError:
                    pass


_said = False


def _say_compiling() -> None:
    """One line, before the first function compiles in this process."""
    global _said
    if not _said:
        _said = True
        print(f"jsb-npc: compiling the numeric core (once: about 30 s, cached in {_CACHE_DIR})", file=sys.stderr,
              flush=True)


def jit(function):
    """`numba.njit(function)` cached in this package's folder (or in memory only); `.py_func` is the Python."""
    dispatcher = njit(cache=False)(function)
    if _CACHE_DIR is not None:
        dispatcher._cache = _Cache(function)
    JITTED.append(dispatcher)
    return dispatcher


def compiled_count() -> int:
    """How many signatures the core compiled (not loaded from the cache) in this process."""
    return sum(sum(d.stats.cache_misses.values()) for d in JITTED)
