"""The report's interactive figures (Plotly JSON specs built from :class:`PaperResults`).

Each function returns a spec ``{"data": [...], "layout": {...}, "variants": {...}}`` whose
arrays are references into a :class:`~quadbench.report.interactive.DataStore`. Every trace
of a controller carries ``meta.controller`` so the page can toggle that controller in every
figure; the reference is the last trace of each panel that has one, so it is drawn on top.
Angles are in degrees, every axis title carries its unit, and hover labels give values
with units.

Lines are decimated for the screen (:func:`~quadbench.report.interactive.minmax_indices`:
every pixel column keeps its first, smallest, largest and last sample) from the runs' full
logs, with a column count about 1.5 times the widest the panel is ever drawn.

Layouts adapt to the box a figure is drawn in: ``layout`` is made for boxes at least
1000 px wide, ``variants["medium"]`` and ``variants["narrow"]`` for narrower ones
(:data:`~quadbench.report.interactive.WIDTH_CLASSES`), each laid out in pixels for the
narrowest box of its class (:data:`CLASSES`): fewer columns of small multiples, panels
stacked instead of side by side, titles wrapped to the width (measured with the page's
font, DejaVu Sans), the legend between the title and the panels with room for the rows it
wraps into.
"""

from __future__ import annotations

import html
import math
import re
from collections.abc import Callable, Sequence
from functools import cache
from typing import Any

import numpy as np

from ..experiments.paper import (
    COLLAPSE_RADIUS,
    FIGURE_SET,
    LITERAL_SCALE,
    LOSS_RADIUS,
    RAMP_SCALE,
    SETTINGS,
    PaperResults,
    fmt,
    setting_tilt,
)
from ..params import QuadParams
from .interactive import DataStore, minmax_indices
from .style import (
    CLOSEUP_FLOOR,
    ERROR_PANELS,
    INPUT_PANELS,
    NO_DISTURBANCE,
    RADII_TEXT,
    REFERENCE,
    STATE_PANELS,
    applied_force,
    closeup_halfspan,
    darker,
    error_signal,
    filter_seconds,
    filtered_mean,
    hex_color,
    prefixed,
    ramp_text,
    state_signal,
    tilt_deg,
)

__all__ = ["CLASSES", "FONT", "Panels", "breaking_bars", "error_multiples", "fair_bars",
           "input_spectra", "literal_onset", "paper_sheet", "rmse_scale", "text_px",
           "tilt_multiples", "wrap"]

FONT = {"family": "DejaVu Sans, Arial, sans-serif", "size": 12, "color": "#222"}
TITLE_SIZE = 13
HEAD_SIZE = 12
LEGEND_SIZE = 11
LINE = 1.3
"""Plotly's line spacing [em]."""

CLASSES = {"wide": 1000.0, "medium": 560.0, "narrow": 340.0}
"""Box width [px] each layout is made for: about the narrowest box of its class (boxes
from 1000 px, from 560 px, and phones from 375 px wide)."""

SHEET_COLUMNS = 320
"""Pixel columns lines of a paper-sheet panel are decimated to (its panels are at most
about 280 px wide, in every layout)."""
SPAN_COLUMNS = 960
"""… of a panel across the figure (at most about 870 px)."""
MULTIPLE_COLUMNS = 240
"""… of a small-multiples panel (at most about 210 px)."""
LITERAL_COLUMNS = 320
"""… of a literal-ramp panel (at most about 300 px)."""

SCENARIO_TEXT = {"paper-nominal": "without disturbance",
                 "paper-ramp": f"with the disturbance: the paper's {ramp_text(RAMP_SCALE)}"}
TUBE = f"{COLLAPSE_RADIUS:g} m tube"


# -- text metrics: the page's font ----------------------------------------------------------
@cache
def _face(bold: bool) -> Any:
    from matplotlib import font_manager, ft2font

    prop = font_manager.FontProperties(family="DejaVu Sans",
                                       weight="bold" if bold else "normal")
    return ft2font.FT2Font(font_manager.findfont(prop))


@cache
def _run_px(text: str, size: float, bold: bool) -> float:
    face = _face(bold)
    face.set_size(size, 72)  # 72 dpi: one point is one CSS pixel
    face.set_text(text, 0.0)
    return float(face.get_width_height()[0]) / 64.0


def text_px(text: str, size: float) -> float:
    """Width [px] of Plotly text (``<br>`` lines, ``<b>`` bold) at font ``size`` px.

    Measured with DejaVu Sans, the first font of the page (and the widest of its
    fallbacks), with 3 % to spare for the browser's rounding.
    """
    widest = 0.0
    for line in re.split(r"<br\s*/?>", text):
        w, bold = 0.0, False
        for part in re.split(r"(<[^>]*>)", line):
            tag = part.lower()
            if tag == "<b>":
                bold = True
            elif tag == "</b>":
                bold = False
            elif part.startswith("<") and part.endswith(">"):
                continue
            elif part:
                w += _run_px(html.unescape(part), size, bold)
        widest = max(widest, w)
    return 1.03 * widest


def wrap(text: str, width: float, size: float) -> tuple[str, int]:
    """Break ``text`` at spaces into lines at most ``width`` px wide: (Plotly text, lines)."""
    lines: list[str] = []
    for para in re.split(r"<br\s*/?>", text):
        cur = ""
        for word in para.split(" "):
            cand = word if not cur else f"{cur} {word}"
            if cur and text_px(cand, size) > width:
                lines.append(cur)
                cur = word
            else:
                cur = cand
        lines.append(cur)
    return "<br>".join(lines), len(lines)


def _lines_px(n: int, size: float) -> float:
    return n * size * LINE


def _legend_px(names: Sequence[str], width: float, gap: float = 4.0) -> float:
    """Height [px] of a horizontal legend of ``names`` wrapped into ``width`` px.

    Plotly's grouped legend places each entry (a 40 px symbol and gap, its text, 5 px)
    after the previous one and starts a row when the next would pass ``width``.
    """
    if not names:
        return 0.0
    x = row = total = 0.0
    for name in names:
        w = 40.0 + text_px(name, LEGEND_SIZE) + 5.0
        n = len(re.split(r"<br\s*/?>", name))
        h = max(_lines_px(n, LEGEND_SIZE), 16.0) + 3.0
        if x > 0 and x + w > width:
            total += row + gap
            x = row = 0.0
        x += w
        row = max(row, h)
    return total + row + 10.0


def _rgba(hex_c: str, alpha: float) -> str:
    return f"rgba({int(hex_c[1:3], 16)},{int(hex_c[3:5], 16)},{int(hex_c[5:7], 16)},{alpha})"


def _tick_label_px(lo: float, hi: float, log: bool, length: float,
                   dtick: float | None = None) -> float:
    """Width [px] of the widest tick label Plotly writes on a y axis ``length`` px long.

    As Plotly picks them: about one tick per 40 px (5 to 10), the step rounded up to 2, 5
    or 10 × 10ⁿ, multiples of it from ``lo`` to ``hi``, trailing zeros dropped, the minus
    sign U+2212; on a log axis (``lo``, ``hi`` in decades) powers of ten written 10ⁿ (the
    exponent raised, at full size).
    """
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return text_px("0", 12.0)
    if log:
        step = int(dtick or 1)
        widths = [text_px("1" if n == 0 else "10", 12.0)
                  + (text_px(str(n).replace("-", "−"), 12.0) if n not in (0, 1) else 0.0)
                  for n in range(math.floor(lo), math.ceil(hi) + 1) if n % step == 0]
        return max(widths or [text_px("10", 12.0)])
    target = min(max(length / 40.0, 4.0), 9.0) + 1.0
    rough = (hi - lo) / target
    base = 10.0 ** math.floor(math.log10(rough))
    m = rough / base
    step = base * (2 if m <= 2 else 5 if m <= 5 else 10)
    dec = max(0, -math.floor(math.log10(step) + 1e-9))
    widest = 0.0
    for k in range(math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9) + 1):
        text = f"{k * step:.{dec}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
        text = "0" if not text.strip("-0.") else text.replace("-", "−")
        widest = max(widest, text_px(text, 12.0))
    return widest


