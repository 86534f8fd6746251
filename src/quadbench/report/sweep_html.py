"""HTML summary of a sweep: per-cell outcomes and intervals, interactive heatmaps and box plots.

Self-contained like the paper report (Plotly embedded, no network request); the page
reports ``data-figures-rendered="n/N"`` on ``<body>``.

Statistics follow :mod:`quadbench.experiments.summary`: one row per grid cell, counted
over distinct outcomes (bit-identical replicates are one), intervals only where a cell
has at least two distinct outcomes and never across grid values.
"""

from __future__ import annotations

import html
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..experiments.summary import (
    CELL_KEYS,
    breaking_distribution,
    outcome,
    summarize,
)
from ..files.outdir import OutputDir  # noqa: E402
from ..store.atomic import atomic_write_bytes
from .interactive import FigureSet
from .plots import FONT
from .style import hex_color

__all__ = ["write_dataset_summary", "write_sweep_summary"]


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


def _heatmaps(rows: list[dict[str, Any]], fs: FigureSet) -> list[str]:
    """One interactive heatmap per controller and scenario: success over distinct outcomes."""
    out = []
    uniq = _distinct(rows)
    for c in sorted({r["controller"] for r in uniq}):
        for scn in sorted({str(r["scenario"]) for r in uniq}):
            mine = [r for r in uniq if r["controller"] == c and str(r["scenario"]) == scn]
            if not mine:
                continue
            xs = sorted({r["disturbance_scale"] for r in mine})
            ys = sorted({r["mass_error"] for r in mine})
            grid: list[list[float | None]] = []
            counts: list[list[str]] = []
            for y in ys:
                row: list[float | None] = []
                crow: list[str] = []
                for x in xs:
                    cell = [r for r in mine
                            if r["disturbance_scale"] == x and r["mass_error"] == y]
                    ok = sum(r["status"] == "ok" for r in cell)
                    row.append(ok / len(cell) if cell else None)
                    crow.append(f"{ok}/{len(cell)}")
                grid.append(row)
                counts.append(crow)
            pooled = _pooled_axes(mine, ("scenario", "disturbance_scale", "mass_error"))
            caption = (f"{html.escape(c)} on {html.escape(scn)}: fraction of distinct outcomes "
                       "that did not fail" + (f", pooled over {html.escape(', '.join(pooled))}"
                                              if pooled else ""))
            spec = {"data": [{
                "type": "heatmap", "x": [f"{x:g}" for x in xs], "y": [f"{y:+g}" for y in ys],
                "z": grid, "text": counts, "zmin": 0, "zmax": 1,
                "colorscale": [[0.0, "#d73027"], [0.5, "#fee08b"], [1.0, "#1a9850"]],
                "colorbar": {"title": {"text": "success [-]", "side": "right"},
                             "thickness": 12},
                "meta": {"controller": c},
                "hovertemplate": ("disturbance scale %{x}, model mass error %{y}: success "
                                  "%{z:.2f} (%{text} distinct outcomes)<extra></extra>")}],
                "layout": {"height": 330, "font": FONT, "margin": {"l": 70, "r": 20, "t": 40,
                                                                    "b": 56},
                           "title": {"text": html.escape(f"{c}, {scn}"), "x": 0.0,
                                     "xanchor": "left",
                                     "font": {"size": 13}},
                           "xaxis": {"title": {"text": "disturbance scale [-]"},
                                     "type": "category"},
                           "yaxis": {"title": {"text": "model mass error [-]"},
                                     "type": "category"}}}
            out.append(fs.add(f"heat-{c}-{scn}", spec, caption))
    return out


def _boxes(rows: list[dict[str, Any]], names: list[str], fs: FigureSet) -> str:
    """Box plot of the position RMSE of every distinct successful outcome per controller."""
    uniq = _distinct(rows)
    data = []
    vals = []
    for c in names:
        v = [float(r["rmse_pos"]) for r in uniq if r["controller"] == c and r["status"] == "ok"
             and r.get("rmse_pos") is not None and math.isfinite(float(r["rmse_pos"]))]
        vals += [x for x in v if x > 0]
        data.append({"type": "box", "y": v, "name": c, "marker": {"color": hex_color(c)},
                     "boxpoints": "outliers", "meta": {"controller": c},
                     "hovertemplate": f"{c}: %{{y:.4g}} m<extra></extra>"})
    log = bool(vals) and max(vals) / min(vals) > 100.0
    spec = {"data": data, "layout": {
        "height": 360, "font": FONT, "showlegend": False,
        "margin": {"l": 70, "r": 20, "t": 40, "b": 50},
        "title": {"text": "Position RMSE of the successful distinct outcomes", "x": 0.0,
                  "xanchor": "left", "font": {"size": 13}},
        "yaxis": {"type": "log" if log else "linear",
                  "title": {"text": "position RMSE [m]" + (", log" if log else "")}}}}
    why = " Log axis: the values span more than two decades." if log else ""
    return fs.add("boxes", spec, "Position RMSE of every distinct successful outcome, pooled "
                  "over the whole grid (a spread, not an interval)." + why)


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
    from ..files.provenance import provenance as current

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
    names = list(summ)
    fs = FigureSet()
    figs = _boxes(rows, names, fs) + '<div class="grid2">' + "".join(_heatmaps(rows, fs)) \
        + "</div>"
    brk = breaking_distribution(rows)
    brows = ""
    for c, vals in brk.items():
        v = np.array(vals)
        fin = v[np.isfinite(v)]
        q = np.percentile(fin, [25, 50, 75]) if fin.size else [np.nan] * 3
        brows += (f"<tr><td>{e(c)}</td><td>{v.size}</td><td>{int(np.sum(~np.isfinite(v)))}</td>"
                  + "".join(f"<td>{_fmt(float(x))}</td>" for x in q) + "</tr>")
    const = ", ".join(f"{k} = {v}" for k, v in constant.items()) or "–"
    head = "".join(f"<th>{e(k)}</th>" for k in axes)
    doc = f"""<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>quadbench sweep summary</title><style>
body{{font-family:"DejaVu Sans",Arial,sans-serif;max-width:1240px;margin:0 auto;
padding:0 18px;font-size:14px;color:#222}}
.tw{{max-width:100%;overflow-x:auto}}table{{border-collapse:collapse;font-size:12px}}
td,th{{border:1px solid #c8c8c8;padding:2px 6px}}th{{background:#f2f2f2}}
figure{{margin:.4em 0 1em}}figcaption{{font-size:12px;color:#444}}.ifig .plot{{width:100%}}
.grid2{{display:grid;grid-template-columns:repeat(auto-fit,minmax(420px,1fr));gap:4px 18px}}
</style></head><body>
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
<div class="tw"><table id="success"><tr><th>controller</th>{head}<th>replicates</th>
<th>distinct outcomes</th><th>varies between replicates</th><th>ok</th><th>Wilson 95 %</th>
<th>mean rmse_pos [m]</th><th>t 95 %</th></tr>{table}</table></div>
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
{fs.script()}
</body></html>"""
    atomic_write_bytes(path, doc.encode())
    return path


def write_dataset_summary(out: str | Path | OutputDir) -> Path:
    """Write ``_summary.html`` into a sweep folder (taking its lock unless given one open).

    The summary is recorded as quadbench's in the folder's manifest; an old-format
    ``summary.html`` that quadbench wrote is replaced by it.
    """
    from ..experiments import dataset
    from ..files.outdir import preflight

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
