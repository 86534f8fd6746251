"""Statistics of a sweep: success rates with Wilson intervals, means with t intervals."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

__all__ = ["load_rows", "mean_ci", "summarize", "wilson"]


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
    """Read every chunk of a sweep dataset, ordered by run id."""
    import pyarrow.parquet as pq

    files = sorted(Path(out).glob("chunk-*.parquet"))
    rows: list[dict[str, Any]] = []
    for f in files:
        rows.extend(pq.read_table(f).to_pylist())
    rows.sort(key=lambda r: r["run_id"])
    return rows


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
