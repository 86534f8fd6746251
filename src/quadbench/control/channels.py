"""Per-channel laws shared by the model-based controllers (docs/model.md §5).

Each channel is a double integrator ``ẋ1 = x2, ẋ2 = f(x) + b U (+ d)`` with error
``e1 = x1d − x1``. The functions return ``v = b U + f`` minus the cancelled model, i.e. the
commanded second derivative, in the channel's units (m/s² or rad/s²); callers divide by
``b``.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["bs_channel", "ibs_channel", "smc_channel", "switch"]

SW_SIGN = 0
SW_SAT = 1
SW_TANH = 2


@njit(cache=True, forceinline=True, error_model="numpy")
def bs_channel(e1, dx1d, ddx1d, x2, k1, k2):
    """Backstepping: ``v = e1 + k2 e2 + ẍ1d + k1 (ẋ1d − x2)``, ``e2 = ẋ1d + k1 e1 − x2``.

    With ``U = (v − f)/b`` the Lyapunov function ``V = ½e1² + ½e2²`` has
    ``V̇ = −k1 e1² − k2 e2²``.
    """
    e2 = dx1d + k1 * e1 - x2
    return e1 + k2 * e2 + ddx1d + k1 * (dx1d - x2)


@njit(cache=True, forceinline=True, error_model="numpy")
def switch(s, phi, mode, lane=None):
    """Switching function: sign, sat(s/Φ) or tanh(s/Φ).

    In a lane pass (``lane`` True) tanh, a library call, is left out: 0 instead (the
    caller's lane form does not hold for ``SW_TANH``).
    """
    if mode == SW_SAT:
        r = s / phi
        if r > 1.0:
            return 1.0
        if r < -1.0:
            return -1.0
        return r
    if mode == SW_TANH:
        if lane is not None and lane:
            return 0.0
        return math.tanh(s / phi)
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, forceinline=True, error_model="numpy")
def smc_channel(e1, dx1d, ddx1d, x2, lam, k, eta, phi, mode, lane=None):
    """Sliding mode: ``s = ė1 + λ e1``, ``v = ẍ1d + λ(ẋ1d − x2) + K sw(s) + η s``.

    Returns ``(v, s)``; with ``U = (v − f)/b``, ``ṡ = −K sw(s) − η s``.
    """
    s = dx1d - x2 + lam * e1
    return ddx1d + lam * (dx1d - x2) + k * switch(s, phi, mode, lane) + eta * s, s


@njit(cache=True, forceinline=True, error_model="numpy")
def ibs_channel(e1, chi, dx1d, ddx1d, x2, c1, c2, lam):
    """Integral backstepping (Bouabdallah & Siegwart 2007).

    ``x2d = ẋ1d + c1 e1 + λχ``, ``e2 = x2d − x2``,
    ``v = ẍ1d + (1 − c1² + λ) e1 + (c1 + c2) e2 − c1 λ χ``; with
    ``V = ½e1² + ½e2² + ½λχ²``, ``V̇ = −c1 e1² − c2 e2²``.
    """
    e2 = dx1d + c1 * e1 + lam * chi - x2
    return ddx1d + (1.0 - c1 * c1 + lam) * e1 + (c1 + c2) * e2 - c1 * lam * chi
