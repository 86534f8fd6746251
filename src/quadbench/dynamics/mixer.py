"""Mixing between the virtual inputs U and the rotor speeds (docs/model.md §1.1).

Rotor layout (docs/model.md §1): rotor 1 at −x_b, 2 at −y_b, 3 at +x_b, 4 at +y_b; rotors 1 and 3
spin counter-clockwise seen from +z_b.

:func:`mix` and :func:`unmix` are the public, checked functions. The compiled kernels
(``mix_sq``, ``unmix_sq``, ``actuate``, ``omega_residual``) are internal: they read their
array arguments without bounds checks, at full speed, so only the engine calls them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from .._checks import vector
from ..errors import InvalidParameterError, quote
from ..layout import NROT, NU, ROT1, ROT2, ROT3, ROT4, U_PITCH, U_ROLL, U_THRUST, U_YAW
from ..params import P_INV_KF, P_INV_KM, P_KF, P_KM, P_WMAX, P_WMIN, QuadParams

__all__ = ["mix", "unmix"]

FLAG_SATURATED = 1
FLAG_NONPHYSICAL = 2


@njit(cache=True, forceinline=True, error_model="numpy")
def mix_sq(u1, u2, u3, u4, inv_kf, inv_km, w2):
    """Write the squared rotor speeds [rad²/s²] that realise U into ``w2`` (shape (4,)).

    Takes the reciprocals ``1/kf`` and ``1/km``: it runs every control step.
    """
    a = u1 * (0.25 * inv_kf)
    b = u2 * (0.5 * inv_kf)
    c = u3 * (0.5 * inv_kf)
    d = u4 * (0.25 * inv_km)
    w2[ROT1] = a + c - d
    w2[ROT2] = a - b + d
    w2[ROT3] = a - c - d
    w2[ROT4] = a + b + d


@njit(cache=True, forceinline=True, error_model="numpy")
def unmix_sq(w2, kf, km, u):
    """Write U = [U1 N, U2 N, U3 N, U4 N·m] produced by squared speeds ``w2`` into ``u``."""
    u[U_THRUST] = kf * (w2[ROT1] + w2[ROT2] + w2[ROT3] + w2[ROT4])
    u[U_ROLL] = kf * (w2[ROT4] - w2[ROT2])
    u[U_PITCH] = kf * (w2[ROT1] - w2[ROT3])
    u[U_YAW] = km * (-w2[ROT1] + w2[ROT2] - w2[ROT3] + w2[ROT4])


@njit(cache=True, forceinline=True, error_model="numpy")
def omega_residual(w2):
    """Residual rotor speed Ω1 − Ω2 + Ω3 − Ω4 [rad/s] from squared speeds (negatives as 0)."""
    return (math.sqrt(max(w2[ROT1], 0.0)) - math.sqrt(max(w2[ROT2], 0.0))
            + math.sqrt(max(w2[ROT3], 0.0)) - math.sqrt(max(w2[ROT4], 0.0)))


@njit(cache=True, forceinline=True, error_model="numpy")
def actuate(u_cmd, p, physical, eff, w2, u_out):
    """Turn commanded U into rotor speeds² and the U actually produced.

    Parameters
    ----------
    u_cmd : ndarray (4,)
        Commanded U [N, N, N, N·m].
    p : ndarray (NP,)
        Plant parameters.
    physical : bool
        Clip each Ω² to [Ωmin², Ωmax²] and recompute U from the clipped speeds.
    eff : ndarray (4,)
        Rotor effectiveness (1 = healthy); scales each rotor's thrust and torque.
    w2 : ndarray (4,)
        Output: commanded squared rotor speeds, clipped when ``physical``.
    u_out : ndarray (4,)
        Output: U produced by the rotors.

    Returns
    -------
    int
        Bit flags: ``FLAG_SATURATED`` (a rotor was clipped), ``FLAG_NONPHYSICAL``
        (ideal actuators asked for U1 < 0 or a negative Ω²).
    """
    kf = p[P_KF]
    km = p[P_KM]
    mix_sq(u_cmd[U_THRUST], u_cmd[U_ROLL], u_cmd[U_PITCH], u_cmd[U_YAW], p[P_INV_KF],
           p[P_INV_KM], w2)
    flags = 0
    healthy = (eff[ROT1] == 1.0 and eff[ROT2] == 1.0 and eff[ROT3] == 1.0
               and eff[ROT4] == 1.0)
    if physical:
        lo = p[P_WMIN] * p[P_WMIN]
        hi = p[P_WMAX] * p[P_WMAX]
        for i in range(NROT):
            if w2[i] < lo:
                w2[i] = lo
                flags |= FLAG_SATURATED
            elif w2[i] > hi:
                w2[i] = hi
                flags |= FLAG_SATURATED
    else:
        if (u_cmd[U_THRUST] < 0.0 or w2[ROT1] < 0.0 or w2[ROT2] < 0.0 or w2[ROT3] < 0.0
                or w2[ROT4] < 0.0):
            flags |= FLAG_NONPHYSICAL
    if healthy and flags & FLAG_SATURATED == 0:
        # Ideal (or unclipped) actuators pass U unchanged: no round-off from the round trip.
        for i in range(NU):
            u_out[i] = u_cmd[i]
    else:
        e0 = eff[ROT1] * w2[ROT1]
        e1 = eff[ROT2] * w2[ROT2]
        e2 = eff[ROT3] * w2[ROT3]
        e3 = eff[ROT4] * w2[ROT4]
        u_out[U_THRUST] = kf * (e0 + e1 + e2 + e3)
        u_out[U_ROLL] = kf * (e3 - e1)
        u_out[U_PITCH] = kf * (e0 - e2)
        u_out[U_YAW] = km * (-e0 + e1 - e2 + e3)
    return flags


def _params(params: object) -> QuadParams:
    if not isinstance(params, QuadParams):
        raise InvalidParameterError(f"params must be a QuadParams, got {quote(params)}")
    return params


def mix(u: Sequence[float] | np.ndarray, params: QuadParams) -> np.ndarray:
    """Return the squared rotor speeds (4,) [rad²/s²] that realise ``u = [U1..U4]``.

    ``u`` must be 4 finite numbers [N, N, N, N·m]; anything else raises
    :class:`~quadbench.errors.InvalidParameterError` naming ``u``.
    """
    us = vector("u", u, NU)
    params = _params(params)
    w2 = np.empty(NROT)
    mix_sq(us[U_THRUST], us[U_ROLL], us[U_PITCH], us[U_YAW], 1.0 / params.kf, 1.0 / params.km,
           w2)
    return w2


def unmix(omega_sq: Sequence[float] | np.ndarray, params: QuadParams) -> np.ndarray:
    """Return ``U = [U1, U2, U3, U4]`` [N, N, N, N·m] produced by squared speeds (4,).

    ``omega_sq`` must be 4 finite numbers [rad²/s²].
    """
    w2 = vector("omega_sq", omega_sq, NROT)
    params = _params(params)
    u = np.empty(NU)
    unmix_sq(w2, params.kf, params.km, u)
    return u
