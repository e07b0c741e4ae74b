"""`python -m jsb_npc` is the `jsb-npc` command."""

import sys

from .cli import main

sys.exit(main())
