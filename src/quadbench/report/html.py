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
from ..experiments.paper.readings import (
    breaking_reading,
    chattering_reading,
    initial_conditions,
    literal_tilt_reading,
    readings,
    startup_reading,
    switching_reading,
)
from ..experiments.paper.results import LOSS_RADIUS, NOISE_SCENARIO, NOISE_SEEDS, noise_spec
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

KEY_METRICS = ("rmse_x", "rmse_y", "rmse_z", "rmse_psi", "rmse_pos", "max_err_pos",
               "max_err_pos_settled", "sse_h", "sse_along", "sse_cross", "sse_x", "sse_y",
               "sse_z", "sse_psi", "iae_x", "iae_y", "iae_z", "iae_psi", "ise_x", "ise_y",
               "ise_z", "ise_psi", "itae_x", "itae_y", "itae_z", "itae_psi", "effort_u1_hover",
               "effort_u2", "effort_u3", "effort_u4", "tv_u2", "peak_after_onset",
               "recovery_time", "sat_fraction", "nonphysical_steps")
METRIC_UNITS: dict[str, tuple[str, float]] = {
    **{f"rmse_{a}": ("m", 1.0) for a in "xyz"}, "rmse_psi": ("deg", DEG),
    "rmse_pos": ("m", 1.0), "max_err_pos": ("m", 1.0), "max_err_pos_settled": ("m", 1.0),
    **{f"sse_{a}": ("m", 1.0) for a in ("x", "y", "z", "h", "along", "cross")},
    "sse_psi": ("deg", DEG),
    **{f"iae_{a}": ("m·s", 1.0) for a in "xyz"}, "iae_psi": ("deg·s", DEG),
    **{f"ise_{a}": ("m²·s", 1.0) for a in "xyz"}, "ise_psi": ("deg²·s", DEG * DEG),
    **{f"itae_{a}": ("m·s²", 1.0) for a in "xyz"}, "itae_psi": ("deg·s²", DEG),
    "effort_u1": ("N²·s", 1.0), "effort_u1_hover": ("N²·s", 1.0), "effort_u2": ("N²·s", 1.0),
    "effort_u3": ("N²·s", 1.0), "effort_u4": ("N²·m²·s", 1.0),
    "tv_u2": ("N", 1.0), "peak_after_onset": ("m", 1.0), "recovery_time": ("s", 1.0),
    "sat_fraction": ("%", 100.0), "nonphysical_steps": ("steps", 1.0),
}
"""Display unit and factor of each metric in the page (the data files keep SI: rad, 0–1)."""
_LABELS = {"rmse_pos": "RMSE ‖e_pos‖", "max_err_pos": "max ‖e_pos‖",
           "max_err_pos_settled": "max ‖e_pos‖ after 5 s", "rmse_psi": "RMSE ψ",
           "sse_psi": "steady |e_ψ|", "sse_h": "steady ‖e_h‖", "sse_along": "steady along",
           "sse_cross": "steady across", "sse_x": "steady |e_x|", "sse_y": "steady |e_y|",
           "sse_z": "steady |e_z|", "sat_fraction": "saturated",
           "nonphysical_steps": "non-physical", "effort_u1": "∫U1²",
           "effort_u1_hover": "∫(U1 − mg)²", "effort_u2": "∫U2²", "effort_u3": "∫U3²",
           "effort_u4": "∫U4²", "tv_u2": "TV U2", "peak_after_onset": "peak after onset",
           "recovery_time": "recovery"}
