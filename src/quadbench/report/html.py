"""The report page (one self-contained HTML file) and its figures.

The page reads like the paper and goes beyond it: the paper's claims checked against the
numbers; the paper's figures one controller at a time; a comparison built for many
controllers (small multiples, breaking-point bars with the feasibility bound, RMSE against
the disturbance scale, ranked tables with units); the paper's literal 9 N scenario; the
fair comparison of tuned gains. Figures are interactive (Plotly, embedded: the file works
offline and makes no request); the same figures are written as PNG, SVG and PDF into
``figures/`` for a paper. The page's style sheet and script are package files
(``templates/report.css``, ``templates/report.js``); the data files ``metrics.csv`` and
``metrics.json`` are computed by :mod:`quadbench.experiments.paper.export`.
"""

from __future__ import annotations

import base64
import html
import json
import math
from dataclasses import fields
from functools import cache
from importlib.resources import files
from pathlib import Path
from typing import Any

from ..control.registry import controller_spec
from ..experiments.paper import (
    ALT_RADII,
    COLLAPSE_RADIUS,
    FIGURE_SET,
    LITERAL_SCALE,
    RAMP_SCALE,
    SETTINGS,
    PaperResults,
    fmt,
    real_tilt_deg,
    setting_tilt,
)
from ..experiments.paper.claims import literal_thrust
from ..experiments.paper.export import metrics_csv, write_metrics
from ..metrics import NUMERICAL_FLOOR
from ..params import QuadParams
from ..scenarios import scenario
from ..store.atomic import atomic_write_bytes
from . import plots
from .drawing import FigureJobs, write_figures
from .interactive import FigureSet
from .style import DEG, hex_color, ramp_text

__all__ = ["KEY_METRICS", "METRIC_UNITS", "metrics_csv", "write_report"]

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
METRIC_UNITS: dict[str, tuple[str, float]] = {
    "rmse_x": ("m", 1.0), "rmse_y": ("m", 1.0), "rmse_z": ("m", 1.0),
    "rmse_psi": ("deg", DEG), "rmse_pos": ("m", 1.0), "max_err_pos": ("m", 1.0),
    "sse_x": ("m", 1.0), "sse_y": ("m", 1.0), "sse_z": ("m", 1.0), "sse_psi": ("deg", DEG),
    "iae_x": ("m·s", 1.0), "itae_x": ("m·s²", 1.0), "effort_u1": ("N²·s", 1.0),
    "tv_u2": ("N", 1.0), "sat_fraction": ("%", 100.0), "nonphysical_steps": ("steps", 1.0),
}
"""Display unit and factor of each metric in the page (the data files keep SI: rad, 0–1)."""
_LABELS = {"rmse_pos": "RMSE ‖e_pos‖", "max_err_pos": "max ‖e_pos‖", "rmse_psi": "RMSE ψ",
           "sse_psi": "final ψ", "sat_fraction": "saturated", "nonphysical_steps": "non-phys.",
           "effort_u1": "effort U1", "tv_u2": "TV U2"}
PARAM_UNITS = {"m": "kg", "Ixx": "kg·m²", "Iyy": "kg·m²", "Izz": "kg·m²", "l": "m",
               "kf": "N·s²", "km": "N·m·s²", "jr": "kg·m²", "omega_min": "rad/s",
               "omega_max": "rad/s", "tau_m": "s", "kt": "N·s/m", "kr": "N·m·s",
               "max_tilt": "deg", "g": "m/s²"}


@cache
def template(name: str) -> str:
    """Return the package file ``quadbench/report/templates/NAME`` (the page's CSS and JS)."""
    return files("quadbench.report").joinpath("templates", name).read_text(encoding="utf-8")


# -- small formatting helpers -------------------------------------------------------------
def _num(v: float | None, digits: int = 4) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.{digits}g}"


def _ranking(values: dict[str, float | None]) -> str:
    known = {k: v for k, v in values.items() if v is not None and math.isfinite(v)}
    return " &lt; ".join(f"{html.escape(k)} ({html.escape(fmt(v))})"
                         for k, v in sorted(known.items(), key=lambda kv: kv[1])) or "–"


