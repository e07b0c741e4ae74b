"""The plant interface shared by the paper-model plant and the JSBSim plants."""

from __future__ import annotations

from typing import NamedTuple, Protocol, Sequence

from ..errors import UserError

__all__ = ["Plant", "PlantError", "AirData", "AIR_DATA_FIELDS", "ControlLimits"]

#: (low, high) bound on each control (rad), or None for no bounds
ControlLimits = tuple[tuple[float, float], ...] | None


class AirData(NamedTuple):
    """What every plant reports beside the seven states: air data and the load factor."""

    V_fps: float
    qbar_psf: float
    mach: float
    h_ft: float
    #: body-axis normal load factor at the CG (what an accelerometer reads), g
    nz_g: float


AIR_DATA_FIELDS = AirData._fields


class PlantError(UserError):
    """A plant that cannot be built (bad aircraft file, unknown property name, no trim)."""


class Plant(Protocol):
    """Fixed-step plant with state x = [p, q, r, alpha, beta, phi, theta] (rad, rad/s)."""

    model_name: str
    dt_s: float

    def reset(self, x0: Sequence[float], u0: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        """Start from state `x0` (the plant's own trim for speed, altitude and the rest), its controls at `u0` (rad:
        a plant with actuators starts them there, so that holding u0 moves none)."""

    def step(self, u: Sequence[float], n_steps: int) -> None:
        """Advance `n_steps` plant steps holding control `u` = (aileron, rudder, elevator) rad."""

    def state(self) -> tuple[float, ...]:
        """The seven states (phi unwrapped)."""

    def trim_state(self) -> tuple[float, ...]:
        """The equilibrium the plant starts from when [initial] gives nothing."""

    def air_data(self) -> AirData:
        """Air data and load factor at the current state."""

    def control_limits_rad(self) -> ControlLimits:
        """The bounds the plant's actuators put on u (rad), or None when it has none."""

    def close(self) -> None:
        """Release resources."""