_TITLES = {
    "max_err_pos_settled": "largest position error after the first 5 s (the start-up "
                           "transient left out)",
    "sse_h": "mean horizontal error norm over the last 10 % (phase-free on the helix)",
    "sse_along": "mean signed error along the reference's horizontal velocity, last 10 %",
    "sse_cross": "mean signed horizontal error across the path (its component to the left "
                 "of travel; e = reference − vehicle), last 10 %",
    "peak_after_onset": "largest position error after the disturbance's onset (t ≥ 10 s)",
    "recovery_time": "time after the onset until the error stays within 0.05 m (–: it "
                     "never does, e.g. a steady offset under the force)",
    "nonphysical_steps": "control steps whose command needs a negative thrust or rotor "
                         "speed squared (ideal actuators pass it)",
    "effort_u1_hover": "thrust effort beyond hover: ∫(U1 − m g)² dt",
    "tv_u2": "total variation Σ|ΔU2| over the control steps (chattering)",
    "sat_fraction": "share of control steps with a clipped rotor",
}
"""Tooltips of the column headers."""
STATUS_TEXT = {"ok": "in tube", "collapsed": "collapsed", "diverged": "diverged"}
"""How the page writes a run's status (metrics.csv keeps ``ok``)."""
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
    known = sorted(((k, v) for k, v in values.items() if v is not None and math.isfinite(v)),
                   key=lambda kv: kv[1])
    out = ""
    for i, (k, v) in enumerate(known):
        if i:
            out += " = " if v == known[i - 1][1] else " &lt; "
        out += f"{html.escape(k)} ({html.escape(fmt(v))})"
    return out or "–"


def _status(r: Any) -> str:
    return STATUS_TEXT.get(str(r), str(r))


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
    tip = f' title="{html.escape(_TITLES[name])}"' if name in _TITLES else ""
    return f"<th{cls}{tip}>{html.escape(label)}<br>[{html.escape(unit)}]</th>"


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


RANKED = {"paper-nominal": ("max_err_pos_settled", "sse_h", "sse_z", "rmse_pos", "rmse_psi",
                             "effort_u1_hover", "effort_u2", "tv_u2", "sat_fraction"),
          "paper-ramp": ("max_err_pos_settled", "sse_h", "sse_z", "peak_after_onset",
                         "recovery_time", "rmse_pos", "rmse_psi", "effort_u1_hover",
                         "effort_u2", "tv_u2", "sat_fraction")}
"""Columns of the ranked tables per scenario (the first one ranks)."""


def _scale_cell(b: Any) -> str:
    if b is None:
        return '<td data-v="">–</td>'
    v = b.scale if math.isfinite(b.scale) else 1e300
    return f'<td data-v="{v!r}">{html.escape(fmt(b.scale, 4))}</td>'


def _ranked_html(res: PaperResults) -> str:
    e = html.escape
    out = []
    for setting in SETTINGS:
        for scn in ("paper-nominal", "paper-ramp"):
            cols = RANKED[scn]
            runs = [(c, res.runs[(setting, scn, c)]) for c in res.controllers]
            runs.sort(key=lambda cr: (cr[1].status.failed,
                                      cr[1].metrics.get(cols[0], math.inf)))
            head = ("<tr><th>#</th><th>controller</th><th>status</th>"
                    + "".join(_head(m, sort=True) for m in cols)
                    + '<th class="sort" title="smallest ramp scale that leaves the 2 m tube">'
                      'tube exit<br>scale [-]</th><th class="sort" title="smallest ramp '
                      f'scale that leaves the {LOSS_RADIUS:g} m tube (docs/model.md §8.3)">'
                      "loss of control<br>scale [-]</th></tr>")
            rows = []
            for k, (c, r) in enumerate(runs, 1):
                rows.append(f'<tr data-controller="{e(c)}"><td>{k}</td><td>{_swatch(c)}{e(c)}'
                            f"</td><td>{e(_status(r.status))}</td>"
                            + "".join(_metric_cell(m, r.metrics.get(m)) for m in cols)
                            + _scale_cell(res.breaking.get((setting, c)))
                            + _scale_cell(res.loss.get((setting, c))) + "</tr>")
            what = "no disturbance" if scn == "paper-nominal" else ramp_text(RAMP_SCALE)
            out.append(f"<h4>{e(setting)} setting, {e(what)}</h4>" + _table(
                f"ranked-{setting}-{scn}", head, "".join(rows), "sortable"))
    start = startup_reading(res) or ""
    return ("<h3>Ranked metrics</h3><p>Ranked by the largest position error after the first "
            "5 s (collapsed runs last), so that the start-up transient does not decide the "
            f"order: {e(start)}. Click a header to sort by it. Errors in m and deg; "
            "steady = over the last 10 % of the run, ‖e_h‖ the horizontal error norm "
            "(phase-free on the helix); RMSE over the whole run, start-up included; "
            "∫(U1 − mg)² is the thrust effort beyond hover (∫U1² ≈ (mg)²T is the same for "
            "every law), ∫U2² the roll-input effort; TV = total variation Σ|ΔU2| "
            "(chattering); peak after onset and recovery (until the error stays within "
            "0.05 m; – where it never does) measure the response to the ramp from t = 10 s; "
            "saturated = share of "
            "control steps with a clipped rotor. Hover a header for its definition."
            f" Cells marked * are below the numerical floor {NUMERICAL_FLOOR:g} (round-off)."
            "</p>" + "".join(out))


