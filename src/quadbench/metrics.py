"""Tracking metrics (SPEC §8): streaming accumulator layout and final values.

The engine accumulates sums over the control steps into a flat array (slots ``M_*``);
:func:`finalize` turns it into the named metrics. Errors are ``reference − actual`` for
x, y, z [m] and ψ [rad], evaluated once per control step on the true state and
integrated with the rectangle rule over the control period ``Tc``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["AXES", "NUMERICAL_FLOOR", "finalize"]

AXES = ("x", "y", "z", "psi")
NUMERICAL_FLOOR = 1e-12
"""Errors below this are round-off, not control performance (SPEC §8)."""

M_N = 0
M_SSE_N = 1
M_SUMSQ = 2
M_IAE = 6
M_ISE = 10
M_ITAE = 14
M_MAX = 18
M_SSE = 22
M_POS_SUMSQ = 26
M_POS_MAX = 27
M_EFFORT = 28
M_TV = 32
M_SAT = 36
M_NONPHYS = 37
M_PEAK_ONSET = 38
M_LAST_OUT = 39
M_U1_NEG = 40
M_T_END = 41
M_TILT_MAX = 42
NMET = 48

# slots of the engine options array
O_COLLAPSE_RADIUS = 0
O_COLLAPSE_GRACE = 1
O_ONSET = 2
O_BAND = 3
O_ROTOR_REACTION = 4
O_SSE_START = 5
O_COLLAPSE_TILT = 6
NOPT = 8


def finalize(acc: np.ndarray, onset: float | None = None) -> dict[str, float]:
    """Return the named metrics from an accumulator array (shape ``(NMET,)``).

    Parameters
    ----------
    acc : ndarray (NMET,)
        Accumulators written by the engine.
    onset : float or None
        Disturbance onset time [s]; enables ``peak_after_onset`` and ``recovery_time``.

    Returns
    -------
    dict
        ``rmse_*, iae_*, ise_*, itae_*, max_err_*, sse_*`` for x, y, z, psi (``sse_*`` is
        NaN when a collapse ended the run before its final 10 %);
        ``rmse_pos, max_err_pos``; ``effort_u1..4`` (∫U²dt), ``tv_u1..4`` (Σ|ΔU|);
        ``sat_fraction``, ``nonphysical_steps``, ``u1_negative_steps``, ``max_tilt_deg``,
        ``t_end`` and, with an onset, ``peak_after_onset`` [m] and ``recovery_time`` [s].
    """
    n = max(acc[M_N], 1.0)
    n_sse = acc[M_SSE_N]
    out: dict[str, float] = {}
    for i, ax in enumerate(AXES):
        out[f"rmse_{ax}"] = math.sqrt(acc[M_SUMSQ + i] / n)
        out[f"iae_{ax}"] = float(acc[M_IAE + i])
        out[f"ise_{ax}"] = float(acc[M_ISE + i])
        out[f"itae_{ax}"] = float(acc[M_ITAE + i])
        out[f"max_err_{ax}"] = float(acc[M_MAX + i])
        out[f"sse_{ax}"] = float(acc[M_SSE + i] / n_sse) if n_sse > 0 else math.nan
    out["rmse_pos"] = math.sqrt(acc[M_POS_SUMSQ] / n)
    out["max_err_pos"] = float(acc[M_POS_MAX])
    for i in range(4):
        out[f"effort_u{i + 1}"] = float(acc[M_EFFORT + i])
        out[f"tv_u{i + 1}"] = float(acc[M_TV + i])
    out["sat_fraction"] = float(acc[M_SAT] / n)
    out["nonphysical_steps"] = float(acc[M_NONPHYS])
    out["u1_negative_steps"] = float(acc[M_U1_NEG])
    out["max_tilt_deg"] = math.degrees(acc[M_TILT_MAX])
    out["t_end"] = float(acc[M_T_END])
    if onset is not None:
        out["peak_after_onset"] = float(acc[M_PEAK_ONSET])
        last = acc[M_LAST_OUT]
        out["recovery_time"] = float(max(last - onset, 0.0)) if last >= 0 else 0.0
    return out
