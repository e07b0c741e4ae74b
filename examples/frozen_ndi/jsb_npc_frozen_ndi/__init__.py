"""A user's own law for jsb-npc, as a package registers one (see pyproject.toml's entry point):

    u = D(x_0)^-1 (nu - a(x)),   nu_i = y_ci'' - k_i1 (L_f c_i - y_ci') - k_i0 e_i - s_i / h,

dynamic inversion with the control effectiveness D frozen at the first state the law sees (a gain a flight
computer could store), the drift a(x) and the error dynamics as the decoupling law's. jsb-npc builds it as
FrozenNDI(output_map, settings, period_s) and calls reset() and update(x, command) every period; its x_s and
control(x, command) let `jsb-npc margins` linearise it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FrozenNDI"]


class FrozenNDI:
    """NDI with D frozen at the initial state; the settings' gains, h and limits as the built-in laws use them."""

    def __init__(self, output_map, settings, period_s: float) -> None:
        self.output_map, self.settings, self.period_s = output_map, settings, float(period_s)
        self.relative_degrees = tuple(output_map.relative_degrees)
        gains = np.array(settings.gains, dtype=float)
        self._k0, self._k1 = gains[:, 0], gains[:, 1]
        self.reset()

    def reset(self) -> None:
        """Zero the integral states and forget the frozen D."""
        self.x_s = np.zeros(len(self.relative_degrees))
        self._D0 = None

    def control(self, x, command):
        """(u, e) at state x (rad, rad/s) for the command rows (y_c, y_c', y_c'') and the integral states x_s,
        which it does not advance: what `jsb-npc margins` linearises (D is frozen at the first state it sees)."""
        chain, a, D = self.output_map.lie(x)
        if self._D0 is None:
            self._D0 = np.array(D, dtype=float)
        command = np.asarray(command, dtype=float)
        e = chain[:, 0] - command[:, 0]
        e_dot = chain[:, 1] - command[:, 1]
        s = e_dot + self._k1 * e + self._k0 * self.x_s
        nu = command[:, 2] - self._k1 * e_dot - self._k0 * e - s / self.settings.h
        u = np.linalg.solve(self._D0, nu - np.asarray(a, dtype=float))
        if self.settings.limits is not None:
            u = np.clip(u, [b[0] for b in self.settings.limits], [b[1] for b in self.settings.limits])
        return u, e

    def update(self, x, command):
        """control(x, command), then the integral states advance by one period of e."""
        u, e = self.control(x, command)
        self.x_s = self.x_s + self.period_s * e
        return u, e