def _summary_html(res: PaperResults) -> str:
    """One row per controller: both scenarios and the breaking scales, per setting."""
    e = html.escape
    nom = ("max_err_pos_settled", "sse_h", "sse_z", "effort_u1_hover")
    ramp = ("sse_h", "sse_z", "peak_after_onset", "recovery_time")
    out = []
    for setting in SETTINGS:
        head = ('<tr><th rowspan="2">controller</th><th colspan="5">no disturbance</th>'
                f'<th colspan="5">{e(ramp_text(RAMP_SCALE))}</th>'
                '<th colspan="3">breaking</th></tr><tr><th>status</th>'
                + "".join(_head(m) for m in nom) + "<th>status</th>"
                + "".join(_head(m) for m in ramp)
                + "<th>tube exit [-]</th><th>loss of control [-]</th><th>bar shows</th></tr>")
        rows = []
        for c in res.controllers:
            rn, rr = res.runs[(setting, "paper-nominal", c)], res.runs[(setting, "paper-ramp", c)]
            kind = breaking_reading(res, setting, c).kind if (setting, c) in res.breaking \
                else "–"
            rows.append(f'<tr data-controller="{e(c)}"><td>{_swatch(c)}{e(c)}</td>'
                        f"<td>{e(_status(rn.status))}</td>"
                        + "".join(_metric_cell(m, rn.metrics.get(m)) for m in nom)
                        + f"<td>{e(_status(rr.status))}</td>"
                        + "".join(_metric_cell(m, rr.metrics.get(m)) for m in ramp)
                        + _scale_cell(res.breaking.get((setting, c)))
                        + _scale_cell(res.loss.get((setting, c))) + f"<td>{e(kind)}</td></tr>")
        out.append(f"<h4>{e(setting)} setting</h4>"
                   + _table(f"summary-{setting}", head, "".join(rows)))
    return ("<h3>Summary per controller and scenario</h3><p>The numbers that tell the laws "
            "apart, start-up transient left out: the largest error after the first 5 s, the "
            "steady errors, the thrust effort beyond hover, the response to the ramp and the "
            "two breaking scales (<a href=\"#breaking-points\">which one the bars show</a>)."
            "</p>" + "".join(out))


def _sentence(text: str, res: PaperResults) -> str:
    """``text`` as a sentence: a capital first letter (unless it is a controller's name)."""
    first = text.split("'")[0].split(" ")[0]
    head = text if first in res.controllers else text[:1].upper() + text[1:]
    return head if head.endswith(".") else head + "."


def _readings_html(res: PaperResults) -> str:
    items = "".join(f"<li>{html.escape(_sentence(t, res))}</li>" for t in readings(res))
    return ('<h3 id="readings">What the numbers mean</h3><p>Computed from the runs above, '
            f"each explains a number a reader would otherwise question.</p><ul>{items}</ul>"
            if items else "")


def _rmse_span(res: PaperResults) -> str:
    """Say how far the RMSE against the scale spans (the caption of ``cmp-rmse-scale``)."""
    lows, highs, factors = [], [], []
    for setting in SETTINGS:
        for c in res.controllers:
            v = [rmse for _s, _f, rmse in res.rmse_vs_scale(setting, c)
                 if math.isfinite(rmse) and rmse > 0]
            if v:
                lows.append(min(v))
                highs.append(max(v))
                factors.append(max(v) / min(v))
    if not factors:
        return ""
    return (f"Log axis: across the controllers and settings the RMSE runs from "
            f"{fmt(min(lows), 2)} to {fmt(max(highs), 2)} m; each controller's own RMSE grows "
            f"by a factor {fmt(min(factors), 2)}–{fmt(max(factors), 2)} between scale 0 and "
            "its largest scale.")


