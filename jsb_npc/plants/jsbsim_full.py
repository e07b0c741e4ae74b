"""The full-nonlinear, variable-speed JSBSim aircraft (`jsbsim-full`): throttle policies and actuators.

The plant starts at a level-flight trim (`plants.trim`) at its flight condition's altitude. The
controller's u is the deviation from the trim surface positions (as in the paper, where u = 0 at trim);
the surfaces move through JSBSim actuators with position and rate limits. No zero-length refresh step
here: it would advance the rate-limited actuators a second time per frame (measured), so the surfaces
respond one frame (1 ms) after the command, like a sampled servo. `lags` puts a first-order lag of time constant
tau (s) before a control's actuator (JSBSim's <lag_filter>, c1 = 1/tau); without one the command goes straight in.
`scales` multiplies the derivatives the aircraft's coefficients come from (properties npc/scale/<name>, set per run);
`mass` flies a generated variant of the aircraft with other mass, inertias or CG (`aircraft.full_xml.MassOffsets`). The
trim passed in must be the one of the same scales and mass (`plants.trim.trim_level_flight` takes both).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from ..aircraft.airframe import Actuators, default_actuators
from ..aircraft.flight_condition import FlightCondition
from ..aircraft.full_xml import (COMMAND_PROPERTIES, NOMINAL_MASS, POSITION_PROPERTIES, STALL_PROPERTY, THROTTLE_PROPERTIES, MassOffsets,
                                 actuator_properties, lag_properties)
from ..aircraft.names import CONTROL_NAMES
from ..aircraft.paper_xml import scale_property
from ..jit import jit
from .base import ControlLimits, PlantError
from .generated import full_aircraft
from .jsbsim_plant import JSBSimPlant, LoopIO, refresh_derivatives, start_engines
from .options import THROTTLE_POLICIES

__all__ = ["FullJSBSimPlant", "TrimPoint", "speed_hold_throttle", "ACCELERATION_PROPERTIES", "THRUST_PROPERTIES", "MASS_PROPERTIES"]

#: speed hold: throttle = trim + KP e + KI int(e), e = (V_ref - V) / V_ref
SPEED_HOLD_KP = 5.0
SPEED_HOLD_KI = 2.0  # 1/s
ACCELERATION_PROPERTIES = ("accelerations/udot-ft_sec2", "accelerations/wdot-ft_sec2", "accelerations/qdot-rad_sec2")
THRUST_PROPERTIES = ("propulsion/engine[0]/thrust-lbs", "propulsion/engine[1]/thrust-lbs")
#: what the loaded aircraft's mass properties read back as (weight lbf, mass slug, inertias slug ft^2, CG in)
MASS_PROPERTIES = ("inertia/weight-lbs", "inertia/mass-slugs", "inertia/ixx-slugs_ft2", "inertia/iyy-slugs_ft2",
                   "inertia/izz-slugs_ft2", "inertia/cg-x-in", "inertia/cg-y-in", "inertia/cg-z-in")


@jit
def speed_hold_throttle(V, hold, dt):
    """The PI speed hold's throttle (0..1) at airspeed V (ft/s) for one plant step of dt (s); hold = (reference
    speed ft/s, trim throttle, KP, KI 1/s, integral), the integral advanced only when not saturated (anti-windup)."""
    error = (hold[0] - V) / hold[0]
    command = hold[1] + hold[2] * error + hold[3] * hold[4]
    if 0.0 < command < 1.0:
        hold[4] += error * dt
    if 0.0 > command:  # min(max(command, 0.0), 1.0) as Python evaluates it
        command = 0.0
    if 1.0 < command:
        command = 1.0
    return command


@dataclass(frozen=True)
class TrimPoint:
    """Level-flight equilibrium: angle of attack and elevator (rad), throttle (0..1), thrust (lbf)."""

    condition: str
    V_fps: float
    altitude_ft: float
    alpha_rad: float
    elevator_rad: float
    throttle: float
    thrust_lbf: float
    residual: float


def _actuator_settings(actuators: Actuators) -> dict[str, float]:
    """{property: value} for (min_deg, max_deg, rate_dps) per control."""
    settings = {}
    for control, (lo, hi, rate) in actuators.items():
        settings.update(zip(actuator_properties(control), (math.radians(lo), math.radians(hi), math.radians(rate))))
    return settings


def _lag_settings(lags: Mapping[str, float], zeros: Mapping[str, float]) -> dict[str, float]:
    """{property: value} switching on the lag of each control with tau > 0 (c1 = 1/tau), filtering the deviation
    from its trim position `zeros[control]` (rad)."""
    settings = {}
    for control, tau in lags.items():
        if control not in CONTROL_NAMES or not (tau >= 0.0 and math.isfinite(tau)):
            raise PlantError(f"actuator lag {control!r} = {tau!r}: need a control of {', '.join(CONTROL_NAMES)} and "
                             "a time constant >= 0 s")
        if tau > 0.0:
            settings.update(zip(lag_properties(control), (1.0, 1.0 / tau, zeros[control])))
    return settings


class FullJSBSimPlant(JSBSimPlant):
    """jsbsim-full at flight condition `fc`, started at `trim`, with a throttle policy and its actuators."""

    extra_properties = (THROTTLE_PROPERTIES + ACCELERATION_PROPERTIES + THRUST_PROPERTIES + MASS_PROPERTIES
                        + POSITION_PROPERTIES)
    logs_surfaces = True

    def __init__(self, fc: FlightCondition, trim: TrimPoint, dt_s: float = 0.001, *, throttle: str = "trim",
                 stall: bool = False, actuators: Mapping[str, tuple[float, float, float]] | None = None,
                 atmosphere: Mapping[str, float] | None = None, lags: Mapping[str, float] | None = None,
                 scales: Mapping[str, float] | None = None, mass: MassOffsets = NOMINAL_MASS,
                 steady_wind_fps: Sequence[float] | None = None) -> None:
        if throttle not in THROTTLE_POLICIES:
            raise PlantError(f"throttle {throttle!r}: allowed {', '.join(THROTTLE_POLICIES)}")
        self.actuators = dict(actuators or default_actuators())
        self.lags = dict(lags or {})
        trim_surfaces = dict(zip(CONTROL_NAMES, (0.0, 0.0, trim.elevator_rad)))
        self.scales = dict(scales or {})
        self.mass = mass
        settings = {STALL_PROPERTY: 1.0 if stall else 0.0, **_actuator_settings(self.actuators),
                    **_lag_settings(self.lags, trim_surfaces),
                    **{scale_property(name): value for name, value in self.scales.items()}}
        aircraft, directory = full_aircraft(mass)
        super().__init__(aircraft, fc, dt_s, model_name="jsbsim-full", control_properties=COMMAND_PROPERTIES,
                         settings=settings, refresh_derivatives=False, aircraft_dir=directory, atmosphere=atmosphere,
                         steady_wind_fps=steady_wind_fps)
        self.throttle_policy = throttle
        self.stall = bool(stall)
        self.trim = trim

    def speed_altitude(self) -> tuple[float, float]:
        return self.trim.V_fps, self.fc.altitude_ft

    def trim_state(self) -> tuple[float, ...]:
        """Level flight: theta = alpha = trim alpha."""
        a = self.trim.alpha_rad
        return (0.0, 0.0, 0.0, a, 0.0, 0.0, a)

    @property
    def trim_surfaces(self) -> tuple[float, float, float]:
        """Aileron, rudder and elevator at trim (rad): u = 0 holds them."""
        return (0.0, 0.0, self.trim.elevator_rad)  # also the zeros of the actuator lags (__init__)

    def surface_readout(self) -> tuple[tuple, tuple[float, ...], tuple[float, ...]]:
        """The actuators' outputs (npc/<control>-pos-rad) less the trim surfaces."""
        return tuple(self._extra_nodes[n] for n in POSITION_PROPERTIES), self.trim_surfaces, (1.0, 1.0, 1.0)

    def _before_ic(self, node, u0: tuple[float, ...]) -> None:
        for n, trim, value in zip(self._control_nodes, self.trim_surfaces, u0):  # the actuators start at trim + u0
            n.set_double_value(trim + value)
        self._set_throttle(self.trim.throttle)

    def _after_ic(self, fdm, node) -> None:
        start_engines(fdm)
        refresh_derivatives(fdm)  # derivatives with the engines at their steady state, as in the trim
        #: the speed hold's (reference speed ft/s, trim throttle, KP, KI 1/s, integral): speed_hold_throttle
        self.hold = np.array([self.trim.V_fps, self.trim.throttle, SPEED_HOLD_KP, SPEED_HOLD_KI, 0.0])
        self._vt = self._air_nodes[0]
        self._set_throttle({"trim": self.trim.throttle, "idle": 0.0, "full": 1.0,
                            "speed-hold": self.trim.throttle}[self.throttle_policy])

    def mass_properties(self) -> dict[str, float]:
        """The loaded aircraft's MASS_PROPERTIES by name."""
        return {name: self._extra_nodes[name].get_double_value() for name in MASS_PROPERTIES}

    def _set_throttle(self, value: float) -> None:
        for name in THROTTLE_PROPERTIES:
            self._extra_nodes[name].set_double_value(value)

    def step(self, u: Sequence[float], n_steps: int) -> None:
        for n, trim, value in zip(self._control_nodes, self.trim_surfaces, u):
            n.set_double_value(trim + value)
        self._advance(n_steps)
        run = self.fdm.run
        if self.throttle_policy != "speed-hold":
            for _ in range(n_steps):
                run()
        else:
            self.speed_hold_steps(n_steps)
        self._unwrap_phi()

    def speed_hold_steps(self, n_steps: int) -> None:
        """`n_steps` plant steps under the PI speed hold, one throttle update per step (also the compiled loop's)."""
        run, vt, hold, dt = self.fdm.run, self._vt.get_double_value, self.hold, self.dt_s
        for _ in range(n_steps):
            self._set_throttle(speed_hold_throttle(vt(), hold, dt))
            run()

    def loop_io(self) -> LoopIO:
        """The loop's adapter: trim + u written every period; the speed hold's throttles where it holds the speed."""
        held = self.throttle_policy == "speed-hold"
        return replace(super().loop_io(), trim_surfaces=self.trim_surfaces, offset=True,
                       throttles=tuple(self._extra_nodes[n] for n in THROTTLE_PROPERTIES) if held else (),
                       hold=self.hold if held else None, hold_steps=self.speed_hold_steps if held else None)

    def control_limits_rad(self) -> ControlLimits:
        """Actuator position limits as bounds on u (deviation from trim), rad."""
        return tuple((math.radians(self.actuators[c][0]) - t, math.radians(self.actuators[c][1]) - t)
                     for c, t in zip(CONTROL_NAMES, self.trim_surfaces))