def _metric_cell(name: str, v: float | None) -> str:
    """Return a table cell for metric ``name`` in its display unit; round-off marked."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return '<td data-v="">–</td>'
    unit, k = METRIC_UNITS.get(name, ("", 1.0))
    x = float(v) * k
    if 0 < abs(float(v)) < NUMERICAL_FLOOR and unit not in ("%", "steps"):
        return (f'<td class="floor" data-v="{x!r}" title="below {NUMERICAL_FLOOR:g}: '
                f'round-off">{x:.1e}*</td>')
    text = f"{int(x)}" if unit == "steps" else f"{x:.4g}"
    return f'<td data-v="{x!r}">{text}</td>'


def _head(name: str, sort: bool = False) -> str:
    unit = METRIC_UNITS.get(name, ("", 1.0))[0]
    label = _LABELS.get(name, name.replace("_", " "))
    cls = ' class="sort"' if sort else ""
    return f"<th{cls}>{html.escape(label)}<br>[{html.escape(unit)}]</th>"


def _table(tid: str, head: str, rows: str, cls: str = "") -> str:
    c = f' class="{cls}"' if cls else ""
    return (f'<div class="tw"><table id="{tid}"{c}><thead>{head}</thead><tbody>{rows}'
            f"</tbody></table></div>")


def _swatch(c: str) -> str:
    return f'<span class="sw" style="background:{hex_color(c)}"></span>'


# -- sections -----------------------------------------------------------------------------
def _claims_html(res: PaperResults) -> str:
    e = html.escape
    rows = "".join(
        f"<tr><td>{e(c.claim)}</td><td>{e(c.measured)}</td>"
        f'<td class="v-{e(c.verdict.replace(" ", "-"))}">{e(c.verdict)}</td>'
        f"<td>{e(c.why)}</td></tr>" for c in res.claims)
    head = ('<tr><th style="width:19%">claim</th><th style="width:30%">measured</th>'
            '<th style="width:10%">verdict</th><th>why</th></tr>')
    return _table("claims", head, rows, "wide")


def _paper_html(res: PaperResults, fs: FigureSet, images: dict[str, tuple[str, str]]) -> str:
    """Return the paper's figures, one controller at a time (ideal setting)."""
    e = html.escape
    names = [c for c in res.controllers if c in FIGURE_SET and ("paper-ramp", c) in res.inputs]
    out = [f"""<h2 id="paper">The paper's figures, one controller at a time</h2>
<p>Each controller of the paper (PD, SMC and its backstepping, here the paper-faithful
<code>bsc-paper</code>) and the enhanced <code>bsc</code>, in the paper's setting (paper model,
ideal actuators), as in its Figs. 2–7: the path with the reference, x, y, z and ψ against the
reference, their errors, the inputs U1–U4 and the applied force, without and with the
disturbance (the paper's ramp at scale {RAMP_SCALE:g}, {9 * RAMP_SCALE:.2f} N per axis: the
paper's 9 N cannot be held, see <a href="#literal">the literal scenario</a>). The reference is
drawn on top in black dashes; angles are in degrees. The inputs are shown as a
{1000 * next(iter(res.inputs.values())).window:.0f} ms mean with the band of every control
step's minimum and maximum, and a close-up of every 1 ms step: sign-switching SMC chatters,
and a decimated trace would alias the chattering into noise of arbitrary look.</p>"""
           if res.inputs else '<h2 id="paper">The paper\'s figures</h2>']
    imgs = [f'<figure><img class="static" alt="{e(stem)}" src="data:image/png;base64,{b64}">'
            f"<figcaption>{e(cap)} (static figure; 3D views are not interactive)"
            f"</figcaption></figure>" for stem, (b64, cap) in images.items()]
    if imgs:
        out.append(f'<div class="grid2">{"".join(imgs)}</div>')
    for c in names:
        out.append(f'<h3 id="paper-{e(c)}">{_swatch(c)}{e(c)}: '
                   f"{e(controller_spec(c).summary)}</h3>")
        for scn in ("paper-nominal", "paper-ramp"):
            what = "without disturbance" if scn == "paper-nominal" else \
                f"with the {ramp_text(RAMP_SCALE)}"
            out.append(fs.add(f"paper-{c}-{scn}", plots.paper_sheet(fs.store, res, c, scn),
                              f"{e(c)} {e(what)}: the paper's Figs. "
                              f"{'2–4' if scn == 'paper-nominal' else '5–7'}. Zoom: drag; "
                              "double-click resets; the legend toggles curves."))
    return "".join(out)


