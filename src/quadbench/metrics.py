"""Tracking metrics (docs/model.md §8): streaming accumulator layout and final values.

The engine accumulates plain sums over the control steps into a flat array (slots
``M_*``: Σe², Σ|e|, Σt|e|, Σu², ...); :func:`finalize` applies the control period and turns
them into the named metrics. Errors are ``reference − actual`` for
x, y, z [m] and ψ [rad], evaluated once per control step on the true state and
integrated with the rectangle rule over the control period ``Tc``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["AXES", "NUMERICAL_FLOOR", "PATH_FRAME_MIN_SPEED", "finalize", "metrics_from_log",
           "total_variation"]

AXES = ("x", "y", "z", "psi")
NUMERICAL_FLOOR = 1e-12
"""Errors below this are round-off, not control performance (docs/model.md §8)."""

M_N = 0  # control steps evaluated
M_SSE_N = 1  # of which in the final 10 %
M_SUMSQ = 2  # Σ e² (x, y, z, ψ)
M_IAE = 6  # Σ |e|
M_ITAE = 10  # Σ t|e|
M_MAX = 14  # max |e|
M_SSE = 18  # Σ |e| over the final 10 %
M_POS_MAX = 22  # max ‖e_pos‖
M_EFFORT = 23  # Σ U² (U1..U4)
M_TV = 27  # Σ |ΔU|
M_SAT = 31  # steps with a clipped rotor
M_NONPHYS = 32  # steps asking for U1 < 0 or Ω² < 0 (ideal actuators)
M_PEAK_ONSET = 33  # max ‖e_pos‖ after the disturbance onset
M_LAST_OUT = 34  # last time ‖e_pos‖ exceeded the recovery band (−1: never)
M_U1_NEG = 35  # steps with U1 < 0
M_T_END = 36  # simulated time reached [s]
M_ANGLE_MAX = 37  # max(|φ|, |θ|) [rad]
M_TC = 38  # control period [s]
M_SSE_H = 39  # Σ ‖e_h‖ over the final 10 % (horizontal error norm)
M_SSE_ALONG = 40  # Σ e_h·t̂ over the final 10 % (path frame of the reference)
M_SSE_CROSS = 41  # Σ e_h·(ẑ × t̂) over the final 10 %
M_POS_MAX_SETTLED = 42  # max ‖e_pos‖ from the collapse grace time on (−1: no such instant)
M_EFFORT_HOVER = 43  # Σ (U1 − m g)², the plant's weight m g
NMET = 44

# slots of the engine options array
O_COLLAPSE_RADIUS = 0
O_COLLAPSE_GRACE = 1
O_ONSET = 2
O_BAND = 3
O_ROTOR_REACTION = 4
O_SSE_START = 5
O_COLLAPSE_TILT = 6
O_COPY_REF = 7  # 1: the law reads its own copy of the reference row (a plugin's, in batches)
O_WEIGHT = 8  # the plant's weight m g [N] (effort_u1_hover)
NOPT = 9

PATH_FRAME_MIN_SPEED = 1e-9
"""Horizontal reference speed [m/s] below which the path frame is the world frame."""


def finalize(acc: np.ndarray, onset: float | None = None, failed: bool = False
             ) -> dict[str, float]:
    """Return the named metrics from an accumulator array (shape ``(NMET,)``).

    Parameters
    ----------
    acc : ndarray (NMET,)
        Accumulators written by the engine.
    onset : float or None
        Disturbance onset time [s]; enables ``peak_after_onset`` and ``recovery_time``.
    failed : bool
        The run collapsed or diverged (it has no recovery time).

    Returns
    -------
    dict
        ``rmse_*, iae_*, ise_*, itae_*, max_err_*, sse_*`` for x, y, z, psi (``sse_*`` is
        NaN when a collapse ended the run before its final 10 %);
        ``sse_h``, ``sse_along``, ``sse_cross`` [m] (steady-state horizontal error: its
        norm and its components in the reference's path frame, NaN like ``sse_*``);
        ``rmse_pos, max_err_pos``; ``max_err_pos_settled`` [m] (largest ‖e_pos‖ from the
        collapse grace time on, NaN if the run ended before it); ``effort_u1..4``
        (∫U²dt), ``tv_u1..4`` (Σ|ΔU|); ``effort_u1_hover`` [N²·s] (∫(U1 − m g)²dt);
        ``sat_fraction``, ``nonphysical_steps``, ``u1_negative_steps``,
        ``max_roll_pitch_deg`` (largest |φ| or |θ|),
        ``t_end`` and, with an onset, ``peak_after_onset`` [m] and ``recovery_time`` [s].

    Notes
    -----
    The steady-state window is the control instants ``t ≥ 0.9 T`` (``opts[O_SSE_START]``,
    T the run's duration). With the horizontal error ``e_h = (e_x, e_y)`` [m, world frame]:
    ``sse_h`` is the mean of ‖e_h‖ = √(e_x² + e_y²) over the window; ``sse_along`` and
    ``sse_cross`` are the signed means of ``e_h·t̂`` and ``e_h·n̂`` in the reference's
    path frame, ``t̂ = (v_x, v_y)/‖v_h‖`` the direction of the reference's horizontal
    velocity and ``n̂ = ẑ × t̂ = (−t̂_y, t̂_x)`` its left normal (z up); where
    ‖v_h‖ < 1e-9 m/s (hover, a step) the path frame is the world frame (``t̂ = x̂``,
    ``n̂ = ŷ``). As ``e = reference − actual``, ``sse_along > 0`` means the vehicle lags
    behind the reference, and ``sse_cross > 0`` that it is to the right of the reference's
    path. The paper's helix (x = R sin ωt, y = R cos ωt, ω > 0) turns clockwise seen from
    above, so its left normal points outward: there ``sse_cross > 0`` means the vehicle
    flies inside the reference circle (cuts the turn), ``sse_cross < 0`` outside it. Unlike
    ``sse_x`` and ``sse_y``, these do not depend on where on the turn the run ends.

    ``max_err_pos_settled`` is the largest ‖e_pos‖ over the control instants
    ``t ≥ opts[O_COLLAPSE_GRACE]`` (5 s by default): the peak error after the start-up
    transient (a run starts at rest on the reference's start point, so on a moving
    reference ``max_err_pos`` is that transient). ``effort_u1_hover`` is
    ``Tc Σ (U1_k − m g)²`` with the commanded collective thrust U1 [N] and the plant's
    weight m g (``opts[O_WEIGHT]``): ∫U1²dt ≈ (m g)² T is nearly the same for every
    law, the deviation from hover thrust is not.

    ``peak_after_onset`` is the largest position error norm ‖e_pos‖ over the control
    instants ``t ≥ onset`` (up to the collapse, for a run that collapsed). ``recovery_time``
    is ``t_r − onset``, where ``t_r`` is the first control instant from which ‖e_pos‖
    stays within the recovery band (default 0.05 m) at every later control instant up
    to the end of the run; it is 0 if the error never left the band after the onset, and
    NaN (null in JSON, empty in CSV) if the run collapsed or diverged, if it is outside
    the band at its last control instant (it never came back), or if it ended before the
    onset. ``peak_after_onset`` is NaN in that last case too.
    """
    n = max(acc[M_N], 1.0)
    n_sse = acc[M_SSE_N]
    tc = float(acc[M_TC])
    out: dict[str, float] = {}
    for i, ax in enumerate(AXES):
        out[f"rmse_{ax}"] = math.sqrt(acc[M_SUMSQ + i] / n)
        out[f"iae_{ax}"] = tc * float(acc[M_IAE + i])
        out[f"ise_{ax}"] = tc * float(acc[M_SUMSQ + i])
        out[f"itae_{ax}"] = tc * float(acc[M_ITAE + i])
        out[f"max_err_{ax}"] = float(acc[M_MAX + i])
        out[f"sse_{ax}"] = float(acc[M_SSE + i] / n_sse) if n_sse > 0 else math.nan
    for key, slot in (("sse_h", M_SSE_H), ("sse_along", M_SSE_ALONG),
                      ("sse_cross", M_SSE_CROSS)):
        out[key] = float(acc[slot] / n_sse) if n_sse > 0 else math.nan
    out["rmse_pos"] = math.sqrt((acc[M_SUMSQ] + acc[M_SUMSQ + 1] + acc[M_SUMSQ + 2]) / n)
    out["max_err_pos"] = float(acc[M_POS_MAX])
    settled = float(acc[M_POS_MAX_SETTLED])  # −1: no control instant after the grace time
    out["max_err_pos_settled"] = settled if settled >= 0.0 else math.nan
    for i in range(4):
        out[f"effort_u{i + 1}"] = tc * float(acc[M_EFFORT + i])
        out[f"tv_u{i + 1}"] = float(acc[M_TV + i])
    out["effort_u1_hover"] = tc * float(acc[M_EFFORT_HOVER])
    out["sat_fraction"] = float(acc[M_SAT] / n)
    out["nonphysical_steps"] = float(acc[M_NONPHYS])
    out["u1_negative_steps"] = float(acc[M_U1_NEG])
    out["max_roll_pitch_deg"] = math.degrees(acc[M_ANGLE_MAX])
    out["t_end"] = float(acc[M_T_END])
    if onset is not None:
        t_last = (acc[M_N] - 1.0) * tc  # the last control instant evaluated
        last = float(acc[M_LAST_OUT])  # last instant outside the band after the onset
        if acc[M_N] < 1.0 or t_last < onset:
            out["peak_after_onset"] = math.nan
            out["recovery_time"] = math.nan
        else:
            out["peak_after_onset"] = float(acc[M_PEAK_ONSET])
            if failed or last >= t_last - 0.5 * tc:
                out["recovery_time"] = math.nan
            elif last < 0.0:
                out["recovery_time"] = 0.0
            else:
                out["recovery_time"] = last + tc - onset
    return out


def total_variation(u: np.ndarray) -> float:
    """Return Σ|Δu| of a sampled signal (chattering measure)."""
    return float(np.sum(np.abs(np.diff(np.asarray(u, dtype=float)))))


def metrics_from_log(t: np.ndarray, err: np.ndarray, u: np.ndarray, tc: float,
                     sse_start: float, *, vref: np.ndarray | None = None,
                     weight: float | None = None, settle_start: float | None = None
                     ) -> dict[str, float]:
    """Compute the error and input metrics from logged signals with NumPy.

    The independent check of the engine's streaming sums (same rectangle rule, same
    definitions as :func:`finalize`).

    Parameters
    ----------
    t : ndarray (n,)
        Control instants [s].
    err : ndarray (n, 4)
        Errors reference − actual for x, y, z [m] and ψ [rad].
    u : ndarray (n, 4)
        Commanded U.
    tc : float
        Control period [s].
    sse_start : float
        Start of the steady-state window [s].
    vref : ndarray (n, 2) or (n, 3), optional
        The reference's velocity [m/s, world frame] at the control instants (its first two
        columns are used); enables ``sse_along`` and ``sse_cross`` (path frame).
    weight : float, optional
        The plant's weight m g [N]; enables ``effort_u1_hover``.
    settle_start : float, optional
        End of the start-up transient [s] (the collapse grace time); enables
        ``max_err_pos_settled``.

    Returns
    -------
    dict
        The metrics of :func:`finalize` that the log determines: ``rmse_*, iae_*, ise_*,
        itae_*, max_err_*, sse_*`` (x, y, z, psi), ``sse_h``, ``rmse_pos``,
        ``max_err_pos``, ``effort_u1..4``, ``tv_u1..4``, and those the optional arguments
        enable.
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(err, dtype=float)
    u = np.asarray(u, dtype=float)
    out: dict[str, float] = {}
    late = t >= sse_start
    for i, ax in enumerate(AXES):
        a = np.abs(e[:, i])
        out[f"rmse_{ax}"] = float(np.sqrt(np.mean(e[:, i] ** 2)))
        out[f"iae_{ax}"] = float(np.sum(a) * tc)
        out[f"ise_{ax}"] = float(np.sum(e[:, i] ** 2) * tc)
        out[f"itae_{ax}"] = float(np.sum(t * a) * tc)
        out[f"max_err_{ax}"] = float(np.max(a))
        out[f"sse_{ax}"] = float(np.mean(a[late])) if late.any() else math.nan
    ex, ey = e[:, 0], e[:, 1]
    out["sse_h"] = float(np.mean(np.hypot(ex, ey)[late])) if late.any() else math.nan
    if vref is not None:
        v = np.asarray(vref, dtype=float)
        speed = np.hypot(v[:, 0], v[:, 1])
        moving = speed >= PATH_FRAME_MIN_SPEED
        safe = np.where(moving, speed, 1.0)
        tx = np.where(moving, v[:, 0] / safe, 1.0)  # the world frame where it hovers
        ty = np.where(moving, v[:, 1] / safe, 0.0)
        along = ex * tx + ey * ty
        cross = ey * tx - ex * ty
        out["sse_along"] = float(np.mean(along[late])) if late.any() else math.nan
        out["sse_cross"] = float(np.mean(cross[late])) if late.any() else math.nan
    pos = np.linalg.norm(e[:, :3], axis=1)
    out["rmse_pos"] = float(np.sqrt(np.mean(pos**2)))
    out["max_err_pos"] = float(np.max(pos))
    if settle_start is not None:
        settled = t >= settle_start
        out["max_err_pos_settled"] = float(np.max(pos[settled])) if settled.any() else math.nan
    for i in range(4):
        out[f"effort_u{i + 1}"] = float(np.sum(u[:, i] ** 2) * tc)
        out[f"tv_u{i + 1}"] = total_variation(u[:, i])
    if weight is not None:
        out["effort_u1_hover"] = float(np.sum((u[:, 0] - weight) ** 2) * tc)
    return out
