"""The paper's nonlinear model (docs/model.md §1), corrected, as a compiled right-hand side.

:func:`paper_dynamics` is the public, checked function; the kernel ``paper_rhs_lane`` is
internal (no bounds checks on its arrays) and called by the engine only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from .._checks import real, vector
from .._jit.nrt import ld, st
from ..errors import InvalidParameterError, quote
from ..layout import (
    D_F,
    D_TAU,
    D_WIND,
    NU,
    NX,
    U_PITCH,
    U_RES,
    U_ROLL,
    U_THRUST,
    U_YAW,
    X_DPHI,
    X_DPSI,
    X_DTHETA,
    X_DX,
    X_DY,
    X_DZ,
    X_PHI,
    X_PSI,
    X_THETA,
    X_X,
    X_Y,
    X_Z,
)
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


@njit(cache=True, forceinline=True, error_model="numpy")
def paper_rhs_lane(b, xo, ko, uo, fo, prm, l, L, sphi, cphi, sth, cth, spsi, cpsi):  # noqa: D417
    """Write dx/dt of the paper model for lane ``l`` of a structure-of-arrays buffer.

    Every quantity of lane ``l`` lives at ``b[offset + i·L + l]`` (row ``i`` of a block of
    ``L`` lanes); with ``L = 1`` a block is a plain vector. The sines and cosines of the
    lane's angles are arguments, so the RK4 stages can share them (see
    :func:`quadbench._jit.kmath.sincos_series`).

    Parameters
    ----------
    b : ndarray (float64)
        The buffer.
    xo : int
        Offset of the state block (12 rows, ``layout`` order).
    ko : int
        Offset of the output block (12 rows): dx/dt.
    uo : int
        Offset of the input block: U1 [N], U2, U3 [N], U4 [N·m], then the residual rotor
        speed Ω1 − Ω2 + Ω3 − Ω4 [rad/s] (5 rows).
    fo : int
        Offset of the disturbance block: force, world frame [N] (3 rows), then torque about
        the body axes [N·m] (3 rows), entering as +τ/I.
    prm : tuple of float
        The parameters the model reads, from :func:`paper_rhs_params` (shared by all
        lanes; passed as values, so that a loop over the lanes reads them once).
    l, L : int
        Lane and number of lanes.
    sphi, cphi, sth, cth, spsi, cpsi : float
        sin and cos of φ, θ, ψ of this state.
    """
    dphi = ld(b, xo + X_DPHI * L + l)
    dtheta = ld(b, xo + X_DTHETA * L + l)
    dpsi = ld(b, xo + X_DPSI * L + l)
    u1 = ld(b, uo + U_THRUST * L + l)
    u2 = ld(b, uo + U_ROLL * L + l)
    u3 = ld(b, uo + U_PITCH * L + l)
    u4 = ld(b, uo + U_YAW * L + l)
    omega_r = ld(b, uo + U_RES * L + l)
    fx = ld(b, fo + D_F * L + l)
    fy = ld(b, fo + (D_F + 1) * L + l)
    fz = ld(b, fo + (D_F + 2) * L + l)
    tx = ld(b, fo + D_TAU * L + l)
    ty = ld(b, fo + (D_TAU + 1) * L + l)
    tz = ld(b, fo + (D_TAU + 2) * L + l)
    a1, a2, a3, a4, a5, b1, b2, b3, iixx, iiyy, iizz, m, im, g, kt, kr = prm
    st(b, ko + X_PHI * L + l, dphi)
    st(b, ko + X_DPHI * L + l, a1 * dtheta * dpsi - a2 * dtheta * omega_r + b1 * u2
       + (tx - kr * dphi) * iixx)
    st(b, ko + X_THETA * L + l, dtheta)
    st(b, ko + X_DTHETA * L + l, a3 * dphi * dpsi + a4 * dphi * omega_r + b2 * u3
       + (ty - kr * dtheta) * iiyy)
    st(b, ko + X_PSI * L + l, dpsi)
    st(b, ko + X_DPSI * L + l, a5 * dphi * dtheta + b3 * u4 + (tz - kr * dpsi) * iizz)
    # Written as (thrust - weight)/m so that U1 = m g holds hover bit-exactly.
    vz = ld(b, xo + X_DZ * L + l)
    vx = ld(b, xo + X_DX * L + l)
    vy = ld(b, xo + X_DY * L + l)
    st(b, ko + X_Z * L + l, vz)
    st(b, ko + X_DZ * L + l, (cphi * cth * u1 - m * g - kt * vz + fz) * im)
    st(b, ko + X_X * L + l, vx)
    st(b, ko + X_DX * L + l, ((cphi * sth * cpsi + sphi * spsi) * u1 - kt * vx + fx) * im)
    st(b, ko + X_Y * L + l, vy)
    st(b, ko + X_DY * L + l, ((cphi * sth * spsi - sphi * cpsi) * u1 - kt * vy + fy) * im)


@njit(cache=True, forceinline=True, error_model="numpy")
def paper_rhs_params(p, po):
    """Return the parameters :func:`paper_rhs_lane` reads, from ``p[po:po + NP]``."""
    return (p[po + P_A1], p[po + P_A2], p[po + P_A3], p[po + P_A4], p[po + P_A5], p[po + P_B1],
            p[po + P_B2], p[po + P_B3], p[po + P_INV_IXX], p[po + P_INV_IYY], p[po + P_INV_IZZ],
            p[po + P_M], p[po + P_INV_M], p[po + P_G], p[po + P_KT], p[po + P_KR])


# _paper_eval's one-lane buffer: state, derivative, inputs (U, then Ωr in row U_RES), force
# and torque (the disturbance rows below D_WIND)
_E_X = 0
_E_K = NX
_E_U = 2 * NX
_E_F = _E_U + U_RES + 1


@njit(cache=True, error_model="numpy")
def _paper_eval(x, u, omega_r, f, p, out):
    # one lane: the buffer holds state, derivative, inputs and disturbance
    b = np.empty(_E_F + D_WIND)
    for i in range(NX):
        b[_E_X + i] = x[i]
    for i in range(NU):
        b[_E_U + i] = u[i]
    b[_E_U + U_RES] = omega_r
    for i in range(D_WIND):
        b[_E_F + i] = f[i]
    paper_rhs_lane(b, _E_X, _E_K, _E_U, _E_F, paper_rhs_params(p, 0), 0, 1,
                   math.sin(x[X_PHI]), math.cos(x[X_PHI]), math.sin(x[X_THETA]),
                   math.cos(x[X_THETA]), math.sin(x[X_PSI]), math.cos(x[X_PSI]))
    for i in range(NX):
        out[i] = b[_E_K + i]


def paper_dynamics(
    x: Sequence[float] | np.ndarray,
    u: Sequence[float] | np.ndarray,
    params: QuadParams,
    force: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
    omega_r: float = 0.0,
) -> np.ndarray:
    """Evaluate the paper model's right-hand side for one state (docs/model.md §1).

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
    us = vector("u", u, NU)
    fs = vector("force", force, 3)
    wr = real("omega_r", omega_r)
    if not isinstance(params, QuadParams):
        raise InvalidParameterError(f"params must be a QuadParams, got {quote(params)}")
    out = np.empty(NX)
    f6 = np.zeros(D_WIND)
    f6[D_F:D_F + 3] = fs
    _paper_eval(xs, us, wr, f6, params.to_array(), out)
    return out