def _toggles(res: PaperResults) -> str:
    e = html.escape
    boxes = " ".join(f'<label>{_swatch(c)}<input type="checkbox" class="qb-toggle" '
                    f'value="{e(c)}" checked> {e(c)}</label>' for c in res.controllers)
    return (f'<div class="toggles" id="toggles"><b>Controllers shown:</b> {boxes}</div>')


def _ranked_html(res: PaperResults) -> str:
    e = html.escape
    cols = ("rmse_pos", "max_err_pos", "rmse_z", "rmse_psi", "sse_z", "effort_u1", "tv_u2",
            "sat_fraction")
    out = []
    for setting in SETTINGS:
        for scn in ("paper-nominal", "paper-ramp"):
            runs = [(c, res.runs[(setting, scn, c)]) for c in res.controllers]
            runs.sort(key=lambda cr: (cr[1].status.failed, cr[1].metrics["rmse_pos"]))
            head = ("<tr><th>#</th><th>controller</th><th>status</th>"
                    + "".join(_head(m, sort=True) for m in cols)
                    + '<th class="sort">breaking<br>scale [-]</th></tr>')
            rows = []
            for k, (c, r) in enumerate(runs, 1):
                bp = res.breaking[(setting, c)].scale
                rows.append(f'<tr data-controller="{e(c)}"><td>{k}</td><td>{_swatch(c)}{e(c)}'
                            f"</td><td>{e(str(r.status))}</td>"
                            + "".join(_metric_cell(m, r.metrics.get(m)) for m in cols)
                            + f'<td data-v="{bp!r}">{e(fmt(bp, 4))}</td></tr>')
            what = "no disturbance" if scn == "paper-nominal" else ramp_text(RAMP_SCALE)
            out.append(f"<h4>{e(setting)} setting, {e(what)}</h4>" + _table(
                f"ranked-{setting}-{scn}", head, "".join(rows), "sortable"))
    return ("<h3>Ranked metrics</h3><p>Sorted by position RMSE (collapsed runs last); click a "
            "header to sort by it. Errors in m and deg; effort ∫U1² dt; TV = total variation "
            "Σ|ΔU2| (chattering); saturated = share of control steps with a clipped rotor."
            f" Cells marked * are below the numerical floor {NUMERICAL_FLOOR:g} (round-off)."
            "</p>" + "".join(out))


def _comparison_html(res: PaperResults, fs: FigureSet) -> str:
    out = [f"""<h2 id="comparison">Comparison of every controller</h2>
<p>One small panel per controller where time series are compared (shared axes), so no panel
carries more than two curves; the checkboxes show or hide a controller in every figure and
table row at once. Ramp runs use the paper's ramp at scale {RAMP_SCALE:g}.</p>""",
           _toggles(res),
           fs.add("cmp-breaking", plots.breaking_bars(fs.store, res),
                  "Breaking scale: the smallest ramp scale whose run leaves the 2 m tube "
                  "(bisection). Whiskers: the range over collapse radii 1.5, 2 and 3 m and the "
                  "bisection brackets. Red dashes: the feasibility bound (largest constant force "
                  "that can be held at rest); dots: following the helix exactly under the force."),
           fs.add("cmp-rmse-scale", plots.rmse_scale(fs.store, res),
                  "Position RMSE against the ramp scale from 0 to past the feasibility bounds, "
                  "from every run of the breaking-point searches (no extra simulation). Log axis: "
                  "the RMSE spans three decades between scale 0 and the collapse."),
           ]
    for setting in SETTINGS:
        out.append(fs.add(f"cmp-error-{setting}", plots.error_multiples(fs.store, res, setting),
                          f"Position error norm, {setting} setting (log axis: the errors span "
                          "many decades across controllers and over each run)."))
    for setting in SETTINGS:
        out.append(fs.add(f"cmp-tilt-{setting}", plots.tilt_multiples(fs.store, res, setting),
                          f"Real tilt, {setting} setting, with its tilt cone."))
    out.append(_ranked_html(res))
    return "".join(out)


