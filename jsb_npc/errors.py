"""The one base class of every error a user can cause (the command line prints it as one line, exit 2), and the
signal that stops a command as Ctrl-C does."""

from __future__ import annotations

import _thread
import signal
import threading
from typing import Callable

__all__ = ["UserError", "Terminated", "raise_terminated", "redelivering"]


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


def _deliver_later(error: KeyboardInterrupt) -> None:
    """`error`'s signal sent to the main thread again REDELIVERY_S from now, from another thread."""
    number = error.number if isinstance(error, Terminated) else signal.SIGINT
    again = threading.Timer(REDELIVERY_S, _thread.interrupt_main, (number,))
    again.daemon = True
    again.start()


def redelivering(previous: Callable) -> Callable:
    """A sys.unraisablehook: Ctrl-C, SIGTERM or SIGHUP raised where Python cannot raise (in a weakref callback or a
    __del__, of which matplotlib's drawing runs many) is sent to the main thread again as its signal, not printed as
    'Exception ignored in ...' with a traceback while the command goes on; anything else goes to `previous`."""

    def hook(unraisable) -> None:
        try:
            if isinstance(unraisable.exc_value, KeyboardInterrupt):  # Terminated is one
                _deliver_later(unraisable.exc_value)
            else:
                previous(unraisable)
        except KeyboardInterrupt as late:  # one delivered while this hook ran (its handler raises here): later again
            _deliver_later(late)

    return hook
