"""Any JSBSim aircraft as the truth plant (`jsbsim-aircraft`): its own aerodynamics, engines and flight control
system, variable speed, started at its level-flight trim (`plants.aircraft_trim`).

The law's three controls drive three of the aircraft's properties through a control map
(`aircraft_files.ControlChannel`: property = trim value + scale * u, clipped to the channel's bounds). The
plant owns those properties: their WRITE attribute is cleared, so the aircraft's own FCS cannot overwrite
them (mapping to a surface position bypasses the FCS channel that drives it; mapping to a pilot command,
such as `fcs/elevator-cmd-norm`, flies through the FCS). Everything else of the FCS keeps running.

No zero-length refresh after a control change (it would advance the aircraft's FCS components a second
time per frame, as on `jsbsim-full`): a control acts one plant step later, like a sampled servo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping, Sequence

from .aircraft_files import STANDARD_SURFACES, ControlChannel
from .base import ControlLimits, PlantError
from .jsbsim_plant import JSBSimPlant, LoopIO, OwnedControls, jsbsim, refresh_derivatives, start_engines

__all__ = ["JSBSimAircraftPlant", "AircraftTrim", "READOUT_PROPERTIES", "readout_rates"]

_WRITE = jsbsim.Attribute.WRITE
#: what a probe reads after the zero-length steps: body accelerations and velocities
READOUT_PROPERTIES = ("accelerations/pdot-rad_sec2", "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2",
                      "accelerations/udot-ft_sec2", "accelerations/vdot-ft_sec2", "accelerations/wdot-ft_sec2",
                      "velocities/u-fps", "velocities/v-fps", "velocities/w-fps")
_INERTIA = ("inertia/ixx-slugs_ft2", "inertia/iyy-slugs_ft2", "inertia/izz-slugs_ft2", "inertia/ixz-slugs_ft2",
            "inertia/mass-slugs")
#: zero-length steps after run_ic before a probe is read: the first makes JSBSim's alpha' (computed from the
#: previous frame's accelerations) consistent with the state, the second checks it settled
PROBE_REFRESHES = 2


@dataclass(frozen=True)
class AircraftTrim:
    """Level flight: speed, angles (rad), the mapped controls' property values, throttle and residuals."""

    aircraft: str
    mach: float
    altitude_ft: float
    V_fps: float
    alpha_rad: float
    theta_rad: float
    controls: tuple[float, float, float]
    throttle: float | None
    thrust_lbf: float = math.nan
    residuals: Mapping[str, float] = field(default_factory=dict)


def readout_rates(values: Sequence[float]) -> dict[str, float]:
    """pdot, qdot, rdot (rad/s^2), udot, vdot, wdot (ft/s^2) and alpha', beta' (rad/s) from a probe's readout."""
    pdot, qdot, rdot, udot, vdot, wdot, u, v, w = values
    uw2 = u * u + w * w
    V2 = uw2 + v * v
    return {"pdot": pdot, "qdot": qdot, "rdot": rdot, "udot": udot, "vdot": vdot, "wdot": wdot,
            "alphadot": (u * wdot - w * udot) / uw2,
            "betadot": (vdot * uw2 - v * (u * udot + w * wdot)) / (V2 * math.sqrt(uw2))}


def _is_surface(name: str) -> bool:
    """True for a surface position property (JSBSim's fcs/<surface>-pos-rad, -pos-deg, -pos-norm)."""
    return "-pos" in name.rsplit("/", 1)[-1]


