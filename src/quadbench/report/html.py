"""Self-contained HTML report (figures embedded), metrics.csv and metrics.json."""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
from pathlib import Path
from typing import Any

from ..atomic import atomic_write_bytes
from ..control.registry import controller_spec
from ..experiments.paper import (
    ALT_RADII,
    COLLAPSE_RADIUS,
    LITERAL_SCALE,
    SETTINGS,
    PaperResults,
    fmt,
    real_tilt_deg,
    setting_tilt,
)
from ..metrics import NUMERICAL_FLOOR
from ..params import QuadParams
from ..scenarios import scenario

__all__ = ["metrics_csv", "write_report"]

CORRECTIONS = (
    "Eq. 1: R(2,2) = sφsθsψ + cφcψ and R(2,3) = cφsθsψ − sφcψ (printed with cθ, sθ).",
    "Eqs. 2 and 8 are the Z-X-Y Euler-rate map, inconsistent with eq. 1 (Z-Y-X).",
    "Eq. 6: a moment needs r³; eq. 13: M_G = ω × h was never defined.",
    "Eq. 16: a4, a5, Ω undefined; b3 must be 1/Izz (U4 is already a torque); z̈ uses "
    "cos x1 cos x3, not cos x2; no drag or disturbance terms although a force is applied.",
    "Eq. 21 (pitch) and eq. 25 (altitude) have the opposite sign: positive feedback, "
    "divergent. Eqs. 27 and 29: x9 is x (not y) and x11 is y; the −k x7 terms must be "
    "damping on the velocity.",
    "No feedforward of the moving reference anywhere: on the helix this leaves a tracking "
    "offset (in z (k7 + k8) żd/(1 + k7k8), 0.12 m with the default gains).",
    "The abstract's claim that BSC \"does not cancel nonlinearities\" is contradicted by its "
    "laws.",
)
TILT_DEG = {s: math.degrees(setting_tilt(s)) for s in SETTINGS}
MODEL_DOC = "docs/model.md"
"""The model document of the project (equations, corrections, definitions)."""
KEY_METRICS = ("rmse_x", "rmse_y", "rmse_z", "rmse_psi", "rmse_pos", "max_err_pos", "sse_x",
               "sse_y", "sse_z", "sse_psi", "iae_x", "itae_x", "effort_u1", "tv_u2",
               "sat_fraction", "nonphysical_steps")


def _num(v: float | None) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.4g}"


def _ranking(values: dict[str, float | None]) -> str:
    known = {k: v for k, v in values.items() if v is not None and math.isfinite(v)}
    return " &lt; ".join(f"{html.escape(k)} ({html.escape(fmt(v))})"
                         for k, v in sorted(known.items(), key=lambda kv: kv[1])) or "–"