def _comparison_html(res: PaperResults, fs: FigureSet) -> str:
    out = [f"""<h2 id="comparison">Comparison of every controller</h2>
<p>One small panel per controller where time series are compared (shared axes), so no panel
carries more than two curves; the checkboxes show or hide a controller in every figure and
table row at once. Ramp runs use the paper's ramp at scale {RAMP_SCALE:g}.</p>""",
           _toggles(res),
           _summary_html(res),
           _readings_html(res),
           fs.add("cmp-breaking", plots.breaking_bars(fs.store, res),
                  f"Two breaking scales per controller (docs/model.md §8.3). Tube exit: the "
                  f"smallest ramp scale whose run leaves the {COLLAPSE_RADIUS:g} m tube "
                  "(whiskers: its bisection bracket, and the range over collapse radii 1.5, 2 "
                  f"and 3 m). Loss of control: the smallest scale whose run leaves a "
                  f"{LOSS_RADIUS:g} m tube, where the error keeps growing because the force "
                  "cannot be held (whiskers: its bracket). Red dashes: the feasibility bound "
                  "(largest constant force that can be held at rest), to compare with loss of "
                  "control; dots: following the helix exactly under the force. "
                  '<a href="#breaking-points">Which scale is which, per law.</a>'),
           fs.add("cmp-rmse-scale", plots.rmse_scale(fs.store, res),
                  "Position RMSE against the ramp scale from 0 to past the feasibility bounds, "
                  "from every run of the breaking-point searches (no extra simulation). "
                  + _rmse_span(res)),
           ]
    for setting in SETTINGS:
        out.append(fs.add(f"cmp-error-{setting}", plots.error_multiples(fs.store, res, setting),
                          f"Position error norm, {setting} setting (log axis: the errors span "
                          "many decades across controllers and over each run)."))
    for setting in SETTINGS:
        out.append(fs.add(f"cmp-tilt-{setting}", plots.tilt_multiples(fs.store, res, setting),
                          f"Real tilt, {setting} setting, with its tilt cone."))
    spectrum = getattr(plots, "input_spectra", None)
    if spectrum is not None and any(tr.freq.size for tr in res.inputs.values()):
        out.append(fs.add("cmp-spectrum", spectrum(fs.store, res),
                          "Frequency content of U2 (roll input) at the full 1 kHz control "
                          "rate, ideal setting: amplitude per 1 Hz bin (Welch, Hann window), "
                          "both paper scenarios. "
                          + (html.escape(_sentence(t, res))
                             if (t := chattering_reading(res)) else "")))
    out.append(_ranked_html(res))
    return "".join(out)


def _bracket(b: Any) -> str:
    return f"[{fmt(b.bracket[0], 4)}, {fmt(b.bracket[1], 4)}]"


def _breaking_rows(res: PaperResults) -> str:
    e = html.escape
    out = []
    for (s, c), b in res.breaking.items():
        alt = "".join(f"<td>{e(fmt(res.breaking_alt[(s, c, r)].scale, 4))}</td>"
                      if (s, c, r) in res.breaking_alt else "<td>–</td>" for r in ALT_RADII)
        lo, hi = res.breaking_range(s, c)
        bound = res.feasibility[s]["s_max"]
        loss = res.loss.get((s, c))
        loss_cells = ("<td>–</td>" * 3 if loss is None else
                      f"<td>{e(fmt(loss.scale, 4))}</td><td>{e(_bracket(loss))}</td>"
                      f"<td>{e(fmt(loss.scale / bound))}</td>")
        kind = breaking_reading(res, s, c).kind
        out.append(
            f'<tr data-controller="{e(c)}"><td>{e(s)}</td><td>{e(c)}</td>'
            f"<td>{e(fmt(b.scale, 4))}</td><td>{e(_bracket(b))}</td>{alt}"
            f"<td>{e(fmt(lo, 4))}–{e(fmt(hi, 4))}</td>{loss_cells}<td>{e(kind)}</td>"
            f"<td>{e(fmt(b.scale * 9))} N</td><td>{bound:.4g}</td></tr>")
    return "".join(out)


