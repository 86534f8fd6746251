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

from ..layout import R_P, R_PSI, X_PSI, X_X, X_Y, X_Z
from ..results import SimResult

__all__ = [
    "CONTROLLER_ORDER", "DEG", "ERROR_PANELS", "FILTER_SECONDS", "INPUT_PANELS", "REFERENCE",
    "STATE_PANELS", "applied_force", "color", "darker", "error_signal", "filtered_mean",
    "hex_color", "prefixed", "ramp_text", "state_signal", "tilt_deg",
]

DEG = 180.0 / math.pi
"""Degrees per radian: every angle is shown in degrees."""

CONTROLLER_ORDER = ("pd", "pd-hover", "pid", "bsc", "bsc-paper", "smc", "ibs", "dobsc", "se3",
                    "lqr")
_TAB10 = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
          "#7f7f7f", "#bcbd22", "#17becf")
_PALETTE = dict(zip(CONTROLLER_ORDER, _TAB10, strict=True))
# muted tones for controllers the project does not know (plugins): stable per name
_OTHERS = ("#5f6b73", "#8a7a5c", "#6b5f80", "#5c806b", "#80605c", "#5c6f80")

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
"""Length of the moving mean drawn over an input's band [s]: longer than the limit cycle
of the switching laws (SMC's U2 and U3 swing with a period of about 0.1 s), so the mean
stays visible where even the short-window means chatter."""


def filtered_mean(t: np.ndarray, mean: np.ndarray, seconds: float = FILTER_SECONDS,
                  ) -> np.ndarray:
    """Centred moving mean of window means ``mean`` (n, k) at equally spaced ``t`` [s].

    At the ends the window shrinks to the samples there are, so the result has the
    input's length and no made-up values.
    """
    mean = np.asarray(mean, dtype=float)
    if t.size < 2:
        return mean.copy()
    half = max(int(round(seconds / float(t[1] - t[0]) / 2.0)), 0)
    c = np.cumsum(np.concatenate([np.zeros((1,) + mean.shape[1:]), mean]), axis=0)
    i = np.arange(mean.shape[0])
    lo = np.maximum(i - half, 0)
    hi = np.minimum(i + half + 1, mean.shape[0])
    n = (hi - lo).reshape((-1,) + (1,) * (mean.ndim - 1))
    out: np.ndarray = (c[hi] - c[lo]) / n
    return out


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
