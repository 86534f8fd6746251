"""Figures of the paper reproduction (the paper's Figures 2–7 and a summary), matplotlib."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..experiments.paper import PaperResults  # noqa: E402
from ..layout import R_P, R_PSI  # noqa: E402

__all__ = ["COLORS", "all_figures"]

_ORDER = ("pd", "pd-hover", "pid", "bsc", "bsc-paper", "smc", "ibs", "dobsc", "se3", "lqr")


class _Palette(dict):
    # a controller outside the built-in ten (a plugin) gets the next colour of a second
    # palette, in the order first asked for: the same within a report
    def __missing__(self, name: str) -> tuple[float, ...]:
        extra = plt.get_cmap("Dark2")(sum(1 for k in self if k not in _ORDER) % 8)
        self[name] = extra
        return extra


COLORS = _Palette({name: plt.get_cmap("tab10")(i) for i, name in enumerate(_ORDER)})
"""One colour per controller, the same in every figure (plugins: a second palette)."""


def _runs(res: PaperResults, setting: str, scenario: str, names: Sequence[str]):
    return [(c, res.runs[(setting, scenario, c)]) for c in names]


def _style(c: str) -> dict[str, object]:
    # sign-switching SMC chatters and would paint over every other curve: draw it behind,
    # translucent
    if c == "smc":
        return {"color": COLORS[c], "alpha": 0.45, "zorder": 1}
    return {"color": COLORS[c], "zorder": 2}


def fig_path(res: PaperResults, setting: str, scenario: str, names: Sequence[str]) -> Figure:
    """3D path of each controller with the reference (the paper's Figure 2a)."""
    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    runs = _runs(res, setting, scenario, names)
    r0 = runs[0][1]
    ax.plot(r0.ref[:, R_P], r0.ref[:, R_P + 1], r0.ref[:, R_P + 2], "k--", lw=1.2,
            label="reference")
    for c, r in runs:
        ax.plot(r.x[:, 8], r.x[:, 10], r.x[:, 6], lw=0.8, label=c, **_style(c))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"path, {scenario} ({setting})")
    ax.legend(fontsize=7, loc="upper left")
    return fig


def fig_states(res: PaperResults, setting: str, scenario: str, names: Sequence[str]) -> Figure:
    """x, y, z, ψ, φ, θ against the reference (Figures 2b–d, 5)."""
    fig, axes = plt.subplots(3, 2, figsize=(9, 7), sharex=True)
    runs = _runs(res, setting, scenario, names)
    r0 = runs[0][1]
    spec = [("x [m]", 8, R_P), ("y [m]", 10, R_P + 1), ("z [m]", 6, R_P + 2),
            ("ψ [deg]", 4, R_PSI), ("φ [deg]", 0, None), ("θ [deg]", 2, None)]
    for ax, (label, ix, ir) in zip(axes.flat, spec, strict=True):
        scale = 57.29577951308232 if "deg" in label else 1.0
        if ir is not None:
            ax.plot(r0.t, r0.ref[:, ir] * scale, "k--", lw=1.0, label="reference")
        for c, r in runs:
            ax.plot(r.t, r.x[:, ix] * scale, lw=0.9, label=c, **_style(c))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"states vs reference, {scenario} ({setting})")
    fig.tight_layout()
    return fig


def _grid4(res: PaperResults, setting: str, scenario: str, names: Sequence[str],
           panels: Sequence[tuple[str, Any]], lw: float, title: str) -> Figure:
    """2×2 panels of ``signal(run)`` against time, one curve per controller."""
    fig, axes = plt.subplots(2, 2, figsize=(9, 5.5), sharex=True)
    for ax, (label, signal) in zip(axes.flat, panels, strict=True):
        for c, r in _runs(res, setting, scenario, names):
            ax.plot(r.t, signal(r), lw=lw, label=c, **_style(c))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{title}, {scenario} ({setting})")
    fig.tight_layout()
    return fig


def _error(ix: int, ir: int) -> Any:
    return lambda r: r.ref[:, ir] - r.x[:, ix]


def _input(i: int) -> Any:
    return lambda r: r.u[:, i]