def _breaking_rows(res: PaperResults) -> str:
    e = html.escape
    out = []
    for (s, c), b in res.breaking.items():
        alt = "".join(f"<td>{e(fmt(res.breaking_alt[(s, c, r)].scale, 4))}</td>"
                      if (s, c, r) in res.breaking_alt else "<td>–</td>" for r in ALT_RADII)
        lo, hi = res.breaking_range(s, c)
        bound = res.feasibility[s]["s_max"]
        out.append(
            f'<tr data-controller="{e(c)}"><td>{e(s)}</td><td>{e(c)}</td>'
            f"<td>{e(fmt(b.scale, 4))}</td>"
            f"<td>[{e(fmt(b.bracket[0], 4))}, {e(fmt(b.bracket[1], 4))}]</td>{alt}"
            f"<td>{e(fmt(lo, 4))}–{e(fmt(hi, 4))}</td><td>{e(fmt(b.scale * 9))} N</td>"
            f"<td>{bound:.4g}</td><td>{e(fmt(b.scale / bound))}</td></tr>")
    return "".join(out)


def _breaking_html(res: PaperResults) -> str:
    e = html.escape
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
    verdict = ("Every breaking scale lies at or below its setting's feasibility bound."
               if not above else "Above the feasibility bound: " + ", ".join(above) + ".")
    head = ("<tr><th>setting</th><th>controller</th><th>breaking scale [-]</th><th>bracket</th>"
            + "".join(f"<th>at {r:g} m</th>" for r in ALT_RADII)
            + "<th>range</th><th>force per axis</th><th>feasibility bound [-]</th>"
              "<th>scale / bound</th></tr>")
    return f"""<h2 id="breaking-points">Breaking points and physical feasibility</h2>
<p>The feasibility bound is the largest constant force that can be <i>held</i> at rest
within the tilt cone and the thrust limits ({MODEL_DOC} §8); following the helix also needs
its acceleration and drag, which lowers it slightly (second number). A breaking scale is the
smallest ramp scale whose run leaves the {COLLAPSE_RADIUS:g} m tube after the first 5 s,
found by bisection: the true value lies in the bracket. The search is repeated with collapse
radii {", ".join(f"{r:g}" for r in ALT_RADII)} m; the range is the union of the three
brackets, i.e. the bisection tolerance plus the sensitivity to the collapse threshold, and
two controllers whose ranges overlap are indistinguishable. {e(verdict)}</p>
<ul>{feas}</ul>
{_table("breaking", head, _breaking_rows(res))}"""


