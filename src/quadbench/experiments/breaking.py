"""Breaking-point search and the physical feasibility bound of a constant force (docs/model.md §8).

The bounds assume the tilt limit is a cone on the real tilt (the angle between body z and
world z), which is how every controller applies ``max_tilt`` (docs/model.md §4).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..layout import R_A, R_V
from ..params import QuadParams
from ..scenarios import Scenario
from ..sim import simulate

__all__ = ["BreakingPoint", "breaking_point", "feasibility_bound", "tracking_bound"]


def feasibility_bound(params: QuadParams, tilt: float, force_per_scale: tuple[float, float, float]
                      = (9.0, 9.0, 9.0), *, thrust_limit: bool = True) -> dict[str, float]:
    """Largest scale s at which a constant force ``s · force_per_scale`` can be held.

    Holding F = (F_h horizontal magnitude, F_z up) at rest needs the thrust
    T = (−F_h, m g − F_z), so it is possible only if ``F_z < m g`` (thrust pushes up
    only), ``F_h ≤ (m g − F_z) tan α`` (the tilt cone: T may lean at most α from world
    z) and ``F_h² + (m g − F_z)² ≤ T_max²`` (docs/model.md §8).

    Parameters
    ----------
    params : QuadParams
        Vehicle (mass, g, rotor limits give T_max).
    tilt : float
        Tilt limit α [rad], a cone on the real tilt.
    force_per_scale : tuple
        Force at scale 1 [N], world frame; the paper's ramp ends at (9, 9, 9) N.
    thrust_limit : bool
        Apply T_max (physical actuators). Ideal actuators pass any thrust, so the ideal
        setting has no T_max condition (``s_thrust_max = inf``).

    Returns
    -------
    dict
        ``s_thrust_up`` (F_z < m g), ``s_tilt`` (tilt limit), ``s_thrust_max`` (T_max) and
        ``s_max``, the smallest of them (``inf`` when a condition never binds).
    """
    fx, fy, fz = force_per_scale
    fh = math.hypot(fx, fy)
    w = params.m * params.g
    s_up = w / fz if fz > 0 else math.inf
    ta = math.tan(tilt)
    s_tilt = w * ta / (fh + fz * ta) if fh + fz * ta > 0 else math.inf
    # (s fh)² + (w − s fz)² = Tmax²  →  a s² − 2 b s + (w² − Tmax²) = 0, the positive root
    tmax = params.thrust_max if thrust_limit else math.inf
    a = fh * fh + fz * fz
    b = w * fz
    c = w * w - tmax * tmax
    disc = b * b - a * c
    s_thr = (b + math.sqrt(disc)) / a if a > 0 and disc >= 0 and math.isfinite(tmax) \
        else math.inf
    return {"s_thrust_up": s_up, "s_tilt": s_tilt, "s_thrust_max": s_thr,
            "s_max": min(s_up, s_tilt, s_thr)}


def tracking_bound(params: QuadParams, tilt: float, ref: np.ndarray, force: np.ndarray, *,
                   kt: float = 0.0, thrust_limit: bool = True) -> float:
    """Largest scale s at which the reference can be followed exactly under ``s · force``.

    The constant-force bound of :func:`feasibility_bound` holds the vehicle at rest; on a
    moving reference the thrust must also supply the reference's acceleration and the drag
    of its velocity. Following ``ref`` exactly needs, at every sample,
    ``T(t) = m a_ref(t) + m g e3 + kt v_ref(t) − s F(t)``, possible only if ``T_z > 0``,
    ``‖T_h‖ ≤ T_z tan α`` and (physical actuators) ``‖T‖ ≤ T_max``. Each condition holds
    for an interval of s that contains 0 (they are convex in s), so their intersection is
    ``[0, s*]`` and bisection finds s*.

    Parameters
    ----------
    params : QuadParams
        Vehicle (mass, g, rotor limits).
    tilt : float
        Tilt cone α [rad].
    ref : ndarray (n, NREF)
        Reference rows (velocity and acceleration are used), world frame.
    force : ndarray (n, 3)
        Disturbance force at scale 1 at the same instants [N], world frame.
    kt : float
        Linear translational drag of the plant [N·s/m].
    thrust_limit : bool
        Apply T_max (physical actuators).

    Returns
    -------
    float
        s* (``inf`` if every scale up to 1e6 is feasible; 0 if the reference alone is not).
    """
    m, g = params.m, params.g
    base = m * np.asarray(ref[:, R_A:R_A + 3], dtype=float) \
        + kt * np.asarray(ref[:, R_V:R_V + 3], dtype=float)
    base[:, 2] += m * g
    f = np.asarray(force, dtype=float)
    ta = math.tan(tilt)
    tmax = params.thrust_max if thrust_limit else math.inf

    def ok(s: float) -> bool:
        t = base - s * f
        tz = t[:, 2]
        th = np.hypot(t[:, 0], t[:, 1])
        return bool(np.all(tz > 0) and np.all(th <= tz * ta)
                    and np.all(np.sum(t * t, axis=1) <= tmax * tmax))

    if not ok(0.0):
        return 0.0
    lo, hi = 0.0, 1.0
    while ok(hi):
        lo, hi = hi, 2 * hi
        if hi > 1e6:
            return math.inf
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


@dataclass(frozen=True)
class BreakingPoint:
    """Result of :func:`breaking_point`.

    Attributes
    ----------
    scale : float
        Smallest disturbance scale found to collapse (upper end of the final bracket), or
        ``inf`` if no scale up to ``s_cap`` collapsed.
    bracket : tuple
        ``(last scale that held, first that collapsed)``: the breaking scale lies in it, so
        its width is the search's resolution.
    runs : int
        Scales evaluated (a run shared with another search, see :func:`breaking_point`,
        counts as one).
    samples : tuple
        ``(scale, collapsed, rmse_pos [m])`` of every simulation of the search, in the
        order run: the report draws position RMSE against the disturbance scale from them
        (no extra simulation). ``rmse_pos`` of a collapsed run covers it up to the collapse.
    """

    scale: float
    bracket: tuple[float, float]
    runs: int
    samples: tuple[tuple[float, bool, float], ...] = ()


def breaking_point(controller: str, scenario: str | Scenario, *, rel_tol: float = 0.01,
                   s_start: float = 0.01, s_cap: float = 16.0,
                   on_run: Callable[[], None] | None = None,
                   shared: dict[float, list[tuple[float, float]]] | None = None,
                   **overrides: Any) -> BreakingPoint:
    """Find the smallest disturbance scale at which ``controller`` collapses.

    Brackets by doubling from ``s_start`` (or halving if it already collapses), then
    bisects until the bracket is within ``rel_tol`` of its upper end.

    ``shared`` lets searches that differ only in ``collapse_radius`` share runs: it maps a
    scale to ``(collapse radius, rmse_pos)`` of the runs at that scale that did not
    collapse. A run that held with radius ``r`` never had its position error above ``r``
    after the grace period, so with any radius ``≥ r`` it is the same run, to the bit;
    such a run is taken from ``shared`` instead of simulated again (search the smaller
    radii first). Every search adds its own runs that held.
    """
    if not 0.0 < rel_tol < 1.0:
        raise InvalidParameterError(f"rel_tol must be in (0, 1), got {rel_tol!r}")
    if shared is not None and overrides.get("collapse_radius") is None:
        raise InvalidParameterError("breaking_point: shared runs need an explicit "
                                    "collapse_radius")
    radius = float(overrides["collapse_radius"]) if shared is not None else math.inf
    runs = 0
    samples: list[tuple[float, bool, float]] = []

    def fails(s: float) -> bool:
        nonlocal runs
        runs += 1
        if on_run is not None:
            on_run()
        held = [rmse for r, rmse in (shared or {}).get(s, ()) if r <= radius]
        if held:
            samples.append((s, False, held[0]))
            return False
        res = simulate(controller, scenario, disturbance_scale=s, log_every=0, **overrides)
        rmse = float(res.metrics["rmse_pos"])
        samples.append((s, res.status.failed, rmse))
        if shared is not None and not res.status.failed:
            shared.setdefault(s, []).append((radius, rmse))
        return res.status.failed

    lo, hi = 0.0, s_start
    if fails(hi):
        while hi > 1e-6 and fails(hi / 2):
            hi /= 2
        lo = hi / 2
    else:
        lo = hi
        while True:
            hi = lo * 2
            if hi > s_cap:
                return BreakingPoint(math.inf, (lo, math.inf), runs, tuple(samples))
            if fails(hi):
                break
            lo = hi
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        if fails(mid):
            hi = mid
        else:
            lo = mid
    return BreakingPoint(hi, (lo, hi), runs, tuple(samples))