def fig_errors(res: PaperResults, setting: str, scenario: str, names: Sequence[str]) -> Figure:
    """Plot the tracking errors e = reference − actual (Figures 3, 6)."""
    panels = [("e_x [m]", _error(8, R_P)), ("e_y [m]", _error(10, R_P + 1)),
              ("e_z [m]", _error(6, R_P + 2)), ("e_ψ [rad]", _error(4, R_PSI))]
    return _grid4(res, setting, scenario, names, panels, 0.9, "tracking errors")


def fig_inputs(res: PaperResults, setting: str, scenario: str, names: Sequence[str]) -> Figure:
    """Plot the inputs U1–U4 (Figures 4, 7)."""
    panels = [(label, _input(i)) for i, label in
              enumerate(("U1 [N]", "U2 [N]", "U3 [N]", "U4 [N·m]"))]
    return _grid4(res, setting, scenario, names, panels, 0.7, "inputs")


def fig_summary(res: PaperResults) -> Figure:
    """Position RMSE of every controller, scenario and setting (log scale)."""
    fig, ax = plt.subplots(figsize=(9, 4))
    names = list(res.controllers)
    keys = [(s, scn) for s in ("ideal", "physical") for scn in ("paper-nominal", "paper-ramp")]
    width = 0.8 / len(keys)
    for j, key in enumerate(keys):
        vals = [res.runs[(key[0], key[1], c)].metrics["rmse_pos"] for c in names]
        ax.bar(np.arange(len(names)) + j * width, vals, width, label=f"{key[1]} ({key[0]})")
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names)
    ax.set_yscale("log")
    ax.set_ylabel("position RMSE [m]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def fig_fair(res: PaperResults) -> Figure:
    """Tuning objective and paper-ramp RMSE, default vs tuned gains (log scale)."""
    rows = [r for r in res.fair if r.tuned_gains is not None]
    names = [r.controller for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    x = np.arange(len(names))
    panels = ((axes[0], "tuning objective",
               [(r.default_objective, r.tuned_objective) for r in rows]),
              (axes[1], "position RMSE, paper-ramp, ideal [m]",
               [r.metrics["rmse_pos ideal paper-ramp"] for r in rows]))
    for ax, label, pairs in panels:
        d = [np.nan if a is None else a for a, _ in pairs]
        t = [np.nan if b is None else b for _, b in pairs]
        ax.bar(x - 0.2, d, 0.4, color="0.7", label="default gains")
        ax.bar(x + 0.2, t, 0.4, color=[COLORS.get(n, "tab:blue") for n in names],
               label="tuned gains")
        ax.set_xticks(x, names, rotation=45, fontsize=8)
        if not any(np.isfinite(v) and v > 0 for v in d + t):
            # hand-written gains carry no tuning record: no objective to show
            ax.text(0.5, 0.5, "not recorded (gains without a tuning record)",
                    ha="center", va="center", transform=ax.transAxes, fontsize=8)
            ax.set_yticks([])
        else:
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def all_figures(res: PaperResults) -> list[tuple[str, str, Figure]]:
    """Return ``(file stem, caption, figure)`` for every figure of the report."""
    names = list(res.controllers)
    out = [("summary_rmse", "Position RMSE of every controller (log scale).", fig_summary(res))]
    if any(r.tuned_gains is not None for r in res.fair):
        out.append(("fair_comparison", "Fair comparison: tuning objective and paper-ramp "
                    "RMSE with the default and the tuned gains.", fig_fair(res)))
    for setting in ("ideal", "physical"):
        for scn in ("paper-nominal", "paper-ramp"):
            tag = f"{scn}_{setting}"
            what = "without disturbance" if scn == "paper-nominal" else \
                "with the ramp disturbance (scale 0.05)"
            for stem, maker, cap in (("path", fig_path, "3D path (paper Fig. 2a)"),
                                     ("states", fig_states, "states (Figs. 2, 5)"),
                                     ("errors", fig_errors, "errors (Figs. 3, 6)"),
                                     ("inputs", fig_inputs, "inputs (Figs. 4, 7)")):
                out.append((f"{stem}_{tag}", f"{cap}, {what}, {setting} setting.",
                            maker(res, setting, scn, names)))
    return out
