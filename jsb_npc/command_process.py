"""What the `jsb-npc` command sets in its own process while it runs, all put back when it returns (`cli.main` is
also called from Python: a user's session, a test): standard output and error that never fail it, SIGTERM and
SIGHUP stopping it as Ctrl-C does, and matplotlib's defaults for its figures."""

from __future__ import annotations

import codecs
import os
import signal
import sys
import threading
from contextlib import contextmanager
from typing import Iterator

from .errors import Redelivering, raise_terminated

__all__ = ["command_process", "ESCAPE_ERRORS"]

#: the encoding error handler of the command's streams: a byte a path carries under the C locale (a surrogate
#: escape) is written as that byte, any other character the encoding lacks as a backslash escape
ESCAPE_ERRORS = "jsb-npc-escape"


def _escape(error: UnicodeError):
    if not isinstance(error, UnicodeEncodeError):
        raise error
    text = error.object[error.start:error.end]
    if all(0xDC80 <= ord(c) <= 0xDCFF for c in text):
        return bytes(ord(c) - 0xDC00 for c in text), error.end
    return codecs.backslashreplace_errors(error)


codecs.register_error(ESCAPE_ERRORS, _escape)


class _StandardOutput:
    """sys.stdout, whose write errors name it (a full disk behind `> file` reads 'standard output: No space left
    on device', not as if the results' disk were full)."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def _named(self, call, *args):
        try:
            return call(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, "standard output") from None

    def write(self, text: str) -> int:
        return self._named(self._stream.write, text)

    def flush(self) -> None:
        self._named(self._stream.flush)

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


@contextmanager
def _streams() -> Iterator[None]:
    """A character the streams' encoding lacks is escaped (ESCAPE_ERRORS); a closed stream (`>&-`) is /dev/null;
    stdout's write errors name it."""
    saved = {name: getattr(sys, name) for name in ("stdout", "stderr")}
    errors = {name: getattr(stream, "errors", None) for name, stream in saved.items()}
    try:
        for name, stream in saved.items():
            if stream is None:
                stream = open(os.devnull, "w", encoding="utf-8")
            elif hasattr(stream, "reconfigure"):
                stream.reconfigure(errors=ESCAPE_ERRORS)
            setattr(sys, name, stream)
        sys.stdout = _StandardOutput(sys.stdout)
        yield
    finally:
        for name, stream in saved.items():
            setattr(sys, name, stream)
            if errors[name] and hasattr(stream, "reconfigure"):
                try:
                    stream.reconfigure(errors=errors[name])
                except (ValueError, OSError):
                    pass  # closed by the command's end


#: the process that installed the handlers: a worker forked from it ends by the signal, as it did before
_OWNER: list[int] = [0]


def _on_signal(number: int, frame) -> None:
    if os.getpid() != _OWNER[0]:  # a Dask cluster's forked worker: its aircraft removed, its default end (a pool's
        generated = sys.modules.get("jsb_npc.plants.generated")  # worker raises Terminated: studies.pool)
        if generated is not None:
            generated.remove_generated()
        signal.signal(number, signal.SIG_DFL)
        os.kill(os.getpid(), number)
        return
    raise_terminated(number, frame)


@contextmanager
def _signals() -> Iterator[None]:
    """SIGTERM and SIGHUP raise Terminated in the command's main thread; a signal the process was started to
    ignore (nohup) stays ignored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for number in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(number) is not signal.SIG_IGN:
            previous[number] = signal.signal(number, _on_signal)
    _OWNER[0] = os.getpid()
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, signal.SIG_DFL if handler is None else handler)  # None: set from C


@contextmanager
def _unraisable() -> Iterator[None]:
    """An interrupt raised where Python cannot raise it is delivered again while the command runs
    (errors.Redelivering)."""
    previous = sys.unraisablehook
    hook = sys.unraisablehook = Redelivering(previous)
    try:
        yield
    finally:
        hook.close()
        sys.unraisablehook = previous


@contextmanager
def _matplotlib() -> Iterator[None]:
    """The command draws files with Agg in matplotlib's default style: a user's MPLBACKEND (an interactive one, or
    a typo that fails matplotlib's import) and matplotlibrc do not reach its figures; after it, they are back."""
    import jsb_npc.report

    backend = os.environ.pop("MPLBACKEND", None)
    before = sys.modules.get("matplotlib")
    saved = dict(dict.items(before.rcParams)) if before is not None else None
    jsb_npc.report.MATPLOTLIB_DEFAULTS = True
    if "jsb_npc.report.style" in sys.modules:  # drawn before in this process: its import set nothing now
        before.rcdefaults()
    try:
        yield
    finally:
        jsb_npc.report.MATPLOTLIB_DEFAULTS = False
        if backend is not None:
            os.environ["MPLBACKEND"] = backend
        after = sys.modules.get("matplotlib")
        if saved is not None:
            after.rcParams.update(saved)
        elif after is not None:
            after.rc_file_defaults()  # imported by the command: the user's matplotlibrc again


@contextmanager
def command_process() -> Iterator[None]:
    """The command's streams, signals and matplotlib, while it runs."""
    with _streams(), _signals(), _unraisable(), _matplotlib():
        yield
