"""Regenerate the derived data files under aircraft_models/ from fc1.toml and airframe.toml:
fc2.toml, then the JSBSim aircraft npc_fc1/, npc_fc2/ (paper-matching) and npc_full/; and f16.toml, identified
from the jsbsim package's F-16 (`jsb-npc identify`).

Run from a checkout with an editable install (`pip install -e .`) after editing fc1.toml or
airframe.toml; the tests fail while the committed files are stale.
"""

from __future__ import annotations

from jsb_npc.aircraft.data import aircraft_models_dir
from jsb_npc.aircraft.generate import write_generated
from jsb_npc.identify.aircraft import identify_aircraft
from jsb_npc.scenario import load_case


def main() -> None:
    for path in write_generated():
        print(f"wrote {path}")
    # F16: identified from the jsbsim package's F-16 with the control map and settings of case F16.1
    plant = load_case("F16.1").plant
    identified = identify_aircraft("f16", 0.6, 15000.0, controls=plant.control_channels(), settings=plant.settings,
                                   name="F16")
    print(f"wrote {identified.write(aircraft_models_dir() / 'f16.toml')}")


if __name__ == "__main__":
    main()
