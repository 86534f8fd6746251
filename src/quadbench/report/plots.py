"""The report's interactive figures (Plotly JSON specs built from :class:`PaperResults`).

Each function returns a spec ``{"data": [...], "layout": {...}}`` whose arrays are
references into a :class:`~quadbench.report.interactive.DataStore`. Every trace of a
controller carries ``meta.controller`` so the page can toggle that controller in every
figure; the reference is the last trace of each panel that has one, so it is drawn on top.
Angles are in degrees, every axis title carries its unit, and hover labels give values
with units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..experiments.paper import (
    COLLAPSE_RADIUS,
    FIGURE_SET,
    LITERAL_SCALE,
    RAMP_SCALE,
    SETTINGS,
    PaperResults,
    fmt,
    setting_tilt,
)
from ..params import QuadParams
from .interactive import DataStore
from .style import (
    ERROR_PANELS,
    FILTER_SECONDS,
    INPUT_PANELS,
    REFERENCE,
    STATE_PANELS,
    applied_force,
    darker,
    error_signal,
    filtered_mean,
    hex_color,
    prefixed,
    ramp_text,
    state_signal,
    tilt_deg,
)

__all__ = ["Grid", "breaking_bars", "error_multiples", "fair_bars", "literal_onset",
           "paper_sheet", "rmse_scale", "tilt_multiples"]

FONT = {"family": "DejaVu Sans, Arial, sans-serif", "size": 12, "color": "#222"}
SCENARIO_TEXT = {"paper-nominal": "without disturbance",
                 "paper-ramp": f"with the disturbance: the paper's {ramp_text(RAMP_SCALE)}"}


def _rgba(hex_c: str, alpha: float) -> str:
    return f"rgba({int(hex_c[1:3], 16)},{int(hex_c[3:5], 16)},{int(hex_c[5:7], 16)},{alpha})"


class Grid:
    """Subplot axes laid out by hand (fast, and spans are easy).

    Parameters
    ----------
    rows, cols : int
        Grid size.
    widths, heights : sequence of float or None
        Relative column widths and row heights (top row first).
    hgap, vgap : float
        Gaps between columns and rows, as fractions of the plotting area.
    """

    def __init__(self, rows: int, cols: int, widths: Sequence[float] | None = None,
                 heights: Sequence[float] | None = None, hgap: float = 0.06,
                 vgap: float = 0.07) -> None:
        w = np.asarray(widths or [1.0] * cols, dtype=float)
        h = np.asarray(heights or [1.0] * rows, dtype=float)
        w = w / w.sum() * (1.0 - hgap * (cols - 1))
        h = h / h.sum() * (1.0 - vgap * (rows - 1))
        self._x0 = np.concatenate([[0.0], np.cumsum(w + hgap)[:-1]])
        self._x1 = self._x0 + w
        top = 1.0 - np.concatenate([[0.0], np.cumsum(h + vgap)[:-1]])
        self._y1 = top
        self._y0 = top - h
        self.layout: dict[str, Any] = {}
        self.n = 0

    def axis(self, r: int, c: int, rowspan: int = 1, colspan: int = 1,
             x: dict[str, Any] | None = None, y: dict[str, Any] | None = None) -> tuple[str, str]:
        """Add an axis pair over cells (r, c)…; return its trace names (``"x3"``, ``"y3"``)."""
        self.n += 1
        k = "" if self.n == 1 else str(self.n)
        dom_x = [float(self._x0[c]), float(self._x1[c + colspan - 1])]
        dom_y = [float(self._y0[r + rowspan - 1]), float(self._y1[r])]
        common = {"showline": True, "linecolor": "#888", "mirror": False, "ticks": "outside",
                  "ticklen": 3, "gridcolor": "#e6e6e6", "zeroline": False,
                  "automargin": False,
                  # 10⁻³, never an SI prefix glued to a number (a µ next to deg is no unit)
                  "exponentformat": "power"}
        self.layout[f"xaxis{k}"] = {**common, "domain": dom_x, "anchor": f"y{k}", **(x or {})}
        self.layout[f"yaxis{k}"] = {**common, "domain": dom_y, "anchor": f"x{k}", **(y or {})}
        return f"x{k}", f"y{k}"


def _title(ax: tuple[str, str], text: str) -> dict[str, Any]:
    """Panel title above an axis pair (an annotation in the axis' domain)."""
    return {"text": text, "xref": f"{ax[0]} domain", "yref": f"{ax[1]} domain", "x": 0.0,
            "y": 1.0, "xanchor": "left", "yanchor": "bottom", "showarrow": False,
            "font": {"size": 12}}


def _layout(grid: Grid, height: int, title: str, annotations: list[dict[str, Any]],
            shapes: list[dict[str, Any]] | None = None, legend: bool = True,
            margin_l: int = 64, margin_b: int = 48, top: int | None = None,
            legend_right: int = 0) -> dict[str, Any]:
    """Return the common layout: title, then the legend in the top margin (never over data).

    ``legend_right`` > 0 puts the legend in a right margin that wide [px] instead, one
    entry per line: for legends too long for one line (one entry per controller).
    """
    top = top if top is not None else 96 if legend and not legend_right else 60
    leg: dict[str, Any] = (
        {"orientation": "v", "x": 1.0, "xanchor": "left", "xref": "paper",
         "y": 1.0, "yanchor": "top", "yref": "paper", "font": {"size": 11}}
        if legend_right else
        {"orientation": "h", "x": 0.0, "xanchor": "left", "y": 1.0 - 30.0 / height,
         "yanchor": "top", "yref": "container", "font": {"size": 11}})
    return {
        "height": height, "font": FONT, "paper_bgcolor": "#fff", "plot_bgcolor": "#fff",
        "margin": {"l": margin_l, "r": 34 + legend_right, "t": top, "b": margin_b},
        "modebar": {"orientation": "v"},  # in the right margin: never over the title
        "title": {"text": title, "x": 0.0, "xanchor": "left", "xref": "container",
                  "y": 1.0, "yanchor": "top", "yref": "container",
                  "pad": {"t": 8, "l": 8}, "font": {"size": 13}, "automargin": False},
        "showlegend": legend, "hovermode": "closest",
        "legend": {**leg, "itemclick": "toggle", "itemdoubleclick": "toggleothers"},
        "annotations": annotations, "shapes": shapes or [],
        **grid.layout,
    }


def _line(store: DataStore, ax: tuple[str, str], t: Any, y: Any, name: str, *,
          controller: str | None, color: str, unit: str, width: float = 1.3,
          dash: str = "solid", legend: str | None = None, show: bool = False,
          visible: bool | str = True, shape: str = "linear", hover: str | None = None,
          tunit: str = "s", tname: str = "t") -> dict[str, Any]:
    tr: dict[str, Any] = {
        "type": "scatter", "mode": "lines", "x": store.ref(t), "y": store.ref(y),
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


def _vline(ax: tuple[str, str], x: float, color: str = "#555", dash: str = "dash",
           width: float = 1.0) -> dict[str, Any]:
    return {"type": "line", "xref": ax[0], "yref": f"{ax[1]} domain", "x0": x, "x1": x,
            "y0": 0, "y1": 1, "line": {"color": color, "dash": dash, "width": width}}


def _hline(ax: tuple[str, str], y: float, color: str = "#555", dash: str = "dash",
           width: float = 1.0) -> dict[str, Any]:
    return {"type": "line", "xref": f"{ax[0]} domain", "yref": ax[1], "x0": 0, "x1": 1,
            "y0": y, "y1": y, "line": {"color": color, "dash": dash, "width": width}}


# -- the paper's figures, one controller at a time ---------------------------------------
def paper_sheet(store: DataStore, res: PaperResults, c: str, scn: str) -> dict[str, Any]:
    """Plot the paper's Figs. 2–7 for one controller and scenario (ideal setting), one sheet.

    Columns: x, y, z, ψ against the reference; their errors; U1–U4 as a 20 ms mean with
    the min–max band of every control step; a close-up of U at every step. Bottom row:
    the disturbance force applied.
    """
    run = res.runs[("ideal", scn, c)]
    inp = res.inputs[(scn, c)]
    col = hex_color(c)
    g = Grid(5, 4, widths=[1.0, 1.0, 1.0, 0.5], heights=[1, 1, 1, 1, 0.8], hgap=0.075,
             vgap=0.055)
    data: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    t = run.t[::2]
    first_time: tuple[str, str] | None = None

    def time_axis(r: int, cc: int, label: str, bottom: bool = False, span: int = 1) \
            -> tuple[str, str]:
        nonlocal first_time
        xa: dict[str, Any] = {"title": {"text": "t [s]"} if bottom else None,
                              "showticklabels": bottom or (r == 3 and cc > 0)}
        if first_time is not None:
            xa["matches"] = first_time[0]
        ax = g.axis(r, cc, colspan=span, x=xa, y={"title": {"text": label, "standoff": 4}})
        if first_time is None:
            first_time = ax
        return ax

    heads = ("position and heading vs reference (Figs. 2, 5)",
             "tracking error e = reference − actual (Figs. 3, 6)",
             "inputs, band = min–max of every step (Figs. 4, 7)",
             "1 ms steps − mean")
    for i, panel in enumerate(STATE_PANELS):
        name = panel[0]
        actual, ref = state_signal(run, panel)
        both, unit = prefixed(np.concatenate([actual, ref]), panel[1])
        actual, ref = both[:actual.size], both[actual.size:]
        ax = time_axis(i, 0, f"{name} [{unit}]")
        data.append(_line(store, ax, t, actual[::2], c, controller=c, color=col, unit=unit,
                          legend="actual", show=i == 0, hover=f"{c} {name}"))
        data.append(_line(store, ax, t, ref[::2], str(REFERENCE["label"]), controller=None,
                          color=str(REFERENCE["color"]), unit=unit,
                          width=float(REFERENCE["width"]), dash=str(REFERENCE["dash"]),
                          legend="reference", show=i == 0,
                          hover=f"reference {name}"))
        if i == 0:
            notes.append(_title(ax, heads[0]))
    for i, panel in enumerate(ERROR_PANELS):
        name = panel[0]
        err, unit = prefixed(error_signal(run, panel), panel[1])
        ax = time_axis(i, 1, f"{name} [{unit}]")
        data.append(_line(store, ax, t, err[::2], "error",
                          controller=c, color=col, unit=unit, legend="error", show=i == 0,
                          hover=f"{c} {name}"))
        shapes.append(_hline(ax, 0.0, color="#999", dash="dot"))
        if i == 0:
            notes.append(_title(ax, heads[1]))
    band = _rgba(col, 0.25)
    edge = _rgba(col, 0.45)
    slow_all = filtered_mean(inp.t, inp.mean)
    for i, (name, unit0) in enumerate(INPUT_PANELS):
        vals, unit = prefixed(np.concatenate([inp.low[:, i], inp.high[:, i], inp.mean[:, i],
                                              slow_all[:, i]]), unit0)
        lo_v, hi_v, mean_v, slow_v = np.split(vals, 4)
        ax = time_axis(i, 2, f"{name} [{unit}]")
        # the band's edges are drawn (thin): where U does not chatter the band is a line
        lo = _line(store, ax, inp.t, lo_v, "min–max band", controller=c, color=edge,
                   unit=unit, width=0.6, legend="band", hover=f"{c} {name} min")
        hi = _line(store, ax, inp.t, hi_v, "min–max band", controller=c, color=edge,
                   unit=unit, width=0.6, legend="band", show=i == 0, hover=f"{c} {name} max")
        hi.update({"fill": "tonexty", "fillcolor": band})
        data += [lo, hi]
        data.append(_line(store, ax, inp.t, mean_v, f"{1000 * inp.window:.0f} ms mean",
                          controller=c, color=_rgba(col, 0.8), unit=unit, width=0.9,
                          legend="mean", show=i == 0, hover=f"{c} {name} mean"))
        data.append(_line(store, ax, inp.t, slow_v, f"{FILTER_SECONDS:g} s moving mean",
                          controller=c, color=darker(col), unit=unit, width=1.6,
                          legend="slow", show=i == 0,
                          hover=f"{c} {name} {FILTER_SECONDS:g} s mean"))
        if i == 0:
            notes.append(_title(ax, heads[2]))
        if inp.zoom_t.size:
            dev, dunit = prefixed(inp.zoom_u[:, i] - inp.zoom_u[:, i].mean(), unit0)
            zx = g.axis(i, 3, x={"title": {"text": "t [s]"} if i == 3 else None, "nticks": 3,
                                 "showticklabels": i == 3},
                        y={"title": {"text": f"Δ{name} [{dunit}]", "standoff": 2}})
            # the switching, not the level: each step minus the close-up's mean
            data.append(_line(store, zx, inp.zoom_t, dev, "1 ms steps − mean",
                              controller=c, color=col, unit=dunit, width=1.0, shape="hv",
                              legend="step", show=i == 0, hover=f"{c} Δ{name}"))
            if i == 0:
                notes.append(_title(zx, heads[3]))
    fax = time_axis(4, 0, "F [N]", bottom=True, span=3)
    force = applied_force(run)[::2]
    same = np.array_equal(force[:, 0], force[:, 1]) and np.array_equal(force[:, 0], force[:, 2])
    names = ("F_x = F_y = F_z",) if same else ("F_x", "F_y", "F_z")
    for j, fname in enumerate(names):
        data.append(_line(store, fax, t, force[:, j], f"force {fname}",
                          controller=None, color=("#444", "#a05", "#05a")[j], unit="N",
                          legend="force", show=True, hover=fname))
    scale = float(run.config.get("disturbance_scale", 0.0))
    ftitle = ("applied disturbance force: none (F = 0)" if scn == "paper-nominal" else
              f"applied disturbance force, world frame: {ramp_text(scale)}")
    notes.append(_title(fax, ftitle))
    status = "held" if run.ok else f"collapsed at t = {fmt(run.collapse_time, 4)} s"
    what = "without disturbance" if scn == "paper-nominal" else \
        f"with the paper's ramp at scale {scale:g}"
    title = (f"<b>{c}</b> {what}: paper model, ideal actuators; {status}, "
             f"position RMSE {fmt(run.metrics['rmse_pos'])} m")
    return {"data": data, "layout": _layout(g, 900, title, notes, shapes)}


# -- comparison of every controller -------------------------------------------------------
def breaking_bars(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Plot the breaking scale per controller and setting, its range, the feasibility bound."""
    names = sorted(res.controllers, key=lambda c: res.breaking[("ideal", c)].scale)
    g = Grid(1, 2, hgap=0.12)
    data: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    for j, setting in enumerate(SETTINGS):
        bound = res.feasibility[setting]["s_max"]
        track = res.tracking.get(setting)
        top = max([bound] + [res.breaking_range(setting, c)[1] for c in names
                             if math.isfinite(res.breaking_range(setting, c)[1])])
        ax = g.axis(0, j, x={"title": {"text": "breaking scale s [-] (force per axis = 9 s N)"},
                             "range": [0, 1.12 * top]},
                    y={"type": "category", "categoryorder": "array", "categoryarray": names,
                       "automargin": True})
        for c in names:
            b = res.breaking[(setting, c)]
            lo, hi = res.breaking_range(setting, c)
            finite = math.isfinite(b.scale)
            data.append({
                "type": "bar", "orientation": "h", "x": [b.scale if finite else None],
                "y": [c], "xaxis": ax[0], "yaxis": ax[1], "name": c,
                "marker": {"color": hex_color(c)}, "meta": {"controller": c},
                "error_x": {"type": "data", "symmetric": False,
                            "array": [hi - b.scale if finite and math.isfinite(hi) else 0],
                            "arrayminus": [b.scale - lo if finite else 0],
                            "color": "#333", "thickness": 1.2, "width": 4},
                "hovertemplate": (f"{c}, {setting}: breaking scale {fmt(b.scale, 4)} "
                                  f"(bracket {fmt(b.bracket[0], 4)}–{fmt(b.bracket[1], 4)}, "
                                  f"range over collapse radii {fmt(lo, 4)}–{fmt(hi, 4)}); "
                                  f"{fmt(9 * b.scale, 3)} N per axis<extra></extra>"),
                "showlegend": False,
            })
        shapes.append(_vline(ax, bound, color="#c00", dash="dash", width=1.5))
        notes.append({"text": f"feasibility bound {bound:.4f}", "xref": ax[0],
                      "yref": f"{ax[1]} domain", "x": bound, "y": 1.0, "xanchor": "right",
                      "yanchor": "bottom", "showarrow": False,
                      "font": {"color": "#c00", "size": 11}})
        if track is not None and math.isfinite(track) and abs(track - bound) > 1e-4 * bound:
            shapes.append(_vline(ax, track, color="#c00", dash="dot", width=1.0))
        tilt = math.degrees(setting_tilt(setting))
        notes.append(_title(ax, f"{setting} setting ({SETTINGS[setting]['plant']} plant, "
                            f"{SETTINGS[setting]['actuators']} actuators, cone {tilt:.0f}°)"))
        notes[-1]["yshift"] = 16  # above the bound's label, whatever the figure's height
    title = ("Breaking scale of the growing ramp: bar = 2 m collapse radius, whisker = range "
             "over radii 1.5–3 m and bisection; red dashes = largest constant force that can "
             "be held")
    return {"data": data, "layout": _layout(g, 150 + 34 * len(names), title, notes, shapes,
                                            legend=False, margin_l=90, top=80)}


def _multiples(n: int, cols: int | None = None) -> tuple[int, int]:
    cols = cols or (5 if n > 8 else 4 if n > 4 else n)
    return math.ceil(n / cols), cols


def _bottom(k: int, n: int, cols: int) -> bool:
    """Whether panel ``k`` of ``n`` is the lowest of its column (it carries the x ticks)."""
    return k + cols >= n


def rmse_scale(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Position RMSE against the ramp scale, one panel per controller, both settings."""
    names = list(res.controllers)
    rows, cols = _multiples(len(names))
    g = Grid(rows, cols, hgap=0.035, vgap=0.11 if rows > 1 else 0.1)
    bounds = {s: res.feasibility[s]["s_max"] for s in SETTINGS}
    top = 1.3 * max(bounds.values())
    # a run that held never left the 2 m tube, so its RMSE is below 2 m: the axis ends there
    held_all = [v for s in SETTINGS for c in names for _, f, v in res.rmse_vs_scale(s, c)
                if not f and v > 0]
    low = 0.5 * min(held_all) if held_all else 1e-3
    data: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    first: tuple[str, str] | None = None
    for k, c in enumerate(names):
        r, cc = divmod(k, cols)
        low_row = _bottom(k, len(names), cols)
        xa: dict[str, Any] = {"range": [0, top], "title": {"text": "ramp scale s [-]"}
                              if low_row else None, "showticklabels": low_row}
        ya: dict[str, Any] = {"type": "log", "title": {"text": "position RMSE [m], log"}
                              if cc == 0 else None, "showticklabels": cc == 0, "dtick": 1,
                              "range": [math.log10(low), math.log10(2 * COLLAPSE_RADIUS)]}
        if first is not None:
            xa["matches"] = first[0]
            ya["matches"] = first[1]
        ax = g.axis(r, cc, x=xa, y=ya)
        first = first or ax
        for setting, dash in (("ideal", "solid"), ("physical", "dash")):
            pts = res.rmse_vs_scale(setting, c)
            held = [(s, v) for s, failed, v in pts if not failed and v > 0]
            if held:
                xs, ys = zip(*held, strict=True)
                tr = _line(store, ax, xs, ys, f"{setting} setting", controller=c,
                           color=hex_color(c), unit="m", dash=dash, legend=setting,
                           show=k == 0, hover=f"{c}, {setting}: RMSE", tunit="",
                           tname="scale")
                tr["mode"] = "lines+markers"
                tr["marker"] = {"size": 4 if setting == "ideal" else 6,
                                "symbol": "circle" if setting == "ideal" else "square-open"}
                data.append(tr)
            bp = res.breaking.get((setting, c))
            if bp is not None and math.isfinite(bp.scale):
                notes.append({"text": "×", "xref": ax[0], "yref": f"{ax[1]} domain",
                              "x": bp.scale, "y": 0.93 if setting == "ideal" else 0.8,
                              "showarrow": False, "font": {"color": hex_color(c), "size": 16},
                              "hovertext": f"{c} collapses from s = {fmt(bp.scale, 4)} "
                                           f"({setting} setting)"})
        for setting, dash in (("ideal", "dash"), ("physical", "dot")):
            shapes.append(_vline(ax, bounds[setting], color="#c00", dash=dash, width=1.0))
        notes.append(_title(ax, c))
    title = ("Position RMSE against the ramp scale; × = breaking scale (upper ideal, lower "
             f"physical); red: feasibility bounds {bounds['ideal']:.3f} (ideal, dashes), "
             f"{bounds['physical']:.3f} (physical, dots)")
    height = 130 + 220 * rows
    return {"data": data, "layout": _layout(g, height, title, notes, shapes)}


def _norm_error(run: Any) -> np.ndarray:
    from ..layout import R_P, X_X, X_Y, X_Z

    e = run.ref[:, R_P:R_P + 3] - run.x[:, [X_X, X_Y, X_Z]]
    return np.sqrt(np.sum(e * e, axis=1))


def _time_multiples(store: DataStore, res: PaperResults, setting: str, what: str) \
        -> dict[str, Any]:
    names = list(res.controllers)
    rows, cols = _multiples(len(names))
    g = Grid(rows, cols, hgap=0.035, vgap=0.11 if rows > 1 else 0.1)
    data: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    first: tuple[str, str] | None = None
    log = what == "error"
    unit = "m" if log else "deg"
    label = "‖e_pos‖ [m], log" if log else "real tilt [deg]"
    cone = math.degrees(setting_tilt(setting))
    for k, c in enumerate(names):
        r, cc = divmod(k, cols)
        low_row = _bottom(k, len(names), cols)
        xa: dict[str, Any] = {"title": {"text": "t [s]"} if low_row else None,
                              "showticklabels": low_row}
        ya: dict[str, Any] = {"type": "log" if log else "linear",
                              "title": {"text": label} if cc == 0 else None,
                              "showticklabels": cc == 0}
        if first is not None:
            xa["matches"] = first[0]
            ya["matches"] = first[1]
        ax = g.axis(r, cc, x=xa, y=ya)
        first = first or ax
        for scn, color, width in (("paper-nominal", "#9a9a9a", 1.0),
                                  ("paper-ramp", hex_color(c), 1.3)):
            run = res.runs[(setting, scn, c)]
            y = _norm_error(run) if log else tilt_deg(run)
            if log:
                y = np.maximum(y, 1e-9)
            data.append(_line(store, ax, run.t[::5], y[::5],
                              "no disturbance" if scn == "paper-nominal" else
                              ramp_text(RAMP_SCALE), controller=c, color=color, unit=unit,
                              width=width, legend=scn, show=k == 0,
                              hover=f"{c} {'‖e‖' if log else 'tilt'}"))
        if not log:
            shapes.append(_hline(ax, cone, color="#c00", dash="dash"))
        notes.append(_title(ax, c))
    what_text = ("Position error norm" if log else "Real tilt acos(cos φ cos θ)")
    extra = "" if log else f"; red dashes: the {cone:.0f}° cone"
    title = (f"{what_text}, {setting} setting: grey without disturbance, colour with the ramp "
             f"at scale {RAMP_SCALE:g}{extra}")
    return {"data": data, "layout": _layout(g, 120 + 170 * rows, title, notes, shapes)}


def error_multiples(store: DataStore, res: PaperResults, setting: str) -> dict[str, Any]:
    """Small multiples of the position error norm (log axis: errors span four decades)."""
    return _time_multiples(store, res, setting, "error")


def tilt_multiples(store: DataStore, res: PaperResults, setting: str) -> dict[str, Any]:
    """Small multiples of the real tilt [deg] with the setting's tilt cone."""
    return _time_multiples(store, res, setting, "tilt")


# -- the paper's literal scenario ---------------------------------------------------------
LITERAL_WINDOW = (9.8, 11.0)
"""Time window of the literal-ramp figure [s]: the onset at 10 s and every collapse."""


def literal_onset(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Plot the first second after the onset of the 9 N ramp: force, error, tilt, thrust."""
    p = QuadParams.paper()
    settings = [s for s in SETTINGS if any(k[0] == s for k in res.literal)]
    g = Grid(4, len(settings), hgap=0.09, vgap=0.06)
    data: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    shown = [c for c in res.controllers if c in FIGURE_SET]
    first: tuple[str, str] | None = None
    rows = (("F [N]", "N"), ("‖e_pos‖ [m]", "m"), ("real tilt [deg]", "deg"), ("U1 [N]", "N"))
    ends = [r.collapse_time for r in res.literal.values() if r.collapse_time is not None]
    window = [LITERAL_WINDOW[0], min(LITERAL_WINDOW[1], max(ends, default=11.0) + 0.15)]
    for j, setting in enumerate(settings):
        bound = res.feasibility[setting]["s_max"]
        t_bound = 10.0 + bound  # the ramp grows 9 N/s, so the scale s is reached at 10 + s
        axes = []
        for i, (label, _unit) in enumerate(rows):
            xa: dict[str, Any] = {"range": window,
                                  "title": {"text": "t [s]"} if i == len(rows) - 1 else None}
            if first is not None:
                xa["matches"] = first[0]
            ax = g.axis(i, j, x=xa, y={"title": {"text": label, "standoff": 4}})
            first = first or ax
            axes.append(ax)
            shapes.append(_vline(ax, t_bound, color="#c00", dash="dash"))
        any_run = next(r for (s, _c), r in res.literal.items() if s == setting)
        force = applied_force(any_run)
        data.append(_line(store, axes[0], any_run.t, force[:, 0], "force F",
                          controller=None, color="#444", unit="N", legend="force",
                          show=j == 0, hover="F_x = F_y = F_z"))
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
            for ax, y, unit, what in ((axes[1], _norm_error(r), "m", "‖e‖"),
                                      (axes[2], tilt_deg(r), "deg", "tilt"),
                                      (axes[3], r.u[:, 0], "N", "U1")):
                data.append(_line(store, ax, r.t, y, c, controller=c, color=col, unit=unit,
                                  legend=c, show=j == 0 and ax is axes[1], visible=vis,
                                  hover=f"{c} {what}"))
        notes.append(_title(axes[0], f"{setting}: F passes {9 * bound:.2f} N (the bound) at "
                            f"{t_bound:.2f} s"))
    title = (f"The paper's literal ramp (scale {LITERAL_SCALE:g}: 9 N/s per axis from t = 10 s, "
             "capped at 9 N) after its onset")
    # one legend entry per controller: a column at the right, never wrapping over the panels
    return {"data": data, "layout": _layout(g, 780, title, notes, shapes, legend_right=100)}


# -- fair comparison ----------------------------------------------------------------------
def fair_bars(store: DataStore, res: PaperResults) -> dict[str, Any]:
    """Default vs tuned: objective, ramp RMSE, breaking scale and closed-loop damping."""
    from ..experiments.damping import LOW_DAMPING

    rows = [r for r in res.fair if r.tuned_gains is not None]
    names = [r.controller for r in rows]
    g = Grid(1, 4, hgap=0.07)
    data: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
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
        ax = g.axis(0, j, x={"type": "category"},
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
    lay = _layout(g, 400, "Default vs tuned gains: objective, ramp RMSE, breaking scale and "
                  f"closed-loop damping at hover (red: feasibility bound, ζ = {LOW_DAMPING:g})",
                  notes, shapes)
    lay["barmode"] = "group"
    return {"data": data, "layout": lay}
