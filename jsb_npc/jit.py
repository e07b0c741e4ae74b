"""`jit`: numba's `njit` for the package's numeric core, with a compile cache scoped to this package.

The compiled code of the functions decorated here is cached in `user_cache_dir()/numba/<version>`, never inside the
installed package and without touching `NUMBA_CACHE_DIR` or any other library's cache: each function gets a cache
of its own whose locator is this package's folder, whatever was imported first. The version is a hash of every
function jitted so far (its bytecode, its constants and the values of the module globals it reads, which numba
compiles in), taken when a function is first compiled or loaded: numba's own index does not see a change in a
callee or in a global constant, this folder does. A folder that cannot be written is still read where it can be
(a read-only install of a filled cache); where it cannot be created the core compiles in memory, and one line on
stderr says so. A cache file that cannot be read (truncated, random bytes) is removed and the function compiled
again: never a traceback. Every decorated function stays callable as plain Python through its `py_func`; with
NUMBA_DISABLE_JIT=1 the functions are plain Python.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path

from numba import config, njit
from numba.core.caching import CompileResultCacheImpl, FunctionCache, NullCache, _CacheLocator

from .user_cache import user_cache_dir

__all__ = ["jit", "cache_dir", "compiled_count", "JITTED", "DISABLED"]

#: every function jitted in this process (their code versions the cache folder; compiled_count reads their stats)
JITTED: list = []
#: NUMBA_DISABLE_JIT=1: the core runs as plain Python (slowly), nothing is compiled or cached
DISABLED = bool(config.DISABLE_JIT)
_FOLDERS: dict[int, Path | None] = {}
_said: set[str] = set()


def _say(what: str, text: str) -> None:
    """One line on stderr, once per process and kind."""
    if what not in _said:
        _said.add(what)
        print(f"jsb-npc: {text}", file=sys.stderr, flush=True)


def _version() -> str:
    """A hash of every function jitted so far: bytecode, constants, and the values of the globals it reads; taken in
    the order of their names, not of their imports, so that two commands that import the core's modules in another
    order share one folder (`margins` had compiled its own copy of what `run` had cached)."""
    digest = hashlib.sha256()
    for dispatcher in sorted(JITTED, key=lambda d: (d.py_func.__module__, d.py_func.__qualname__,
                                                    d.py_func.__code__.co_firstlineno)):
        function = dispatcher.py_func
        code = function.__code__
        digest.update(f"{function.__module__}.{function.__qualname__}".encode())
        digest.update(code.co_code)
        digest.update(repr(code.co_consts).encode())
        for name in code.co_names:
            value = function.__globals__.get(name)
            if isinstance(value, (bool, int, float, str, tuple)):
                digest.update(f"{name}={value!r}".encode())
    return digest.hexdigest()[:16]


def _readable_folder(path: Path) -> bool:
    return path.is_dir() and os.access(path, os.R_OK | os.X_OK)


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def cache_dir() -> Path | None:
    """Where the compiled core is cached for the functions jitted so far (None: compiled in memory only)."""
    count = len(JITTED)
    if count not in _FOLDERS:
        root = user_cache_dir()
        path = root / "numba" / _version() if root else None
        if DISABLED:
            _FOLDERS[count] = None
        elif path is None:
            _say("unwritable", "no cache folder (no XDG_CACHE_HOME and no home directory); compiling in memory (about "
                               "30 s per process)")
            _FOLDERS[count] = None
        elif _writable(path) or _readable_folder(path):
            _FOLDERS[count] = path
        else:
            _say("unwritable", f"cache folder {path} cannot be written; compiling in memory (about 30 s per process)")
            _FOLDERS[count] = None
    return _FOLDERS[count]


class _Locator(_CacheLocator):
    """Every function of the core cached in the folder of its version (the version already keys the code, so the
    source stamp is the version)."""

    def __init__(self, py_func, folder: Path) -> None:
        #: the module and line: functions of the same name in two modules never share a file
        self._where = f"{py_func.__module__.replace('.', '_')}-{py_func.__code__.co_firstlineno}"
        self._folder = folder

    def get_cache_path(self) -> str:
        return str(self._folder)

    def get_source_stamp(self):
        return self._folder.name

    def get_disambiguator(self) -> str:
        return self._where

    @classmethod
    def from_function(cls, py_func, py_file):
        return cls(py_func, cache_dir())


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
            _say("compiling", f"compiling the numeric core for this kind of run (about 30 s the first time, seconds for "
                               f"a later kind; once, cached in {self._cache_path})")
        return loaded

    def save_overload(self, sig, data):
        try:
            super().save_overload(sig, data)
        except Exception:  # noqa: BLE001 - a corrupted index met while saving, a read-only or full disk: in memory
            self._remove_files()

    def _remove_files(self) -> None:
        prefix = self._cache_file._index_name.removesuffix(".nbi")
        try:
            names = os.listdir(self._cache_path)
        except OSError:
            return
        for name in names:
            if name.startswith(prefix):
                try:
                    os.remove(os.path.join(self._cache_path, name))
                except OSError:
                    pass


class _LazyCache:
    """The function's cache, made when numba first asks for it (the first compile or load), so that the version
    covers every function jitted by then: its callees among them."""

    def __init__(self, function) -> None:
        self._function = function
        self._real = None

    def __getattr__(self, name: str):
        if self._real is None:
            self._real = NullCache() if cache_dir() is None else _Cache(self._function)
        return getattr(self._real, name)


def jit(function):
    """`numba.njit(function)` cached in this package's folder (or in memory only); `.py_func` is the Python."""
    dispatcher = njit(cache=False)(function)
    if DISABLED:  # numba hands the function back as it is
        function.py_func = function
        return function
    dispatcher._cache = _LazyCache(function)
    JITTED.append(dispatcher)
    return dispatcher


def compiled_count() -> int:
    """How many signatures the core compiled (not loaded from the cache) in this process."""
    return sum(sum(d._cache_misses.values()) for d in JITTED)