def _fair_html(res: PaperResults) -> str:
    """Return the fair-comparison section (empty without ``--tuned``)."""
    if not res.fair:
        return ""
    e = html.escape
    labels = list(res.fair[0].metrics)
    head = "".join(f"<th colspan=2>{e(m)}</th>" for m in labels)
    sub = "<th>default</th><th>tuned</th>" * len(labels)
    rows = []
    for r in res.fair:
        cells = "".join(f"<td>{_num(d)}</td><td>{_num(t)}</td>" for d, t in r.metrics.values())
        rows.append(f"<tr><td>{e(r.controller)}</td><td>{r.trials if r.trials else '–'}</td>"
                    f"<td>{_num(r.default_objective)}</td><td>{_num(r.tuned_objective)}</td>"
                    f"{cells}</tr>")
    def short(g: dict[str, float]) -> str:  # 4 significant digits; the gains file has all
        return e(json.dumps({k: float(f"{v:.4g}") for k, v in g.items()}))

    grows = "".join(
        f"<tr><td>{e(r.controller)}</td><td><code>{short(r.default_gains)}</code></td>"
        f"<td><code>{short(r.tuned_gains) if r.tuned_gains else 'not tuned'}"
        f"</code></td></tr>" for r in res.fair)
    budgets = sorted({r.trials for r in res.fair if r.trials})
    sets = sorted({json.dumps([r.tuning.get("scenarios"), r.tuning.get("setting")])
                   for r in res.fair if r.tuning})
    if len(sets) <= 1:
        scns, setting = json.loads(sets[0]) if sets else (None, None)
        same = (f"the same scenario set ({e(', '.join(scns or ['–']))}) and setting "
                f"({e(str(setting or '–'))})")
    else:
        same = "<b>different scenario sets or settings (objectives are not comparable)</b>"
    untuned = [r.controller for r in res.fair if r.tuned_gains is None]
    ramp = "rmse_pos ideal paper-ramp"
    return f"""<h2 id="fair">Fair comparison: default vs tuned gains</h2>
<p>Every controller tuned for the same objective (weighted ISE and ITAE of position and yaw,
plus control effort and a collapse penalty, summed over a scenario set) with {same}; trial
budgets: {e(", ".join(map(str, budgets))) or "–"}. The default gains were each study's first
trial. {("Not tuned: " + e(", ".join(untuned)) + ".") if untuned else ""}</p>
<ul>
<li>Ranking by objective, default gains: {_ranking({r.controller: r.default_objective
                                                    for r in res.fair})}</li>
<li>Ranking by objective, tuned gains: {_ranking({r.controller: r.tuned_objective
                                                  for r in res.fair})}</li>
<li>Ranking by {e(ramp)}, default gains: {_ranking({r.controller: r.metrics[ramp][0]
                                                   for r in res.fair})}</li>
<li>Ranking by {e(ramp)}, tuned gains: {_ranking({r.controller: r.metrics[ramp][1]
                                                 for r in res.fair})}</li>
</ul>
<table id="fair-metrics"><tr><th rowspan=2>controller</th><th rowspan=2>trials</th>
<th colspan=2>objective</th>{head}</tr><tr><th>default</th><th>tuned</th>{sub}</tr>
{"".join(rows)}</table>
<table id="fair-gains"><tr><th>controller</th><th>default gains</th><th>tuned gains</th></tr>
{grows}</table>"""


def _cell(v: float) -> str:
    if isinstance(v, float) and math.isfinite(v) and 0 < abs(v) < NUMERICAL_FLOOR:
        return f'<td class="floor" title="below {NUMERICAL_FLOOR:g}: round-off">{v:.1e}*</td>'
    if isinstance(v, float) and not math.isfinite(v):
        return "<td>–</td>"
    return f"<td>{v:.4g}</td>"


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


def _rows(res: PaperResults) -> list[dict[str, Any]]:
    rows = []
    for (setting, scn, c), r in res.runs.items():
        row: dict[str, Any] = {"setting": setting, "scenario": scn, "controller": c,
                               "status": str(r.status), "collapse_time": r.collapse_time}
        row.update(r.metrics)
        rows.append(row)
    return rows


def _breaking_json(res: PaperResults, setting: str, c: str, clean: Any) -> dict[str, Any]:
    b = res.breaking[(setting, c)]
    lo, hi = res.breaking_range(setting, c)
    return {"setting": setting, "controller": c, "collapse_radius": COLLAPSE_RADIUS,
            "scale": clean(b.scale), "bracket": [clean(x) for x in b.bracket], "runs": b.runs,
            "alternative_radii": [
                {"collapse_radius": r, "scale": clean(a.scale),
                 "bracket": [clean(x) for x in a.bracket]}
                for (s, cc, r), a in res.breaking_alt.items() if s == setting and cc == c],
            "range": [clean(lo), clean(hi)],
            "sensitivity": clean(res.sensitivity(setting, c)),
            "feasibility_bound": clean(res.feasibility[setting]["s_max"])}


def _literal_json(res: PaperResults, setting: str, c: str, clean: Any) -> dict[str, Any]:
    r = res.literal[(setting, c)]
    return {"setting": setting, "controller": c, "scale": LITERAL_SCALE, "status": str(r.status),
            "collapse_time": r.collapse_time,
            "max_real_tilt_deg": clean(float(real_tilt_deg(r).max())) if r.t.size else None}


