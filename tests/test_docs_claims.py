"""What the README and the documentation name exists: every `jsb_npc.x.y` they cite imports (as a module, or as
a name in its module), and every "`name` in `jsb_npc.module`" is there."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from jsb_npc.control.plugins import ENTRY_POINT_GROUP

ROOT = Path(__file__).parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _resolves(dotted: str) -> bool:
    try:
        importlib.import_module(dotted)
        return True
    except ImportError:
        module, _, name = dotted.rpartition(".")
        try:
            return hasattr(importlib.import_module(module), name)
        except ImportError:
            return False


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_cited_module_and_name_exists(page):
    text = page.read_text()
    cited = set(re.findall(r"`(jsb_npc(?:\.\w+)+)`", text)) - {ENTRY_POINT_GROUP}  # a group name, not a module
    assert all(_resolves(d) for d in cited), sorted(d for d in cited if not _resolves(d))
    for name, module in re.findall(r"`(\w+)`\s+in\s+`(jsb_npc(?:\.\w+)*)`", text):
        assert hasattr(importlib.import_module(module), name), f"{page.name}: {name} in {module}"
