"""Second-order command filter: attitude references and their derivatives (docs/model.md §4)."""

from __future__ import annotations

import math

from numba import njit

__all__ = ["CF_DY", "CF_EXP", "CF_ON", "CF_Y", "NCF", "OUT_DDY", "OUT_DY", "OUT_Y",
           "command_filter"]

CF_Y, CF_DY, CF_ON, CF_EXP = 0, 1, 2, 3
"""A filter's memory slots, from its first slot ``i``: y, ẏ, the started flag (nonzero once
started) and the cached ``exp(-wn dt)``."""
NCF = 4
"""Memory slots per filter."""

OUT_Y, OUT_DY, OUT_DDY = 0, 1, 2
"""The filter's output slots, from its first output slot ``j``: y, ẏ, ÿ."""


@njit(cache=True, forceinline=True, error_model="numpy")
def command_filter(target, wn, dt, mem, i, out, j, lane=None):
    """Advance a critically damped 2nd-order filter and write value, rate, acceleration.

    The filter ``ÿ = wn²(u − y) − 2 wn ẏ`` is stepped exactly for ``u`` held over ``dt``
    (zero-order hold), so it is stable for any ``wn·dt``. On the first call (``mem[i + CF_ON]``
    zero) it starts at rest on the target.

    Parameters
    ----------
    target : float
        Filter input u.
    wn : float
        Natural frequency [rad/s].
    dt : float
        Step [s].
    mem : ndarray
        Memory; slots ``i + CF_Y`` (y), ``i + CF_DY`` (ẏ), ``i + CF_ON`` (initialised
        flag) and ``i + CF_EXP`` (the cached ``exp(-wn dt)``) are used.
    out : ndarray
        Output: ``out[j + OUT_Y], out[j + OUT_DY], out[j + OUT_DDY]`` = y, ẏ, ÿ before the
        step (the values that hold over this control period).
    j : int
        First output slot.
    lane : None or bool
        True in a lane pass: no first-call start (it needs the library's exp); returns
        False if the filter has not started (the lane is then redone). None in a law.

    Returns
    -------
    bool
        True (always, unless ``lane``).
    """
    if lane is not None and lane:
        ok = mem[i + CF_ON] != 0.0
    else:
        ok = True
        if mem[i + CF_ON] == 0.0:
            mem[i + CF_Y] = target
            mem[i + CF_DY] = 0.0
            mem[i + CF_ON] = 1.0
            mem[i + CF_EXP] = math.exp(-wn * dt)
    y = mem[i + CF_Y]
    dy = mem[i + CF_DY]
    out[j + OUT_Y] = y
    out[j + OUT_DY] = dy
    out[j + OUT_DDY] = wn * wn * (target - y) - 2.0 * wn * dy
    # Exact ZOH transition of [[0, 1], [-wn², -2 wn]]: e^{At} = e^{-wn t}[[1+wn t, t],
    # [-wn² t, 1-wn t]], applied to the deviation from the held target.
    e = mem[i + CF_EXP]
    d0 = y - target
    mem[i + CF_Y] = target + e * ((1.0 + wn * dt) * d0 + dt * dy)
    mem[i + CF_DY] = e * (-wn * wn * dt * d0 + (1.0 - wn * dt) * dy)
    return ok
