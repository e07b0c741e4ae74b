"""Output maps of the design model: y = (x_i for i in names), each of relative degree 2, with the Lie
derivatives the law needs (L_f c_i = f_i(x), a_i = grad(f_i) . f, D_i = grad(f_i) . g)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .model import OUTPUT_NAMES, PaperAircraftModel, as_state, lie, state_index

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

    def lie(self, x: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(chain, a, D): chain[i] = [c_i, L_f c_i], a_i = L_f^2 c_i, D_i = L_g L_f c_i (model.lie)."""
        m = len(self.index)
        chain, a, D = np.empty((m, 2)), np.empty(m), np.empty((m, 3))
        lie(as_state(x), self.model.parameters, np.array(self.index, dtype=np.int64), chain, a, D,
            np.empty(7), np.empty(7))
        return chain, a, D


class ScheduledAircraftOutputs(AircraftOutputs):
    """Output map whose design model follows the measured airspeed and dynamic pressure."""

    def update_air_data(self, V_fps: float, qbar_psf: float) -> None:
        """Rescale the design model to the plant's current V and qbar (called before each control update)."""
        self.model.set_air_data(V_fps, qbar_psf)


def output_map(model: PaperAircraftModel, names: Sequence[str], scheduled: bool = False) -> AircraftOutputs:
    """The design-model output map for the given output states (rescaled each step if `scheduled`)."""
    return (ScheduledAircraftOutputs if scheduled else AircraftOutputs)(model, names)
