"""HTML summary of a sweep: per-cell outcomes and intervals, heatmaps and box plots.

Statistics follow :mod:`quadbench.experiments.summary`: one row per grid cell, counted
over distinct outcomes (bit-identical replicates are one), intervals only where a cell
has at least two distinct outcomes and never across grid values.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic import atomic_write_bytes  # noqa: E402
from ..experiments.summary import (  # noqa: E402
    CELL_KEYS,
    breaking_distribution,
    outcome,
    summarize,
)
from ..outdir import OutputDir  # noqa: E402

__all__ = ["write_dataset_summary", "write_sweep_summary"]


def _png(fig: Any) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def _distinct(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows with bit-identical replicates (same cell, same outcome) kept once."""
    seen = set()
    out = []
    for r in rows:
        key = (r["controller"], *(r.get(k) for k in CELL_KEYS), outcome(r))
        if key not in seen:
            seen.add(key)
            out.append(r)
    return out


def _pooled_axes(rows: list[dict[str, Any]], shown: tuple[str, ...]) -> list[str]:
    return [k for k in CELL_KEYS if k not in shown and len({r.get(k) for r in rows}) > 1]


def _heatmaps(rows: list[dict[str, Any]]) -> list[tuple[str, str]]:
    out = []
    uniq = _distinct(rows)
    for c in sorted({r["controller"] for r in uniq}):
        for scn in sorted({str(r["scenario"]) for r in uniq}):
            mine = [r for r in uniq if r["controller"] == c and str(r["scenario"]) == scn]
            if not mine:
                continue
            xs = sorted({r["disturbance_scale"] for r in mine})
            ys = sorted({r["mass_error"] for r in mine})
            grid = np.full((len(ys), len(xs)), np.nan)
            for j, y in enumerate(ys):
                for i, x in enumerate(xs):
                    cell = [r for r in mine
                            if r["disturbance_scale"] == x and r["mass_error"] == y]
                    if cell:
                        grid[j, i] = np.mean([r["status"] == "ok" for r in cell])
            fig, ax = plt.subplots(figsize=(4.5, 3.2))
            im = ax.imshow(grid, origin="lower", aspect="auto", vmin=0, vmax=1, cmap="RdYlGn")
            ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs], rotation=45, fontsize=7)
            ax.set_yticks(range(len(ys)), [f"{y:+g}" for y in ys], fontsize=7)
            ax.set_xlabel("disturbance scale")
            ax.set_ylabel("model mass error")
            ax.set_title(f"success over distinct outcomes, {c}, {scn}", fontsize=8)
            fig.colorbar(im, ax=ax)
            fig.tight_layout()
            pooled = _pooled_axes(mine, ("scenario", "disturbance_scale", "mass_error"))
            caption = (f"{c} on {scn}: fraction of distinct outcomes that did not fail"
                       + (f", pooled over {', '.join(pooled)}" if pooled else ""))
            out.append((_png(fig), caption))
    return out