def _breaking_html(res: PaperResults) -> str:
    e = html.escape
    feas = "".join(
        f"<li>{e(s)} setting ({e(SETTINGS[s]['plant'])} plant, {e(SETTINGS[s]['actuators'])} "
        f"actuators, a cone of {TILT_DEG[s]:.0f}° on the real tilt): scale ≤ "
        f"{f['s_max']:.4f} (thrust up {f['s_thrust_up']:.3f}, tilt {f['s_tilt']:.4f}, "
        f"T_max {e(fmt(f['s_thrust_max'], 4))}"
        f"{'' if SETTINGS[s]['actuators'] == 'physical' else ': ideal actuators have none'}); "
        f"following the helix exactly under the force: scale ≤ "
        f"{e(fmt(res.tracking.get(s), 4))}</li>" for s, f in res.feasibility.items())
    above = [f"{c} ({s}, {b.scale / res.feasibility[s]['s_max']:.3f}× the bound)"
             for (s, c), b in res.loss.items() if b.bracket[0] > res.feasibility[s]["s_max"]]
    verdict = ("No law holds control beyond its setting's feasibility bound (every "
               "loss-of-control bracket starts at or below it)." if not above else
               "Loss of control above the feasibility bound: " + ", ".join(above) + ".")
    head = ("<tr><th>setting</th><th>controller</th><th>tube exit (2 m) [-]</th>"
            "<th>bracket</th>" + "".join(f"<th>at {r:g} m</th>" for r in ALT_RADII)
            + f"<th>range</th><th>loss of control ({LOSS_RADIUS:g} m) [-]</th><th>bracket</th>"
              "<th>loss / bound</th><th>the 2 m scale is</th><th>force per axis</th>"
              "<th>feasibility bound [-]</th></tr>")
    items = []
    for setting in SETTINGS:
        for c in res.controllers:
            if (setting, c) not in res.breaking:
                continue
            items.append(f"{setting.capitalize()} setting: "
                         f"{_sentence(breaking_reading(res, setting, c).sentence, res)}")
            sw = switching_reading(res, setting, c)
            if sw:
                items.append(f"{setting.capitalize()} setting: {_sentence(sw, res)}")
    reading = "".join(f"<li>{e(t)}</li>" for t in items)
    return f"""<h2 id="breaking-points">Breaking points and physical feasibility</h2>
<p>The feasibility bound is the largest constant force that can be <i>held</i> at rest
within the tilt cone and the thrust limits ({MODEL_DOC} §8); following the helix also needs
its acceleration and drag, which lowers it slightly (second number). The disturbance scale
S multiplies the paper's ramp (9 S N per axis at its cap). Two breaking scales are measured
({MODEL_DOC} §8.3), each by bisection (the true value lies in its bracket):</p>
<ul><li><b>tube exit</b>: the smallest scale whose run leaves the {COLLAPSE_RADIUS:g} m tube
after the first 5 s, repeated with collapse radii {", ".join(f"{r:g}" for r in ALT_RADII)} m.
Controllers are compared at the same radius; the range is the union of the three brackets.
For a law without integral action this is its steady offset under the force reaching the
radius, not a loss of control;</li>
<li><b>loss of control</b>: the smallest scale whose run leaves a {LOSS_RADIUS:g} m tube:
the error keeps growing because the force cannot be held (the tilt at its cone or the
thrust at its limit). This is the scale to compare with the feasibility bound.
{e(verdict)}</li></ul>
<ul>{feas}</ul>
{_table("breaking", head, _breaking_rows(res))}
<h3>Which breaking scale each law's bar shows</h3><ul>{reading}</ul>"""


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
        when = "in tube" if r.ok else fmt(r.collapse_time, 5)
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
inverted flight). The largest force that can be held is scale {bound:.3f} of it
({9 * bound:.2f} N per axis) within the 40° cone, and below scale {up:.3f} for any upright
attitude (beyond it the upward force exceeds the weight). The ramp's force passes that bound
at t = {10 + bound:.3f} s, {1000 * bound:.0f} ms after its onset. Here {collapsed} of
{len(res.literal)} runs collapse, {e(span)}.</p>
<p>The paper's own force: "9t from t = 10 s" on each axis, capped at 9 N. We read it as
9(t − 10) N, zero at the onset and continuous, reaching the cap at t = 11 s: an
interpretation (read literally, 9t would jump to 90 N at t = 10 s and start at its cap).
Collapse time = when the run leaves the 2 m tube; the real tilt is the largest
acos(cos φ cos θ) before it{e(tilt_note)}. {e(literal_tilt_reading(res) or "")} Beyond scale
{up:.3f} the upward force exceeds the weight, thrust falls to its floor and the rotors to
their minimum speed, so the attitude loop loses authority.</p>
<div class="grid2" style="grid-template-columns:minmax(0,1fr) minmax(360px,auto)">
{fs.add("literal-onset", plots.literal_onset(fs.store, res),
        "The first second after the onset, both settings: the paper's controllers and bsc "
        "(others: click their legend entry). Red dashes: the force passes the feasibility "
        "bound; dotted: 2 m collapse radius, tilt cone, weight m g.")}
