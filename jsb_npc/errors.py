"""The one base class of every error a user can cause (the command line prints it as one line, exit 2), and the
signal that stops a command as Ctrl-C does."""

from __future__ import annotations

import _thread
import signal
import threading
from typing import Callable

__all__ = ["UserError", "Terminated", "raise_terminated", "Redelivering"]


class UserError(ValueError):
    """Bad input (a scenario, a file, an option): the message names the bad key or value and what is allowed."""


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, stopping the command as Ctrl-C does: what it was writing is cleaned up (a killed run
    left its hidden temporary run folder, 218 MB for a long one), what it finished is kept. Picklable: a pool's
    worker sends it back as its task's end."""

    def __init__(self, number: int) -> None:
        super().__init__(number)
        self.number = int(number)

    def __str__(self) -> str:
        return signal.Signals(self.number).name


def raise_terminated(number: int, frame) -> None:
    """A signal handler: Terminated(number)."""
    raise Terminated(number)


#: how long after an interrupt was found unraisable it is raised again (s): long enough for the hook to have returned
#: on a loaded machine, short beside any command's reaction to Ctrl-C
REDELIVERY_S = 0.01


class Redelivering:
    """A sys.unraisablehook: Ctrl-C, SIGTERM or SIGHUP raised where Python cannot raise (in a weakref callback or a
    __del__, of which matplotlib's drawing runs many) is sent to the main thread again as its signal REDELIVERY_S
    later, from another thread, not printed as 'Exception ignored in ...' with a traceback while the command goes
    on; anything else goes to `previous`. `close()` (the command has ended) cancels what it has not sent yet: it
    would reach the caller's code after the command returned."""

    def __init__(self, previous: Callable) -> None:
        self.previous = previous
        self._lock = threading.Lock()
        self._closed = False
        self._timers: list[threading.Timer] = []

    def __call__(self, unraisable) -> None:
        try:
            if isinstance(unraisable.exc_value, KeyboardInterrupt):  # Terminated is one
                self._later(unraisable.exc_value)
            else:
                self.previous(unraisable)
        except KeyboardInterrupt as late:  # one delivered while this hook ran (its handler raises here): later again
            self._later(late)

    def _later(self, error: KeyboardInterrupt) -> None:
        number = error.number if isinstance(error, Terminated) else signal.SIGINT

        def send() -> None:
            with self._lock:
                if not self._closed:
                    _thread.interrupt_main(number)

        timer = threading.Timer(REDELIVERY_S, send)
        timer.daemon = True
        with self._lock:
            if self._closed:
                return
            self._timers = [t for t in self._timers if t.is_alive()] + [timer]
        timer.start()

    def close(self) -> None:
        """Send nothing more."""
        with self._lock:
            self._closed = True
            for timer in self._timers:
                timer.cancel()
