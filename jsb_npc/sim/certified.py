"""The Sec. IV certificate of a flown run (`analysis.certificate`): its inputs from the run's history, its law and
its commands, and the result with the certificate's columns and metrics (the truth: `sim.build.truth_of`)."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..aircraft.model import CONTROL_NAMES, STATE_NAMES
from ..analysis.certificate import (CERTIFICATE_COLUMNS, CertificateInputs, ProbedTruth, Truth, certificate_columns,
                                    sampled_certificate_columns, scheduled_design)
from ..errors import UserError
from ..runs.result import RunResult
from .loop import Simulation

__all__ = ["certify", "certificate_inputs", "CertificateError"]


class CertificateError(UserError):
    """A run whose certificate cannot be computed (a plant without a closed-form truth, a law it does not cover)."""


def certificate_inputs(result: RunResult, simulation: Simulation) -> CertificateInputs:
    """What the certificate reads of a run flown by `simulation`: its history, its law, the commands' derivatives
    on the loop's grid."""
    controller = simulation.controller
    outputs = controller.output_map
    gains = np.array(getattr(getattr(controller, "settings", None), "gains", ()), dtype=float)
    if (getattr(outputs, "index", None) is None or len(outputs.index) != 3 or gains.shape != (3, 2)
            or tuple(controller.relative_degrees) != (2, 2, 2)):
        raise CertificateError("analysis.certificate: covers laws of three aircraft outputs of relative degree 2 "
                               f"with gains (k0, k1) per output, not {type(controller).__name__}'s")
    rows = len(result.column("t"))
    model = controller.output_map.model
    design = model.parameters
    if simulation.scheduled:
        fc = model.fc
        design = scheduled_design(design, result.column("V_fps"), result.column("qbar_psf"), fc.qbar_psf, fc.V_fps,
                                  fc.g_fps2)
    return CertificateInputs(
        states=np.column_stack([result.column(n) for n in STATE_NAMES]),
        errors=np.column_stack([result.column(f"{o}_err") for o in result.output_names]),
        commands=np.asarray(simulation.command.evaluate(np.arange(rows) * controller.period_s, 2), dtype=float),
        controls=np.column_stack([result.column(c) for c in CONTROL_NAMES]), index=np.asarray(outputs.index),
        k0=gains[:, 0], k1=gains[:, 1], h=controller.settings.h, period_s=controller.period_s, design=design)


def certify(result: RunResult, simulation: Simulation, truth: Truth | ProbedTruth) -> RunResult:
    """`result` with the columns beta0_norm, s_norm, s_bound (rad/s) appended (metrics: `certificate`); a probed
    truth fills every `every`-th row (NaN between) and records its cost in the meta (certificate_probes,
    certificate_s)."""
    inputs = certificate_inputs(result, simulation)
    meta = dict(result.meta)
    if isinstance(truth, ProbedTruth):
        started = time.perf_counter()
        columns, probes = _probed_columns(result, simulation.plant, inputs, truth.every)
        meta.update(certificate_every=truth.every, certificate_probes=probes,
                    certificate_s=round(time.perf_counter() - started, 3))
    else:
        columns = certificate_columns(inputs, truth)
    return replace(result, columns=result.columns + CERTIFICATE_COLUMNS, data=np.column_stack([result.data, columns]),
                   meta=meta)


def _probed_columns(result: RunResult, plant, inputs: CertificateInputs, every: int) -> tuple[np.ndarray, int]:
    """The certificate at every `every`-th row whose state is known, the truth probed at the row's state, speed and
    altitude (`analysis.probed`); and the number of probes it took. The plant is closed after."""
    from ..analysis.probed import PROBES_PER_STATE, probed_first_derivatives, probed_lie

    X = inputs.states
    air = np.column_stack([result.column("V_fps"), result.column("h_ft")])
    known = np.flatnonzero(np.isfinite(X).all(axis=1) & np.isfinite(air).all(axis=1))
    rows = known[known % every == 0]
    index = inputs.index
    try:
        columns = sampled_certificate_columns(inputs, rows, lambda r: probed_lie(plant, X[r], index, air[r]),
                                              lambda r: probed_first_derivatives(plant, X[r], index, air[r]))
    finally:
        plant.close()
    after = int(np.count_nonzero(rows + 1 < len(X)))
    return columns, PROBES_PER_STATE * len(rows) + after
