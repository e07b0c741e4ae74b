"""The plant interface shared by the paper-model plant and the JSBSim plants."""

from __future__ import annotations

from typing import Protocol, Sequence

__all__ = ["Plant", "PlantError", "AIR_DATA_NAMES"]

#: extra signals every plant reports: airspeed, dynamic pressure, Mach, altitude, load factor
AIR_DATA_NAMES = ("V_fps", "qbar_psf", "mach", "h_ft", "nz_g")


class PlantError(RuntimeError):
    """A plant that cannot be built or stepped (bad aircraft file, bad property name...)."""


class Plant(Protocol):
    """Fixed-step plant with state x = [p, q, r, alpha, beta, phi, theta] (rad, rad/s)."""

    model_name: str
    dt_s: float

    def reset(self, x0: Sequence[float]) -> None:
        """Start from state `x0` (the plant's own trim for speed, altitude and the rest)."""

    def step(self, u: Sequence[float], n_steps: int) -> None:
        """Advance `n_steps` plant steps holding control `u` = (aileron, rudder, elevator) rad."""

    def state(self) -> tuple[float, ...]:
        """The seven states (phi unwrapped)."""

    def trim_state(self) -> tuple[float, ...]:
        """The equilibrium the plant starts from when [initial] gives nothing."""

    def air_data(self) -> tuple[float, float, float, float, float]:
        """(V_fps, qbar_psf, mach, h_ft, nz_g) at the current state."""

    def close(self) -> None:
        """Release resources."""
