"""The one base class of every error a user can cause: the command line prints it as one line, exit 2."""

from __future__ import annotations

__all__ = ["UserError"]


class UserError(ValueError):
    """Bad input (a scenario, a file, an option): the message names the bad key or value and what is allowed."""
