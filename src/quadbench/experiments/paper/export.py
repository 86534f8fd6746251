"""The reproduction's data files: ``metrics.csv`` and ``metrics.json``.

Computed from :class:`~.results.PaperResults` only; the page (:mod:`quadbench.report.html`)
shows the same rows. SI units throughout (rad, fractions); an undefined value (NaN, an
infinite one) is an empty CSV cell and a JSON ``null``.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

from ...store.atomic import atomic_write_bytes
from .readings import breaking_reading, readings
from .results import (
    COLLAPSE_RADIUS,
    LITERAL_SCALE,
    LOSS_RADIUS,
    NOISE_SCENARIO,
    NOISE_SEEDS,
    PaperResults,
    noise_spec,
    real_tilt_deg,
)

__all__ = ["metrics_csv", "metrics_json", "metrics_rows", "write_metrics"]

_ID_COLUMNS = ("setting", "scenario", "controller", "status", "collapse_time")


def metrics_csv(rows: list[dict[str, Any]]) -> str:
    """Return ``metrics.csv``: one row per run; an undefined value (None, NaN) is empty.

    Identification columns come first (those present), then the metrics in name order.
    """
    first = [c for c in _ID_COLUMNS if any(c in r for r in rows)]
    names = first + sorted({k for r in rows for k in r} - set(first))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=names, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if v is None or (isinstance(v, float) and not math.isfinite(v))
                    else v for k, v in r.items()})
    return buf.getvalue()


def metrics_rows(res: PaperResults) -> list[dict[str, Any]]:
    """Return one row per paper-scenario run (the rows of ``metrics.csv``).

    Each row holds the run's setting, scenario, controller, status, collapse time and every
    metric; the page's metric tables show the same rows. The helix-noise runs of the noise
    claim (ideal setting) come last.
    """
    rows = []
    runs = [*res.runs.items(),
            *((("ideal", NOISE_SCENARIO, c), r) for c, r in res.noise_runs.items())]
    for (setting, scn, c), r in runs:
        row: dict[str, Any] = {"setting": setting, "scenario": scn, "controller": c,
                               "status": str(r.status), "collapse_time": r.collapse_time}
        row.update(r.metrics)
        rows.append(row)
    return rows


def _clean(v: Any) -> Any:
    return None if isinstance(v, float) and not math.isfinite(v) else v


def _breaking_json(res: PaperResults, setting: str, c: str) -> dict[str, Any]:
    b = res.breaking[(setting, c)]
    lo, hi = res.breaking_range(setting, c)
    loss = res.loss.get((setting, c))
    reading = breaking_reading(res, setting, c)
    return {"setting": setting, "controller": c, "collapse_radius": COLLAPSE_RADIUS,
            "scale": _clean(b.scale), "bracket": [_clean(x) for x in b.bracket],
            "runs": b.runs,
            "alternative_radii": [
                {"collapse_radius": r, "scale": _clean(a.scale),
                 "bracket": [_clean(x) for x in a.bracket]}
                for (s, cc, r), a in res.breaking_alt.items() if s == setting and cc == c],
            "range": [_clean(lo), _clean(hi)],
            "loss_of_control": None if loss is None else {
                "collapse_radius": LOSS_RADIUS, "scale": _clean(loss.scale),
                "bracket": [_clean(x) for x in loss.bracket]},
            "kind": reading.kind, "reading": reading.sentence,
            "sensitivity": _clean(res.sensitivity(setting, c)),
            "feasibility_bound": _clean(res.feasibility[setting]["s_max"]),
            "rmse_vs_scale": [{"scale": s, "collapsed": f, "rmse_pos": _clean(v)}
                              for s, f, v in res.rmse_vs_scale(setting, c)]}


def _rate(res: PaperResults) -> float | None:
    for r in res.runs.values():
        dt, every = r.config.get("dt"), r.config.get("ctrl_every")
        if dt and every:
            return 1.0 / (float(dt) * int(every))
    return None


def _literal_json(res: PaperResults, setting: str, c: str) -> dict[str, Any]:
    r = res.literal[(setting, c)]
    return {"setting": setting, "controller": c, "scale": LITERAL_SCALE, "status": str(r.status),
            "collapse_time": r.collapse_time,
            "max_real_tilt_deg": _clean(float(real_tilt_deg(r).max())) if r.t.size else None}


def _damping_json(d: Any) -> dict[str, Any] | None:
    if d is None:
        return None
    return {"zeta": _clean(d.zeta), "wn": _clean(d.wn), "reason": d.reason}


def _fair_json(r: Any) -> dict[str, Any]:
    out = {k: _clean(v) if not isinstance(v, dict) else v for k, v in r.__dict__.items()
           if k not in ("damping",)}
    out["damping"] = {"default": _damping_json(r.damping[0]),
                      "tuned": _damping_json(r.damping[1])}
    out["concerns"] = r.concerns()
    return out


def metrics_json(res: PaperResults, rows: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """Return the document of ``metrics.json`` (JSON-ready: undefined values are None).

    The runs (``rows``, default :func:`metrics_rows`), the breaking points with their
    ranges and RMSE against the scale, the feasibility and tracking bounds, the literal
    runs, the claims, the fair comparison, the run time, the version and the provenance.
    """
    from ... import __version__

    rows = metrics_rows(res) if rows is None else rows
    return {
        "runs": [{k: _clean(v) for k, v in r.items()} for r in rows],
        "breaking_points": [_breaking_json(res, s, c) for (s, c) in res.breaking],
        "feasibility": {s: {k: _clean(v) for k, v in f.items()}
                        for s, f in res.feasibility.items()},
        "tracking_bound": {s: _clean(v) for s, v in res.tracking.items()},
        "literal": [_literal_json(res, s, c) for (s, c) in res.literal],
        "claims": [c.__dict__ for c in res.claims],
        "readings": readings(res),
        "noise": {"scenario": NOISE_SCENARIO, "rate_hz": _rate(res),
                  "seeds": list(NOISE_SEEDS),
                  "tv_u2": {c: {"clean": v["tv_u2_clean"],
                                "noisy_by_seed": v.get("tv_u2_noisy_seeds")}
                            for c, v in res.noise.items()},
                  "model": "white Gaussian, independent per state and control step, added "
                           "to the state the controller reads",
                  "std": noise_spec()},
        "fair": [_fair_json(r) for r in res.fair],
        "seconds": res.seconds,
        "version": __version__,
        "provenance": res.provenance,
    }


def write_metrics(res: PaperResults, out: Path,
                  rows: list[dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Write ``metrics.csv`` and ``metrics.json`` into the folder ``out``, each atomically.

    Returns the rows written (``rows``, default :func:`metrics_rows`).
    """
    rows = metrics_rows(res) if rows is None else rows
    atomic_write_bytes(out / "metrics.csv", metrics_csv(rows).encode())
    atomic_write_bytes(out / "metrics.json", json.dumps(metrics_json(res, rows), indent=1).encode())
    return rows