<div>{_table("literal", head, "".join(rows))}<p style="font-size:12px">Collapse: when the
run leaves the {COLLAPSE_RADIUS:g} m tube; the ramp starts at t = 10 s.</p></div></div>"""


def _named_values(gains_type: type) -> dict[str, dict[float, str]]:
    """Names of coded gain values (a sliding-mode law's ``switching``: 0 is sign)."""
    from ..control.smc import SWITCHING, SMCGains

    if issubclass(gains_type, SMCGains):
        return {"switching": {v: f" ({k})" for k, v in SWITCHING.items()}}
    return {}


def _gains_table(tid: str, c: str, default: dict[str, float], tuned: dict[str, float] | None,
                 ) -> str:
    e = html.escape
    spec = controller_spec(c)
    units = {f.name: f.metadata.get("unit", "") for f in fields(spec.gains_type)}
    head = ("<tr><th>gain</th><th>unit</th>" + ("<th>default</th><th>tuned</th><th>change</th>"
                                               if tuned is not None else "<th>value</th>")
            + "</tr>")
    rows = []
    named = _named_values(spec.gains_type)
    for k, v in default.items():
        cells = (f"<td>{e(k)}</td><td>{e(units.get(k, ''))}</td>"
                 f"<td>{v:.4g}{e(named.get(k, {}).get(v, ''))}</td>")
        if tuned is not None:
            t = tuned.get(k, v)
            ch = "–" if v == 0 or t == v else f"{100 * (t / v - 1):+.0f} %"
            cells += f"<td>{t:.4g}{e(named.get(k, {}).get(t, ''))}</td><td>{ch}</td>"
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
                           "max_err_pos_settled", "peak_after_onset", "recovery_time")),
              ("metrics-steady", ("sse_h", "sse_along", "sse_cross", "sse_x", "sse_y", "sse_z",
                                  "sse_psi")),
              ("metrics-integral", ("iae_x", "iae_y", "iae_z", "iae_psi", "ise_x", "ise_y",
                                    "ise_z", "ise_psi", "itae_x", "itae_y", "itae_z",
                                    "itae_psi")),
              ("metrics-effort", ("effort_u1_hover", "effort_u2", "effort_u3", "effort_u4",
                                  "tv_u2", "sat_fraction", "nonphysical_steps")))
    out = []
    for tid, cols in groups:
        head = ("<tr><th>setting</th><th>scenario</th><th>controller</th><th>status</th>"
                + "".join(_head(m) for m in cols) + "</tr>")
        body = "".join(
            f'<tr data-controller="{e(r["controller"])}"><td>{e(r["setting"])}</td>'
            f"<td>{e(r['scenario'])}</td><td>{e(r['controller'])}</td>"
            f"<td>{e(_status(r['status']))}</td>"
            + "".join(_metric_cell(m, r.get(m)) for m in cols) + "</tr>" for r in rows)
        out.append(_table(tid, head, body))
    return f"""<h2 id="metrics-all">All metrics</h2>
<p>Every run of both paper scenarios (the ramp at scale {RAMP_SCALE:g}) and the
{NOISE_SCENARIO} runs of the noise claim (<a href="#noise">noise below</a>). Errors are
reference − actual: m for x, y, z and deg for ψ (metrics.csv and metrics.json keep SI: rad,
fractions). Steady = over the last 10 % of the run: ‖e_h‖ is the mean horizontal error norm,
which on the helix does not depend on where the run ends (|e_x| and |e_y| do: the last 10 %
is a tenth of the turn); along and across are the signed horizontal error in the path frame
(along the reference's horizontal velocity, and to its left). IAE = ∫|e| dt, ISE = ∫e² dt,
ITAE = ∫t|e| dt per axis; ∫(U1 − mg)² is the thrust effort beyond hover, ∫U2², ∫U3², ∫U4² the
effort of the moments' inputs; non-physical = control steps whose command needs a negative
thrust or rotor speed squared (ideal actuators pass it); status "in tube" is
<code>ok</code> in metrics.csv. Cells marked * and grey are below the numerical floor
{NUMERICAL_FLOOR:g}: round-off, not control performance.</p>
{"".join(out)}
{_noise_html(res)}"""