def _literal_html(res: PaperResults, fs: FigureSet) -> str:
    e = html.escape
    if not res.literal:
        return ""
    bound = res.feasibility["physical"]["s_max"]
    up = res.feasibility["physical"]["s_thrust_up"]
    thrust, w, _lean = literal_thrust()
    settings = [st for st in SETTINGS if any(k[0] == st for k in res.literal)]
    tilt_lit = []
    cells: dict[str, dict[str, str]] = {}
    for (s, c), r in res.literal.items():
        onset = min(d.onset for d in scenario(r.scenario).disturbances if d.onset is not None)
        after = "–" if r.collapse_time is None else fmt(r.collapse_time - onset, 3)
        tilt = float(real_tilt_deg(r).max()) if r.t.size else math.nan
        if SETTINGS[s]["actuators"] == "physical" and r.t.size:
            tilt_lit.append(tilt - TILT_DEG[s])
        when = "held" if r.ok else fmt(r.collapse_time, 5)
        cells.setdefault(c, {})[s] = (f"<td>{e(when)}</td><td>{e(after)}</td>"
                                      f"<td>{e(fmt(tilt, 3))}</td>")
    # one row per controller, both settings side by side: narrow enough to sit by the figure
    rows = [f'<tr data-controller="{e(c)}"><td>{_swatch(c)}{e(c)}</td>'
            + "".join(cells[c].get(st, "<td>–</td>" * 3) for st in settings) + "</tr>"
            for c in res.controllers if c in cells]
    collapsed = sum(1 for r in res.literal.values() if not r.ok)
    times = [r.collapse_time for r in res.literal.values() if r.collapse_time is not None]
    span = (f"between t = {fmt(min(times), 4)} s and {fmt(max(times), 4)} s, "
            f"{fmt(min(times) - 10, 3)}–{fmt(max(times) - 10, 3)} s after the onset"
            if times else "")
    head = ('<tr><th rowspan="2">controller</th>'
            + "".join(f'<th colspan="3">{e(st)} setting</th>' for st in settings) + "</tr><tr>"
            + "<th>collapse<br>at t [s]</th><th>after<br>onset [s]</th><th>max tilt<br>[deg]</th>"
            * len(settings) + "</tr>")
    tilt_note = (f" (physical setting: at most {max(tilt_lit):+.1f}° from the cone)"
                 if tilt_lit else "")
    return f"""<h2 id="literal">The paper's literal scenario: 9 N per axis (scale
{LITERAL_SCALE:g})</h2>
<p class="statement"><b>The paper's 9 N per axis cannot be rejected by a 0.2 kg vehicle with
real actuators:</b> holding F = (9, 9, 9) N needs a thrust of {thrust:.2f} N,
{thrust / w:.1f}× the weight ({w:.3f} N), pointing below the horizon (F_z = 9 N &gt; m g:
inverted flight). The largest force that can be held is s ≤ {bound:.3f} of it
({9 * bound:.2f} N per axis) within the 40° cone, and s &lt; {up:.3f} for any tilt. The
ramp passes that bound {bound:.3f} s after its onset. Here {collapsed} of {len(res.literal)}
runs collapse, {e(span)}.</p>
<p>The paper's own force: 9 N/s on each axis from t = 10 s, capped at 9 N. Collapse time =
when the run leaves the 2 m tube; the real tilt is the largest acos(cos φ cos θ) before
it{e(tilt_note)}. Beyond s = {up:.3f} the upward force exceeds the weight, thrust falls to its
floor and the rotors to their minimum speed, so the attitude loop loses authority.</p>
<div class="grid2" style="grid-template-columns:minmax(0,1fr) minmax(360px,auto)">
{fs.add("literal-onset", plots.literal_onset(fs.store, res),
        "The first second after the onset, both settings: the paper's controllers and bsc "
        "(others: click their legend entry). Red dashes: the force passes the feasibility "
        "bound; dotted: 2 m collapse radius, tilt cone, weight m g.")}
<div>{_table("literal", head, "".join(rows))}<p style="font-size:12px">Collapse: when the
run leaves the {COLLAPSE_RADIUS:g} m tube; the ramp starts at t = 10 s.</p></div></div>"""


def _gains_table(tid: str, c: str, default: dict[str, float], tuned: dict[str, float] | None,
                 ) -> str:
    e = html.escape
    spec = controller_spec(c)
    units = {f.name: f.metadata.get("unit", "") for f in fields(spec.gains_type)}
    head = ("<tr><th>gain</th><th>unit</th>" + ("<th>default</th><th>tuned</th><th>change</th>"
                                               if tuned is not None else "<th>value</th>")
            + "</tr>")
    rows = []
    for k, v in default.items():
        cells = f"<td>{e(k)}</td><td>{e(units.get(k, ''))}</td><td>{v:.4g}</td>"
        if tuned is not None:
            t = tuned.get(k, v)
            ch = "–" if v == 0 or t == v else f"{100 * (t / v - 1):+.0f} %"
            cells += f"<td>{t:.4g}</td><td>{ch}</td>"
        rows.append(f"<tr>{cells}</tr>")
    return (f'<div><h4>{_swatch(c)}{e(c)}</h4>'
            + _table(tid, head, "".join(rows)) + "</div>")


