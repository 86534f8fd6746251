"""The full rigid-body "truth" plant (SPEC §2): quaternion attitude, body rates, motors.

State layout: see :mod:`quadbench.layout` (17 slots). Rotor thrust is ``kf Ω|Ω|``, so a
negative speed (reachable only with ideal actuators) pushes down, as U1 < 0 does in the
paper model; physical actuators never command one.

The three public functions check their arguments; the compiled kernels (``full_rhs``,
``state_to_paper``, ``paper_to_state``, ``euler_to_quat``) are internal: they read their
arrays without bounds checks and only the engine calls them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from .._checks import boolean, vector
from ..errors import InvalidParameterError, quote
from ..layout import NS, NX
from ..params import (
    P_G,
    P_INV_IXX,
    P_INV_IYY,
    P_INV_IZZ,
    P_INV_KF,
    P_INV_M,
    P_INV_TAUM,
    P_IXX,
    P_IYY,
    P_IZZ,
    P_JR,
    P_KF,
    P_KM,
    P_KR,
    P_KT,
    P_L,
    P_M,
    P_TAUM,
    QuadParams,
)

__all__ = ["full_dynamics", "full_state_from_paper", "paper_state_from_full"]


@njit(cache=True, inline="always", error_model="numpy")
def euler_to_quat(phi, theta, psi, q):
    """Write the unit quaternion (w, x, y, z) of R = Rz(ψ) Ry(θ) Rx(φ) into ``q``."""
    cr = math.cos(0.5 * phi)
    sr = math.sin(0.5 * phi)
    cp = math.cos(0.5 * theta)
    sp = math.sin(0.5 * theta)
    cy = math.cos(0.5 * psi)
    sy = math.sin(0.5 * psi)
    q[0] = cr * cp * cy + sr * sp * sy
    q[1] = sr * cp * cy - cr * sp * sy
    q[2] = cr * sp * cy + sr * cp * sy
    q[3] = cr * cp * sy - sr * sp * cy


@njit(cache=True, inline="always", error_model="numpy")
def state_to_paper(s, x):
    """Write the paper-order Euler state (12,) seen by controllers from full state ``s``.

    Uses the exact Z-Y-X conversion: angles from the rotation matrix and
    ``η̇ = W(η)⁻¹ ω`` (SPEC §2).
    """
    qw, qx, qy, qz = s[6], s[7], s[8], s[9]
    r11 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r21 = 2.0 * (qx * qy + qw * qz)
    r31 = 2.0 * (qx * qz - qw * qy)
    r32 = 2.0 * (qy * qz + qw * qx)
    r33 = 1.0 - 2.0 * (qx * qx + qy * qy)
    phi = math.atan2(r32, r33)
    st = -r31
    if st > 1.0:
        st = 1.0
    elif st < -1.0:
        st = -1.0
    theta = math.asin(st)
    psi = math.atan2(r21, r11)
    p, q, r = s[10], s[11], s[12]
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cth = math.cos(theta)
    a = sphi * q + cphi * r
    x[0] = phi
    x[1] = p + a * math.tan(theta)
    x[2] = theta
    x[3] = cphi * q - sphi * r
    x[4] = psi
    x[5] = a / cth
    x[6] = s[2]
    x[7] = s[5]
    x[8] = s[0]
    x[9] = s[3]
    x[10] = s[1]
    x[11] = s[4]


@njit(cache=True, inline="always", error_model="numpy")
def paper_to_state(x, s):
    """Write the full state for paper state ``x`` (rotor speeds left untouched)."""
    s[0] = x[8]
    s[1] = x[10]
    s[2] = x[6]
    s[3] = x[9]
    s[4] = x[11]
    s[5] = x[7]
    q = np.empty(4)
    euler_to_quat(x[0], x[2], x[4], q)
    for i in range(4):
        s[6 + i] = q[i]
    phi, theta = x[0], x[2]
    dphi, dtheta, dpsi = x[1], x[3], x[5]
    # ω = W(η) η̇ for Z-Y-X angles (SPEC §2).
    s[10] = dphi - math.sin(theta) * dpsi
    s[11] = math.cos(phi) * dtheta + math.sin(phi) * math.cos(theta) * dpsi
    s[12] = -math.sin(phi) * dtheta + math.cos(phi) * math.cos(theta) * dpsi


@njit(cache=True, inline="always", error_model="numpy")
def full_rhs(s, w_cmd, fx, fy, fz, tx, ty, tz, p, eff, rotor_reaction, out):  # noqa: D417
    """Write ds/dt of the full rigid-body model into ``out`` (shape (17,)).

    Parameters
    ----------
    s : ndarray (17,)
        Full state (see :mod:`quadbench.layout`).
    w_cmd : ndarray (4,)
        Commanded rotor speeds [rad/s]; with ``tau_m = 0`` the engine holds the rotor
        states equal to it and their derivative is zero.
    fx, fy, fz : float
        External force, world frame [N].
    tx, ty, tz : float
        External torque, body frame [N·m].
    p : ndarray (NP,)
        Plant parameters.
    eff : ndarray (4,)
        Rotor effectiveness factors (1 = healthy).
    rotor_reaction : bool
        Include the yaw reaction −Jr dΩr/dt of accelerating rotors.
    """
    m = p[P_M]
    kf = p[P_KF]
    km = p[P_KM]
    l = p[P_L]
    jr = p[P_JR]
    kt = p[P_KT]
    kr = p[P_KR]
    ixx = p[P_IXX]
    iyy = p[P_IYY]
    izz = p[P_IZZ]
    tau_m = p[P_TAUM]
    w1, w2, w3, w4 = s[13], s[14], s[15], s[16]
    t1 = eff[0] * kf * w1 * abs(w1)
    t2 = eff[1] * kf * w2 * abs(w2)
    t3 = eff[2] * kf * w3 * abs(w3)
    t4 = eff[3] * kf * w4 * abs(w4)
    ratio = km * p[P_INV_KF]
    im = p[P_INV_M]
    thrust = t1 + t2 + t3 + t4
    qw, qx, qy, qz = s[6], s[7], s[8], s[9]
    bx = 2.0 * (qx * qz + qw * qy)
    by = 2.0 * (qy * qz - qw * qx)
    bz = 1.0 - 2.0 * (qx * qx + qy * qy)
    out[0] = s[3]
    out[1] = s[4]
    out[2] = s[5]
    out[3] = (bx * thrust - kt * s[3] + fx) * im
    out[4] = (by * thrust - kt * s[4] + fy) * im
    out[5] = (bz * thrust - m * p[P_G] - kt * s[5] + fz) * im
    wp, wq, wr = s[10], s[11], s[12]
    out[6] = -0.5 * (qx * wp + qy * wq + qz * wr)
    out[7] = 0.5 * (qw * wp + qy * wr - qz * wq)
    out[8] = 0.5 * (qw * wq - qx * wr + qz * wp)
    out[9] = 0.5 * (qw * wr + qx * wq - qy * wp)
    mx = l * (t4 - t2)
    my = l * (t1 - t3)
    mz = ratio * (-t1 + t2 - t3 + t4)
    h = jr * (w1 - w2 + w3 - w4)
    if tau_m > 0.0:
        inv_tau = p[P_INV_TAUM]
        for i in range(4):
            out[13 + i] = (w_cmd[i] - s[13 + i]) * inv_tau
        if rotor_reaction:
            mz -= jr * (out[13] - out[14] + out[15] - out[16])
    else:
        for i in range(4):
            out[13 + i] = 0.0
    # I ω̇ = M − ω×Iω − ω×h − Kr ω + τ_d with h = Jr Ωr e3 (SPEC §2).
    out[10] = (mx - (izz - iyy) * wq * wr - wq * h - kr * wp + tx) * p[P_INV_IXX]
    out[11] = (my - (ixx - izz) * wr * wp + wp * h - kr * wq + ty) * p[P_INV_IYY]
    out[12] = (mz - (iyy - ixx) * wp * wq - kr * wr + tz) * p[P_INV_IZZ]


def full_state_from_paper(
    x: Sequence[float] | np.ndarray, omega: Sequence[float] | np.ndarray | None = None
) -> np.ndarray:
    """Return the full state (17,) for a paper-order state ``x`` (12,).

    ``omega`` gives the rotor speeds [rad/s] (default zero).
    """
    xs = vector("x", x, NX)
    s = np.zeros(NS)
    paper_to_state(xs, s)
    if omega is not None:
        s[13:17] = vector("omega", omega, 4)
    return s


def paper_state_from_full(s: Sequence[float] | np.ndarray) -> np.ndarray:
    """Return the paper-order Euler state (12,) of a full state (17,)."""
    ss = vector("s", s, NS)
    x = np.empty(NX)
    state_to_paper(ss, x)
    return x


def full_dynamics(
    s: Sequence[float] | np.ndarray,
    omega_cmd: Sequence[float] | np.ndarray,
    params: QuadParams,
    force: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
    torque: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
    rotor_reaction: bool = False,
) -> np.ndarray:
    """Evaluate the full model's right-hand side (17,) for one state.

    Parameters
    ----------
    s : array_like (17,)
        Full state.
    omega_cmd : array_like (4,)
        Commanded rotor speeds [rad/s].
    params : QuadParams
        Vehicle parameters.
    force : array_like (3,)
        External force, world frame [N].
    torque : array_like (3,)
        External torque, body frame [N·m].
    rotor_reaction : bool
        Include the yaw reaction of accelerating rotors.
    """
    ss = vector("s", s, NS)
    wc = vector("omega_cmd", omega_cmd, 4)
    f = vector("force", force, 3)
    t = vector("torque", torque, 3)
    reaction = boolean("rotor_reaction", rotor_reaction)
    if not isinstance(params, QuadParams):
        raise InvalidParameterError(f"params must be a QuadParams, got {quote(params)}")
    out = np.empty(NS)
    full_rhs(ss, wc, f[0], f[1], f[2], t[0], t[1], t[2], params.to_array(), np.ones(4),
             reaction, out)
    return out
