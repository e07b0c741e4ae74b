"""The names of the aircraft's states, controls and outputs, and the states' positions: what the scenario, the
runs and the studies need without the compiled model (`aircraft.model` re-exports them)."""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["STATE_NAMES", "STATE_INDEX", "CONTROL_NAMES", "OUTPUT_NAMES", "state_index"]

#: the state vector, in this order everywhere (plants, loop, history columns, [initial] keys)
STATE_NAMES = ("p", "q", "r", "alpha", "beta", "phi", "theta")
#: name -> position in the state vector
STATE_INDEX = MappingProxyType({name: i for i, name in enumerate(STATE_NAMES)})
CONTROL_NAMES = ("aileron", "rudder", "elevator")
#: outputs the aircraft model can control (each of relative degree 2 in the design model)
OUTPUT_NAMES = ("theta", "beta", "phi", "alpha")


def state_index(name: str) -> int:
    """Position of state `name` in the state vector (ValueError listing the states otherwise)."""
    try:
        return STATE_INDEX[name]
    except KeyError:
        raise ValueError(f"unknown state {name!r}; states: {', '.join(STATE_NAMES)}") from None