def _axis_extent(axes: dict[str, Any], name: str, data: Sequence[dict[str, Any]],
                 store: DataStore, letter: str) -> tuple[float, float, bool]:
    """(lo, hi, log) of an axis from its range or its traces' data (padded 5 %)."""
    ax = axes[name]
    log = ax.get("type") == "log"
    if ax.get("range"):
        lo, hi = ax["range"]
        return float(lo), float(hi), log
    group = {name}
    target = ax.get("matches")
    for k, a in axes.items():
        if k[0] == letter and (a.get("matches") == _short(name) or k == _long(target)
                               or (target and a.get("matches") == target)):
            group.add(k)
    vals = []
    for tr in data:
        key = _long(tr.get(f"{letter}axis", letter))
        if key in group and tr.get(letter) is not None:
            v = store.values(tr[letter])
            v = v[np.isfinite(v)]
            if log:
                v = np.log10(v[v > 0])
            if v.size:
                vals += [float(v.min()), float(v.max())]
    if not vals:
        return 0.0, 1.0, log
    lo, hi = min(vals), max(vals)
    pad = 0.05 * (hi - lo) if hi > lo else 1.0
    return lo - pad, hi + pad, log


def _short(name: str) -> str:
    """``"yaxis3"`` → ``"y3"``."""
    return name[0] + name[5:]


def _long(name: str | None) -> str:
    """``"y3"`` → ``"yaxis3"``."""
    return "" if not name else name[0] + "axis" + name[1:]


def _axis_titles(axes: dict[str, Any], data: Sequence[dict[str, Any]], store: DataStore,
                 plot_h: float) -> list[dict[str, Any]]:
    """Take the axis titles out of ``axes`` and return them as annotations beside the axes.

    Plotly places an axis title by measuring every tick label of the axis (to keep clear
    of them): that measuring was a third of the time of drawing the report. Here the title
    sits beside the widest label the axis shows (:func:`_tick_label_px`, measured with the
    page's font) and below the x tick labels.
    """
    notes = []
    for key in sorted(axes):
        ax = axes[key]
        title = ax.pop("title", None)
        text = title.get("text") if isinstance(title, dict) else title
        if not text:
            continue
        other = _long(ax["anchor"])
        if key[0] == "y":
            if ax.get("showticklabels", True) is False:
                width = 0.0
            elif ax.get("ticktext"):
                width = max(text_px(str(t), 12.0) for t in ax["ticktext"])
            else:
                lo, hi, log = _axis_extent(axes, key, data, store, "y")
                y0, y1 = ax["domain"]
                width = _tick_label_px(lo, hi, log, (y1 - y0) * plot_h, ax.get("dtick"))
            notes.append({"text": text, "textangle": -90, "showarrow": False,
                          "xref": f"{_short(other)} domain", "x": 0.0, "xanchor": "right",
                          "xshift": -(width + 8.0), "yref": f"{_short(key)} domain",
                          "y": 0.5, "yanchor": "middle", "font": {"size": 12}})
        else:
            below = TICKS_PX if ax.get("showticklabels", True) is not False else 4.0
            notes.append({"text": text, "showarrow": False, "xref": f"{_short(key)} domain",
                          "x": 0.5, "xanchor": "center", "yref": f"{_short(other)} domain",
                          "y": 0.0, "yanchor": "top", "yshift": -below,
                          "font": {"size": 12}})
    return notes


# -- panels and their places ----------------------------------------------------------------
_AXIS = {"type": "linear",  # never guessed from the data (the guess reads every trace)
         "showline": True, "linecolor": "#888", "mirror": False, "ticks": "outside",
         "ticklen": 3, "gridcolor": "#e6e6e6", "zeroline": False, "automargin": False,
         # fixed: Plotly then measures no tick label to rotate or hide it (the layout leaves
         # room for them; tests/test_report_layout.py checks that none is cut or overlaps)
         "tickangle": 0, "ticklabeloverflow": "allow",
         # 10⁻³, never an SI prefix glued to a number (a µ next to deg is no unit)
         "exponentformat": "power"}
TICKS_PX = 24.0
"""Height below a panel of its x tick labels [px]."""
XTITLE_PX = 44.0
"""… of its tick labels and axis title."""


class Panels:
    """The axis pairs of one figure; where they sit is given per layout (:meth:`layout`)."""

    def __init__(self) -> None:
        self.axes: list[tuple[dict[str, Any], dict[str, Any]]] = []

    def axis(self, x: dict[str, Any] | None = None, y: dict[str, Any] | None = None
             ) -> tuple[str, str]:
        """Add an axis pair; return its trace names (``"x3"``, ``"y3"``)."""
        self.axes.append((dict(x or {}), dict(y or {})))
        k = "" if len(self.axes) == 1 else str(len(self.axes))
        return f"x{k}", f"y{k}"

    def layout(self, places: dict[int, tuple[float, float, float, float]],
               x_over: dict[int, dict[str, Any]] | None = None,
               y_over: dict[int, dict[str, Any]] | None = None) -> dict[str, Any]:
        """Return the ``xaxisN``/``yaxisN`` entries of one layout.

        Panel i sits at ``places[i]`` = (x0, x1, y0, y1) in paper fractions, with that
        layout's overrides (tick labels, titles).
        """
        out: dict[str, Any] = {}
        for i, (xa, ya) in enumerate(self.axes):
            k = "" if i == 0 else str(i + 1)
            x0, x1, y0, y1 = places[i]
            out[f"xaxis{k}"] = {**_AXIS, "domain": [x0, x1], "anchor": f"y{k}", **xa,
                                **(x_over or {}).get(i, {})}
            out[f"yaxis{k}"] = {**_AXIS, "domain": [y0, y1], "anchor": f"x{k}", **ya,
                                **(y_over or {}).get(i, {})}
        return out


class Place:
    """Panels placed top to bottom in pixels of one layout's plot area (``width`` px wide)."""

    def __init__(self, width: float) -> None:
        self.width = width
        self.y = 0.0
        self.px: dict[int, tuple[float, float, float, float]] = {}

    def gap(self, px: float) -> None:
        """Leave ``px`` pixels below the last row."""
        self.y += px

    def rows(self, grid: Sequence[Sequence[int | None]], widths: Sequence[float] | None,
             row_h: float | Sequence[float], hgap: float, vgap: float) -> None:
        """Place panels by rows: ``grid[r][c]`` is a panel index (repeated: it spans)."""
        cols = max(len(r) for r in grid)
        w = np.asarray(widths if widths is not None else [1.0] * cols, dtype=float)
        w = w / w.sum() * (self.width - hgap * (cols - 1))
        x0 = np.concatenate([[0.0], np.cumsum(w + hgap)[:-1]])
        heights = [row_h] * len(grid) if isinstance(row_h, (int, float)) else list(row_h)
        for r, row in enumerate(grid):
            top = self.y
            for c, k in enumerate(row):
                if k is None:
                    continue
                box = (float(x0[c]), float(x0[c] + w[c]), top, top + heights[r])
                if k in self.px:
                    a = self.px[k]
                    box = (min(a[0], box[0]), max(a[1], box[1]), min(a[2], box[2]),
                           max(a[3], box[3]))
                self.px[k] = box
            self.y = top + heights[r] + (vgap if r < len(grid) - 1 else 0.0)

    def fractions(self) -> dict[int, tuple[float, float, float, float]]:
        """Every panel's (x0, x1, y0, y1) in paper fractions of the plot area."""
        h = self.y
        return {k: (a / self.width, b / self.width, 1.0 - bot / h, 1.0 - top / h)
                for k, (a, b, top, bot) in self.px.items()}


def _title(ax: tuple[str, str], text: str) -> dict[str, Any]:
    """Panel title above an axis pair (an annotation in the axis' domain)."""
    return {"text": text, "xref": f"{ax[0]} domain", "yref": f"{ax[1]} domain", "x": 0.0,
            "y": 1.0, "xanchor": "left", "yanchor": "bottom", "showarrow": False,
            "align": "left", "font": {"size": HEAD_SIZE}}


def _legend_names(data: Sequence[dict[str, Any]]) -> list[str]:
    return [str(t["name"]) for t in data if t.get("showlegend")]