class JSBSimAircraftPlant(JSBSimPlant):
    """A JSBSim aircraft started at `trim`, the law's controls on `controls` (aileron, rudder, elevator)."""

    def __init__(self, aircraft: str, aircraft_dir: Path, trim: AircraftTrim, dt_s: float = 0.001, *,
                 controls: Sequence[ControlChannel], settings: Mapping[str, float] | None = None,
                 atmosphere: Mapping[str, float] | None = None, steady_wind_fps: Sequence[float] | None = None) -> None:
        if len(controls) != 3:
            raise PlantError(f"controls: need 3 channels (aileron, rudder, elevator), got {len(controls)}")
        self.channels = tuple(controls)
        super().__init__(aircraft, None, dt_s, model_name="jsbsim-aircraft",  # type: ignore[arg-type]
                         control_properties=tuple(c.property for c in self.channels), settings=settings,
                         refresh_derivatives=False, aircraft_dir=aircraft_dir, atmosphere=atmosphere,
                         steady_wind_fps=steady_wind_fps)
        self.trim = trim
        #: (V ft/s, altitude ft) of a probe away from the trim's (None: the trim's)
        self._probe_air: tuple[float, float] | None = None
        #: a channel on a pilot command (not a surface position, `-pos` in its name) moves its surface through the
        #: aircraft's FCS: then the surfaces are logged beside the law's controls
        self.logs_surfaces = any(not _is_surface(c.property) for c in self.channels)
        self._surfaces: tuple = ()
        self._surface_zero: tuple[float, ...] = (0.0, 0.0, 0.0)

    # -- construction ------------------------------------------------------------------------
    def _new_fdm(self):
        fdm, node = super()._new_fdm()
        self.n_engines = fdm.get_propulsion().get_num_engines()
        self._throttle_nodes = [node(f"fcs/throttle-cmd-norm[{i}]") for i in range(self.n_engines)]
        self._thrust_nodes = [node(f"propulsion/engine[{i}]/thrust-lbs") for i in range(self.n_engines)]
        self._readout_nodes = [node(n) for n in READOUT_PROPERTIES]
        self._inertia_nodes = [node(n) for n in _INERTIA]
        for n in self._control_nodes:  # the plant owns the mapped properties: the aircraft's FCS cannot write them
            n.set_attribute(_WRITE, False)
        if self.logs_surfaces:  # each channel's surface: its own property, else JSBSim's standard one where it is
            self._surfaces = tuple(n if _is_surface(c.property) else (node(s, False) or n)
                                   for c, n, s in zip(self.channels, self._control_nodes, STANDARD_SURFACES))
        return fdm, node

    @staticmethod
    def _own(n, value: float) -> None:
        n.set_attribute(_WRITE, True)
        n.set_double_value(value)
        n.set_attribute(_WRITE, False)

    def speed_altitude(self) -> tuple[float, float]:
        return getattr(self, "_probe_air", None) or (self.trim.V_fps, self.trim.altitude_ft)

    def trim_state(self) -> tuple[float, ...]:
        return (0.0, 0.0, 0.0, self.trim.alpha_rad, 0.0, 0.0, self.trim.theta_rad)

    def property_values(self, u: Sequence[float]) -> list[float]:
        """The mapped properties' values for law controls u (rad): trim + scale u, clipped to each channel."""
        return [min(max(t + c.scale * ui, c.low), c.high) for c, t, ui in zip(self.channels, self.trim.controls, u)]

    def _before_ic(self, node, u0: tuple[float, ...]) -> None:
        for n, value in zip(self._control_nodes, self.property_values(u0)):
            self._own(n, value)
        if self.trim.throttle is not None:
            for n in self._throttle_nodes:
                n.set_double_value(self.trim.throttle)

    def _after_ic(self, fdm, node) -> None:
        if self.n_engines:
            start_engines(fdm)
        for _ in range(PROBE_REFRESHES):
            refresh_derivatives(fdm)
        self._surface_zero = tuple(n.get_double_value() for n in self._surfaces) or (0.0, 0.0, 0.0)

    def surface_readout(self) -> tuple[tuple, tuple[float, ...], tuple[float, ...]]:
        """Where a channel drives a pilot command: each surface's deviation from its position at the start, in the
        law's sign (the channel's scale's); a channel on a surface position reads (property - trim) / scale (= u
        within its bounds), and so does one whose aircraft has no fcs/<control>-pos-rad."""
        if not self.logs_surfaces:
            return super().surface_readout()
        gains = tuple(1.0 / c.scale if n is own else math.copysign(1.0, c.scale)
                      for c, n, own in zip(self.channels, self._surfaces, self._control_nodes))
        zeros = tuple(t if n is own else z for t, z, n, own in zip(self.trim.controls, self._surface_zero,
                                                                     self._surfaces, self._control_nodes))
        return self._surfaces, zeros, gains

    # -- flying ------------------------------------------------------------------------------
    def apply_controls(self, u: Sequence[float]) -> None:
        """Write the mapped properties for law controls u (rad) where u changed (the plant owns them: their WRITE
        attribute is set for the write only). The compiled loop calls it between its steps."""
        if tuple(u) != self._u:
            for n, value in zip(self._control_nodes, self.property_values(u)):
                self._own(n, value)
            self._u = tuple(u)

    def step(self, u: Sequence[float], n_steps: int) -> None:
        self.apply_controls(u)
        self._advance(n_steps)
        run = self.fdm.run
        for _ in range(n_steps):
            run()
        self._unwrap_phi()

    def loop_io(self) -> LoopIO:
        """The loop's adapter: the plant maps and writes its owned controls itself (apply_controls), described for
        the compiled loop's native write (`owned`)."""
        channels = self.channels
        owned = OwnedControls(tuple(self._control_nodes), tuple(self.trim.controls), tuple(c.scale for c in channels),
                              tuple(c.low for c in channels), tuple(c.high for c in channels), _WRITE, self._written)
        return replace(super().loop_io(), controls=(), apply_controls=self.apply_controls, owned=owned)

    def _written(self, u: Sequence[float]) -> None:
        """The loop wrote these controls last (apply_controls goes on from them)."""
        self._u = tuple(u)

    def control_limits_rad(self) -> ControlLimits:
        """Each channel's bounds as bounds on u (deviation from trim, law rad), or None when unbounded."""
        bounds = []
        for c, t in zip(self.channels, self.trim.controls):
            a, b = (c.low - t) / c.scale, (c.high - t) / c.scale
            bounds.append((min(a, b), max(a, b)))
        return None if all(math.isinf(lo) and math.isinf(hi) for lo, hi in bounds) else tuple(bounds)

    # -- probing (identification and trim) ---------------------------------------------------
    def probe(self, x: Sequence[float], u: Sequence[float] = (0.0, 0.0, 0.0),
              air: tuple[float, float] | None = None) -> dict[str, float]:
        """A fresh FGFDMExec at state x with controls u (law rad), engines at their steady state, derivatives
        refreshed and JSBSim's alpha' consistent with the state: the body accelerations, alpha' and beta'. At the
        trim's speed and altitude, or at air = (V ft/s, altitude ft)."""
        self._probe_air = None if air is None else (float(air[0]), float(air[1]))
        try:
            self.reset(x, u)
        finally:
            self._probe_air = None
        return readout_rates([n.get_double_value() for n in self._readout_nodes])

    def thrust_lbf(self) -> float:
        return sum(n.get_double_value() for n in self._thrust_nodes)

    def inertia(self) -> dict[str, float]:
        """Ixx, Iyy, Izz, Ixz (slug ft^2) and the mass (slug) of the loaded aircraft."""
        return dict(zip(("ixx", "iyy", "izz", "ixz", "mass"), (n.get_double_value() for n in self._inertia_nodes)))
