"""Statistics of a sweep: success rates with Wilson intervals, means with t intervals."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

__all__ = ["breaking_distribution", "load_rows", "mean_ci", "summarize", "wilson"]


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k/n`` (Wilson 1927)."""
    if n <= 0:
        return (0.0, 1.0)
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    denom = 1 + z * z / n
    center = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (max(0.0, center - half), min(1.0, center + half))


def mean_ci(x: np.ndarray, confidence: float = 0.95) -> tuple[float, float, float]:
    """Return ``(mean, low, high)``: Student-t interval of the mean of finite values."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return (math.nan, math.nan, math.nan)
    m = float(np.mean(x))
    if x.size == 1:
        return (m, m, m)
    half = float(stats.t.ppf(0.5 + confidence / 2, x.size - 1) * np.std(x, ddof=1)
                 / math.sqrt(x.size))
    return (m, m - half, m + half)


def load_rows(out: str | Path) -> list[dict[str, Any]]:
    """Read every chunk of a sweep dataset, ordered by run id (see ``dataset.load_rows``)."""
    from .dataset import load_rows as _load

    return _load(out)


def summarize(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Summarise a sweep per controller.

    Runs, successes, success rate with its Wilson interval, and the mean position RMSE of
    successful runs with its t interval.
    """
    out: dict[str, dict[str, Any]] = {}
    for c in sorted({r["controller"] for r in rows}):
        mine = [r for r in rows if r["controller"] == c]
        ok = [r for r in mine if r["status"] == "ok"]
        lo, hi = wilson(len(ok), len(mine))
        m, mlo, mhi = mean_ci(np.array([r["rmse_pos"] for r in ok]))
        out[c] = {"runs": len(mine), "ok": len(ok), "success": len(ok) / len(mine),
                  "success_low": lo, "success_high": hi, "rmse_pos_mean": m,
                  "rmse_pos_low": mlo, "rmse_pos_high": mhi}
    return out


_CELL_KEYS = ("scenario", "mass_error", "inertia_error", "kf_error", "initial_offset",
              "wind_scale", "noise_scale", "seed")


def breaking_distribution(rows: list[dict[str, Any]]) -> dict[str, list[float]]:
    """Return the breaking disturbance scales per controller under the swept uncertainty.

    Rows are grouped by everything but the disturbance scale (model errors, offsets, wind,
    noise, seed); in each group the breaking scale is the smallest scale whose run failed,
    ``inf`` if none did. Returns the list of breaking scales per controller.
    """
    groups: dict[tuple[Any, ...], float] = {}
    for r in rows:
        key = (r["controller"], *(r.get(k) for k in _CELL_KEYS))
        s = r["disturbance_scale"] if r["status"] != "ok" else math.inf
        groups[key] = min(groups.get(key, math.inf), s)
    out: dict[str, list[float]] = {}
    for key, s in sorted(groups.items(), key=lambda kv: str(kv[0])):
        out.setdefault(key[0], []).append(s)
    return out
