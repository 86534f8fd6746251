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
    "CONTROLLER_ORDER", "DEG", "ERROR_PANELS", "INPUT_PANELS", "REFERENCE", "STATE_PANELS",
    "applied_force", "color", "error_signal", "hex_color", "ramp_text", "state_signal",
    "tilt_deg",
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


def color(name: str) -> tuple[float, float, float]:
    """Colour of controller ``name`` as an RGB tuple in [0, 1] (matplotlib)."""
    h = hex_color(name)
    return (int(h[1:3], 16) / 255, int(h[3:5], 16) / 255, int(h[5:7], 16) / 255)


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