def _breaking_rows(res: PaperResults) -> str:
    e = html.escape
    out = []
    for (s, c), b in res.breaking.items():
        alt = "".join(f"<td>{e(fmt(res.breaking_alt[(s, c, r)].scale, 4))}</td>"
                      if (s, c, r) in res.breaking_alt else "<td>–</td>" for r in ALT_RADII)
        lo, hi = res.breaking_range(s, c)
        bound = res.feasibility[s]["s_max"]
        out.append(
            f"<tr><td>{e(s)}</td><td>{e(c)}</td><td>{e(fmt(b.scale, 4))}</td>"
            f"<td>[{e(fmt(b.bracket[0], 4))}, {e(fmt(b.bracket[1], 4))}]</td>{alt}"
            f"<td>{e(fmt(lo, 4))}–{e(fmt(hi, 4))}</td><td>{e(fmt(b.scale * 9))} N</td>"
            f"<td>{bound:.4g}</td><td>{e(fmt(b.scale / bound))}</td></tr>")
    return "".join(out)


def _literal_rows(res: PaperResults) -> str:
    e = html.escape
    out = []
    for (s, c), r in res.literal.items():
        onset = min(d.onset for d in scenario(r.scenario).disturbances if d.onset is not None)
        after = "–" if r.collapse_time is None else fmt(r.collapse_time - onset, 3)
        tilt = fmt(float(real_tilt_deg(r).max()), 3) if r.t.size else "–"
        out.append(f"<tr><td>{e(s)}</td><td>{e(c)}</td><td>{e(str(r.status))}</td>"
                   f"<td>{e(fmt(r.collapse_time, 5))}</td><td>{e(after)}</td>"
                   f"<td>{e(tilt)}</td></tr>")
    return "".join(out)


def _provenance_rows(prov: dict[str, Any]) -> str:
    e = html.escape
    return "".join(f"<tr><td>{e(k)}</td><td><code>{e(str(v) if v is not None else '–')}</code>"
                   f"</td></tr>" for k, v in prov.items())


