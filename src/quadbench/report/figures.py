"""Static figures of the paper reproduction (matplotlib), sized and set for a paper.

One style for all: 8 pt DejaVu Sans, full width 7.16 in (a two-column page), the
reference in black dashes drawn last (on top), angles in degrees, legends above the
panels (never over data), log axes only where the values span decades and the axis
label says so. :func:`all_figures` returns them; :func:`quadbench.report.html.write_report`
writes each as PNG, SVG and PDF into ``figures/``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from functools import partial
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from ..experiments.paper import (  # noqa: E402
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
from ..layout import R_P, X_X, X_Y, X_Z  # noqa: E402
from ..params import QuadParams  # noqa: E402
from .interactive import minmax_indices  # noqa: E402
from .style import (
    CLOSEUP_FLOOR,
    ERROR_PANELS,
    INPUT_PANELS,
    NO_DISTURBANCE,
    RADII_TEXT,  # noqa: E402
    REFERENCE,
    STATE_PANELS,
    applied_force,
    closeup_halfspan,
    color,
    darker,
    error_signal,
    filter_seconds,
    filtered_mean,
    prefixed,
    ramp_text,
    state_signal,
    tilt_deg,
)

__all__ = ["COLORS", "EMBEDDED", "FULL_WIDTH", "PRINT_COLUMNS", "STYLE", "FigureSpec",
           "all_figures", "fig_spectrum", "figure_specs", "paper_figure_specs",
           "publication_style"]

FULL_WIDTH = 7.16
"""Width of every figure [in]: a full two-column page."""

PRINT_COLUMNS = 400
"""Columns a line of a sheet's panel is decimated to (every column's extremes kept): a
panel is about 1.6 in wide, 320 dots at 200 dpi."""

STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans", "font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "legend.fontsize": 7,
    "figure.titlesize": 9, "axes.linewidth": 0.6, "lines.linewidth": 0.9,
    "xtick.major.width": 0.6, "ytick.major.width": 0.6, "xtick.major.size": 2.5,
    "ytick.major.size": 2.5, "axes.grid": True, "grid.alpha": 0.3, "grid.linewidth": 0.5,
    "legend.frameon": False, "savefig.dpi": 200, "pdf.fonttype": 42, "svg.fonttype": "none",
    "axes.titlelocation": "left", "axes.formatter.useoffset": False,
}
"""The one matplotlib style of every static figure."""

EMBEDDED = ("paper_path3d_",)
"""Stems of static figures the HTML page shows as images (3D views: an interactive 3D
plot would need WebGL)."""


class _Colors(dict[str, tuple[float, float, float]]):
    """Controller → colour; a name the project does not know gets a muted tone."""

    def __missing__(self, key: str) -> tuple[float, float, float]:
        return color(key)


COLORS = _Colors()
"""One colour per controller, the same in every figure (and in the interactive ones)."""


def hex_of(rgb: tuple[float, float, float]) -> str:
    """``#rrggbb`` of an RGB tuple in [0, 1]."""
    return "#" + "".join(f"{round(255 * v):02x}" for v in rgb)


@contextmanager
def publication_style() -> Iterator[None]:
    """Apply :data:`STYLE` for the figures made inside the block."""
    with matplotlib.rc_context(STYLE):  # type: ignore[arg-type]
        yield


def _ref_style() -> dict[str, Any]:
    return {"color": REFERENCE["color"], "lw": float(REFERENCE["width"]) * 0.8, "ls": "--",
            "zorder": 10, "label": REFERENCE["label"]}


def _top_legend(fig: Figure, handles: Sequence[Any], y: float = 0.995,
                ncol: int | None = None) -> None:
    fig.legend(handles=list(handles), loc="upper center", bbox_to_anchor=(0.5, y),
               ncol=ncol or len(handles), handlelength=2.2, columnspacing=1.2)


