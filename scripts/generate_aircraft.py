"""Regenerate the derived data files under aircraft_models/ from fc1.toml and airframe.toml.

Run after editing fc1.toml or airframe.toml; the tests fail while the committed files are stale.
"""

from __future__ import annotations

from jsb_npc.flight_condition import write_fc2


def main() -> None:
    print(f"wrote {write_fc2()}")


if __name__ == "__main__":
    main()