def _noise_html(res: PaperResults) -> str:
    e = html.escape
    spec = noise_spec()
    rows = "".join(f"<tr><td>{e(n['state'])}</td><td>{n['std']:.4g}</td><td>{e(n['unit'])}</td>"
                   f"<td>{e(_noise_display(n))}</td></tr>" for n in spec)
    seeds = [str(k) for k in NOISE_SEEDS]
    return f"""<h3 id="noise">Measurement noise ({NOISE_SCENARIO})</h3>
<p>The noise claim compares each law on the helix with and without sensor noise: white
Gaussian noise, drawn independently for each state at every control step (1 kHz) from the
run's seeded generator, added to the state the controller reads; the plant and the metrics
use the true state. The claim is checked with seeds {e(", ".join(seeds))} and holds only if
its comparison is the same for every seed; the tables show seed 0. Standard deviations:</p>
{_table("noise-spec", "<tr><th>state</th><th>std</th><th>unit</th><th>shown as</th></tr>",
        rows)}"""


def _noise_display(n: dict[str, Any]) -> str:
    if n["unit"] == "rad":
        return f"{math.degrees(n['std']):.3g}°"
    if n["unit"] == "rad/s":
        return f"{math.degrees(n['std']):.3g}°/s"
    if n["unit"] == "m":
        return f"{100 * n['std']:.3g} cm"
    return f"{n['std']:.3g} {n['unit']}"


def _params_html(res: PaperResults) -> str:
    e = html.escape
    p = QuadParams.paper()
    def value(k: str, v: float) -> str:
        if k != "max_tilt":
            return f"{v:.4g}"
        return (f"{math.degrees(v):.4g} (physical setting; the ideal setting uses a "
                f"{TILT_DEG['ideal']:.0f}° cone)")

    prow = "".join(
        f"<tr><td>{e(k)}</td><td>{e(value(k, v))}</td>"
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


_PROVENANCE_NONE = {"git_commit": "none: not run from a git checkout (an installed package)"}


def _provenance_rows(prov: dict[str, Any]) -> str:
    e = html.escape

    def text(k: str, v: Any) -> str:
        return str(v) if v is not None else _PROVENANCE_NONE.get(k, "not recorded")

    return "".join(f"<tr><td>{e(k)}</td><td><code>{e(text(k, v))}</code></td></tr>"
                   for k, v in prov.items())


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
points scan the scale. Initial conditions: {e(initial_conditions())} (so every law has a
start-up transient; the ranked tables leave the first 5 s out). Every equation, correction
and definition used here is in the project's model document, <code>{MODEL_DOC}</code>.</p>
<p class="statement"><b>The paper's 9 N per axis cannot be rejected by a 0.2 kg vehicle with
real actuators:</b> holding it needs about {tw:.1f}× the weight in thrust and inverted flight; the
largest rejectable scale is {res.feasibility['physical']['s_max']:.3f} with a 40° tilt
limit, and below {res.feasibility['physical']['s_thrust_up']:.3f} for any upright attitude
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
<p>Run time {res.seconds:.1f} s {'(quick mode)' if res.quick else ''}.</p>
{fs.script()}
<script>
{template("report.js")}</script>
</body></html>
"""
    atomic_write_bytes(out / "report.html", doc.encode())
    return out / "report.html"
