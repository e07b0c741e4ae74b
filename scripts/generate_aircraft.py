"""Regenerate the derived data files under aircraft_models/ from fc1.toml and airframe.toml:
fc2.toml, then the JSBSim aircraft npc_fc1/, npc_fc2/ (paper-matching) and npc_full/.

Run from a checkout with an editable install (`pip install -e .`) after editing fc1.toml or
airframe.toml; the tests fail while the committed files are stale.
"""

from __future__ import annotations

from jsb_npc.aircraft.generate import write_generated


def main() -> None:
    for path in write_generated():
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
