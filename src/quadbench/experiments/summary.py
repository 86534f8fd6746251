"""Statistics of a sweep, per grid cell, over the outcomes that actually differ.

A *cell* is one point of the sweep grid for one controller: a scenario and one value of
every swept axis (disturbance scale, model errors, initial offset, wind and noise scale).
Its *replicates* are the runs that differ only in their seed. The seed changes a run only
through what is random in it: the direction of a non-zero initial offset and the sensor
noise. A replicate that reproduces another bit for bit (a deterministic cell: no offset, no
noise) is the same outcome, not new evidence, so every statistic counts *distinct
outcomes*. Intervals are computed per cell, never pooled across grid values, model errors
or controllers; a cell with a single outcome has no interval.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

__all__ = ["CELL_KEYS", "breaking_distribution", "cells", "load_rows", "mean_ci", "outcome",
           "replicate_sources", "summarize", "wilson"]

CELL_KEYS = ("scenario", "disturbance_scale", "mass_error", "inertia_error", "kf_error",
             "initial_offset", "wind_scale", "noise_scale")
"""Row keys that define a grid cell (with the controller); the seed is not one of them."""

_NOT_OUTCOME = frozenset(("run_id", "seed", "config_hash", "version", "sweep", "controller",
                          *CELL_KEYS))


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


def outcome(row: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    """Return what a run produced: status, collapse time and every metric (exact values).

    Two replicates with equal outcomes are bit-identical results: one piece of evidence.
    """
    return tuple(sorted((k, v) for k, v in row.items() if k not in _NOT_OUTCOME))


def _cell_key(row: dict[str, Any]) -> tuple[Any, ...]:
    return (row["controller"], *(row.get(k) for k in CELL_KEYS))


def replicate_sources(row: dict[str, Any]) -> tuple[list[str], list[str]]:
    """Return ``(varies, fixed)``: what the seed changes between a cell's replicates.

    ``varies`` lists the random inputs drawn from the seed (the initial-offset direction
    when the offset is non-zero, the sensor noise when the scenario has noise and its
    scale is non-zero); ``fixed`` lists random inputs that are present but the same in
    every replicate (wind gusts: the scenario's Dryden realisation has its own seed).
    """
    from ..disturbances import DrydenWind
    from ..errors import UnknownNameError
    from ..scenarios import scenario

    varies: list[str] = []
    fixed: list[str] = []
    if (row.get("initial_offset") or 0.0) > 0.0:
        varies.append("initial offset direction")
    try:
        scn = scenario(str(row["scenario"]))
    except UnknownNameError:
        return varies, fixed
    if any(v != 0.0 for v in scn.noise_std) and (row.get("noise_scale") or 0.0) != 0.0:
        varies.append("sensor noise")
    if any(isinstance(d, DrydenWind) for d in scn.disturbances) and (
            row.get("wind_scale") or 0.0) != 0.0:
        fixed.append("wind gusts (one realisation)")
    return varies, fixed


def cells(rows: list[dict[str, Any]], confidence: float = 0.95) -> list[dict[str, Any]]:
    """Summarise each grid cell over its distinct outcomes.

    Returns one dict per (controller, cell), in first-row order, with the cell's
    ``controller`` and :data:`CELL_KEYS` values and: ``replicates`` (rows), ``outcomes``
    (distinct outcomes), ``varies`` and ``fixed`` (:func:`replicate_sources`), ``ok``
    (distinct outcomes that did not fail), ``success`` (``ok/outcomes``) with its Wilson
    interval ``success_low``/``success_high``, and the mean position RMSE of the distinct
    successful outcomes ``rmse_pos_mean`` with its Student-t interval
    ``rmse_pos_low``/``rmse_pos_high``. An interval needs two distinct outcomes: with one
    it is None.
    """
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(_cell_key(r), []).append(r)
    out = []
    for key, members in groups.items():
        distinct: dict[tuple[tuple[str, Any], ...], dict[str, Any]] = {}
        for r in members:
            distinct.setdefault(outcome(r), r)
        uniq = list(distinct.values())
        ok = [r for r in uniq if r["status"] == "ok"]
        n = len(uniq)
        varies, fixed = replicate_sources(members[0])
        cell: dict[str, Any] = {"controller": key[0], **dict(zip(CELL_KEYS, key[1:],
                                                                 strict=True))}
        cell.update(replicates=len(members), outcomes=n, varies=varies, fixed=fixed,
                    ok=len(ok), success=len(ok) / n)
        lo, hi = wilson(len(ok), n, confidence) if n >= 2 else (None, None)
        cell.update(success_low=lo, success_high=hi)
        vals = np.array([r["rmse_pos"] for r in ok if r.get("rmse_pos") is not None],
                        dtype=float)
        m, mlo, mhi = mean_ci(vals, confidence)
        cell.update(rmse_pos_mean=m if vals.size else None,
                    rmse_pos_low=mlo if vals.size >= 2 else None,
                    rmse_pos_high=mhi if vals.size >= 2 else None)
        out.append(cell)
    return out


def summarize(rows: list[dict[str, Any]], confidence: float = 0.95) -> dict[str, dict[str, Any]]:
    """Summarise a sweep per controller: counts over distinct outcomes, and its cells.

    ``{controller: {"runs", "cells" (list, see :func:`cells`), "outcomes", "ok",
    "success"}}``. ``success`` is the fraction of the controller's distinct outcomes that
    did not fail, a description of the whole grid (no interval: the cells differ, so they
    are not replicates of one experiment; the intervals are in each cell).
    """
    out: dict[str, dict[str, Any]] = {}
    for cell in cells(rows, confidence):
        s = out.setdefault(cell["controller"], {"runs": 0, "cells": [], "outcomes": 0, "ok": 0})
        s["runs"] += cell["replicates"]
        s["cells"].append(cell)
        s["outcomes"] += cell["outcomes"]
        s["ok"] += cell["ok"]
    for s in out.values():
        s["success"] = s["ok"] / s["outcomes"]
    return dict(sorted(out.items()))


def breaking_distribution(rows: list[dict[str, Any]]) -> dict[str, list[float]]:
    """Return the breaking disturbance scales per controller under the swept uncertainty.

    Rows are grouped by everything but the disturbance scale and the seed (model errors,
    offsets, wind, noise); in each group, each seed's breaking scale is the smallest scale
    whose run failed (``inf`` if none did). Seeds whose runs are bit-identical at every
    scale are one outcome and count once. Returns the list of breaking scales per
    controller.
    """
    groups: dict[tuple[Any, ...], dict[Any, dict[Any, Any]]] = {}
    for r in rows:
        key = (r["controller"], *(r.get(k) for k in CELL_KEYS if k != "disturbance_scale"))
        groups.setdefault(key, {}).setdefault(r.get("seed"), {})[r["disturbance_scale"]] = r
    out: dict[str, list[float]] = {}
    for key, by_seed in sorted(groups.items(), key=lambda kv: str(kv[0])):
        seen = set()
        for _seed, by_scale in sorted(by_seed.items(), key=lambda kv: str(kv[0])):
            signature = tuple((s, outcome(by_scale[s])) for s in sorted(by_scale))
            if signature in seen:
                continue
            seen.add(signature)
            failed = [s for s, r in by_scale.items() if r["status"] != "ok"]
            out.setdefault(key[0], []).append(min(failed) if failed else math.inf)
    return out
