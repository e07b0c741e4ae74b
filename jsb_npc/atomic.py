"""Atomic file and directory writes: write beside the target under a temporary name, then one atomic step.

Files: a temporary file renamed over the target (`os.replace`). Directories: a temporary folder that is
renamed into place, or exchanged with the existing target in one step (Linux `renameat2` with
RENAME_EXCHANGE), so a reader sees the old folder or the whole new one, never a mix and never nothing.
Files a user put into the old folder (anything the writer does not write itself) are carried into the new
one. Concurrent writers are safe: the last complete one wins. A temporary folder left by a killed writer
(its process id is in the name) is removed by the next writer of the same target and ignored by readers.
"""

from __future__ import annotations

import ctypes
import errno
import os
import shutil
import tempfile
from contextlib import contextmanager
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Iterable, Iterator

__all__ = ["write_text_atomic", "write_bytes_atomic", "atomic_directory", "exchange_paths", "is_temporary",
           "remove_stale_temporaries", "write_utf8"]

_RENAME_EXCHANGE = 2
_TMP_SUFFIX = ".tmp"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def is_temporary(name: str) -> bool:
    """True for the names of this module's temporary files and folders (readers skip them)."""
    return name.startswith(".") and name.endswith(_TMP_SUFFIX)


@contextmanager
def _naming(target: Path, tmp: Path | None = None) -> Iterator[None]:
    """An OSError in the block names what is being written: `target` for a temporary file or folder of it and for
    an error that names no file (a full disk's write), the place in `target` for a file inside the temporary
    folder `tmp`; any other file's error is left as it is."""
    try:
        yield
    except OSError as exc:
        name = str(exc.filename) if exc.filename else ""
        if exc.errno is None or name == str(target):
            raise
        if tmp is not None and name.startswith(str(tmp)):
            name = str(target / Path(name).relative_to(tmp))
        elif not name or is_temporary(Path(name).name):
            name = str(target)
        else:
            raise
        raise OSError(exc.errno, exc.strerror, name) from exc


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write `data` to `path` so that readers see the old file or the whole new one; an OSError names `path`."""
    path = Path(path)
    with _naming(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=_TMP_SUFFIX, dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; give the file ordinary permissions
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Text version of `write_bytes_atomic` (UTF-8, as write_utf8)."""
    write_bytes_atomic(path, text.encode("utf-8", "surrogateescape"))


def write_utf8(path: str | Path, text: str) -> None:
    """`text` into `path` as UTF-8 whatever the locale, not atomically (a file of a folder written atomically): a
    path's bytes that the C locale holds as surrogate escapes are written as they were."""
    Path(path).write_bytes(text.encode("utf-8", "surrogateescape"))


def _renameat2():
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        function = libc.renameat2
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    function.restype = ctypes.c_int
    return function


_RENAMEAT2 = _renameat2()
_AT_FDCWD = -100


def exchange_paths(a: Path, b: Path) -> bool:
    """Swap two existing paths in one atomic step; False where the system cannot (then nothing changed)."""
    if _RENAMEAT2 is None:
        return False
    if _RENAMEAT2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _writer_gone(pid: str) -> bool:
    return pid.isdigit() and not _alive(int(pid))


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _remove_stale(target: Path) -> None:
    """Remove temporary folders of `target` whose writer is no longer running."""
    for path in target.parent.glob(f".{target.name}.*{_TMP_SUFFIX}"):
        parts = path.name[len(target.name) + 2:].split(".")
        if parts and _writer_gone(parts[0]):
            shutil.rmtree(path, ignore_errors=True)


def remove_stale_temporaries(folder: str | Path) -> int:
    """Remove every temporary file and folder in `folder` (`.<name>.<pid>.<random>.tmp`, `.<name>.<pid>.old.tmp`)
    whose writer is no longer running, whatever its target; returns how many. A live writer's are left alone."""
    folder = Path(folder)
    removed = 0
    for path in folder.glob(f".*{_TMP_SUFFIX}") if folder.is_dir() else ():
        parts = path.name[: -len(_TMP_SUFFIX)].split(".")
        if len(parts) >= 4 and _writer_gone(parts[-2]):
            _remove(path)
            removed += 1
    return removed


def _carry_over(old: Path, new: Path, written: Iterable[str]) -> None:
    """Hard-link (or copy) into `new` every entry of `old` that is not the writer's (`written`: names and glob
    patterns)."""
    written = list(written)
    for entry in old.iterdir():
        if (any(fnmatchcase(entry.name, name) for name in written) or (new / entry.name).exists()
                or is_temporary(entry.name)):
            continue
        if entry.is_dir():
            shutil.copytree(entry, new / entry.name, copy_function=_link_or_copy)
        else:
            _link_or_copy(entry, new / entry.name)


def _link_or_copy(source, target) -> None:
    try:
        os.link(source, target)
    except OSError:
        shutil.copy2(source, target)


@contextmanager
def atomic_directory(target: str | Path, owned: Iterable[str] = ()) -> Iterator[Path]:
    """Yield a temporary directory that replaces `target` (in one step) only if the block succeeds.

    On an exception the temporary directory is removed and an existing `target` is untouched. Entries of an
    existing `target` that the block did not write and that are not `owned` by the writer (names, or glob
    patterns such as 'bode-*.png', that it writes at other times) are kept: carried into the new folder.
    """
    target = Path(target)
    if target.is_symlink():  # exchanged, the link would be replaced by a folder and left behind as a leftover
        raise FileExistsError(errno.EEXIST, "a symbolic link is in the way of the folder to write (it is replaced as "
                                            "a whole); write to the folder it points to, or remove the link",
                              str(target))
    if target.exists() and not target.is_dir():  # exchanged with the new folder, it would be hidden as a leftover
        raise FileExistsError(errno.EEXIST, "a file is in the way of the folder to write; move it", str(target))
    with _naming(target):
        target.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale(target)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}.", suffix=_TMP_SUFFIX, dir=target.parent))
        os.chmod(tmp, 0o777 & ~_umask())
    try:
        with _naming(target, tmp):
            yield tmp
            _move_into_place(tmp, target, [p.name for p in tmp.iterdir()] + list(owned))
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _move_into_place(tmp: Path, target: Path, written: list[str]) -> None:
    """Rename the finished temporary folder to `target`, or exchange the two (what the writer did not write
    carried over first)."""
    while True:
        if not target.exists():
            try:
                os.rename(tmp, target)  # fails if another writer created target meanwhile: then exchange
                return
            except OSError as exc:
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
        if target.is_dir():
            _carry_over(target, tmp, written)
        if exchange_paths(tmp, target):
            shutil.rmtree(tmp, ignore_errors=True)  # tmp now holds the old folder
            return
        if not target.exists():
            continue
        # no atomic exchange on this system: two renames (a reader may briefly see no folder)
        old = target.with_name(f".{target.name}.{os.getpid()}.old{_TMP_SUFFIX}")
        os.replace(target, old)
        os.rename(tmp, target)
        shutil.rmtree(old, ignore_errors=True)
        return
