"""The paper's nonlinear model (SPEC §1), corrected, as a compiled right-hand side.

:func:`paper_dynamics` is the public, checked function; the kernel ``paper_rhs`` is
internal (no bounds checks on its arrays) and called by the engine only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from .._checks import real, vector
from ..errors import InvalidParameterError, quote
from ..layout import NX
from ..params import (
    P_A1,
    P_A2,
    P_A3,
    P_A4,
    P_A5,
    P_B1,
    P_B2,
    P_B3,
    P_G,
    P_INV_IXX,
    P_INV_IYY,
    P_INV_IZZ,
    P_INV_M,
    P_KR,
    P_KT,
    P_M,
    QuadParams,
)

__all__ = ["paper_dynamics"]


@njit(cache=True, inline="always", error_model="numpy")
def paper_rhs(x, u1, u2, u3, u4, omega_r, fx, fy, fz, tx, ty, tz, p, out):  # noqa: D417
    """Write dx/dt of the paper model into ``out`` (shape (12,)).

    Parameters
    ----------
    x : ndarray (12,)
        Paper state (``layout`` order).
    u1, u2, u3, u4 : float
        Thrust [N], roll and pitch force differences [N], yaw torque [N·m].
    omega_r : float
        Residual rotor speed Ω1 − Ω2 + Ω3 − Ω4 [rad/s].
    fx, fy, fz : float
        External force, world frame [N].
    tx, ty, tz : float
        External torque about the body axes [N·m], entering as +τ/I.
    p : ndarray (NP,)
        Parameter array (``QuadParams.to_array``).
    """
    phi, dphi, theta, dtheta, psi, dpsi = x[0], x[1], x[2], x[3], x[4], x[5]
    m = p[P_M]
    im = p[P_INV_M]
    kt = p[P_KT]
    kr = p[P_KR]
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cth = math.cos(theta)
    sth = math.sin(theta)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    out[0] = dphi
    out[1] = (p[P_A1] * dtheta * dpsi - p[P_A2] * dtheta * omega_r + p[P_B1] * u2
              + (tx - kr * dphi) * p[P_INV_IXX])
    out[2] = dtheta
    out[3] = (p[P_A3] * dphi * dpsi + p[P_A4] * dphi * omega_r + p[P_B2] * u3
              + (ty - kr * dtheta) * p[P_INV_IYY])
    out[4] = dpsi
    out[5] = p[P_A5] * dphi * dtheta + p[P_B3] * u4 + (tz - kr * dpsi) * p[P_INV_IZZ]
    # Written as (thrust - weight)/m so that U1 = m g holds hover bit-exactly.
    out[6] = x[7]
    out[7] = (cphi * cth * u1 - m * p[P_G] - kt * x[7] + fz) * im
    out[8] = x[9]
    out[9] = ((cphi * sth * cpsi + sphi * spsi) * u1 - kt * x[9] + fx) * im
    out[10] = x[11]
    out[11] = ((cphi * sth * spsi - sphi * cpsi) * u1 - kt * x[11] + fy) * im


def paper_dynamics(
    x: Sequence[float] | np.ndarray,
    u: Sequence[float] | np.ndarray,
    params: QuadParams,
    force: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
    omega_r: float = 0.0,
) -> np.ndarray:
    """Evaluate the paper model's right-hand side for one state (SPEC §1).

    Parameters
    ----------
    x : array_like (12,)
        ``[phi, dphi, theta, dtheta, psi, dpsi, z, dz, x, dx, y, dy]`` [rad, rad/s, m, m/s].
    u : array_like (4,)
        ``[U1, U2, U3, U4]`` [N, N, N, N·m].
    params : QuadParams
        Vehicle parameters.
    force : array_like (3,)
        External force in the inertial frame [N].
    omega_r : float
        Residual rotor speed [rad/s].

    Returns
    -------
    ndarray (12,)
        State derivative.
    """
    xs = vector("x", x, NX)
    us = vector("u", u, 4)
    fs = vector("force", force, 3)
    wr = real("omega_r", omega_r)
    if not isinstance(params, QuadParams):
        raise InvalidParameterError(f"params must be a QuadParams, got {quote(params)}")
    out = np.empty(NX)
    paper_rhs(xs, us[0], us[1], us[2], us[3], wr, fs[0], fs[1], fs[2],
              0.0, 0.0, 0.0, params.to_array(), out)
    return out