def write_report(res: PaperResults, out: Path, figures: list[tuple[str, str, Any]],
                 formats: tuple[str, ...] = ("png", "svg"), note: str | None = None) -> Path:
    """Write ``report.html``, ``metrics.csv``, ``metrics.json`` and ``figures/`` into ``out``."""
    import matplotlib.pyplot as plt

    from .. import __version__

    out.mkdir(parents=True, exist_ok=True)
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    e = html.escape
    fig_html = []
    for stem, caption, fig in figures:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100)
        png = buf.getvalue()
        atomic_write_bytes(figdir / f"{stem}.png", png)
        for ext in formats:
            if ext != "png":
                b = io.BytesIO()
                fig.savefig(b, format=ext)
                atomic_write_bytes(figdir / f"{stem}.{ext}", b.getvalue())
        plt.close(fig)
        fig_html.append(
            f'<figure><img alt="{e(stem)}" src="data:image/png;base64,'
            f'{base64.b64encode(png).decode()}"><figcaption>{e(caption)}</figcaption></figure>')

    rows = _rows(res)
    atomic_write_bytes(out / "metrics.csv", metrics_csv(rows).encode())

    def clean(v: Any) -> Any:
        return None if isinstance(v, float) and not math.isfinite(v) else v

    payload = {
        "runs": [{k: clean(v) for k, v in r.items()} for r in rows],
        "breaking_points": [_breaking_json(res, s, c, clean) for (s, c) in res.breaking],
        "feasibility": {s: {k: clean(v) for k, v in f.items()}
                        for s, f in res.feasibility.items()},
        "tracking_bound": {s: clean(v) for s, v in res.tracking.items()},
        "literal": [_literal_json(res, s, c, clean) for (s, c) in res.literal],
        "claims": [c.__dict__ for c in res.claims],
        "fair": [{k: clean(v) if not isinstance(v, dict) else v for k, v in r.__dict__.items()}
                 for r in res.fair],
        "seconds": res.seconds,
        "version": __version__,
        "provenance": res.provenance,
    }
    atomic_write_bytes(out / "metrics.json", json.dumps(payload, indent=1).encode())

    claims = "".join(
        f"<tr><td>{e(c.claim)}</td><td>{e(c.measured)}</td>"
        f'<td class="v-{e(c.verdict.replace(" ", "-"))}">{e(c.verdict)}</td>'
        f"<td>{e(c.why)}</td></tr>" for c in res.claims)
    head = "".join(f"<th>{e(m)}</th>" for m in KEY_METRICS)
    mrows = "".join(
        f"<tr><td>{e(r['setting'])}</td><td>{e(r['scenario'])}</td><td>{e(r['controller'])}"
        f"</td><td>{e(r['status'])}</td>" + "".join(_cell(float(r[m])) for m in KEY_METRICS)
        + "</tr>" for r in rows)
    brows = _breaking_rows(res)
    lrows = _literal_rows(res)
    feas = "".join(
        f"<li>{e(s)} setting ({e(SETTINGS[s]['plant'])} plant, {e(SETTINGS[s]['actuators'])} "
        f"actuators, a cone of {TILT_DEG[s]:.0f}° on the real tilt): s ≤ "
        f"{f['s_max']:.4f} (thrust up {f['s_thrust_up']:.3f}, tilt {f['s_tilt']:.4f}, "
        f"T_max {e(fmt(f['s_thrust_max'], 4))}"
        f"{'' if SETTINGS[s]['actuators'] == 'physical' else ': ideal actuators have none'}); "
        f"following the helix exactly under the force: s ≤ {e(fmt(res.tracking.get(s), 4))}"
        f"</li>" for s, f in res.feasibility.items())
    above = [f"{c} ({s}, {b.scale / res.feasibility[s]['s_max']:.3f}× the bound)"
             for (s, c), b in res.breaking.items() if b.scale > res.feasibility[s]["s_max"]]
    verdict_bound = (
        "Every breaking scale lies at or below its setting's feasibility bound."
        if not above else "Above the feasibility bound: " + ", ".join(above) + ".")
    tilt_lit = [real_tilt_deg(r).max() - TILT_DEG[s] for (s, c), r in res.literal.items()
                if SETTINGS[s]["actuators"] == "physical" and r.t.size]
    def used(c: str) -> dict[str, float]:
        return (res.gains[c] if c in res.gains else controller_spec(c).default_gains()).as_dict()

    gains = "".join(
        f"<tr><td>{e(c)}</td><td><code>{e(json.dumps(used(c)))}</code></td></tr>"
        for c in res.controllers)
    gains_title = "gains (from --gains where given)" if res.gains else "default gains"
    params = e(json.dumps(QuadParams.paper().__dict__))
    corrections = "".join(f"<li>{e(x)}</li>" for x in CORRECTIONS)
    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>quadbench: paper reproduction</title>
