"""HTML summary of a sweep: success rates, metric intervals, heatmaps and box plots."""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic import atomic_write_bytes  # noqa: E402
from ..experiments.summary import breaking_distribution, summarize  # noqa: E402
from ..outdir import OutputDir  # noqa: E402

__all__ = ["write_dataset_summary", "write_sweep_summary"]


def _png(fig: Any) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def _heatmaps(rows: list[dict[str, Any]]) -> list[str]:
    out = []
    for c in sorted({r["controller"] for r in rows}):
        mine = [r for r in rows if r["controller"] == c]
        xs = sorted({r["disturbance_scale"] for r in mine})
        ys = sorted({r["mass_error"] for r in mine})
        grid = np.full((len(ys), len(xs)), np.nan)
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                cell = [r for r in mine if r["disturbance_scale"] == x and r["mass_error"] == y]
                if cell:
                    grid[j, i] = np.mean([r["status"] == "ok" for r in cell])
        fig, ax = plt.subplots(figsize=(4.5, 3.2))
        im = ax.imshow(grid, origin="lower", aspect="auto", vmin=0, vmax=1, cmap="RdYlGn")
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs], rotation=45, fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{y:+g}" for y in ys], fontsize=7)
        ax.set_xlabel("disturbance scale")
        ax.set_ylabel("model mass error")
        ax.set_title(f"success rate, {c}")
        fig.colorbar(im, ax=ax)
        fig.tight_layout()
        out.append(_png(fig))
    return out


def write_sweep_summary(rows: list[dict[str, Any]], path: Path) -> Path:
    """Write a self-contained ``summary.html`` for the sweep rows."""
    e = html.escape
    summ = summarize(rows)
    table = "".join(
        f"<tr><td>{e(c)}</td><td>{s['runs']}</td><td>{s['ok']}</td><td>{s['success']:.3f}</td>"
        f"<td>[{s['success_low']:.3f}, {s['success_high']:.3f}]</td>"
        f"<td>{s['rmse_pos_mean']:.4g}</td><td>[{s['rmse_pos_low']:.4g}, "
        f"{s['rmse_pos_high']:.4g}]</td></tr>" for c, s in summ.items())
    fig, ax = plt.subplots(figsize=(7, 3.5))
    names = list(summ)
    data = [[r["rmse_pos"] for r in rows if r["controller"] == c and r["status"] == "ok"]
            or [np.nan] for c in names]
    ax.boxplot(data, tick_labels=names)
    if any(v is not None and v > 0 for d in data for v in d):  # none when every run failed
        ax.set_yscale("log")
    ax.set_ylabel("position RMSE of successful runs [m]")
    fig.tight_layout()
    imgs = [_png(fig), *_heatmaps(rows)]
    brk = breaking_distribution(rows)
    brows = ""
    for c, vals in brk.items():
        v = np.array(vals)
        fin = v[np.isfinite(v)]
        q = np.percentile(fin, [25, 50, 75]) if fin.size else [np.nan] * 3
        brows += (f"<tr><td>{e(c)}</td><td>{v.size}</td><td>{int(np.sum(~np.isfinite(v)))}</td>"
                  f"<td>{q[0]:.4g}</td><td>{q[1]:.4g}</td><td>{q[2]:.4g}</td></tr>")
    figs = "".join(f'<img alt="figure" src="data:image/png;base64,{b}">' for b in imgs)
    doc = f"""<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">
<title>quadbench sweep summary</title><style>body{{font-family:sans-serif;margin:1em}}
table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:2px 6px}}
img{{max-width:48%;margin:4px}}</style></head><body>
<h1>Sweep {e(str(rows[0].get('sweep', '')) if rows else '')}: {len(rows)} runs</h1>
<p>Scenarios: {e(", ".join(sorted({str(r["scenario"]) for r in rows})))}.</p>
<table id="success"><tr><th>controller</th><th>runs</th><th>ok</th><th>success</th>
<th>Wilson 95 %</th><th>mean rmse_pos [m]</th><th>t 95 %</th></tr>{table}</table>
<h2>Breaking disturbance scale under the swept uncertainty</h2>
<p>Per group of runs that differ only in disturbance scale: the smallest scale that failed.</p>
<table id="breaking"><tr><th>controller</th><th>groups</th><th>never failed</th><th>25 %</th>
<th>median</th><th>75 %</th></tr>{brows}</table>
{figs}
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