def _fair_html(res: PaperResults, fs: FigureSet) -> str:
    """Return the fair-comparison section (empty without ``--tuned``)."""
    from ..experiments.damping import LOW_DAMPING, damping_text

    if not res.fair:
        return ""
    e = html.escape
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

    def pair(d: float | None, t: float | None, digits: int = 4) -> str:
        if t is None:
            return f"{_num(d, digits)}"
        ch = "" if d is None or not d or not math.isfinite(d) or t is None else \
            f" ({100 * (t / d - 1):+.0f} %)"
        return f"{_num(d, digits)} → {_num(t, digits)}{ch}"

    rows = []
    for r in res.fair:
        concerns = r.concerns()
        if r.tuned_gains is None:
            verdict, cls = "not tuned", ""
        elif any(not c.startswith("damping not known") for c in concerns):
            verdict, cls = "flagged: " + "; ".join(concerns), "flag"
        else:
            better = r.tuned_objective is not None and r.default_objective is not None and \
                r.tuned_objective < r.default_objective
            verdict = ("objective improved, no flag" if better else "objective not improved"
                       ) + (f" ({'; '.join(concerns)})" if concerns else "")
            cls = "ok" if better else ""
        cells = [pair(r.default_objective, r.tuned_objective)]
        for key in ("rmse_pos ideal paper-nominal", ramp, "rmse_pos physical paper-ramp"):
            d, t = r.metrics.get(key, (math.nan, None))
            cells.append(pair(d, t))
        d, t = r.metrics["breaking scale ideal"]
        cells.append(pair(d, t))
        cells.append(damping_text(r.damping[0]) + (
            f" → {damping_text(r.damping[1])}" if r.tuned_gains is not None else ""))
        rows.append(f'<tr data-controller="{e(r.controller)}"><td>{_swatch(r.controller)}'
                    f"{e(r.controller)}</td><td>{r.trials if r.trials else '–'}</td>"
                    + "".join(f"<td>{e(x)}</td>" for x in cells)
                    + f'<td class="{cls}">{e(verdict)}</td></tr>')
    head = ('<tr><th style="width:8%">controller</th><th style="width:5%">trials</th>'
            "<th>objective</th><th>RMSE nominal, ideal [m]</th><th>RMSE ramp, ideal [m]</th>"
            "<th>RMSE ramp, physical [m]</th><th>breaking scale, ideal [-]</th>"
            '<th style="width:14%">closed-loop damping (min ζ at hover)</th>'
            '<th style="width:15%">verdict</th></tr>')
    gains = "".join(_gains_table(f"fair-gains-{r.controller}", r.controller, r.default_gains,
                                 r.tuned_gains) for r in res.fair if r.tuned_gains is not None)
    fig = fs.add("fair", plots.fair_bars(fs.store, res),
                 "Default (grey) and tuned gains (controller colour).") \
        if any(r.tuned_gains is not None for r in res.fair) else ""
    return f"""<h2 id="fair">Fair comparison: default vs tuned gains</h2>
<p>Every controller tuned for the same objective (weighted ISE and ITAE of position and yaw,
plus control effort and a collapse penalty, summed over a scenario set) with {same}; trial
budgets: {e(", ".join(map(str, budgets))) or "–"}. The default gains were each study's first
trial. {("Not tuned: " + e(", ".join(untuned)) + ".") if untuned else ""} Tuning has a cost
too: next to the objective and the RMSE, the breaking scale before and after, and the
closed-loop damping from the gains' linearisation at hover (the smallest damping ratio of the
closed-loop poles, plant and controller states together). A tuned result that lowers the
breaking scale beyond the search's resolution or leaves the loop with ζ &lt; {LOW_DAMPING:g}
is flagged, not presented as an improvement.</p>
<ul>
<li>Ranking by objective, default gains: {_ranking({r.controller: r.default_objective
                                                    for r in res.fair})}</li>
<li>Ranking by objective, tuned gains: {_ranking({r.controller: r.tuned_objective
                                                  for r in res.fair})}</li>
<li>Ranking by {e(ramp)}, tuned gains: {_ranking({r.controller: r.metrics[ramp][1]
                                                 for r in res.fair})}</li>
</ul>
{_table("fair-metrics", head, "".join(rows), "wide")}
{fig}
<h3>Tuned gains</h3><div class="gains">{gains or "<p>none</p>"}</div>"""


