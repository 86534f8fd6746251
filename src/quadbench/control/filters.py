"""Second-order command filter: attitude references and their derivatives (docs/model.md §4)."""

from __future__ import annotations

import math

from numba import njit

__all__ = ["command_filter"]


@njit(cache=True, forceinline=True, error_model="numpy")
def command_filter(target, wn, dt, mem, i, out, j, lane=None):
    """Advance a critically damped 2nd-order filter and write value, rate, acceleration.

    The filter ``ÿ = wn²(u − y) − 2 wn ẏ`` is stepped exactly for ``u`` held over ``dt``
    (zero-order hold), so it is stable for any ``wn·dt``. On the first call (``mem[i+2]``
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
        Memory; slots ``i`` (y), ``i+1`` (ẏ), ``i+2`` (initialised flag) and ``i+3``
        (the cached ``exp(-wn dt)``) are used.
    out : ndarray
        Output: ``out[j], out[j+1], out[j+2]`` = y, ẏ, ÿ before the step (the values that
        hold over this control period).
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
        ok = mem[i + 2] != 0.0
    else:
        ok = True
        if mem[i + 2] == 0.0:
            mem[i] = target
            mem[i + 1] = 0.0
            mem[i + 2] = 1.0
            mem[i + 3] = math.exp(-wn * dt)
    y = mem[i]
    dy = mem[i + 1]
    out[j] = y
    out[j + 1] = dy
    out[j + 2] = wn * wn * (target - y) - 2.0 * wn * dy
    # Exact ZOH transition of [[0, 1], [-wn², -2 wn]]: e^{At} = e^{-wn t}[[1+wn t, t],
    # [-wn² t, 1-wn t]], applied to the deviation from the held target.
    e = mem[i + 3]
    d0 = y - target
    mem[i] = target + e * ((1.0 + wn * dt) * d0 + dt * dy)
    mem[i + 1] = e * (-wn * wn * dt * d0 + (1.0 - wn * dt) * dy)
    return ok
