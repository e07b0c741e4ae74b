"""`python -m jsb_npc` is the `jsb-npc` command."""

from .cli import console

console()