def _fmt(v: Any, spec: str = ".4g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return format(v, spec)


def _cell_rows(cell_list: list[dict[str, Any]], axes: list[str]) -> str:
    e = html.escape
    out = []
    for c in cell_list:
        grid = "".join(f"<td>{e(_fmt(c[k], 'g') if k != 'scenario' else str(c[k]))}</td>"
                       for k in axes)
        varies = ", ".join(c["varies"]) or "nothing (deterministic)"
        if c["fixed"]:
            varies += "; same in every replicate: " + ", ".join(c["fixed"])
        if c["success_low"] is None:
            wilson = "one outcome: no interval"
        else:
            wilson = f"[{c['success_low']:.3f}, {c['success_high']:.3f}]"
        tint = ("–" if c["rmse_pos_low"] is None
                else f"[{c['rmse_pos_low']:.4g}, {c['rmse_pos_high']:.4g}]")
        out.append(
            f"<tr><td>{e(c['controller'])}</td>{grid}<td>{c['replicates']}</td>"
            f"<td>{c['outcomes']}</td><td>{e(varies)}</td><td>{c['ok']}/{c['outcomes']}</td>"
            f"<td>{e(wilson)}</td><td>{_fmt(c['rmse_pos_mean'])}</td><td>{e(tint)}</td></tr>")
    return "".join(out)


def _provenance(prov: dict[str, Any] | None, title: str) -> str:
    if not prov:
        return ""
    e = html.escape
    rows = "".join(f"<tr><td>{e(k)}</td><td><code>{e(str(v) if v is not None else '–')}"
                   f"</code></td></tr>" for k, v in prov.items())
    return f"<h3>{e(title)}</h3><table class=\"provenance\">{rows}</table>"


def write_sweep_summary(rows: list[dict[str, Any]], path: Path,
                        provenance: dict[str, Any] | None = None) -> Path:
    """Write a self-contained ``summary.html`` for the sweep rows.

    ``provenance`` describes the command writing the summary (default: this process);
    the dataset's own provenance is read from ``_sweep.json`` (or an old ``sweep.json``)
    next to ``path`` when present.
    """
    from ..experiments.dataset import read_meta
    from ..provenance import provenance as current

    e = html.escape
    prov = provenance if provenance is not None else current()
    meta = read_meta(Path(path).parent)
    dataset_prov = meta.get("provenance") if meta is not None else None
    summ = summarize(rows)
    cell_list = [c for s in summ.values() for c in s["cells"]]
    axes = [k for k in CELL_KEYS if len({c[k] for c in cell_list}) > 1] or ["scenario"]
    constant = {k: cell_list[0][k] for k in CELL_KEYS if k not in axes} if cell_list else {}
    table = _cell_rows(cell_list, axes)
    overview = "".join(
        f"<tr><td>{e(c)}</td><td>{s['runs']}</td><td>{len(s['cells'])}</td>"
        f"<td>{s['outcomes']}</td><td>{s['ok']}</td></tr>" for c, s in summ.items())
    n_outcomes = sum(s["outcomes"] for s in summ.values())
    fig, ax = plt.subplots(figsize=(7, 3.5))
    names = list(summ)
    uniq = _distinct(rows)
    data = [[r["rmse_pos"] for r in uniq if r["controller"] == c and r["status"] == "ok"
             and r.get("rmse_pos") is not None] or [np.nan] for c in names]
    ax.boxplot(data, tick_labels=names)
    if any(v is not None and v > 0 for d in data for v in d):  # none when all failed
        ax.set_yscale("log")
    ax.set_ylabel("position RMSE of successful outcomes [m]")
    fig.tight_layout()
    imgs = [(_png(fig), "position RMSE of every distinct successful outcome, pooled over the "
             "whole grid (a spread, not an interval)"), *_heatmaps(rows)]
    brk = breaking_distribution(rows)
    brows = ""
    for c, vals in brk.items():
        v = np.array(vals)
        fin = v[np.isfinite(v)]
        q = np.percentile(fin, [25, 50, 75]) if fin.size else [np.nan] * 3
        brows += (f"<tr><td>{e(c)}</td><td>{v.size}</td><td>{int(np.sum(~np.isfinite(v)))}</td>"
                  f"<td>{q[0]:.4g}</td><td>{q[1]:.4g}</td><td>{q[2]:.4g}</td></tr>")
    figs = "".join(f'<figure><img alt="figure" src="data:image/png;base64,{b}">'
                   f"<figcaption>{e(cap)}</figcaption></figure>" for b, cap in imgs)
    const = ", ".join(f"{k} = {v}" for k, v in constant.items()) or "–"
    head = "".join(f"<th>{e(k)}</th>" for k in axes)
    doc = f"""<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">
<title>quadbench sweep summary</title><style>body{{font-family:sans-serif;margin:1em}}
table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:2px 6px}}
figure{{display:inline-block;max-width:48%;margin:4px}}img{{max-width:100%}}
figcaption{{font-size:12px}}</style></head><body>
<h1>Sweep {e(str(rows[0].get('sweep', '')) if rows else '')}: {len(rows)} runs,
{n_outcomes} distinct outcomes</h1>
<p>Scenarios: {e(", ".join(sorted({str(r["scenario"]) for r in rows})))}. Same in every
cell: {e(const)}.</p>
<p>One row per grid cell (a controller and one value of every swept axis). Replicates
differ only in their seed, which changes the initial-offset direction (when the offset is
non-zero) and the sensor noise (when the scenario has noise); replicates that reproduce
another bit for bit are one outcome. Wilson (success) and Student-t (mean position RMSE of
the successful outcomes) 95 % intervals are over a cell's distinct outcomes only and need
at least two of them.</p>
<table id="success"><tr><th>controller</th>{head}<th>replicates</th><th>distinct outcomes</th>
<th>varies between replicates</th><th>ok</th><th>Wilson 95 %</th><th>mean rmse_pos [m]</th>
<th>t 95 %</th></tr>{table}</table>
<h2>Per controller (counts only: cells are different experiments)</h2>
<table id="controllers"><tr><th>controller</th><th>runs</th><th>cells</th>
<th>distinct outcomes</th><th>ok outcomes</th></tr>{overview}</table>
<h2>Breaking disturbance scale under the swept uncertainty</h2>
<p>Per group of runs that differ only in disturbance scale and seed: each distinct seed's
smallest scale that failed (identical seeds count once).</p>
<table id="breaking"><tr><th>controller</th><th>groups</th><th>never failed</th><th>25 %</th>
<th>median</th><th>75 %</th></tr>{brows}</table>
{figs}
<h2>Provenance</h2>
{_provenance(dataset_prov, "dataset (_sweep.json)")}
{_provenance(prov, "this summary")}
<script>window.addEventListener("load", function () {{
var im = Array.prototype.slice.call(document.images);
var ok = im.filter(function (i) {{ return i.complete && i.naturalWidth > 0; }}).length;
document.body.setAttribute("data-images-loaded", ok + "/" + im.length); }});</script>
</body></html>"""
    atomic_write_bytes(path, doc.encode())
    return path


def write_dataset_summary(out: str | Path | OutputDir) -> Path:
    """Write ``_summary.html`` into a sweep folder (taking its lock unless given one open).

    The summary is recorded as quadbench's in the folder's manifest; an old-format
    ``summary.html`` that quadbench wrote is replaced by it.
    """
    from ..experiments import dataset
    from ..outdir import preflight

    if not isinstance(out, OutputDir):
        with OutputDir(preflight(out), "sweep", patterns=[dataset.CHUNK_PATTERN]) as od:
            return write_dataset_summary(od)
    out.refuse_foreign([dataset.SUMMARY])
    out.claim([dataset.SUMMARY])
    path = write_sweep_summary(dataset.load_rows(out.path), out.path / dataset.SUMMARY)
    if out.owns(dataset.LEGACY_SUMMARY) and out.exists(dataset.LEGACY_SUMMARY):
        out.remove(dataset.LEGACY_SUMMARY)  # migrated to _summary.html
        out.save()
    return path
