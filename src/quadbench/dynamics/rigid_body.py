"""The full rigid-body "truth" plant (docs/model.md §2): quaternion attitude, body rates, motors.

State layout: see :mod:`quadbench.layout` (17 slots). Rotor thrust is ``kf Ω|Ω|``, so a
negative speed (reachable only with ideal actuators) pushes down, as U1 < 0 does in the
paper model; physical actuators never command one.

The three public functions check their arguments; the compiled kernels
(``full_rhs_lane``, ``state_to_paper[_lane]``, ``paper_to_state[_lane]``) are
internal: they read their arrays without bounds checks and only the
engine calls them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from .._checks import boolean, vector
from .._jit.kmath import fast_atan2, fast_sincos
from .._jit.nrt import ld, st
from ..errors import InvalidParameterError, quote
from ..layout import (
    D_F,
    D_TAU,
    D_WIND,
    NROT,
    NS,
    NX,
    ROT1,
    ROT2,
    ROT3,
    ROT4,
    S_P,
    S_Q,
    S_ROT,
    S_V,
    S_W,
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


@njit(cache=True, forceinline=True, error_model="numpy")
def state_to_paper_lane(b, so, L, l, x):
    """Write the paper-order Euler state (12,) of lane ``l`` of a full-state block.

    The full state of lane ``l`` is ``b[so + i·L + l]`` for slot ``i`` (see
    :func:`full_rhs_lane`). Uses the exact Z-Y-X conversion: angles from the rotation
    matrix and ``η̇ = W(η)⁻¹ ω`` (docs/model.md §2).
    """
    qw = b[so + S_Q * L + l]
    qx = b[so + (S_Q + 1) * L + l]
    qy = b[so + (S_Q + 2) * L + l]
    qz = b[so + (S_Q + 3) * L + l]
    r11 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r21 = 2.0 * (qx * qy + qw * qz)
    r31 = 2.0 * (qx * qz - qw * qy)
    r32 = 2.0 * (qy * qz + qw * qx)
    r33 = 1.0 - 2.0 * (qx * qx + qy * qy)
    phi = fast_atan2(r32, r33)
    st = -r31
    if st > 1.0:
        st = 1.0
    elif st < -1.0:
        st = -1.0
    theta = math.asin(st)
    psi = fast_atan2(r21, r11)
    p = b[so + S_W * L + l]
    q = b[so + (S_W + 1) * L + l]
    r = b[so + (S_W + 2) * L + l]
    sphi, cphi = fast_sincos(phi)
    sth, cth = fast_sincos(theta)
    a = sphi * q + cphi * r
    x[X_PHI] = phi
    x[X_DPHI] = p + a * (sth / cth)
    x[X_THETA] = theta
    x[X_DTHETA] = cphi * q - sphi * r
    x[X_PSI] = psi
    x[X_DPSI] = a / cth
    x[X_Z] = b[so + (S_P + 2) * L + l]
    x[X_DZ] = b[so + (S_V + 2) * L + l]
    x[X_X] = b[so + S_P * L + l]
    x[X_DX] = b[so + S_V * L + l]
    x[X_Y] = b[so + (S_P + 1) * L + l]
    x[X_DY] = b[so + (S_V + 1) * L + l]


@njit(cache=True, forceinline=True, error_model="numpy")
def state_to_paper(s, x):
    """Write the paper-order Euler state (12,) seen by controllers from full state ``s``."""
    state_to_paper_lane(s, 0, 1, 0, x)


@njit(cache=True, forceinline=True, error_model="numpy")
def paper_to_state_lane(x, b, so, L, l):
    """Write the full state of lane ``l`` for paper state ``x`` (rotor speeds untouched)."""
    b[so + S_P * L + l] = x[X_X]
    b[so + (S_P + 1) * L + l] = x[X_Y]
    b[so + (S_P + 2) * L + l] = x[X_Z]
    b[so + S_V * L + l] = x[X_DX]
    b[so + (S_V + 1) * L + l] = x[X_DY]
    b[so + (S_V + 2) * L + l] = x[X_DZ]
    cr = math.cos(0.5 * x[X_PHI])
    sr = math.sin(0.5 * x[X_PHI])
    cp = math.cos(0.5 * x[X_THETA])
    sp = math.sin(0.5 * x[X_THETA])
    cy = math.cos(0.5 * x[X_PSI])
    sy = math.sin(0.5 * x[X_PSI])
    # the quaternion of R = Rz(ψ) Ry(θ) Rx(φ)
    b[so + S_Q * L + l] = cr * cp * cy + sr * sp * sy
    b[so + (S_Q + 1) * L + l] = sr * cp * cy - cr * sp * sy
    b[so + (S_Q + 2) * L + l] = cr * sp * cy + sr * cp * sy
    b[so + (S_Q + 3) * L + l] = cr * cp * sy - sr * sp * cy
    phi, theta = x[X_PHI], x[X_THETA]
    dphi, dtheta, dpsi = x[X_DPHI], x[X_DTHETA], x[X_DPSI]
    # ω = W(η) η̇ for Z-Y-X angles (docs/model.md §2).
    b[so + S_W * L + l] = dphi - math.sin(theta) * dpsi
    b[so + (S_W + 1) * L + l] = math.cos(phi) * dtheta + math.sin(phi) * math.cos(theta) * dpsi
    b[so + (S_W + 2) * L + l] = (-math.sin(phi) * dtheta
                                 + math.cos(phi) * math.cos(theta) * dpsi)


@njit(cache=True, forceinline=True, error_model="numpy")
def paper_to_state(x, s):
    """Write the full state for paper state ``x`` (rotor speeds left untouched)."""
    paper_to_state_lane(x, s, 0, 1, 0)


@njit(cache=True, forceinline=True, error_model="numpy")
def full_rhs_lane(b, so, ko, wo, fo, prm, l, L, rotor_reaction):  # noqa: D417
    """Write ds/dt of the full rigid-body model for lane ``l`` of a structure-of-arrays buffer.

    Every quantity of lane ``l`` lives at ``b[offset + i·L + l]`` (see
    :func:`quadbench.dynamics.paper.paper_rhs_lane`); with ``L = 1`` blocks are vectors.

    Parameters
    ----------
    b : ndarray (float64)
        The buffer.
    so, ko : int
        Offsets of the state block (17 rows, see :mod:`quadbench.layout`) and of its
        derivative.
    wo : int
        Offset of the commanded rotor speeds [rad/s] (4 rows); with ``tau_m = 0`` the
        engine holds the rotor states equal to them and their derivative is zero.
    fo : int
        Offset of the disturbance block: force, world frame [N] (3 rows), then torque, body
        frame [N·m] (3 rows).
    prm : tuple of float
        The plant parameters and rotor effectiveness factors (1 = healthy) the model
        reads, from :func:`full_rhs_params` (shared by all lanes; passed as values, so that
        a loop over the lanes reads them once).
    l, L : int
        Lane and number of lanes.
    rotor_reaction : bool
        Include the yaw reaction −Jr dΩr/dt of accelerating rotors.
    """
    (m, kf, km, arm, jr, kt, kr, ixx, iyy, izz, tau_m, ratio, im, g, inv_tau, iixx, iiyy, iizz,
     e0, e1, e2, e3) = prm
    w1 = ld(b, so + (S_ROT + ROT1) * L + l)
    w2 = ld(b, so + (S_ROT + ROT2) * L + l)
    w3 = ld(b, so + (S_ROT + ROT3) * L + l)
    w4 = ld(b, so + (S_ROT + ROT4) * L + l)
    t1 = e0 * kf * w1 * abs(w1)
    t2 = e1 * kf * w2 * abs(w2)
    t3 = e2 * kf * w3 * abs(w3)
    t4 = e3 * kf * w4 * abs(w4)
    thrust = t1 + t2 + t3 + t4
    qw = ld(b, so + S_Q * L + l)
    qx = ld(b, so + (S_Q + 1) * L + l)
    qy = ld(b, so + (S_Q + 2) * L + l)
    qz = ld(b, so + (S_Q + 3) * L + l)
    vx = ld(b, so + S_V * L + l)
    vy = ld(b, so + (S_V + 1) * L + l)
    vz = ld(b, so + (S_V + 2) * L + l)
    bx = 2.0 * (qx * qz + qw * qy)
    by = 2.0 * (qy * qz - qw * qx)
    bz = 1.0 - 2.0 * (qx * qx + qy * qy)
    st(b, ko + S_P * L + l, vx)
    st(b, ko + (S_P + 1) * L + l, vy)
    st(b, ko + (S_P + 2) * L + l, vz)
    st(b, ko + S_V * L + l, (bx * thrust - kt * vx + ld(b, fo + D_F * L + l)) * im)
    st(b, ko + (S_V + 1) * L + l, (by * thrust - kt * vy + ld(b, fo + (D_F + 1) * L + l)) * im)
    st(b, ko + (S_V + 2) * L + l, (bz * thrust - m * g - kt * vz
                                   + ld(b, fo + (D_F + 2) * L + l)) * im)
    wp = ld(b, so + S_W * L + l)
    wq = ld(b, so + (S_W + 1) * L + l)
    wr = ld(b, so + (S_W + 2) * L + l)
    st(b, ko + S_Q * L + l, -0.5 * (qx * wp + qy * wq + qz * wr))
    st(b, ko + (S_Q + 1) * L + l, 0.5 * (qw * wp + qy * wr - qz * wq))
    st(b, ko + (S_Q + 2) * L + l, 0.5 * (qw * wq - qx * wr + qz * wp))
    st(b, ko + (S_Q + 3) * L + l, 0.5 * (qw * wr + qx * wq - qy * wp))
    mx = arm * (t4 - t2)
    my = arm * (t1 - t3)
    mz = ratio * (-t1 + t2 - t3 + t4)
    h = jr * (w1 - w2 + w3 - w4)
    if tau_m > 0.0:
        d1 = (ld(b, wo + ROT1 * L + l) - w1) * inv_tau
        d2 = (ld(b, wo + ROT2 * L + l) - w2) * inv_tau
        d3 = (ld(b, wo + ROT3 * L + l) - w3) * inv_tau
        d4 = (ld(b, wo + ROT4 * L + l) - w4) * inv_tau
        if rotor_reaction:
            mz -= jr * (d1 - d2 + d3 - d4)
    else:
        d1 = d2 = d3 = d4 = 0.0
    st(b, ko + (S_ROT + ROT1) * L + l, d1)
    st(b, ko + (S_ROT + ROT2) * L + l, d2)
    st(b, ko + (S_ROT + ROT3) * L + l, d3)
    st(b, ko + (S_ROT + ROT4) * L + l, d4)
    # I ω̇ = M − ω×Iω − ω×h − Kr ω + τ_d with h = Jr Ωr e3 (docs/model.md §2).
    st(b, ko + S_W * L + l, (mx - (izz - iyy) * wq * wr - wq * h - kr * wp
                             + ld(b, fo + D_TAU * L + l)) * iixx)
    st(b, ko + (S_W + 1) * L + l, (my - (ixx - izz) * wr * wp + wp * h - kr * wq
                                   + ld(b, fo + (D_TAU + 1) * L + l)) * iiyy)
    st(b, ko + (S_W + 2) * L + l, (mz - (iyy - ixx) * wp * wq - kr * wr
                                   + ld(b, fo + (D_TAU + 2) * L + l)) * iizz)


@njit(cache=True, forceinline=True, error_model="numpy")
def full_rhs_params(p, po, eo):
    """Return what :func:`full_rhs_lane` reads: parameters ``p[po:]``, effectiveness ``p[eo:]``."""
    return (p[po + P_M], p[po + P_KF], p[po + P_KM], p[po + P_L], p[po + P_JR], p[po + P_KT],
            p[po + P_KR], p[po + P_IXX], p[po + P_IYY], p[po + P_IZZ], p[po + P_TAUM],
            p[po + P_KM] * p[po + P_INV_KF], p[po + P_INV_M], p[po + P_G], p[po + P_INV_TAUM],
            p[po + P_INV_IXX], p[po + P_INV_IYY], p[po + P_INV_IZZ], p[eo + ROT1],
            p[eo + ROT2], p[eo + ROT3], p[eo + ROT4])


# _full_eval's one-lane buffer: state, derivative, rotor commands, force and torque (the
# disturbance rows below D_WIND), then the parameters and the rotor effectiveness
_E_S = 0
_E_K = NS
_E_W = 2 * NS
_E_F = _E_W + NROT
_E_P = _E_F + D_WIND


@njit(cache=True, error_model="numpy")
def _full_eval(s, w_cmd, f, p, eff, rotor_reaction, out):
    # one lane: state, derivative, rotor commands, disturbance, parameters, effectiveness
    b = np.empty(_E_P + p.size + NROT)
    for i in range(NS):
        b[_E_S + i] = s[i]
    for i in range(NROT):
        b[_E_W + i] = w_cmd[i]
    for i in range(D_WIND):
        b[_E_F + i] = f[i]
    po = _E_P
    for i in range(p.size):
        b[po + i] = p[i]
    for i in range(NROT):
        b[po + p.size + i] = eff[i]
    full_rhs_lane(b, _E_S, _E_K, _E_W, _E_F, full_rhs_params(b, po, po + p.size), 0, 1,
                  rotor_reaction)
    for i in range(NS):
        out[i] = b[_E_K + i]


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
        s[S_ROT:S_ROT + NROT] = vector("omega", omega, NROT)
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
    _full_eval(ss, wc, np.concatenate([f, t]), params.to_array(), np.ones(4),
               reaction, out)
    return out