def _all_metrics_html(res: PaperResults, rows: list[dict[str, Any]]) -> str:
    e = html.escape
    groups = (("metrics", ("rmse_x", "rmse_y", "rmse_z", "rmse_psi", "rmse_pos", "max_err_pos",
                           "sse_x", "sse_y", "sse_z", "sse_psi")),
              ("metrics-effort", ("iae_x", "itae_x", "effort_u1", "tv_u2", "sat_fraction",
                                  "nonphysical_steps")))
    out = []
    for tid, cols in groups:
        head = ("<tr><th>setting</th><th>scenario</th><th>controller</th><th>status</th>"
                + "".join(_head(m) for m in cols) + "</tr>")
        body = "".join(
            f'<tr data-controller="{e(r["controller"])}"><td>{e(r["setting"])}</td>'
            f"<td>{e(r['scenario'])}</td><td>{e(r['controller'])}</td><td>{e(r['status'])}</td>"
            + "".join(_metric_cell(m, r.get(m)) for m in cols) + "</tr>" for r in rows)
        out.append(_table(tid, head, body))
    return f"""<h2 id="metrics-all">All metrics</h2>
<p>Every run of both paper scenarios (the ramp at scale {RAMP_SCALE:g}). Errors are
reference − actual: m for x, y, z and deg for ψ (metrics.csv and metrics.json keep SI: rad,
fractions); final = mean |e| over the last 10 % of the run. Cells marked * and grey are below
the numerical floor {NUMERICAL_FLOOR:g}: round-off, not control performance.</p>
{"".join(out)}"""


def _params_html(res: PaperResults) -> str:
    e = html.escape
    p = QuadParams.paper()
    prow = "".join(
        f"<tr><td>{e(k)}</td><td>{(math.degrees(v) if k == 'max_tilt' else v):.4g}</td>"
        f"<td>{e(PARAM_UNITS.get(k, ''))}</td></tr>" for k, v in p.__dict__.items())
    ptable = _table("params", "<tr><th>parameter</th><th>value</th><th>unit</th></tr>", prow)

    def used(c: str) -> dict[str, float]:
        return (res.gains[c] if c in res.gains else controller_spec(c).default_gains()).as_dict()

    gains = "".join(_gains_table(f"gains-{c}", c, used(c), None) for c in res.controllers)
    title = "Gains (from --gains where given)" if res.gains else "Default gains"
    return f"""<h2 id="parameters">Parameters and gains</h2>
<div class="grid2" style="grid-template-columns:minmax(260px,1fr) minmax(0,3fr)">
<div><h3>Vehicle (paper preset)</h3>{ptable}<p>The physical setting adds drag kt = 0.01 N·s/m
and kr = 1e-5 N·m·s and the full rigid-body plant with motor lag.</p></div>
<div><h3>{title}</h3><div class="gains">{gains}</div></div></div>"""


def _provenance_rows(prov: dict[str, Any]) -> str:
    e = html.escape
    return "".join(f"<tr><td>{e(k)}</td><td><code>{e(str(v) if v is not None else '–')}</code>"
                   f"</td></tr>" for k, v in prov.items())


def _files_html(written: list[tuple[str, str, list[str]]]) -> str:
    e = html.escape
    if not written:
        return ""
    items = "".join(f"<li>{e(stem)}: " + ", ".join(
        f'<a href="figures/{e(stem)}.{ext}">{ext.upper()}</a>' for ext in exts)
        + f"<br><small>{e(cap)}</small></li>" for stem, cap, exts in written)
    return (f'<h2 id="files">Static figures for a paper</h2><p>The same figures at publication '
            f"quality in <code>figures/</code> (full page width 7.16 in, 8 pt DejaVu Sans):</p>"
            f'<ul class="files">{items}</ul>')


