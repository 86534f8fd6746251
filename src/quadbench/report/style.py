"""What every figure of the report shares: colours, the reference's style, labels with units.

The static (matplotlib) and the interactive (Plotly) figures draw the same quantities
from the same helpers here, so a panel reads the same in both: angles in degrees, the
reference drawn last in black dashes, one colour per controller everywhere.
"""

from __future__ import annotations

import math
import zlib
from typing import Any

import numpy as np

from ..experiments.paper.results import ALT_RADII, COLLAPSE_RADIUS
from ..layout import R_P, R_PSI, X_PSI, X_X, X_Y, X_Z
from ..results import SimResult

__all__ = [
    "CLOSEUP_FLOOR", "CONTROLLER_ORDER", "DEG", "ERROR_PANELS", "FILTER_SECONDS",
    "INPUT_PANELS", "NO_DISTURBANCE", "RADII_TEXT", "REFERENCE", "STATE_PANELS", "applied_force",
    "closeup_halfspan", "color", "darker", "error_signal", "filter_samples", "filter_seconds",
    "filtered_mean", "hex_color", "prefixed", "ramp_text", "state_signal", "tilt_deg",
]

RADII_TEXT = f"{min(*ALT_RADII, COLLAPSE_RADIUS):g}–{max(*ALT_RADII, COLLAPSE_RADIUS):g} m"
"""The collapse radii a tube-exit range spans, as the figures' labels write them."""

DEG = 180.0 / math.pi
"""Degrees per radian: every angle is shown in degrees."""

CONTROLLER_ORDER = ("pd", "pd-hover", "pid", "bsc", "bsc-paper", "smc", "ibs", "dobsc", "se3",
                    "lqr")
# matplotlib's tab10, except its grey (#7f7f7f): grey means "no disturbance" in the figures,
# so dobsc gets a dark indigo (Material indigo 900), at least 26 CIEDE2000 units from every
# other controller's colour, from black (the reference) and from the greys
_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#1a237e", "#bcbd22", "#17becf")
_PALETTE = dict(zip(CONTROLLER_ORDER, _COLORS, strict=True))
# deeper tones for controllers the project does not know (plugins): stable per name, none
# of them grey
_OTHERS = ("#7b3294", "#00796b", "#b35806", "#4d7c0f", "#ad1457")

NO_DISTURBANCE = "#9a9a9a"
"""Colour of a run without disturbance next to the same controller's ramp run (grey: no
controller has a grey)."""

REFERENCE: dict[str, Any] = {"color": "#000000", "width": 1.4, "dash": "dash",
                             "label": "reference"}
"""The reference's style: black dashes above every other line."""

STATE_PANELS = (("x", "m", X_X, R_P), ("y", "m", X_Y, R_P + 1), ("z", "m", X_Z, R_P + 2),
                ("ψ", "deg", X_PSI, R_PSI))
"""(name, unit, state column, reference column) of the paper's position and heading panels."""
ERROR_PANELS = tuple((f"e_{n}", u, ix, ir) for n, u, ix, ir in STATE_PANELS)
INPUT_PANELS = (("U1", "N"), ("U2", "N"), ("U3", "N"), ("U4", "N·m"))
"""(name, unit) of the four inputs."""


def hex_color(name: str) -> str:
    """Colour of controller ``name`` as ``#rrggbb`` (any name: unknown ones get a muted tone)."""
    if name in _PALETTE:
        return _PALETTE[name]
    return _OTHERS[zlib.crc32(name.encode()) % len(_OTHERS)]


def darker(hex_c: str, k: float = 0.55) -> str:
    """``hex_c`` mixed with black (``k`` of the colour kept): the filtered mean on its band."""
    r, g, b = (int(hex_c[i:i + 2], 16) for i in (1, 3, 5))
    return f"#{int(r * k):02x}{int(g * k):02x}{int(b * k):02x}"


def color(name: str) -> tuple[float, float, float]:
    """Colour of controller ``name`` as an RGB tuple in [0, 1] (matplotlib)."""
    h = hex_color(name)
    return (int(h[1:3], 16) / 255, int(h[3:5], 16) / 255, int(h[5:7], 16) / 255)


FILTER_SECONDS = 0.5
"""Nominal length of the moving mean drawn over an input's band [s] (its exact length is
:func:`filter_seconds`): longer than the limit cycle of the switching laws (SMC's U2 and
U3 swing with a period of about 0.1 s), so the mean stays visible where even the window
means (:data:`quadbench.experiments.paper.INPUT_WINDOW` control steps, 20 ms) chatter."""

CLOSEUP_FLOOR = 0.01
"""Smallest span of a close-up's Δ axis, as a fraction of the input's range over the run:
a smooth law's step-to-step change (round-off, 10⁻¹⁵ N) reads as flat, not as a signal."""


def filter_samples(step: float, seconds: float = FILTER_SECONDS) -> int:
    """Return the samples in the centred moving mean of :func:`filtered_mean`.

    The odd count nearest to ``seconds / step``: a centred window has as many samples
    after its centre as before.
    """
    if step <= 0:
        return 1
    n = max(int(round(seconds / step)), 1)
    return n if n % 2 else n + 1


