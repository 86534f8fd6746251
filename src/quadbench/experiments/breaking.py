"""Breaking-point search and the physical feasibility bound of a constant force (SPEC §8)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidParameterError
from ..params import QuadParams
from ..scenarios import Scenario
from ..simulate import simulate

__all__ = ["BreakingPoint", "breaking_point", "feasibility_bound"]


def feasibility_bound(params: QuadParams, tilt: float, force_per_scale: tuple[float, float, float]
                      = (9.0, 9.0, 9.0)) -> dict[str, float]:
    """Largest scale s at which a constant force ``s · force_per_scale`` can be held.

    Holding F = (F_h horizontal magnitude, F_z up) needs thrust T = (−F_h, m g − F_z), so it
    is possible only if ``F_z < m g`` (thrust pushes up only), ``F_h ≤ (m g − F_z) tan α``
    (tilt limit α) and ``F_h² + (m g − F_z)² ≤ T_max²`` (SPEC §8).

    Parameters
    ----------
    params : QuadParams
        Vehicle (mass, g, rotor limits give T_max).
    tilt : float
        Tilt limit α [rad].
    force_per_scale : tuple
        Force at scale 1 [N], world frame; the paper's ramp ends at (9, 9, 9) N.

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
    tmax = params.thrust_max
    a = fh * fh + fz * fz
    b = w * fz
    c = w * w - tmax * tmax
    disc = b * b - a * c
    s_thr = (b + math.sqrt(disc)) / a if a > 0 and disc >= 0 else math.inf
    return {"s_thrust_up": s_up, "s_tilt": s_tilt, "s_thrust_max": s_thr,
            "s_max": min(s_up, s_tilt, s_thr)}


@dataclass(frozen=True)
class BreakingPoint:
    """Result of :func:`breaking_point`.

    Attributes
    ----------
    scale : float
        Smallest disturbance scale found to collapse (upper end of the final bracket), or
        ``inf`` if no scale up to ``s_cap`` collapsed.
    bracket : tuple
        ``(last scale that held, first that collapsed)``.
    runs : int
        Simulations used.
    """

    scale: float
    bracket: tuple[float, float]
    runs: int


def breaking_point(controller: str, scenario: str | Scenario, *, rel_tol: float = 0.01,
                   s_start: float = 0.01, s_cap: float = 16.0,
                   on_run: Callable[[], None] | None = None, **overrides: Any) -> BreakingPoint:
    """Find the smallest disturbance scale at which ``controller`` collapses.

    Brackets by doubling from ``s_start`` (or halving if it already collapses), then
    bisects until the bracket is within ``rel_tol`` of its upper end.
    """
    if not 0.0 < rel_tol < 1.0:
        raise InvalidParameterError(f"rel_tol must be in (0, 1), got {rel_tol!r}")
    runs = 0

    def fails(s: float) -> bool:
        nonlocal runs
        runs += 1
        if on_run is not None:
            on_run()
        res = simulate(controller, scenario, disturbance_scale=s, log_every=0, **overrides)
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
                return BreakingPoint(math.inf, (lo, math.inf), runs)
            if fails(hi):
                break
            lo = hi
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        if fails(mid):
            hi = mid
        else:
            lo = mid
    return BreakingPoint(hi, (lo, hi), runs)
