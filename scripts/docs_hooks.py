"""MkDocs hooks: the performance page's table of figures, read from docs/bench.json (written by scripts/bench.py),
and the scenario page's key reference, rendered from the scenario schema's table (jsb_npc.scenario.reference)."""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["on_page_markdown"]

PLACEHOLDER = "<!-- bench.json -->"
SCENARIO_KEYS = "<!-- scenario-keys -->"


def on_page_markdown(markdown: str, page, config, files) -> str:
    if SCENARIO_KEYS in markdown:
        from jsb_npc.scenario.reference import markdown as scenario_keys

        markdown = markdown.replace(SCENARIO_KEYS, scenario_keys())
    if PLACEHOLDER not in markdown:
        return markdown
    path = Path(config["docs_dir"]) / "bench.json"
    if not path.is_file():
        return markdown.replace(PLACEHOLDER, "*No `docs/bench.json`: run `python scripts/bench.py --out docs/bench.json`.*")
    record = json.loads(path.read_text())
    targets = record.get("targets", {})
    rows = [f"| `{name}` | {value:.3g} | {targets.get(name, '')} |" for name, value in record["figures"].items()]
    machine = record.get("machine", {})
    head = (f"Measured {record['measured_utc']} on {machine.get('cores', '?')} cores, Python {machine.get('python', '?')}"
            f"{' (quick: no reproduce, study or cold start)' if record.get('quick') else ''}.\n\n"
            "| figure | value | target |\n|---|---|---|\n")
    return markdown.replace(PLACEHOLDER, head + "\n".join(rows) + "\n")
