"""Output maps of the design model: y = (x_i for i in names), each of relative degree 2, with the Lie
derivatives the law needs (L_f c_i = f_i(x), a_i = grad(f_i) . f, D_i = grad(f_i) . g)."""

from __future__ import annotations

from typing import Sequence

from .model import OUTPUT_NAMES, PaperAircraftModel, state_index

__all__ = ["AircraftOutputs", "ScheduledAircraftOutputs", "output_map"]


class AircraftOutputs:
    """Output set y = (x_i for i in names) of the design model: relative degree 2 each."""

    def __init__(self, model: PaperAircraftModel, names: Sequence[str]) -> None:
        bad = [n for n in names if n not in OUTPUT_NAMES]
        if bad or not names:
            raise ValueError(f"outputs: unknown {bad or 'empty list'}; allowed: {', '.join(OUTPUT_NAMES)}")
        if len(set(names)) != len(names):
            raise ValueError(f"outputs: {list(names)} repeats a name")
        if len(names) != model.n_inputs:
            raise ValueError(f"outputs: need {model.n_inputs} outputs for {model.n_inputs} controls, got {len(names)}")
        self.model = model
        self.names = tuple(names)
        self.index = tuple(state_index(n) for n in names)
        self.relative_degrees = (2,) * len(names)

    def lie(self, x: Sequence[float]) -> tuple[list[list[float]], list[float], list[list[float]]]:
        """(chain, a, D): chain[i] = [c_i, L_f c_i], a_i = L_f^2 c_i, D_i = L_g L_f c_i."""
        model = self.model
        fx = model.drift(x)
        f0, f1, f2, f3, f4, f5, f6 = fx
        (la, lr, _), (_, _, me), (na, nr, _), (_, _, ze), (ya, yr, _) = model.input_rows(x)[:5]
        chain, a, D = [], [], []
        for name, k in zip(self.names, self.index):
            g0, g1, g2, g3, g4, g5, g6 = model.drift_gradient(name, x)
            chain.append([x[k], fx[k]])
            a.append(g0 * f0 + g1 * f1 + g2 * f2 + g3 * f3 + g4 * f4 + g5 * f5 + g6 * f6)
            D.append([g0 * la + g2 * na + g4 * ya, g0 * lr + g2 * nr + g4 * yr, g1 * me + g3 * ze])
        return chain, a, D


class ScheduledAircraftOutputs(AircraftOutputs):
    """Output map whose design model follows the measured airspeed and dynamic pressure."""

    def update_air_data(self, V_fps: float, qbar_psf: float) -> None:
        """Rescale the design model to the plant's current V and qbar (called before each control update)."""
        self.model.set_air_data(V_fps, qbar_psf)


def output_map(model: PaperAircraftModel, names: Sequence[str], scheduled: bool = False) -> AircraftOutputs:
    """The design-model output map for the given output states (rescaled each step if `scheduled`)."""
    return (ScheduledAircraftOutputs if scheduled else AircraftOutputs)(model, names)