# -- the paper's figures, one controller at a time ---------------------------------------
def _align_ylabels(fig: Figure, axes: Sequence[Any]) -> None:
    """Put the y labels of ``axes`` (one column) at one offset, clear of their tick labels.

    Like ``Figure.align_ylabels`` but without measuring the tick labels at every draw
    (that measuring was a quarter of the time of writing a sheet in three formats): the
    width of the longest tick label is estimated from its characters (DejaVu Sans digits
    are 0.64 em wide), which the overlap test of the figures checks.
    """
    size = matplotlib.rcParams["ytick.labelsize"]
    size = size if isinstance(size, (int, float)) else 7.0
    pad = (matplotlib.rcParams["ytick.major.size"] + matplotlib.rcParams["ytick.major.pad"]
           + 3.0)  # tick, its gap to the label, a gap to the axis label [pt]
    longest = 0
    for ax in axes:
        lo, hi = sorted(ax.get_ylim())
        locs = [v for v in ax.yaxis.get_majorticklocs() if lo <= v <= hi]
        labels = ax.yaxis.get_major_formatter().format_ticks(locs)
        longest = max([longest] + [len(t) for t in labels])
    for ax in axes:
        width_pt = ax.get_position().width * fig.get_figwidth() * 72.0
        ax.yaxis.set_label_coords(-(longest * 0.64 * size + pad) / width_pt, 0.5)