def _frame(cls: str, title: str, data: Sequence[dict[str, Any]], *, margin_l: float,
           margin_r: float = 20.0, head_lines: int = 1, legend: bool = True,
           right_legend: float = 0.0) -> tuple[float, str, float]:
    """Return the top of a layout: (top margin, wrapped title, legend top) [px].

    The title (wrapped to the box), then the legend (horizontal, wrapped into the plot
    width; or in a right margin ``right_legend`` px wide), then the first row's panel
    titles (``head_lines`` lines).
    """
    width = CLASSES[cls]
    text, n = wrap(title, width - 16.0, TITLE_SIZE)
    y = 8.0 + _lines_px(n, TITLE_SIZE) + 4.0
    legend_top = y
    if legend and not right_legend:
        leg = _legend_px(_legend_names(data), width - margin_l - margin_r)
        y += leg + (4.0 if leg else 0.0)
    y += _lines_px(head_lines, HEAD_SIZE) + 4.0 if head_lines else 2.0
    return y, text, legend_top


def _layout(cls: str, panels: Panels, place: Place, *, title: str, top: float,
            legend_top: float, annotations: list[dict[str, Any]],
            data: Sequence[dict[str, Any]], store: DataStore,
            shapes: list[dict[str, Any]] | None = None, legend: bool = True,
            margin_l: float = 64.0, margin_r: float = 20.0, margin_b: float = 48.0,
            right_legend: float = 0.0, x_over: dict[int, dict[str, Any]] | None = None,
            y_over: dict[int, dict[str, Any]] | None = None) -> dict[str, Any]:
    """Return one layout: the plot area is ``place``'s, the margins hold the rest."""
    height = int(math.ceil(top + place.y + margin_b))
    axes = panels.layout(place.fractions(), x_over, y_over)
    titles = _axis_titles(axes, data, store, place.y)
    # a y title left of the first column needs its tick labels, itself and a gap: the left
    # margin grows for wide labels (the panels keep their places as fractions)
    for note in titles:
        if note.get("textangle") == -90:
            xa = axes[_long(note["xref"].split()[0])]
            if xa["domain"][0] <= 1e-9:
                margin_l = max(margin_l, math.ceil(-note["xshift"] + _lines_px(1, 12.0) + 3))
    leg: dict[str, Any] = (
        {"orientation": "v", "x": 1.0, "xanchor": "left", "xref": "paper", "y": 1.0,
         "yanchor": "top", "yref": "paper"} if right_legend else
        {"orientation": "h", "x": 0.0, "xanchor": "left", "xref": "paper",
         "y": 1.0 - legend_top / height, "yanchor": "top", "yref": "container"})
    return {
        "height": height, "font": FONT, "paper_bgcolor": "#fff", "plot_bgcolor": "#fff",
        "margin": {"l": margin_l, "r": margin_r + right_legend, "t": math.ceil(top),
                   "b": margin_b, "autoexpand": False},
        "modebar": {"orientation": "h"},
        "title": {"text": title, "x": 0.0, "xanchor": "left", "xref": "container",
                  "y": 1.0, "yanchor": "top", "yref": "container",
                  # Plotly puts the first line of a wrapped title a line higher
                  "pad": {"t": 8 if "<br>" not in title else 20, "l": 8},
                  "font": {"size": TITLE_SIZE}, "automargin": False},
        "showlegend": legend, "hovermode": "closest",
        "legend": {**leg, "font": {"size": LEGEND_SIZE}, "traceorder": "grouped",
                   "tracegroupgap": 4, "itemclick": "toggle",
                   "itemdoubleclick": "toggleothers"},
        "annotations": annotations + titles, "shapes": shapes or [],
        **axes,
    }


def _patch(base: dict[str, Any], other: dict[str, Any]) -> dict[str, Any]:
    """Return what ``other`` changes in ``base``, one level deep (the page script's merge)."""
    out: dict[str, Any] = {}
    for k, v in other.items():
        b = base.get(k)
        if v == b:
            continue
        if isinstance(v, dict) and isinstance(b, dict):
            sub = {j: w for j, w in v.items() if b.get(j) != w}
            sub.update({j: None for j in b if j not in v})
            out[k] = sub
        else:
            out[k] = v
    out.update({k: None for k in base if k not in other})
    return out


def _spec(data: list[dict[str, Any]], build: Callable[[str], dict[str, Any]]
          ) -> dict[str, Any]:
    """Return the spec: ``build("wide")`` as the layout, the other classes as variants."""
    wide = build("wide")
    return {"data": data, "layout": wide,
            "variants": {c: _patch(wide, build(c)) for c in ("medium", "narrow")}}


# -- traces ---------------------------------------------------------------------------------
def _line(store: DataStore, ax: tuple[str, str], t: Any, y: Any, name: str, *,
          controller: str | None, color: str, unit: str, width: float = 1.3,
          dash: str = "solid", legend: str | None = None, show: bool = False,
          visible: bool | str = True, shape: str = "linear", hover: str | None = None,
          tunit: str = "s", tname: str = "t", columns: int | None = None,
          log_x: bool = False) -> dict[str, Any]:
    """Return a line trace; with ``columns``, decimated to that many pixel columns."""
    tv = np.asarray(t, dtype=float)
    yv = np.asarray(y, dtype=float)
    if columns is not None and tv.shape == yv.shape:
        idx = minmax_indices(tv, yv, columns, log_x=log_x)
        xs: dict[str, Any] = store.take(tv, idx) if idx.size < tv.size else store.ref(tv)
        yv = yv[idx]
    else:
        xs = store.ref(tv)
    tr: dict[str, Any] = {
        "type": "scatter", "mode": "lines", "x": xs, "y": store.ref(yv),
        "xaxis": ax[0], "yaxis": ax[1], "name": name,
        "line": {"color": color, "width": width, "dash": dash, "shape": shape},
        "hovertemplate": (hover or name) + f": %{{y:.4g}} {unit}<br>{tname} = %{{x:.4g}} "
                         f"{tunit}<extra></extra>",
        "legendgroup": legend or name, "showlegend": show,
    }
    if controller is not None:
        tr["meta"] = {"controller": controller}
    if visible is not True:
        tr["visible"] = visible
    return tr


def _key(name: str, color: str, *, dash: str = "solid", width: float = 1.3,
         mode: str = "lines", marker: dict[str, Any] | None = None, legend: str | None = None
         ) -> dict[str, Any]:
    """Return a legend entry with nothing to draw (for shapes, which have none)."""
    tr: dict[str, Any] = {"type": "scatter", "mode": mode, "x": [None], "y": [None],
                          "name": name, "line": {"color": color, "dash": dash, "width": width},
                          "legendgroup": legend or name, "showlegend": True,
                          "hoverinfo": "skip"}
    if marker is not None:
        tr["marker"] = marker
    return tr


def _vline(ax: tuple[str, str], x: float, color: str = "#555", dash: str = "dash",
           width: float = 1.0) -> dict[str, Any]:
    return {"type": "line", "xref": ax[0], "yref": f"{ax[1]} domain", "x0": x, "x1": x,
            "y0": 0, "y1": 1, "line": {"color": color, "dash": dash, "width": width}}


def _hline(ax: tuple[str, str], y: float, color: str = "#555", dash: str = "dash",
           width: float = 1.0) -> dict[str, Any]:
    return {"type": "line", "xref": f"{ax[0]} domain", "yref": ax[1], "x0": 0, "x1": 1,
            "y0": y, "y1": y, "line": {"color": color, "dash": dash, "width": width}}


def _grid(n: int, cols: int) -> list[list[int | None]]:
    rows = math.ceil(n / cols)
    return [[k if (k := r * cols + c) < n else None for c in range(cols)] for r in range(rows)]


def _lowest(k: int, n: int, cols: int) -> bool:
    """Whether panel ``k`` of ``n`` in ``cols`` columns is the lowest of its column."""
    return k + cols >= n


