"""The one base class of every error a user can cause (the command line prints it as one line, exit 2), and the
signal that stops a command as Ctrl-C does."""

from __future__ import annotations

import signal

__all__ = ["UserError", "Terminated", "raise_terminated"]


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
