"""Shared allocation: commanded acceleration → thrust and attitude references (SPEC §4)."""

from __future__ import annotations

import math

from numba import njit

from ..params import P_G, P_M, P_TILT

__all__ = ["ACC_Z_FLOOR", "allocate", "allocate_paper", "wrap_angle"]

ACC_Z_FLOOR = 0.5
"""Floor on az + g [m/s²]: thrust can only push up, and the atan2 form needs a sign."""


@njit(cache=True, inline="always", error_model="numpy")
def wrap_angle(a):
    """Wrap an angle difference to [−π, π) [rad]."""
    if -math.pi <= a < math.pi:  # the usual case, without a float modulo
        return a
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, inline="always", error_model="numpy")
def _clip(v, lim):
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


@njit(cache=True, inline="always", error_model="numpy")
def allocate(ax, ay, az, psi, pm, out):
    """Exact, asin-free allocation (SPEC §4), written into ``out = [U1, φd, θd]``.

    Parameters
    ----------
    ax, ay, az : float
        Commanded acceleration in the world frame [m/s²] (gravity not included).
    psi : float
        Measured yaw [rad].
    pm : ndarray (NP,)
        Controller model parameters (mass, g, tilt limit).
    out : ndarray (3,)
        Output: U1 [N], φd [rad], θd [rad].

    Notes
    -----
    ``θd = atan2(ax cψ + ay sψ, az + g)``, ``φd = atan(cθd (ax sψ − ay cψ)/(az + g))``,
    both clipped to the tilt limit; ``U1 = m (az + g)/(cφd cθd)``, equal to
    ``m ‖(ax, ay, az + g)‖`` when nothing is clipped and holding altitude first when a
    tilt limit bites.
    """
    g = pm[P_G]
    tilt = pm[P_TILT]
    bz = az + g
    if bz < ACC_Z_FLOOR:
        bz = ACC_Z_FLOOR
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    n = ax * cpsi + ay * spsi
    theta_d = math.atan2(n, bz)
    # cos(atan2(n, bz)) = bz/|(n, bz)| for bz > 0, and cos(atan q) = 1/sqrt(1 + q²):
    # a square root instead of a cosine on the unclipped path (the usual one)
    if abs(theta_d) <= tilt:
        ctheta = bz / math.sqrt(n * n + bz * bz)
    else:
        theta_d = _clip(theta_d, tilt)
        ctheta = math.cos(theta_d)
    q = ctheta * (ax * spsi - ay * cpsi) / bz
    phi_d = math.atan(q)
    if abs(phi_d) <= tilt:
        cphi = 1.0 / math.sqrt(1.0 + q * q)
    else:
        phi_d = _clip(phi_d, tilt)
        cphi = math.cos(phi_d)
    out[0] = pm[P_M] * bz / (cphi * ctheta)
    out[1] = phi_d
    out[2] = theta_d


@njit(cache=True, inline="always", error_model="numpy")
def allocate_paper(ax, ay, az, phi, theta, psi, pm, out):
    """Allocate as the paper does (SPEC §4), writing ``out = [U1, φd, θd]``.

    ``U1 = m (az + g)/(cφ cθ)`` with the measured angles, ``Ux = m ax/U1``,
    ``φd = asin(Ux sψ − Uy cψ)``, ``θd = asin((Ux cψ + Uy sψ)/cφd)``; asin arguments
    are clipped to [−1, 1] and the angles to the tilt limit.
    """
    g = pm[P_G]
    m = pm[P_M]
    tilt = pm[P_TILT]
    bz = az + g
    if bz < ACC_Z_FLOOR:
        bz = ACC_Z_FLOOR
    u1 = m * bz / (math.cos(phi) * math.cos(theta))
    ux = m * ax / u1
    uy = m * ay / u1
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    phi_d = _clip(math.asin(_clip(ux * spsi - uy * cpsi, 1.0)), tilt)
    theta_d = _clip(math.asin(_clip((ux * cpsi + uy * spsi) / math.cos(phi_d), 1.0)), tilt)
    out[0] = u1
    out[1] = phi_d
    out[2] = theta_d