# -- the paper's figures, one controller at a time ---------------------------------------
def paper_sheet(store: DataStore, res: PaperResults, c: str, scn: str) -> dict[str, Any]:
    """Plot the paper's Figs. 2–7 for one controller and scenario (ideal setting), one sheet.

    Columns: x, y, z, ψ against the reference; their errors; U1–U4 as a 20 ms mean with
    the min–max band of every control step and a moving mean; a close-up of U at every
    step, its axis at least :data:`~quadbench.report.style.CLOSEUP_FLOOR` of the input's
    range (so round-off reads as flat). Bottom: the disturbance force applied. On a
    narrower box the four columns become two, then one.
    """
    run = res.runs[("ideal", scn, c)]
    inp = res.inputs[(scn, c)]
    col = hex_color(c)
    P = Panels()
    data: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    groups: dict[str, list[int]] = {"state": [], "error": [], "input": [], "zoom": []}
    t = run.t
    first: tuple[str, str] | None = None

    def time_axis(group: str, label: str) -> tuple[str, str]:
        nonlocal first
        xa: dict[str, Any] = {"matches": first[0]} if first is not None else {}
        ax = P.axis(x=xa, y={"title": {"text": label}})
        first = first or ax
        groups[group].append(len(P.axes) - 1)
        return ax

    window_ms = 1000 * inp.window
    slow_s = filter_seconds(inp.t)
    heads = {"state": "position and heading vs reference (Figs. 2, 5)",
             "error": "tracking error e = reference − actual (Figs. 3, 6)",
             "input": "inputs U1–U4; band = min–max of every 1 ms step (Figs. 4, 7)",
             "zoom": "1 ms steps − mean"}
    for i, panel in enumerate(STATE_PANELS):
        name = panel[0]
        actual, ref = state_signal(run, panel)
        both, unit = prefixed(np.concatenate([actual, ref]), panel[1])
        actual, ref = both[:actual.size], both[actual.size:]
        ax = time_axis("state", f"{name} [{unit}]")
        data.append(_line(store, ax, t, actual, c, controller=c, color=col, unit=unit,
                          legend="actual", show=i == 0, hover=f"{c} {name}",
                          columns=SHEET_COLUMNS))
        data.append(_line(store, ax, t, ref, str(REFERENCE["label"]), controller=None,
                          color=str(REFERENCE["color"]), unit=unit,
                          width=float(REFERENCE["width"]), dash=str(REFERENCE["dash"]),
                          legend="reference", show=i == 0, hover=f"reference {name}",
                          columns=SHEET_COLUMNS))
    for i, panel in enumerate(ERROR_PANELS):
        name = panel[0]
        err, unit = prefixed(error_signal(run, panel), panel[1])
        ax = time_axis("error", f"{name} [{unit}]")
        data.append(_line(store, ax, t, err, "error", controller=c, color=col, unit=unit,
                          legend="error", show=i == 0, hover=f"{c} {name}",
                          columns=SHEET_COLUMNS))
        shapes.append(_hline(ax, 0.0, color="#999", dash="dot"))
    band = _rgba(col, 0.25)
    edge = _rgba(col, 0.45)
    slow_all = filtered_mean(inp.t, inp.mean)
    for i, (name, unit0) in enumerate(INPUT_PANELS):
        vals, unit = prefixed(np.concatenate([inp.low[:, i], inp.high[:, i], inp.mean[:, i],
                                              slow_all[:, i]]), unit0)
        lo_v, hi_v, mean_v, slow_v = np.split(vals, 4)
        ax = time_axis("input", f"{name} [{unit}]")
        # one polygon: the minima forward, the maxima back; its edges are drawn (thin):
        # where U does not chatter the band is a line. Hovering a vertex gives its value.
        i_lo = minmax_indices(inp.t, lo_v, SHEET_COLUMNS)
        i_hi = minmax_indices(inp.t, hi_v, SHEET_COLUMNS)[::-1]
        data.append({
            "type": "scatter", "mode": "lines",
            "x": store.ref(np.concatenate([inp.t[i_lo], inp.t[i_hi]])),
            "y": store.ref(np.concatenate([lo_v[i_lo], hi_v[i_hi]])),
            "xaxis": ax[0], "yaxis": ax[1], "name": "min–max band", "legendgroup": "band",
            "showlegend": i == 0, "fill": "toself", "fillcolor": band, "hoveron": "points",
            "line": {"color": edge, "width": 0.6}, "meta": {"controller": c},
            "hovertemplate": f"{c} {name} min or max of a {window_ms:.0f} ms window: "
                             f"%{{y:.4g}} {unit}<br>t = %{{x:.4g}} s<extra></extra>"})
        data.append(_line(store, ax, inp.t, mean_v, f"{window_ms:.0f} ms mean",
                          controller=c, color=_rgba(col, 0.8), unit=unit, width=0.9,
                          legend="mean", show=i == 0, hover=f"{c} {name} {window_ms:.0f} ms mean",
                          columns=SHEET_COLUMNS))
        data.append(_line(store, ax, inp.t, slow_v, f"{slow_s:.2g} s moving mean",
                          controller=c, color=darker(col), unit=unit, width=1.6,
                          legend="slow", show=i == 0,
                          hover=f"{c} {name} {slow_s:.2g} s mean", columns=SHEET_COLUMNS))
    if inp.zoom_t.size:
        for i, (name, unit0) in enumerate(INPUT_PANELS):
            dev0 = inp.zoom_u[:, i] - inp.zoom_u[:, i].mean()
            half0 = closeup_halfspan(dev0, float(inp.high[:, i].max() - inp.low[:, i].min()))
            scaled, dunit = prefixed(np.append(dev0, half0), unit0)
            dev, half = scaled[:-1], float(scaled[-1])
            zx = P.axis(x={"nticks": 3}, y={"title": {"text": f"Δ{name} [{dunit}]"},
                                            "range": [-half, half]})
            groups["zoom"].append(len(P.axes) - 1)
            # the switching, not the level: each step minus the close-up's mean
            data.append(_line(store, zx, inp.zoom_t, dev,
                              f"1 ms steps − mean<br>(axis ≥ {100 * CLOSEUP_FLOOR:g} % of "
                              "U's range)", controller=c, color=col, unit=dunit, width=1.0,
                              shape="hv", legend="step", show=i == 0, hover=f"{c} Δ{name}"))
    force_i = len(P.axes)
    xa: dict[str, Any] = {"matches": first[0]} if first is not None else {}
    fax = P.axis(x=xa, y={"title": {"text": "F [N]"}})
    force = applied_force(run)
    same = np.array_equal(force[:, 0], force[:, 1]) and np.array_equal(force[:, 0], force[:, 2])
    names = ("F_x = F_y = F_z",) if same else ("F_x", "F_y", "F_z")
    for j, fname in enumerate(names):
        data.append(_line(store, fax, t, force[:, j], "force" if same else f"force {fname}",
                          controller=None, color=("#444", "#a05", "#05a")[j], unit="N",
                          legend="force", show=True, hover=fname, columns=SPAN_COLUMNS))
    scale = float(run.config.get("disturbance_scale", 0.0))
    ftitle = ("applied disturbance force: none (F = 0)" if scn == "paper-nominal" else
              f"applied disturbance force F_x = F_y = F_z, world frame: {ramp_text(scale)}"
              if same else f"applied disturbance force, world frame: {ramp_text(scale)}")
    status = (f"stayed in the {TUBE}" if run.ok else
              f"left the {TUBE} at t = {fmt(run.collapse_time, 4)} s")
    what = "without disturbance" if scn == "paper-nominal" else \
        f"with the paper's ramp at scale {scale:g}"
    title = (f"<b>{c}</b> {what}: paper model, ideal actuators; {status}, "
             f"position RMSE {fmt(run.metrics['rmse_pos'])} m")
    order = ("state", "error", "input", "zoom")
    weights = {"state": 1.0, "error": 1.0, "input": 1.0, "zoom": 0.55}
    present = [g for g in order if groups[g]]

    def build(cls: str) -> dict[str, Any]:
        per_row = {"wide": 4, "medium": 2, "narrow": 1}[cls]
        ml, mr, hgap = (64.0, 20.0, 78.0) if cls != "narrow" else (62.0, 16.0, 0.0)
        panel_h = {"wide": 116.0, "medium": 112.0, "narrow": 104.0}[cls]
        width = CLASSES[cls] - ml - mr
        blocks = [present[k:k + per_row] for k in range(0, len(present), per_row)]
        notes: list[dict[str, Any]] = []
        x_over: dict[int, dict[str, Any]] = {}
        head_lines: list[int] = []
        place = Place(width)
        for b, block in enumerate(blocks):
            w = np.array([weights[g] for g in block])
            col_w = w / w.sum() * (width - hgap * (len(block) - 1))
            lines = 1
            for g, cw in zip(block, col_w, strict=True):
                # a panel title may run over the gap to the next column, not into it
                text, n = wrap(heads[g], cw + (hgap if g != block[-1] else mr) - 8.0,
                               HEAD_SIZE)
                lines = max(lines, n)
                notes.append(_title(_names(groups[g][0]), text))
            head_lines.append(lines)
            if b > 0:
                below = XTITLE_PX if "zoom" in blocks[b - 1] else TICKS_PX
                place.gap(below + _lines_px(lines, HEAD_SIZE) + 8.0)
            place.rows([[groups[g][r] for g in block] for r in range(4)], list(w), panel_h,
                       hgap, 12.0)
            for g in block:
                for k in groups[g]:
                    shown = k == groups[g][-1]  # tick labels under a column's last panel
                    x_over[k] = {"showticklabels": shown,
                                 "title": {"text": "t [s]"} if shown and g == "zoom"
                                 else None}
        # the force panel: under the state, error and input columns on a wide box, across
        # the box otherwise
        cols = [g for g in blocks[-1] if g != "zoom"] if cls == "wide" else blocks[-1]
        w = np.array([weights[g] for g in blocks[-1]])
        col_w = w / w.sum() * (width - hgap * (len(blocks[-1]) - 1))
        span = sum(cw + hgap for g, cw in zip(blocks[-1], col_w, strict=True) if g in cols)
        fhead, fl = wrap(ftitle, span - 8.0 if cls == "wide" else width + mr - 8.0,
                         HEAD_SIZE)
        below = XTITLE_PX if "zoom" in blocks[-1] and cls != "wide" else TICKS_PX
        place.gap(below + _lines_px(fl, HEAD_SIZE) + 8.0)
        if cls == "wide":
            place.rows([[force_i if g in cols else None for g in blocks[-1]]], list(w), 88.0,
                       hgap, 0.0)
        else:
            place.rows([[force_i]], None, 88.0, 0.0, 0.0)
        x_over[force_i] = {"showticklabels": True, "title": {"text": "t [s]"}}
        notes.append(_title(fax, fhead))
        top, text, legend_top = _frame(cls, title, data, margin_l=ml, margin_r=mr,
                                       head_lines=head_lines[0])
        return _layout(cls, P, place, data=data, store=store, title=text, top=top,
                       legend_top=legend_top,
                       annotations=notes, shapes=shapes, margin_l=ml, margin_r=mr,
                       margin_b=XTITLE_PX + 4.0, x_over=x_over)

    return _spec(data, build)


