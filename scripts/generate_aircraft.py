"""Regenerate the derived data files under aircraft_models/ from fc1.toml and airframe.toml:
fc2.toml, then the JSBSim aircraft npc_fc1/, npc_fc2/ (paper-matching) and npc_full/.

Run after editing fc1.toml or airframe.toml; the tests fail while the committed files are stale.
"""

from __future__ import annotations

from jsb_npc.flight_condition import write_fc2
from jsb_npc.jsbsim_full_xml import write_full
from jsb_npc.jsbsim_xml import write_paper_matching


def main() -> None:
    print(f"wrote {write_fc2()}")
    for path in write_paper_matching() + [write_full()]:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