# -- the page -----------------------------------------------------------------------------
def write_report(res: PaperResults, out: Path, figures: list[tuple[str, str, Any]],
                 formats: tuple[str, ...] = ("png", "svg", "pdf"),
                 note: str | None = None, jobs: int | None = None,
                 started: FigureJobs | None = None) -> Path:
    """Write ``report.html``, ``metrics.csv``, ``metrics.json`` and ``figures/`` into ``out``.

    Parameters
    ----------
    res : PaperResults
        What :func:`quadbench.experiments.paper.run_paper` returned.
    out : Path
        Folder (created).
    figures : list
        ``(stem, caption, figure)`` from :func:`quadbench.report.figures.all_figures`, or
        ``(stem, caption, make)`` from :func:`~quadbench.report.figures.figure_specs`
        (drawn here, by ``jobs`` worker processes): written in every format of
        ``formats``; the 3D views are also shown in the page.
    formats : tuple of str
        Static figure formats (``png``, ``svg``, ``pdf``).
    note : str or None
        A note shown at the top of the page.
    jobs : int or None
        Worker processes drawing static figures (default: up to 2, the CPU count).
    started : FigureJobs or None
        Figures of ``figures`` already handed to worker processes (see
        :mod:`quadbench.report.drawing`): those they have begun are waited for, the others
        are taken back and drawn with the rest.
    """
    import os

    out.mkdir(parents=True, exist_ok=True)
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    e = html.escape
    jobs = jobs if jobs is not None else min(2, os.cpu_count() or 1)
    pngs = write_figures(figures, formats, figdir, jobs, started)
    images = {stem: (base64.b64encode(png).decode(), cap)
              for (stem, cap, _), png in zip(figures, pngs, strict=True) if png is not None}
    written = [(stem, cap, list(formats)) for stem, cap, _ in figures]

    rows = write_metrics(res, out)  # metrics.csv and metrics.json

    fs = FigureSet()
    paper = _paper_html(res, fs, images)
    comparison = _comparison_html(res, fs)
    literal = _literal_html(res, fs)
    fair = _fair_html(res, fs)
    nav = " ".join(f'<a href="#{k}">{v}</a>' for k, v in (
        ("paper-claims", "claims"), ("paper", "paper figures"), ("comparison", "comparison"),
        ("breaking-points", "breaking points"), ("literal", "literal 9 N"),
        *((("fair", "fair comparison"),) if res.fair else ()), ("metrics-all", "all metrics"),
        ("corrections", "corrections"), ("parameters", "parameters and gains"),
        ("files", "figure files"), ("provenance", "provenance")))
    corrections = "".join(f"<li>{e(x)}</li>" for x in CORRECTIONS)
    tw = literal_thrust().ratio  # thrust/weight that holding 9 N per axis needs (the claims')
    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>quadbench: paper reproduction</title><style>
{template("report.css")}</style></head><body>
<h1>Reproduction of Saibi et al., "Enhanced backstepping control for disturbances rejection
in quadrotors"</h1>
{f'<p id="note"><b>Note:</b> {e(note)}</p>' if note else ""}
<nav>{nav}</nav>
<p>Both paper scenarios (helix of radius 8 m, one turn, 20π s; with and without the ramp
force), {len(res.controllers)} controllers, in the paper's setting (paper model, ideal
actuators, tilt cone 80°) and a physical one (full rigid body with motor lag, rotor reaction
torque, rotor-speed limits, drag, tilt cone 40°). The tilt limit is a cone on the real tilt,
the angle between body z and world z. RK4 at dt = 1 ms, control every step (zero-order hold).
Ramp runs use disturbance scale {RAMP_SCALE:g} ({9 * RAMP_SCALE:.2f} N per axis); breaking
points scan the scale. Every equation, correction and definition used here is in the
project's model document, <code>{MODEL_DOC}</code>.</p>
<p class="statement"><b>The paper's 9 N per axis cannot be rejected by a 0.2 kg vehicle with
real actuators:</b> holding it needs about {tw:.1f}× the weight in thrust and inverted flight; the
largest rejectable scale is s ≤ {res.feasibility['physical']['s_max']:.3f} with a 40° tilt
limit and s &lt; {res.feasibility['physical']['s_thrust_up']:.3f} for any tilt
(<a href="#literal">what the literal scenario does</a>).</p>
<h2 id="paper-claims">Claims of the paper</h2>
{_claims_html(res)}
{paper}
{comparison}
{_breaking_html(res)}
{literal}
{fair}
{_all_metrics_html(res, rows)}
<h2 id="corrections">Corrections to the paper ({MODEL_DOC} §9)</h2><ol>{corrections}</ol>
{_params_html(res)}
{_files_html(written)}
<h2 id="provenance">Provenance</h2>
{_table("provenance", "<tr><th>what</th><th>value</th></tr>", _provenance_rows(res.provenance))}
<p>Run time {res.seconds:.1f} s {'(quick mode)' if res.quick else ''}; seed 0 (noise
runs).</p>
{fs.script()}
<script>
{template("report.js")}</script>
</body></html>
"""
    atomic_write_bytes(out / "report.html", doc.encode())
    return out / "report.html"