def filter_seconds(t: np.ndarray, seconds: float = FILTER_SECONDS) -> float:
    """Length [s] of the moving mean :func:`filtered_mean` takes over samples at ``t``."""
    if t.size < 2:
        return 0.0
    step = float(t[1] - t[0])
    return filter_samples(step, seconds) * step


def filtered_mean(t: np.ndarray, mean: np.ndarray, seconds: float = FILTER_SECONDS,
                  ) -> np.ndarray:
    """Centred moving mean of window means ``mean`` (n, k) at equally spaced ``t`` [s].

    The window holds :func:`filter_samples` samples (:func:`filter_seconds` long). At the
    ends it shrinks to the samples there are, so the result has the input's length and no
    made-up values.
    """
    mean = np.asarray(mean, dtype=float)
    if t.size < 2:
        return mean.copy()
    half = filter_samples(float(t[1] - t[0]), seconds) // 2
    c = np.cumsum(np.concatenate([np.zeros((1,) + mean.shape[1:]), mean]), axis=0)
    i = np.arange(mean.shape[0])
    lo = np.maximum(i - half, 0)
    hi = np.minimum(i + half + 1, mean.shape[0])
    n = (hi - lo).reshape((-1,) + (1,) * (mean.ndim - 1))
    out: np.ndarray = (c[hi] - c[lo]) / n
    return out


def closeup_halfspan(dev: np.ndarray, span: float, floor: float = CLOSEUP_FLOOR) -> float:
    """Return half the span of a close-up's Δ axis (in the unit of ``dev``).

    The deviations ``dev`` with a margin, and at least ``floor`` of the input's range
    ``span`` over the run: a deviation far below that (round-off) is drawn as a flat line.
    """
    d = np.asarray(dev, dtype=float)
    d = d[np.isfinite(d)]
    top = float(np.max(np.abs(d))) if d.size else 0.0
    half = max(1.1 * top, 0.5 * floor * abs(float(span)))
    return half if half > 0 else 1.0


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def prefixed(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    """Scale tiny values by a power of ten written into the unit: ``(v·10⁶, "10⁻⁶ deg")``.

    Short tick labels (``−2`` instead of ``−0.002``) keep the axis label clear of the ticks,
    and no SI prefix is glued to a number (a ``µ`` next to degrees reads as a unit).
    Values of 0.01 and more, and all-zero data, are returned unchanged.
    """
    v = np.asarray(values, dtype=float)
    finite = v[np.isfinite(v)]
    top = float(np.max(np.abs(finite))) if finite.size else 0.0
    if top == 0.0 or top >= 0.01:
        return v, unit
    k = 3 * math.floor(math.log10(top) / 3)
    return v * 10.0 ** (-k), f"10{str(k).translate(_SUPERSCRIPT)} {unit}"


def _scale(unit: str) -> float:
    return DEG if unit == "deg" else 1.0


def state_signal(res: SimResult, panel: tuple[str, str, int, int]) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """(actual, reference) of a :data:`STATE_PANELS` entry, in its unit."""
    _, unit, ix, ir = panel
    k = _scale(unit)
    return res.x[:, ix] * k, res.ref[:, ir] * k


def error_signal(res: SimResult, panel: tuple[str, str, int, int]) -> np.ndarray:
    """Tracking error reference − actual of an :data:`ERROR_PANELS` entry, in its unit.

    The heading error is wrapped to (−180°, 180°], as the metrics wrap it.
    """
    _, unit, ix, ir = panel
    e = res.ref[:, ir] - res.x[:, ix]
    if ix == X_PSI:
        e = (e + math.pi) % (2 * math.pi) - math.pi
    return e * _scale(unit)


def tilt_deg(res: SimResult) -> np.ndarray:
    """Real tilt acos(cos φ cos θ) [deg] per log row."""
    c = np.cos(res.x[:, 0]) * np.cos(res.x[:, 2])
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def applied_force(res: SimResult) -> np.ndarray:
    """Disturbance force actually applied at the log rows, (n, 3) [N] world frame.

    The run's scenario disturbances sampled at ``res.t`` times its disturbance scale (what
    the engine applies); zeros for a scenario the registry does not know.
    """
    from ..errors import UnknownNameError
    from ..layout import D_F
    from ..scenarios import scenario

    try:
        scn = scenario(res.scenario)
    except UnknownNameError:
        return np.zeros((res.t.size, 3))
    from ..disturbances import sample_all

    rows = sample_all(scn.disturbances, np.asarray(res.t, dtype=float))
    return rows[:, D_F:D_F + 3] * float(res.config.get("disturbance_scale", 1.0))


def ramp_text(scale: float) -> str:
    """How a scaled paper ramp is printed next to every figure that shows one."""
    return (f"ramp at scale {scale:g} ({9 * scale:.3g} N/s per axis from t = 10 s, capped at "
            f"{9 * scale:.3g} N)")