def fig_sheet(res: PaperResults, c: str, scn: str) -> Figure:
    """Plot the paper's Figs. 2–7 for one controller: states, errors, inputs, force."""
    run = res.runs[("ideal", scn, c)]
    inp = res.inputs[(scn, c)]
    col = COLORS[c]
    fig = plt.figure(figsize=(FULL_WIDTH, 7.8))
    gs = fig.add_gridspec(5, 4, width_ratios=[1, 1, 1, 0.62], height_ratios=[1, 1, 1, 1, 0.8],
                          left=0.085, right=0.99, top=0.885, bottom=0.06, wspace=0.62,
                          hspace=0.36)
    t = run.t
    base = fig.add_subplot(gs[0, 0])
    shared: list[Any] = []
    # the band's envelope in windows three times longer (an extreme of three window
    # extremes is the same extreme); the mean is the page's: one per input window (20 ms)
    m = (inp.t.size // 3) * 3
    env_t = inp.t[:m].reshape(-1, 3).mean(axis=1)
    env_lo = inp.low[:m].reshape(-1, 3, 4).min(axis=1)
    env_hi = inp.high[:m].reshape(-1, 3, 4).max(axis=1)
    window_ms = 1000 * inp.window
    # the moving mean (filter_seconds long): visible where even the window means chatter
    slow = filtered_mean(inp.t, inp.mean)
    slow_s = filter_seconds(inp.t)
    columns: list[list[Any]] = [[], [], [], []]

    def thin(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # what a printed panel can show (about 1.6 in at 200 dpi), every column's extremes kept
        keep = minmax_indices(x, y, PRINT_COLUMNS)
        return x[keep], y[keep]

    def labelled(ax: Any, name: str, unit: str, y: np.ndarray, col_k: int) -> np.ndarray:
        y2, unit2 = prefixed(y, unit)
        ax.set_ylabel(f"{name} [{unit2}]")
        ax.locator_params(axis="y", nbins=4)
        columns[col_k].append(ax)  # aligned per column, clear of the widest tick label
        return y2

    for i, panel in enumerate(STATE_PANELS):
        ax = base if i == 0 else fig.add_subplot(gs[i, 0], sharex=base)
        shared.append(ax)
        actual, ref = state_signal(run, panel)
        k = labelled(ax, panel[0], panel[1], np.concatenate([actual, ref]), 0)
        n = actual.size
        ax.plot(*thin(t, k[:n]), color=col, lw=1.0, label=c)
        ax.plot(*thin(t, k[n:]), **_ref_style())  # last: on top
    shared[0].set_title("state vs reference")
    for i, panel in enumerate(ERROR_PANELS):
        ax = fig.add_subplot(gs[i, 1], sharex=base)
        shared.append(ax)
        ax.plot(*thin(t, labelled(ax, panel[0], panel[1], error_signal(run, panel), 1)),
                color=col, lw=0.9)
        ax.axhline(0.0, color="0.6", lw=0.5, ls=":")
        if i == 0:
            ax.set_title("error = ref − actual")
    for i, (name, unit) in enumerate(INPUT_PANELS):
        ax = fig.add_subplot(gs[i, 2], sharex=base)
        shared.append(ax)
        n, k = env_t.size, inp.t.size
        both = labelled(ax, name, unit, np.concatenate([env_lo[:, i], env_hi[:, i],
                                                        inp.mean[:, i], slow[:, i]]), 2)
        ax.fill_between(env_t, both[:n], both[n:2 * n], color=col, alpha=0.25, lw=0.4)
        ax.plot(*thin(inp.t, both[2 * n:2 * n + k]), color=col, lw=0.7, alpha=0.8)
        ax.plot(*thin(inp.t, both[2 * n + k:]), color=darker(hex_of(col)), lw=1.1)
        if i == 0:
            ax.set_title("inputs (band: min–max)")
        if inp.zoom_t.size:
            z = fig.add_subplot(gs[i, 3])
            dev = inp.zoom_u[:, i] - inp.zoom_u[:, i].mean()  # the switching, not the level
            # at least CLOSEUP_FLOOR of the input's range: round-off reads as flat
            half = closeup_halfspan(dev, float(inp.high[:, i].max() - inp.low[:, i].min()))
            scaled = labelled(z, f"Δ{name}", unit, np.append(dev, half), 3)
            z.step(inp.zoom_t, scaled[:-1], where="post", color=col, lw=0.7)
            z.set_ylim(-scaled[-1], scaled[-1])
            z.set_xticks([inp.zoom_t[0], inp.zoom_t[-1]],
                         [f"{inp.zoom_t[0]:.1f}", f"{inp.zoom_t[-1]:.1f}"])
            if i == 0:
                z.set_title("1 ms steps")
            if i == 3:
                z.set_xlabel("t [s]")
            else:
                z.tick_params(labelbottom=False)
    fax = fig.add_subplot(gs[4, 0:3], sharex=base)
    force = applied_force(run)
    fax.plot(*thin(t, force[:, 0]), color="0.25", lw=1.0)
    fax.set_ylabel("F [N]")
    columns[0].append(fax)
    fax.locator_params(axis="y", nbins=3)
    fax.set_xlabel("t [s]")
    scale = float(run.config.get("disturbance_scale", 0.0))
    fax.set_title("applied force: none" if scn == "paper-nominal" else
                  f"applied force on x, y and z: {ramp_text(scale)}")
    for ax in shared:
        ax.tick_params(labelbottom=False)
    what = "no disturbance" if scn == "paper-nominal" else \
        f"paper's ramp at scale {RAMP_SCALE:g}"
    status = (f"in the {COLLAPSE_RADIUS:g} m tube" if run.ok else
              f"left the {COLLAPSE_RADIUS:g} m tube at {fmt(run.collapse_time, 4)} s")
    fig.suptitle(f"{c}, {what} (paper Figs. {'2–4' if scn == 'paper-nominal' else '5–7'}; "
                 f"ideal setting; {status}; RMSE {fmt(run.metrics['rmse_pos'])} m)",
                 x=0.02, y=0.985, ha="left")
    _top_legend(fig, [Line2D([], [], color=col, lw=1.0, label=f"{c}"),
                      Line2D([], [], **_ref_style()),
                      Patch(color=col, alpha=0.3, label="input min–max"),
                      Line2D([], [], color=col, lw=0.7, alpha=0.8,
                             label=f"{window_ms:.0f} ms mean"),
                      Line2D([], [], color=darker(hex_of(col)), lw=1.1,
                             label=f"{slow_s:.2g} s moving mean"),
                      Line2D([], [], color=col, lw=0.7, drawstyle="steps-post",
                             label=f"Δ: each 1 ms step − close-up mean (axis ≥ "
                                   f"{100 * CLOSEUP_FLOOR:g} % of the input's range)")],
                y=0.96, ncol=3)
    for axes in columns:
        _align_ylabels(fig, axes)
    return fig


def fig_path3d(res: PaperResults, scn: str) -> Figure:
    """Plot the 3D path of each of the paper's controllers with the reference (Fig. 2a)."""
    names = [c for c in res.controllers if c in FIGURE_SET]
    cols = 2 if len(names) > 1 else 1
    rows = math.ceil(len(names) / cols)
    fig = plt.figure(figsize=(FULL_WIDTH, 2.6 * rows + 0.55))
    for k, c in enumerate(names):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d", computed_zorder=False)
        r = res.runs[("ideal", scn, c)]
        ax.plot(r.x[::4, X_X], r.x[::4, X_Y], r.x[::4, X_Z], color=COLORS[c], lw=1.0,
                zorder=1)
        ref = _ref_style()
        ax.plot(r.ref[::4, R_P], r.ref[::4, R_P + 1], r.ref[::4, R_P + 2], color=ref["color"],
                lw=ref["lw"], ls="--", zorder=10)
        ax.set_xlabel("x [m]", labelpad=0)
        ax.set_ylabel("y [m]", labelpad=0)
        ax.set_zlabel("z [m]", labelpad=-2)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(matplotlib.ticker.MaxNLocator(4))
        ax.tick_params(pad=-2)
        ax.set_title(f"{c} ({'in tube' if r.ok else 'left the tube'})", pad=0)
    what = "no disturbance" if scn == "paper-nominal" else f"ramp at scale {RAMP_SCALE:g}"
    fig.suptitle(f"3D path and reference (paper Fig. 2a), ideal setting, {what}", x=0.02,
                 ha="left", y=0.99)
    _top_legend(fig, [Line2D([], [], color="0.3", lw=1.0, label="actual (controller colour)"),
                      Line2D([], [], **_ref_style())], y=0.955)
    fig.subplots_adjust(left=0.0, right=0.97, top=0.88, bottom=0.07, wspace=0.0,
                        hspace=0.2)
    return fig


# -- comparison ---------------------------------------------------------------------------
def fig_breaking(res: PaperResults) -> Figure:
    """Plot the two breaking scales per law and setting, and the feasibility bound.

    Per law two bars: the tube exit (the run leaves the 2 m tube) and, where the results
    have it, the loss of control (it leaves the ``LOSS_RADIUS`` tube, hatched); each with
    its own bisection bracket as whiskers. A thin line with end marks above the tube-exit
    bar spans its range over the collapse radii (``style.RADII_TEXT``); the feasibility
    bound (red dashes) is what the loss-of-control bars compare with.
    """
    loss_radius = LOSS_RADIUS
    loss = res.loss
    names = sorted(res.controllers, key=lambda c: res.breaking[("ideal", c)].scale)
    has_loss = any(k[1] in names for k in loss)
    pitch = 1.0
    fig, axes = plt.subplots(1, 2, figsize=(FULL_WIDTH, 1.0 + (0.3 if has_loss else 0.2)
                                            * len(names)), sharey=True)
    y = np.arange(len(names)) * pitch
    tube_y, loss_y, range_y = (0.19, -0.19, 0.42) if has_loss else (0.0, 0.0, 0.36)
    h = 0.34 if has_loss else 0.6

    def whiskers(bps: list[Any]) -> np.ndarray:
        err = np.array([[b.scale - b.bracket[0], b.bracket[1] - b.scale] for b in bps]).T
        return np.where(np.isfinite(err), err, 0.0)

    for ax, setting in zip(axes, SETTINGS, strict=True):
        bound = res.feasibility[setting]["s_max"]
        tube = [res.breaking[(setting, c)] for c in names]
        ranges = [res.breaking_range(setting, c) for c in names]
        cols = [COLORS[c] for c in names]
        ax.barh(y + tube_y, [b.scale for b in tube], color=cols, height=h,
                xerr=whiskers(tube), error_kw={"lw": 0.8, "capsize": 1.5})
        ends = [bound] + [v for lo_hi in ranges for v in lo_hi if math.isfinite(v)]
        if has_loss:
            lost = [loss.get((setting, c)) for c in names]
            ok = [i for i, b in enumerate(lost) if b is not None]
            ax.barh(y[ok] + loss_y, [lost[i].scale for i in ok], height=h, color="white",
                    edgecolor=[cols[i] for i in ok], hatch="////", lw=0.8,
                    xerr=whiskers([lost[i] for i in ok]), error_kw={"lw": 0.8, "capsize": 1.5})
            ends += [v for i in ok for v in lost[i].bracket if math.isfinite(v)]
        for yi, (lo, hi) in zip(y, ranges, strict=True):
            if math.isfinite(lo) and math.isfinite(hi):
                ax.plot([lo, hi], [yi + range_y] * 2, color="0.35", lw=0.7, marker="|", ms=3)
        ax.axvline(bound, color="#c00", ls="--", lw=1.0)
        ax.set_xlim(0, 1.1 * max(ends))
        ax.set_xlabel("breaking scale S [-] (9 S N per axis)")
        ax.set_title(f"{setting} setting (tilt cone {math.degrees(setting_tilt(setting)):.0f}°)")
        ax.grid(axis="y", visible=False)
    axes[0].set_yticks(y, names)
    handles: list[Any] = [Patch(color="0.45", label=f"tube exit ({COLLAPSE_RADIUS:g} m tube)")]
    if has_loss:
        handles.append(Patch(facecolor="white", edgecolor="0.45", hatch="////",
                             label=f"loss of control ({loss_radius:g} m tube)"))
    handles += [Line2D([], [], color="0.35", lw=0.7, marker="|",
                       label=f"tube exit over collapse radii {RADII_TEXT}"),
                Line2D([], [], color="#c00", ls="--", lw=1.0,
                       label="feasibility bound" + (" (compare: loss of control)"
                                                    if has_loss else ""))]
    _top_legend(fig, handles, ncol=2)
    fig.subplots_adjust(left=0.12, right=0.98, top=1 - 0.62 / fig.get_figheight(),
                        bottom=0.42 / fig.get_figheight() + 0.02, wspace=0.08)
    return fig


def _multiples(n: int) -> tuple[int, int]:
    cols = 5 if n > 8 else 4 if n > 4 else max(n, 1)
    return math.ceil(n / cols), cols


def fig_rmse_scale(res: PaperResults) -> Figure:
    """Plot position RMSE against the ramp scale, one panel per controller (log y)."""
    names = list(res.controllers)
    rows, cols = _multiples(len(names))
    fig, axes = plt.subplots(rows, cols, figsize=(FULL_WIDTH, 0.75 + 1.45 * rows), sharex=True,
                             sharey=True, squeeze=False)
    bounds = {s: res.feasibility[s]["s_max"] for s in SETTINGS}
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.set_visible(False)
            continue
        c = names[k]
        for setting, ls in (("ideal", "-"), ("physical", "--")):
            pts = res.rmse_vs_scale(setting, c)
            held = [(s, v) for s, failed, v in pts if not failed and v > 0]
            if held:
                xs, ys = zip(*held, strict=True)
                ax.plot(xs, ys, ls=ls, marker="." if ls == "-" else "s", ms=2.5 if ls == "-"
                        else 1.8, color=COLORS[c], lw=0.9 if ls == "-" else 0.8,
                        alpha=1.0 if ls == "-" else 0.6, zorder=3 if ls == "--" else 2)
            out = [(s, v) for s, failed, v in pts if failed and v > 0]
            if out:
                # a run that left the tube stopped there: its RMSE until then, marked so
                xs, ys = zip(*out, strict=True)
                ax.plot(xs, ys, ls="", marker="x" if setting == "ideal" else "+",
                        ms=3.5, mew=0.8, color=COLORS[c], zorder=4)
        for setting, ls in (("ideal", "--"), ("physical", ":")):
            ax.axvline(bounds[setting], color="#c00", ls=ls, lw=0.8)
        ax.set_yscale("log")
        ax.set_title(c)
        ax.set_xlim(0, 1.3 * max(bounds.values()))
        ax.locator_params(axis="x", nbins=3)
    for ax in axes[:, 0]:
        ax.set_ylabel("RMSE [m], log")
    for ax in axes[-1, :]:
        ax.set_xlabel("ramp scale S [-]")
    _top_legend(fig, [Line2D([], [], color="0.3", ls="-", label="ideal setting"),
                      Line2D([], [], color="0.3", ls="--", label="physical setting"),
                      Line2D([], [], color="0.3", ls="", marker="x", ms=3.5,
                             label="left the tube: RMSE until then (ideal ×, physical +)"),
                      Line2D([], [], color="#c00", ls="--", label="bounds (ideal, physical)")])
    fig.subplots_adjust(left=0.09, right=0.98, top=1 - 0.45 / fig.get_figheight(),
                        bottom=0.42 / fig.get_figheight(), wspace=0.12, hspace=0.42)
    return fig


def _norm_error(run: Any) -> np.ndarray:
    e = run.ref[:, R_P:R_P + 3] - run.x[:, [X_X, X_Y, X_Z]]
    return np.sqrt(np.sum(e * e, axis=1))


def fig_error_multiples(res: PaperResults, setting: str) -> Figure:
    """Plot the position error norm per controller (small multiples, log y)."""
    names = list(res.controllers)
    rows, cols = _multiples(len(names))
    fig, axes = plt.subplots(rows, cols, figsize=(FULL_WIDTH, 0.75 + 1.35 * rows), sharex=True,
                             sharey=True, squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.set_visible(False)
            continue
        c = names[k]
        for scn, col, lw in (("paper-nominal", NO_DISTURBANCE, 0.7),
                             ("paper-ramp", COLORS[c], 0.9)):
            run = res.runs[(setting, scn, c)]
            e = np.maximum(_norm_error(run), 1e-9)
            keep = minmax_indices(run.t, np.log10(e), PRINT_COLUMNS // 2)
            ax.plot(run.t[keep], e[keep], color=col, lw=lw)
        ax.set_yscale("log")
        ax.set_title(c)
        ax.locator_params(axis="x", nbins=4)
    for ax in axes[:, 0]:
        ax.set_ylabel("‖e_pos‖ [m], log")
    for ax in axes[-1, :]:
        ax.set_xlabel("t [s]")
    _top_legend(fig, [Line2D([], [], color=NO_DISTURBANCE, label="no disturbance"),
                      Line2D([], [], color="0.2", label=ramp_text(RAMP_SCALE))])
    fig.subplots_adjust(left=0.09, right=0.98, top=1 - 0.45 / fig.get_figheight(),
                        bottom=0.42 / fig.get_figheight(), wspace=0.12, hspace=0.42)
    return fig


def fig_spectrum(res: PaperResults, channel: int = 1) -> Figure:
    """Plot one input's amplitude spectrum (U2 by default) per law, both paper scenarios.

    ``res.inputs[(scenario, c)].freq`` and ``.amp``: the one-sided amplitude at the full
    1 kHz control rate, ideal setting, log-log, one panel per scenario, one line per law of
    :data:`FIGURE_SET` (the 0 Hz bin, the removed mean, left out).
    """
    name, unit = INPUT_PANELS[channel]
    scns = [s for s in ("paper-nominal", "paper-ramp")
            if any(k[0] == s and v.freq.size
                   for k, v in res.inputs.items())]
    laws = [c for c in res.controllers if c in FIGURE_SET]
    fig, axes = plt.subplots(1, max(len(scns), 1), figsize=(FULL_WIDTH, 2.6), sharey=True,
                             squeeze=False)
    for ax, scn in zip(axes[0], scns, strict=False):
        for c in laws:
            tr = res.inputs.get((scn, c))
            if tr is None or not tr.freq.size:
                continue
            f = np.asarray(tr.freq, dtype=float)
            a = np.asarray(tr.amp, dtype=float)[:, channel]
            keep = (f > 0) & (a > 0)
            ax.plot(f[keep], a[keep], color=COLORS[c], lw=0.8, label=c)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("frequency [Hz], log")
        ax.set_title("without disturbance" if scn == "paper-nominal" else
                     f"ramp at scale {RAMP_SCALE:g}")
    axes[0][0].set_ylabel(f"{name} amplitude [{unit}], log")
    fig.suptitle(f"Frequency content of {name} at the full 1 kHz control rate, ideal "
                 "setting", x=0.02, ha="left", y=0.99)
    _top_legend(fig, [Line2D([], [], color=COLORS[c], label=c) for c in laws], y=0.925)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.78, bottom=0.17, wspace=0.08)
    return fig


# -- the literal 9 N ramp -----------------------------------------------------------------
def fig_literal(res: PaperResults) -> Figure:
    """Plot the first second after the onset of the paper's 9 N ramp, both settings."""
    p = QuadParams.paper()
    settings = [s for s in SETTINGS if any(k[0] == s for k in res.literal)]
    fig, axes = plt.subplots(4, len(settings), figsize=(FULL_WIDTH, 5.6), sharex=True,
                             squeeze=False)
    names = [c for c in res.controllers if c in FIGURE_SET]
    for j, setting in enumerate(settings):
        bound = res.feasibility[setting]["s_max"]
        col_axes = axes[:, j]
        runs = {c: res.literal[(setting, c)] for c in names if (setting, c) in res.literal}
        any_run = next(iter(runs.values()))
        col_axes[0].plot(any_run.t, applied_force(any_run)[:, 0], color="0.25", lw=1.0)
        col_axes[0].axhline(9 * bound, color="#c00", ls=":", lw=0.8)
        for c, r in runs.items():
            col_axes[1].plot(r.t, _norm_error(r), color=COLORS[c], lw=0.9)
            col_axes[2].plot(r.t, tilt_deg(r), color=COLORS[c], lw=0.9)
            col_axes[3].plot(r.t, r.u[:, 0], color=COLORS[c], lw=0.9)
        col_axes[1].axhline(COLLAPSE_RADIUS, color="0.4", ls=":", lw=0.8)
        col_axes[2].axhline(math.degrees(setting_tilt(setting)), color="0.4", ls=":", lw=0.8)
        col_axes[3].axhline(p.m * p.g, color="0.4", ls=":", lw=0.8)
        for ax in col_axes:
            ax.axvline(10.0 + bound, color="#c00", ls="--", lw=0.8)
            ax.locator_params(axis="y", nbins=4)
        col_axes[0].set_title(f"{setting}: force passes the bound {9 * bound:.2f} N at "
                              f"{10 + bound:.3f} s")
        col_axes[-1].set_xlabel("t [s]")
        ends = [r.collapse_time for r in runs.values() if r.collapse_time is not None]
        col_axes[-1].set_xlim(9.8, min(11.0, max(ends, default=11.0) + 0.15))
    for ax, label in zip(axes[:, 0], ("F [N]", "‖e_pos‖ [m]", "real tilt [deg]", "U1 [N]"),
                         strict=True):
        ax.set_ylabel(label)
    handles = [Line2D([], [], color=COLORS[c], label=c) for c in names]
    handles += [Line2D([], [], color="#c00", ls="--", label="force = feasibility bound"),
                Line2D([], [], color="0.4", ls=":", label=f"{COLLAPSE_RADIUS:g} m, cone, weight")]
    fig.suptitle(f"Literal ramp, scale {LITERAL_SCALE:g} (9 N/s per axis from t = 10 s, capped "
                 "at 9 N): the first second", x=0.02, ha="left", y=0.995)
    _top_legend(fig, handles, y=0.965)
    fig.align_ylabels()
    fig.subplots_adjust(left=0.1, right=0.98, top=0.88, bottom=0.08, wspace=0.22, hspace=0.3)
    return fig


def fig_fair(res: PaperResults) -> Figure:
    """Plot default vs tuned: objective, ramp RMSE, breaking scale, closed-loop damping."""
    from ..experiments.damping import LOW_DAMPING

    rows = [r for r in res.fair if r.tuned_gains is not None]
    names = [r.controller for r in rows]
    fig, axes = plt.subplots(1, 4, figsize=(FULL_WIDTH, 2.5))
    x = np.arange(len(names))

    def zeta(d: Any) -> float:
        return math.nan if d is None or d.zeta is None else float(d.zeta)

    panels: tuple[tuple[str, list[tuple[float | None, float | None]]], ...] = (
        ("objective [-]", [(r.default_objective, r.tuned_objective) for r in rows]),
              ("ramp RMSE, ideal [m]", [r.metrics["rmse_pos ideal paper-ramp"] for r in rows]),
              ("breaking scale [-]", [r.metrics["breaking scale ideal"] for r in rows]),
              ("min damping ζ [-]", [(zeta(r.damping[0]), zeta(r.damping[1])) for r in rows]))
    for j, (ax, (label, pairs)) in enumerate(zip(axes, panels, strict=True)):
        d = np.array([np.nan if a is None else a for a, _ in pairs], dtype=float)
        t = np.array([np.nan if b is None else b for _, b in pairs], dtype=float)
        ax.bar(x - 0.2, d, 0.4, color="0.7")
        ax.bar(x + 0.2, t, 0.4, color=[COLORS[n] for n in names])
        vals = np.concatenate([d, t])
        vals = vals[np.isfinite(vals) & (vals > 0)]
        if not vals.size:
            # hand-written gains carry no tuning record: no objective to show
            ax.text(0.5, 0.5, "not recorded", ha="center", va="center",
                    transform=ax.transAxes)
            ax.set_yticks([])
        elif vals.max() / vals.min() > 100.0:
            ax.set_yscale("log")
            label += ", log"
        ax.set_ylabel(label)
        ax.set_xticks(x, names, rotation=60, ha="right")
        ax.grid(axis="x", visible=False)
        if j == 2:
            ax.axhline(res.feasibility["ideal"]["s_max"], color="#c00", ls="--", lw=0.8)
        if j == 3:
            ax.axhline(LOW_DAMPING, color="#c00", ls="--", lw=0.8)
    _top_legend(fig, [Patch(color="0.7", label="default gains"),
                      Patch(color="0.35", label="tuned gains (controller colour)"),
                      Line2D([], [], color="#c00", ls="--",
                             label=f"feasibility bound; ζ = {LOW_DAMPING:g}")])
    fig.subplots_adjust(left=0.07, right=0.99, top=0.86, bottom=0.3, wspace=0.55)
    return fig


FigureSpec = tuple[str, str, Callable[[], Figure]]
"""``(file stem, caption, make)``: a static figure not drawn yet."""


def paper_figure_specs(res: PaperResults) -> list[FigureSpec]:
    """Return the paper's figures (3D paths, per-controller sheets), not drawn yet.

    They show only the ideal setting's paper-scenario runs (``res.runs``, ``res.inputs``),
    so they can be drawn as soon as those are done (see :mod:`quadbench.report.drawing`).
    """
    out: list[FigureSpec] = []
    figset = [c for c in res.controllers if c in FIGURE_SET and ("paper-ramp", c) in res.inputs]
    for scn in ("paper-nominal", "paper-ramp"):
        what = "without disturbance" if scn == "paper-nominal" else \
            f"with the {ramp_text(RAMP_SCALE)}"
        if figset:
            out.append((f"paper_path3d_{scn}", f"3D path of the paper's controllers and bsc "
                        f"with the reference (paper Fig. 2a), {what}.",
                        partial(fig_path3d, res, scn)))
        for c in figset:
            out.append((f"paper_{c}_{scn}", f"{c}: states, errors, inputs and the applied "
                        f"force (paper Figs. 2–7), {what}, ideal setting.",
                        partial(fig_sheet, res, c, scn)))
    if any(getattr(res.inputs.get((scn, c)), "freq", np.zeros(0)).size
           for scn in ("paper-nominal", "paper-ramp") for c in figset):
        out.append(("spectrum_u2", "Frequency content of U2 at the full 1 kHz control "
                    "rate: amplitude spectrum per law, both paper scenarios, ideal setting.",
                    partial(fig_spectrum, res)))
    return out


def figure_specs(res: PaperResults) -> list[FigureSpec]:
    """Return every static figure of the report, not drawn yet (see :func:`all_figures`).

    The paper's figures (:func:`paper_figure_specs`) first. Drawing is the slow part
    (text layout, rasterising); :func:`quadbench.report.html.write_report` draws these in
    worker processes.
    """
    out = paper_figure_specs(res)
    out.append(("compare_breaking", "Breaking scales of every controller: tube exit (2 m) "
                "and loss of control, each with its bisection bracket, the tube exit's range "
                "over the collapse radii, and the feasibility bound.",
                partial(fig_breaking, res)))
    out.append(("compare_rmse_scale", "Position RMSE against the ramp scale, one panel per "
                "controller (log axis: the RMSE spans decades).", partial(fig_rmse_scale, res)))
    for setting in SETTINGS:
        out.append((f"compare_error_{setting}", f"Position error norm, {setting} setting, "
                    f"without and with the {ramp_text(RAMP_SCALE)}.",
                    partial(fig_error_multiples, res, setting)))
    if res.literal:
        out.append(("literal_onset", "The paper's literal 9 N ramp: the first second after the "
                    "onset.", partial(fig_literal, res)))
    if any(r.tuned_gains is not None for r in res.fair):
        out.append(("fair_comparison", "Fair comparison: default vs tuned gains (objective, "
                    "ramp RMSE, breaking scale, closed-loop damping).", partial(fig_fair, res)))
    return out


def all_figures(res: PaperResults) -> list[tuple[str, str, Figure]]:
    """Return ``(file stem, caption, figure)`` for every static figure of the report."""
    with publication_style():
        return [(stem, cap, make()) for stem, cap, make in figure_specs(res)]