<style>
body{{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;color:#222}}
table{{border-collapse:collapse;font-size:12px;margin:1em 0}}
td,th{{border:1px solid #bbb;padding:2px 5px;text-align:right}}
td:first-child,th:first-child{{text-align:left}}
#claims td{{text-align:left;vertical-align:top}}
.floor{{background:#eee;color:#777}} .v-holds{{background:#d8f0d8}}
.v-does-not-hold{{background:#f6d6d6}} .v-not-meaningful{{background:#eee}}
.v-indistinguishable{{background:#fdf3cf}} .v-analytical{{background:#e3ecf8}}
figure{{display:inline-block;margin:.5em;max-width:48%}} img{{max-width:100%}}
figcaption{{font-size:12px}}
</style></head><body>
<h1>Reproduction of Saibi et al., "Enhanced backstepping control for disturbances rejection
in quadrotors"</h1>
{f'<p id="note"><b>Note:</b> {e(note)}</p>' if note else ""}
<p>Both paper scenarios (helix of radius 8 m, one turn, 20π s; with and without the ramp
force), every controller, in the paper's setting (paper model, ideal actuators, tilt cone
80°) and a physical one (full rigid body with motor lag, rotor reaction torque,
rotor-speed limits, drag, tilt cone 40°). The tilt limit is a cone on the real tilt, the
angle between body z and world z. RK4 at dt = 1 ms, control every step (zero-order hold).
Ramp runs use disturbance scale {0.05} (0.45 N per axis); breaking points scan the scale.
Every equation, correction and definition used here is in the project's model document,
<code>{MODEL_DOC}</code>.</p>
<p><b>The paper's 9 N per axis cannot be rejected by a 0.2 kg vehicle with real actuators:</b>
holding it needs about 7.4× the weight in thrust and inverted flight; the largest
rejectable scale is s ≤ {res.feasibility['physical']['s_max']:.3f} with a 40° tilt limit and
s &lt; {res.feasibility['physical']['s_thrust_up']:.3f} for any tilt.</p>
<h2>Claims of the paper</h2>
<table id="claims"><tr><th>claim</th><th>measured</th><th>verdict</th><th>why</th></tr>
{claims}</table>
<h2>Metrics</h2>
<p>Errors are reference − actual in m (x, y, z) and rad (ψ); cells marked * and grey are
below the numerical floor {NUMERICAL_FLOOR:g}: round-off, not control performance.</p>
<table id="metrics"><tr><th>setting</th><th>scenario</th><th>controller</th><th>status</th>
{head}</tr>{mrows}</table>
<h2>Breaking points and physical feasibility</h2>
<p>The feasibility bound is the largest constant force that can be <i>held</i> at rest
within the tilt cone and the thrust limits ({MODEL_DOC} §8); following the helix also needs
its acceleration and drag, which lowers it slightly (second number). A breaking scale is the
smallest ramp scale whose run leaves the {COLLAPSE_RADIUS:g} m tube after the first 5 s,
found by bisection: the true value lies in the bracket. The search is repeated with collapse
radii {", ".join(f"{r:g}" for r in ALT_RADII)} m; the range is the union of the three
brackets, i.e. the bisection tolerance plus the sensitivity to the collapse threshold, and
two controllers whose ranges overlap are indistinguishable. {e(verdict_bound)}</p>
<ul>{feas}</ul>
<table id="breaking"><tr><th>setting</th><th>controller</th><th>breaking scale</th>
<th>bracket</th>{"".join(f"<th>at {r:g} m</th>" for r in ALT_RADII)}<th>range</th>
<th>force per axis</th><th>feasibility bound</th><th>scale / bound</th></tr>{brows}</table>
<h3>The literal 9 N ramp (scale {LITERAL_SCALE:g})</h3>
<p>The paper's own force: 9 N/s on each axis from t = 10 s, capped at 9 N. It passes the
physical bound {res.feasibility['physical']['s_max'] * 9:.2f} N per axis
{res.feasibility['physical']['s_max']:.3f} s after the onset. Collapse time = when
the run leaves the 2 m tube; the real tilt is the largest acos(cos φ cos θ) before it
{"" if not tilt_lit else f"(physical setting: at most {max(tilt_lit):+.1f}° from the cone)"}.
Beyond s = {res.feasibility['physical']['s_thrust_up']:.3f} the upward force exceeds the
weight, thrust falls to its floor and the rotors to their minimum speed, so the attitude
loop loses authority.</p>
<table id="literal"><tr><th>setting</th><th>controller</th><th>status</th>
<th>collapse time [s]</th><th>after onset [s]</th><th>max real tilt [°]</th></tr>
{lrows}</table>
{_fair_html(res)}
<h2>Figures</h2>
{''.join(fig_html)}
<h2>Corrections to the paper ({MODEL_DOC} §9)</h2><ol>{corrections}</ol>
<h2>Parameters and gains</h2>
<p>Vehicle (paper preset): <code>{params}</code>. The physical setting adds drag
kt = 0.01 N·s/m, kr = 1e-5 N·m·s.</p>
<table id="gains"><tr><th>controller</th><th>{gains_title}</th></tr>{gains}</table>
<h2>Provenance</h2>
<table id="provenance">{_provenance_rows(res.provenance)}</table>
<p>Run time {res.seconds:.1f} s {'(quick mode)' if res.quick else ''}; seed 0 (noise
runs).</p>
<script>
// lets a headless browser report that every embedded figure decoded
window.addEventListener("load", function () {{
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) {{ return i.complete && i.naturalWidth > 0; }}).length;
  document.body.setAttribute("data-images-loaded", ok + "/" + imgs.length);
}});
</script>
</body></html>
"""
    atomic_write_bytes(out / "report.html", doc.encode())
    return out / "report.html"
