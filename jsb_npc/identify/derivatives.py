"""The derivatives of Eq. (26) from a JSBSim aircraft, by central differences at several step sizes.

About the level-flight trim x* = (0, 0, 0, alpha*, 0, 0, theta* = alpha*) at constant speed, each probe is a
fresh FGFDMExec at a perturbed state or control (`JSBSimAircraftPlant.probe`), read after zero-length steps:
the body angular accelerations p', q', r' (JSBSim's, so moments per unit inertia with the full inertia
tensor: primed derivatives when Ixz != 0) and alpha', beta' from the body accelerations (JSBSim's exact
kinematics, aerodynamic and propulsive forces). Per derivative:

- first derivatives: the central difference D(a) = [y(+a) - y(-a)] / 2a at each step a of STEPS;
- the alpha cross terms (l_beta_alpha, l_r_alpha, n_p_alpha, l_alpha_da, n_alpha_da) and m_alphadot: mixed
  central differences [D_x(alpha* + a) - D_x(alpha* - a)] / 2a (for m_alphadot, -d2 q'/dp dbeta, the
  coefficient Eq. 26 gives the p beta term of q');
- the estimate is the least-squares fit D(a) = d0 + d2 a^2 over the steps (the error of a central
  difference is even in a): d0 is the derivative, the rms residual of that fit the fit residual, and
  (D(a_max) - D(a_min)) / |d0| the nonlinearity over the step range.

alpha' is read after JSBSim's own alpha' (which it computes from the previous frame's accelerations) has
been made consistent with the probed state, so q' includes any alpha-dot term of the aircraft's pitching
moment: the identified mbar_q = m_q + m_alphadot and mbar_alpha = m_alpha + m_alphadot z_alpha are the
paper's combined terms directly. The inertia ratios are i1 = (Iz - Iy)/Ix, i2 = (Iz - Ix)/Iy,
i3 = (Iy - Ix)/Iz from JSBSim's inertia properties.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..aircraft.flight_condition import DERIVATIVE_NAMES
from ..plants.jsbsim_aircraft import AircraftTrim, JSBSimAircraftPlant

__all__ = ["STEPS", "Fit", "identify_derivatives", "VARIABLES"]

_D = math.radians(1.0)
#: perturbation sizes per variable kind (rad, rad/s): a step study over a factor 4
STEPS = {"angle": (0.25 * _D, 0.5 * _D, 1.0 * _D), "rate": (1.0 * _D, 2.0 * _D, 4.0 * _D),
         "control": (0.25 * _D, 0.5 * _D, 1.0 * _D)}
#: variable -> (kind, index in the state x or ("u", index in u))
VARIABLES = {"p": ("rate", ("x", 0)), "q": ("rate", ("x", 1)), "r": ("rate", ("x", 2)), "alpha": ("angle", ("x", 3)),
             "beta": ("angle", ("x", 4)), "aileron": ("control", ("u", 0)), "rudder": ("control", ("u", 1)),
             "elevator": ("control", ("u", 2))}
#: derivative -> (output, variable, cross variable or None, sign)
_FIRST = {
    "l_p": ("pdot", "p"), "l_q": ("pdot", "q"), "l_r": ("pdot", "r"), "l_beta": ("pdot", "beta"),
    "l_da": ("pdot", "aileron"), "l_dr": ("pdot", "rudder"),
    "mbar_alpha": ("qdot", "alpha"), "mbar_q": ("qdot", "q"), "mbar_de": ("qdot", "elevator"),
    "n_p": ("rdot", "p"), "n_r": ("rdot", "r"), "n_q": ("rdot", "q"), "n_beta": ("rdot", "beta"),
    "n_da": ("rdot", "aileron"), "n_dr": ("rdot", "rudder"),
    "z_alpha": ("alphadot", "alpha"), "z_de": ("alphadot", "elevator"),
    "y_beta": ("betadot", "beta"), "y_da": ("betadot", "aileron"), "y_dr": ("betadot", "rudder"),
}
_CROSS = {
    "l_beta_alpha": ("pdot", "beta", "alpha", 1.0), "l_r_alpha": ("pdot", "r", "alpha", 1.0),
    "l_alpha_da": ("pdot", "aileron", "alpha", 1.0), "n_p_alpha": ("rdot", "p", "alpha", 1.0),
    "n_alpha_da": ("rdot", "aileron", "alpha", 1.0), "m_alphadot": ("qdot", "p", "beta", -1.0),
}


@dataclass(frozen=True)
class Fit:
    """One identified derivative: the estimate, the central differences per step, the fit residual and the
    nonlinearity over the steps."""

    name: str
    value: float
    steps: tuple[float, ...]
    differences: tuple[float, ...]
    residual: float
    nonlinearity: float
    method: str

    def as_text(self) -> str:
        diffs = ", ".join(f"{d:.6g}" for d in self.differences)
        return (f"{self.value:.8g} ({self.method}; steps {', '.join(f'{s:.4g}' for s in self.steps)}; differences "
                f"{diffs}; fit residual {self.residual:.2g}; nonlinearity {100 * self.nonlinearity:.3g} %)")


def _fit(name: str, steps: Sequence[float], differences: Sequence[float], method: str) -> Fit:
    a = np.asarray(steps)
    d = np.asarray(differences)
    design = np.column_stack([np.ones_like(a), a * a])
    coefficients, *_ = np.linalg.lstsq(design, d, rcond=None)
    d0 = float(coefficients[0])
    residual = float(np.sqrt(np.mean((design @ coefficients - d) ** 2)))
    scale = max(abs(d0), 1e-12)
    nonlinearity = float((d[-1] - d[0]) / scale) if abs(d0) > 1e-9 else 0.0
    return Fit(name, d0, tuple(float(s) for s in steps), tuple(float(v) for v in d), residual, nonlinearity, method)


def identify_derivatives(plant: JSBSimAircraftPlant, trim: AircraftTrim,
                         steps: Mapping[str, Sequence[float]] = STEPS) -> tuple[dict[str, float], dict[str, Fit], int]:
    """Every derivative of DERIVATIVE_NAMES at `trim` ({name: value}, {name: Fit}, number of probes)."""
    x_trim = np.array(plant.trim_state())
    cache: dict[tuple, dict[str, float]] = {}

    def probe(offsets: tuple[tuple[str, float], ...]) -> dict[str, float]:
        key = tuple(sorted(offsets))
        if key not in cache:
            x, u = x_trim.copy(), np.zeros(3)
            for variable, delta in offsets:
                where, i = VARIABLES[variable][1]
                (x if where == "x" else u)[i] += delta
            cache[key] = plant.probe(x, u)
        return cache[key]

    def central(output: str, variable: str, a: float, base: tuple[tuple[str, float], ...] = ()) -> float:
        return (probe(base + ((variable, a),))[output] - probe(base + ((variable, -a),))[output]) / (2.0 * a)

    def kind_steps(variable: str) -> tuple[float, ...]:
        return tuple(steps[VARIABLES[variable][0]])

    values: dict[str, float] = {}
    fits: dict[str, Fit] = {}
    for name, (output, variable) in _FIRST.items():
        a = kind_steps(variable)
        fits[name] = _fit(name, a, [central(output, variable, s) for s in a], f"d {output} / d {variable}")
    for name, (output, variable, cross, sign) in _CROSS.items():
        a, b = kind_steps(variable), kind_steps(cross)
        mixed = [sign * (central(output, variable, s, ((cross, c),)) - central(output, variable, s, ((cross, -c),)))
                 / (2.0 * c) for s, c in zip(a, b)]
        fits[name] = _fit(name, a, mixed, f"{'-' if sign < 0 else ''}d2 {output} / d {variable} d {cross}")
    values = {name: fits[name].value for name in fits}
    inertia = plant.inertia()
    ix, iy, iz = inertia["ixx"], inertia["iyy"], inertia["izz"]
    values.update({"i1": (iz - iy) / ix, "i2": (iz - ix) / iy, "i3": (iy - ix) / iz})
    missing = [n for n in DERIVATIVE_NAMES if n not in values]
    assert not missing, missing
    return {n: values[n] for n in DERIVATIVE_NAMES}, fits, len(cache)