def _names(k: int) -> tuple[str, str]:
    """Trace names of axis pair ``k`` (0-based)."""
    s = "" if k == 0 else str(k + 1)
    return f"x{s}", f"y{s}"


# -- comparison of every controller -------------------------------------------------------
def breaking_bars(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Plot the two breaking scales per controller and setting, and the feasibility bound.

    Per controller two bars: where the run first leaves the 2 m tube ("tube exit") and
    where it loses control (leaves the ``LOSS_RADIUS`` tube, when ``res.loss`` has it),
    each with its own bisection bracket as whiskers; above the tube-exit bar a line with
    end marks spans its range over the collapse radii (``style.RADII_TEXT``). The
    feasibility bound (red dashes) is what the loss-of-control bars compare with. Never
    both in one bar.
    """
    loss_radius = LOSS_RADIUS
    loss_all: dict[tuple[str, str], Any] = res.loss
    names = sorted(res.controllers, key=lambda c: res.breaking[("ideal", c)].scale)
    P = Panels()
    data: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    labels: list[tuple[tuple[str, str], str, float]] = []
    pos = {c: float(i) for i, c in enumerate(names)}
    tube_y, loss_y, range_y = 0.19, -0.19, 0.43
    has_loss = any(k[1] in names for k in loss_all)
    for setting in SETTINGS:
        bound = res.feasibility[setting]["s_max"]
        track = res.tracking.get(setting)
        ends = [bound]
        for c in names:
            ends += [v for v in res.breaking_range(setting, c) if math.isfinite(v)]
            lb = loss_all.get((setting, c))
            if lb is not None:
                ends += [v for v in lb.bracket if math.isfinite(v)]
        ax = P.axis(x={"range": [0, 1.1 * max(ends)]},
                    y={"tickmode": "array", "tickvals": [pos[c] for c in names],
                       "ticktext": names, "range": [-0.7, len(names) - 0.4],
                       "showgrid": False, "zeroline": False})
        for c in names:
            b = res.breaking[(setting, c)]
            lo, hi = res.breaking_range(setting, c)
            col = hex_color(c)
            kinds = [("tube", b, tube_y, f"tube exit ({TUBE})")]
            lb = loss_all.get((setting, c))
            if lb is not None:
                kinds.append(("loss", lb, loss_y, f"loss of control ({loss_radius:g} m tube)"))
            for kind, bp, dy, label in kinds:
                finite = math.isfinite(bp.scale)
                b_lo, b_hi = bp.bracket
                ratio = f"; {fmt(bp.scale / bound, 3)}× the feasibility bound" \
                    if kind == "loss" else ""
                data.append({
                    "type": "bar", "orientation": "h", "x": [bp.scale if finite else None],
                    "y": [pos[c] + dy], "width": [0.34], "xaxis": ax[0], "yaxis": ax[1],
                    "name": label, "legendgroup": kind, "showlegend": False,
                    "marker": ({"color": col} if kind == "tube" else
                               {"color": "#fff", "line": {"color": col, "width": 1.5},
                                "pattern": {"shape": "/", "fgcolor": col, "size": 6,
                                            "solidity": 0.35}}),
                    "meta": {"controller": c},
                    "error_x": {"type": "data", "symmetric": False,
                                "array": [b_hi - bp.scale if finite and math.isfinite(b_hi)
                                          else 0],
                                "arrayminus": [bp.scale - b_lo if finite else 0],
                                "color": "#222", "thickness": 1.2, "width": 3},
                    "hovertemplate": (f"{c}, {setting}: {label} at scale {fmt(bp.scale, 4)} "
                                      f"(bisection bracket {fmt(b_lo, 4)}–{fmt(b_hi, 4)}); "
                                      f"{fmt(9 * bp.scale, 3)} N per axis{ratio}"
                                      "<extra></extra>"),
                })
            if math.isfinite(lo) and math.isfinite(hi):
                data.append({
                    "type": "scatter", "mode": "lines+markers", "x": [lo, hi],
                    "y": [pos[c] + range_y] * 2, "xaxis": ax[0], "yaxis": ax[1],
                    "name": f"tube exit: range over collapse radii {RADII_TEXT}",
                    "legendgroup": "range", "showlegend": False,
                    "line": {"color": "#555", "width": 1.0},
                    "marker": {"symbol": "line-ns-open", "size": 7, "color": "#555"},
                    "meta": {"controller": c},
                    "hovertemplate": (f"{c}, {setting}: tube exit over collapse radii "
                                      f"{RADII_TEXT}: {fmt(lo, 4)}–{fmt(hi, 4)}<extra></extra>")})
        shapes.append(_vline(ax, bound, color="#c00", dash="dash", width=1.5))
        if track is not None and math.isfinite(track) and abs(track - bound) > 1e-4 * bound:
            shapes.append(_vline(ax, track, color="#c00", dash="dot", width=1.0))
        tilt = math.degrees(setting_tilt(setting))
        labels.append((ax, f"{setting} setting ({SETTINGS[setting]['plant']} plant, "
                           f"{SETTINGS[setting]['actuators']} actuators, cone {tilt:.0f}°)",
                       bound))
    keys = [_key(f"tube exit ({TUBE})", "#777", mode="markers",
                 marker={"symbol": "square", "size": 11, "color": "#777"}, legend="tube")]
    if has_loss:
        keys.append(_key(f"loss of control ({loss_radius:g} m tube)", "#777", mode="markers",
                         marker={"symbol": "square-open", "size": 11, "color": "#777",
                                 "line": {"width": 1.5}}, legend="loss"))
    keys += [_key(f"tube exit over collapse<br>radii {RADII_TEXT}", "#555", mode="lines+markers",
                  marker={"symbol": "line-ns-open", "size": 7, "color": "#555"},
                  width=1.0, legend="range"),
             _key("feasibility bound", "#c00", dash="dash", width=1.5, legend="bound")]
    for k in keys:
        k.update({"xaxis": "x", "yaxis": "y"})
    data += keys
    title = ("Breaking scales of the growing ramp per law: where the run leaves the "
             f"{TUBE}" + (f" and where it loses control ({loss_radius:g} m)" if has_loss
                          else "") + "; whiskers = bisection brackets; red dashes = the "
             "feasibility bound, the largest constant force that can be held" +
             (" (to compare with loss of control)" if has_loss else ""))
    n = len(names)

    def build(cls: str) -> dict[str, Any]:
        ml, mr = 84.0, 20.0
        width = CLASSES[cls] - ml - mr
        side = cls != "narrow"
        hgap = 40.0
        pitch = 44.0 if has_loss else 30.0
        panel_h = pitch * (n + 0.3)
        notes: list[dict[str, Any]] = []
        place = Place(width)
        heads = []
        for _ax, text, _bound in labels:
            room = (width - hgap) / 2 + hgap - 6 if side else width + mr - 6
            heads.append(wrap(text, room, HEAD_SIZE))
        head_lines = max(h[1] for h in heads)
        xtitle, xl = wrap("scale S [-] (force per axis = 9 S N)",
                          (width - hgap) / 2 if side else width, 12.0)
        x_over = {i: {"title": {"text": xtitle}} for i in range(len(labels))}
        bound_lines = 1
        if side:
            place.rows([[0, 1]], None, panel_h, hgap, 0.0)
        else:
            place.rows([[0]], None, panel_h, 0.0, 0.0)
            place.gap(XTITLE_PX + _lines_px(xl - 1, 12.0) + _lines_px(head_lines
                                                                       + bound_lines, 12.0)
                      + 8.0)
            place.rows([[1]], None, panel_h, 0.0, 0.0)
        for (ax, _t, bound), (text, _n) in zip(labels, heads, strict=True):
            notes.append({**_title(ax, text), "yshift": _lines_px(bound_lines, 11.0) + 2})
            notes.append({"text": f"feasibility bound {bound:.4f}", "xref": ax[0],
                          "yref": f"{ax[1]} domain", "x": bound, "y": 1.0, "xanchor": "right",
                          "yanchor": "bottom", "showarrow": False,
                          "font": {"color": "#c00", "size": 11}})
        top, text, legend_top = _frame(cls, title, data, margin_l=ml, margin_r=mr,
                                       head_lines=head_lines + bound_lines)
        return _layout(cls, P, place, data=data, store=store, title=text, top=top,
                       legend_top=legend_top,
                       annotations=notes, shapes=shapes, margin_l=ml, margin_r=mr,
                       margin_b=XTITLE_PX + _lines_px(xl - 1, 12.0) + 4.0, x_over=x_over,
                       y_over={1: {"showticklabels": not side}})

    return _spec(data, build)


def _multiple_cols(n: int, cls: str) -> int:
    if cls == "wide":
        return 5 if n > 8 else 4 if n > 4 else max(n, 1)
    if cls == "medium":
        return 3 if n > 4 else 2 if n > 1 else 1
    return 2 if n > 1 else 1


def _multiples_layout(cls: str, store: DataStore, P: Panels, names: Sequence[str],
                      data: list[dict[str, Any]],
                      title: str, ytitle: str, panel_h: float,
                      shapes: list[dict[str, Any]], xtitle: str,
                      extra: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """Small multiples, one panel per controller, in as many columns as the box allows."""
    n = len(names)
    cols = _multiple_cols(n, cls)
    ml, mr, hgap = 64.0, 20.0, 26.0
    width = CLASSES[cls] - ml - mr
    place = Place(width)
    place.rows(_grid(n, cols), None, panel_h, hgap, _lines_px(1, HEAD_SIZE) + 12.0)
    x_over = {k: {"showticklabels": _lowest(k, n, cols),
                  "title": {"text": xtitle} if _lowest(k, n, cols) else None}
              for k in range(n)}
    y_over = {k: {"showticklabels": k % cols == 0,
                  "title": {"text": ytitle} if k % cols == 0 else None} for k in range(n)}
    # the panels over an empty cell of the last row carry tick labels and an axis title:
    # the titles of that row's panels sit beside them, never under them
    notes = [_title(_names(k), c) for k, c in enumerate(names)] + list(extra)
    top, text, legend_top = _frame(cls, title, data, margin_l=ml, margin_r=mr)
    return _layout(cls, P, place, data=data, store=store, title=text, top=top,
                       legend_top=legend_top,
                   annotations=notes, shapes=shapes, margin_l=ml, margin_r=mr,
                   margin_b=XTITLE_PX + 4.0, x_over=x_over, y_over=y_over)


def rmse_scale(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Position RMSE against the ramp scale, one panel per controller, both settings.

    A run that left the tube is drawn as a × at its RMSE until it left (the run stopped
    there, so its RMSE is over a shorter time and not comparable with the others): the
    legend says so, and no mark sits at a height that is not an RMSE.
    """
    names = list(res.controllers)
    P = Panels()
    bounds = {s: res.feasibility[s]["s_max"] for s in SETTINGS}
    right = 1.3 * max(bounds.values())
    pts_all = {(s, c): res.rmse_vs_scale(s, c) for s in SETTINGS for c in names}
    positive = [v for pts in pts_all.values() for _, _, v in pts if v > 0 and math.isfinite(v)]
    low = 0.5 * min(positive) if positive else 1e-3
    high = 2.0 * max(positive + [COLLAPSE_RADIUS])
    data: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    first: tuple[str, str] | None = None
    for k, c in enumerate(names):
        xa: dict[str, Any] = {"range": [0, right], "nticks": 4}
        ya: dict[str, Any] = {"type": "log", "dtick": 1,
                              "range": [math.log10(low), math.log10(high)]}
        if first is not None:
            xa["matches"] = first[0]
            ya["matches"] = first[1]
        ax = P.axis(x=xa, y=ya)
        first = first or ax
        for setting, dash in (("ideal", "solid"), ("physical", "dash")):
            pts = pts_all[(setting, c)]
            held = [(s, v) for s, failed, v in pts if not failed and v > 0]
            if held:
                xs, ys = zip(*held, strict=True)
                tr = _line(store, ax, xs, ys, f"{setting} setting, in tube", controller=c,
                           color=hex_color(c), unit="m", dash=dash, legend=setting,
                           show=k == 0, hover=f"{c}, {setting}, in the tube: RMSE", tunit="",
                           tname="scale")
                tr["mode"] = "lines+markers"
                tr["marker"] = {"size": 4 if setting == "ideal" else 6,
                                "symbol": "circle" if setting == "ideal" else "square-open"}
                data.append(tr)
            out = [(s, v) for s, failed, v in pts if failed and v > 0]
            if out:
                xs, ys = zip(*out, strict=True)
                data.append({
                    "type": "scatter", "mode": "markers", "x": store.ref(xs),
                    "y": store.ref(ys), "xaxis": ax[0], "yaxis": ax[1],
                    "name": f"{setting}: left the tube (RMSE until then)"
                            + (" ×" if setting == "ideal" else " +"),
                    "legendgroup": f"out-{setting}", "showlegend": k == 0,
                    "marker": {"symbol": "x-thin-open" if setting == "ideal" else
                               "cross-thin-open", "size": 7,
                               "color": hex_color(c), "line": {"width": 1.4,
                                                               "color": hex_color(c)}},
                    "meta": {"controller": c},
                    "hovertemplate": (f"{c}, {setting}: left the {TUBE} at scale %{{x:.4g}}; "
                                      "RMSE until it left %{y:.4g} m<extra></extra>")})
        for setting, dash in (("ideal", "dash"), ("physical", "dot")):
            shapes.append(_vline(ax, bounds[setting], color="#c00", dash=dash, width=1.0))
    title = ("Position RMSE against the ramp scale (× = a run that left the tube, at its RMSE "
             f"until then); red: feasibility bounds {bounds['ideal']:.3f} (ideal, dashes), "
             f"{bounds['physical']:.3f} (physical, dots)")
    spec_data = data

    def build(cls: str) -> dict[str, Any]:
        return _multiples_layout(cls, store, P, names, spec_data, title, "position RMSE [m], log",
                                 170.0 if cls != "narrow" else 150.0, shapes,
                                 "ramp scale S [-]")

    return _spec(data, build)


def _norm_error(run: Any) -> np.ndarray:
    from ..layout import R_P, X_X, X_Y, X_Z

    e = run.ref[:, R_P:R_P + 3] - run.x[:, [X_X, X_Y, X_Z]]
    return np.sqrt(np.sum(e * e, axis=1))


def _time_multiples(store: DataStore, res: PaperResults, setting: str, what: str) \
        -> dict[str, Any]:
    names = list(res.controllers)
    P = Panels()
    data: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    first: tuple[str, str] | None = None
    log = what == "error"
    unit = "m" if log else "deg"
    label = "‖e_pos‖ [m], log" if log else "real tilt [deg]"
    cone = math.degrees(setting_tilt(setting))
    for k, c in enumerate(names):
        xa: dict[str, Any] = {"nticks": 4}
        ya: dict[str, Any] = {"type": "log" if log else "linear"}
        if first is not None:
            xa["matches"] = first[0]
            ya["matches"] = first[1]
        ax = P.axis(x=xa, y=ya)
        first = first or ax
        for scn, color, width in (("paper-nominal", NO_DISTURBANCE, 1.0),
                                  ("paper-ramp", hex_color(c), 1.3)):
            run = res.runs[(setting, scn, c)]
            y = _norm_error(run) if log else tilt_deg(run)
            if log:
                y = np.maximum(y, 1e-9)
            data.append(_line(store, ax, run.t, y,
                              "no disturbance" if scn == "paper-nominal" else
                              f"ramp at scale {RAMP_SCALE:g}", controller=c, color=color,
                              unit=unit, width=width, legend=scn, show=k == 0,
                              hover=f"{c} {'‖e‖' if log else 'tilt'}",
                              columns=MULTIPLE_COLUMNS))
        if not log:
            shapes.append(_hline(ax, cone, color="#c00", dash="dash"))
    what_text = ("Position error norm" if log else "Real tilt acos(cos φ cos θ)")
    extra = "" if log else f"; red dashes: the {cone:.0f}° cone"
    title = (f"{what_text}, {setting} setting: grey without disturbance, colour with the "
             f"{ramp_text(RAMP_SCALE)}{extra}")

    def build(cls: str) -> dict[str, Any]:
        return _multiples_layout(cls, store, P, names, data, title, label,
                                 130.0 if cls != "narrow" else 120.0, shapes, "t [s]")

    return _spec(data, build)


def error_multiples(store: DataStore, res: PaperResults, setting: str) -> dict[str, Any]:
    """Small multiples of the position error norm (log axis: errors span four decades)."""
    return _time_multiples(store, res, setting, "error")


def tilt_multiples(store: DataStore, res: PaperResults, setting: str) -> dict[str, Any]:
    """Small multiples of the real tilt [deg] with the setting's tilt cone."""
    return _time_multiples(store, res, setting, "tilt")


# -- the frequency content of the inputs ----------------------------------------------------
def input_spectra(store: DataStore, res: PaperResults, channel: int = 1) -> dict[str, Any]:
    """Amplitude spectrum of one input (U2 by default) per law, both paper scenarios.

    From ``res.inputs[(scenario, c)].freq`` and ``.amp`` (one-sided amplitude at the full
    1 kHz control rate, ideal setting), log-log, one panel per scenario with one line per
    law of :data:`FIGURE_SET` (the legend toggles them). The 0 Hz bin (the mean, removed)
    is left out; an amplitude of exactly 0 cannot be drawn on a log axis and leaves a gap.
    """
    name, unit = INPUT_PANELS[channel]
    P = Panels()
    data: list[dict[str, Any]] = []
    scns = [s for s in ("paper-nominal", "paper-ramp")
            if any(k[0] == s and v.freq.size
                   for k, v in res.inputs.items())]
    laws = [c for c in res.controllers if c in FIGURE_SET]
    first: tuple[str, str] | None = None
    heads = []
    for j, scn in enumerate(scns):
        ya: dict[str, Any] = {"type": "log", "exponentformat": "power", "dtick": 2}
        xa: dict[str, Any] = {"type": "log", "dtick": 1}
        if first is not None:
            xa["matches"] = first[0]
            ya["matches"] = first[1]
        ax = P.axis(x=xa, y=ya)
        first = first or ax
        for c in laws:
            tr = res.inputs.get((scn, c))
            if tr is None or not tr.freq.size:
                continue
            freq = tr.freq
            f = np.asarray(freq, dtype=float)
            a = np.asarray(tr.amp, dtype=float)[:, channel]
            keep = f > 0
            amp = np.where(a[keep] > 0, a[keep], np.nan)
            data.append(_line(store, ax, f[keep], amp, c, controller=c, color=hex_color(c),
                              unit=unit, width=1.1, legend=c, show=j == 0,
                              hover=f"{c} {name} amplitude", tunit="Hz", tname="f",
                              columns=SHEET_COLUMNS, log_x=True))
        heads.append((ax, SCENARIO_TEXT[scn] if scn == "paper-nominal" else
                      f"with the {ramp_text(RAMP_SCALE)}"))
    title = (f"Frequency content of {name} at the full 1 kHz control rate, ideal setting: "
             "amplitude spectrum per law (log-log)")
    ytitle = f"{name} amplitude [{unit}], log"

    def build(cls: str) -> dict[str, Any]:
        ml, mr = 64.0, 20.0
        width = CLASSES[cls] - ml - mr
        side = cls != "narrow" and len(scns) > 1
        hgap = 30.0
        place = Place(width)
        notes = []
        texts = [wrap(h, (width - hgap) / 2 + hgap - 6 if side else width + mr - 6,
                      HEAD_SIZE) for _, h in heads]
        lines = max([n for _, n in texts] + [1])
        k = len(scns)
        if side:
            place.rows([list(range(k))], None, 260.0, hgap, 0.0)
        else:
            for i in range(k):
                if i:
                    place.gap(XTITLE_PX + _lines_px(lines, HEAD_SIZE) + 8.0)
                place.rows([[i]], None, 230.0, 0.0, 0.0)
        for (ax, _h), (text, _n) in zip(heads, texts, strict=True):
            notes.append(_title(ax, text))
        x_over = {i: {"title": {"text": "frequency [Hz], log"}} for i in range(k)}
        y_over = {i: {"title": {"text": ytitle} if (i == 0 or not side) else None,
                      "showticklabels": i == 0 or not side} for i in range(k)}
        top, text, legend_top = _frame(cls, title, data, margin_l=ml, margin_r=mr,
                                       head_lines=lines)
        return _layout(cls, P, place, data=data, store=store, title=text, top=top,
                       legend_top=legend_top,
                       annotations=notes, margin_l=ml, margin_r=mr, margin_b=XTITLE_PX + 4,
                       x_over=x_over, y_over=y_over)

    return _spec(data, build)


# -- the paper's literal scenario ---------------------------------------------------------
LITERAL_WINDOW = (9.8, 11.0)
"""Time window of the literal-ramp figure [s]: the onset at 10 s and every collapse."""
LITERAL_FROM = 9.5
"""The literal figure's data start here [s]: the window and a little before it."""


def literal_onset(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Plot the first second after the onset of the 9 N ramp: force, error, tilt, thrust."""
    p = QuadParams.paper()
    settings = [s for s in SETTINGS if any(k[0] == s for k in res.literal)]
    P = Panels()
    data: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    shown = [c for c in res.controllers if c in FIGURE_SET]
    first: tuple[str, str] | None = None
    rows = (("F [N]", "N"), ("‖e_pos‖ [m]", "m"), ("real tilt [deg]", "deg"), ("U1 [N]", "N"))
    ends = [r.collapse_time for r in res.literal.values() if r.collapse_time is not None]
    window = [LITERAL_WINDOW[0], min(LITERAL_WINDOW[1], max(ends, default=11.0) + 0.15)]
    heads = []
    for setting in settings:
        bound = res.feasibility[setting]["s_max"]
        t_bound = 10.0 + bound  # the ramp grows 9 N/s, so the scale s is reached at 10 + s
        axes = []
        for label, _unit in rows:
            xa: dict[str, Any] = {"range": window}
            if first is not None:
                xa["matches"] = first[0]
            ax = P.axis(x=xa, y={"title": {"text": label}})
            first = first or ax
            axes.append(ax)
            shapes.append(_vline(ax, t_bound, color="#c00", dash="dash"))
        any_run = next(r for (s, _c), r in res.literal.items() if s == setting)
        sel = any_run.t >= LITERAL_FROM
        force = applied_force(any_run)
        data.append(_line(store, axes[0], any_run.t[sel], force[sel, 0], "force F",
                          controller=None, color="#444", unit="N", legend="force",
                          show=setting == settings[0], hover="F_x = F_y = F_z"))
        shapes.append(_hline(axes[0], 9 * bound, color="#c00", dash="dot"))
        shapes.append(_hline(axes[1], COLLAPSE_RADIUS, color="#555", dash="dot"))
        shapes.append(_hline(axes[2], math.degrees(setting_tilt(setting)), color="#555",
                             dash="dot"))
        shapes.append(_hline(axes[3], p.m * p.g, color="#555", dash="dot"))
        for c in res.controllers:
            r = res.literal.get((setting, c))
            if r is None:
                continue
            vis: bool | str = True if c in shown else "legendonly"
            col = hex_color(c)
            sel = r.t >= LITERAL_FROM
            for ax, y, unit, what in ((axes[1], _norm_error(r), "m", "‖e‖"),
                                      (axes[2], tilt_deg(r), "deg", "tilt"),
                                      (axes[3], r.u[:, 0], "N", "U1")):
                data.append(_line(store, ax, r.t[sel], y[sel], c, controller=c, color=col,
                                  unit=unit, legend=c,
                                  show=setting == settings[0] and ax is axes[1],
                                  visible=vis, hover=f"{c} {what}", columns=LITERAL_COLUMNS))
        heads.append((axes[0], f"{setting}: F passes {9 * bound:.2f} N (the bound) at "
                               f"{t_bound:.2f} s"))
    title = (f"The paper's literal ramp (scale {LITERAL_SCALE:g}: 9 N/s per axis from t = 10 s, "
             "capped at 9 N) after its onset")
    per = len(rows)

    def build(cls: str) -> dict[str, Any]:
        narrow = cls == "narrow"
        ml, mr = 62.0, 14.0
        right = 0.0 if narrow else 104.0  # one legend entry per line at the right
        width = CLASSES[cls] - ml - mr - right
        hgap = 66.0
        place = Place(width)
        k = len(settings)
        if narrow:
            texts = [wrap(h, width + mr - 6, HEAD_SIZE) for _, h in heads]
        else:
            texts = [wrap(h, (width - hgap * (k - 1)) / k + (hgap if j < k - 1 else mr) - 6,
                          HEAD_SIZE) for j, (_, h) in enumerate(heads)]
        lines = max(n for _, n in texts)
        x_over: dict[int, dict[str, Any]] = {}
        if narrow:
            for j in range(k):
                if j:
                    place.gap(XTITLE_PX + _lines_px(lines, HEAD_SIZE) + 8.0)
                place.rows([[j * per + i] for i in range(per)], None, 110.0, 0.0, 12.0)
        else:
            place.rows([[j * per + i for j in range(k)] for i in range(per)], None, 128.0,
                       hgap, 12.0)
        for j in range(k):
            for i in range(per):
                x_over[j * per + i] = {"showticklabels": i == per - 1,
                                       "title": {"text": "t [s]"} if i == per - 1 else None}
        notes = [_title(ax, text) for (ax, _h), (text, _n) in zip(heads, texts, strict=True)]
        top, text, legend_top = _frame(cls, title, data, margin_l=ml, margin_r=mr + right,
                                       head_lines=lines, right_legend=right)
        return _layout(cls, P, place, data=data, store=store, title=text, top=top,
                       legend_top=legend_top,
                       annotations=notes, shapes=shapes, margin_l=ml, margin_r=mr,
                       margin_b=XTITLE_PX + 4.0, right_legend=right, x_over=x_over)

    return _spec(data, build)


# -- fair comparison ----------------------------------------------------------------------
def fair_bars(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Default vs tuned: objective, ramp RMSE, breaking scale and closed-loop damping."""
    from ..experiments.damping import LOW_DAMPING

    rows = [r for r in res.fair if r.tuned_gains is not None]
    names = [r.controller for r in rows]
    P = Panels()
    data: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    ramp = "rmse_pos ideal paper-ramp"

    def zeta(d: Any) -> float | None:
        return None if d is None or d.zeta is None else float(d.zeta)

    panels: tuple[tuple[str, list[tuple[float | None, float | None]]], ...] = (
        ("tuning objective [-]", [(r.default_objective, r.tuned_objective) for r in rows]),
        ("ramp RMSE, ideal [m]", [r.metrics[ramp] for r in rows]),
        ("breaking scale, ideal [-]", [r.metrics["breaking scale ideal"] for r in rows]),
        ("min damping ratio ζ [-]", [(zeta(r.damping[0]), zeta(r.damping[1])) for r in rows]),
    )
    for j, (label, pairs) in enumerate(panels):
        vals = [v for pair in pairs for v in pair if v is not None and v > 0]
        log = bool(vals) and max(vals) / min(vals) > 100.0
        ax = P.axis(x={"type": "category"},
                    y={"type": "log" if log else "linear",
                       "title": {"text": label + (", log" if log else "")}})
        for k, (c, (d, t)) in enumerate(zip(names, pairs, strict=True)):
            for which, v, colr in (("default", d, "#b0b0b0"), ("tuned", t, hex_color(c))):
                data.append({"type": "bar", "x": [c], "y": [v], "xaxis": ax[0],
                             "yaxis": ax[1], "name": f"{which} gains",
                             "offsetgroup": which, "marker": {"color": colr},
                             "meta": {"controller": c}, "legendgroup": which,
                             "showlegend": j == 0 and k == 0,
                             "hovertemplate": f"{c}, {which} gains: %{{y:.4g}}<extra></extra>"})
        if j == 2:
            shapes.append(_hline(ax, res.feasibility["ideal"]["s_max"], color="#c00"))
        if j == 3:
            shapes.append(_hline(ax, LOW_DAMPING, color="#c00"))
    title = ("Default vs tuned gains: objective, ramp RMSE, breaking scale and closed-loop "
             f"damping at hover (red: feasibility bound, ζ = {LOW_DAMPING:g})")

    def build(cls: str) -> dict[str, Any]:
        cols = {"wide": 4, "medium": 2, "narrow": 1}[cls]
        ml, mr, hgap = 66.0, 20.0, 74.0
        width = CLASSES[cls] - ml - mr
        place = Place(width)
        place.rows(_grid(4, cols), None, 240.0 if cols == 4 else 200.0, hgap,
                   XTITLE_PX + 30.0)
        top, text, legend_top = _frame(cls, title, data, margin_l=ml, margin_r=mr,
                                       head_lines=0)
        lay = _layout(cls, P, place, data=data, store=store, title=text, top=top,
                      legend_top=legend_top,
                      annotations=[], shapes=shapes, margin_l=ml, margin_r=mr,
                      margin_b=XTITLE_PX + 30.0)
        lay["barmode"] = "group"
        return lay

    return _spec(data, build)
