"""The cascade shared by every controller: outer acceleration → attitude targets (docs/model.md §4).

Memory slots used here (every controller's memory array starts with them): the roll
and pitch command filters and the residual rotor speed implied by the last command.
"""

from __future__ import annotations

import math

from numba import njit

from .._jit.kmath import sqrt
from .._jit.plain import plain
from ..layout import (
    A_PHID,
    A_PSID,
    A_THETAD,
    R_ATT_MODE,
    R_PHI,
    R_PSI,
    R_THETA,
    U_PITCH,
    U_ROLL,
    U_THRUST,
    U_YAW,
    X_DPHI,
    X_DPSI,
    X_DTHETA,
    X_PHI,
    X_PSI,
    X_THETA,
)
from ..params import P_A1, P_A2, P_A3, P_A4, P_A5, P_G, P_INV_KF, P_INV_KM, P_M
from .allocation import AL_PHI, AL_THETA, AL_THRUST, allocate, allocate_paper
from .filters import command_filter

__all__ = [
    "ATT_DDPHI", "ATT_DDTHETA", "ATT_DPHI", "ATT_DTHETA", "ATT_PHI", "ATT_THETA", "ATT_THRUST",
    "M_FREE", "M_OMR", "NATT", "NMEM", "attitude_model", "outer_to_attitude", "publish_targets",
    "remember_input",
]

M_FILT_PHI = 0
M_FILT_THETA = 4
M_OMR = 8
M_FREE = 10
NMEM = 64

MODE_EXACT = 0
MODE_PAPER = 1

ATT_THRUST, ATT_PHI, ATT_DPHI, ATT_DDPHI, ATT_THETA, ATT_DTHETA, ATT_DDTHETA = range(7)
"""Slots of the attitude targets ``att`` that :func:`outer_to_attitude` writes (the law's
work array): U1 [N], φd, φ̇d, φ̈d, θd, θ̇d, θ̈d [rad, rad/s, rad/s²]. The allocation writes
its output (``AL_*``) into the same array first: U1 and φd are already in place, θd moves."""
NATT = 7
assert ATT_THRUST == AL_THRUST and ATT_PHI == AL_PHI


@njit(cache=True, forceinline=True, error_model="numpy")
def outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, wn, mode, att, lane=None):
    """Turn a commanded acceleration into thrust and filtered attitude targets.

    Parameters
    ----------
    ax, ay, az : float
        Commanded acceleration, world frame [m/s²].
    xm : ndarray (12,)
        Measured paper state.
    r : ndarray (NREF,)
        Reference row (an attitude-mode row overrides roll and pitch targets).
    pm : ndarray (NP,)
        Controller model parameters.
    mem : ndarray (NMEM,)
        Controller memory.
    dtc : float
        Control period [s].
    wn : float
        Command-filter natural frequency [rad/s].
    mode : int
        ``MODE_EXACT`` (atan2 allocation, filtered derivatives) or ``MODE_PAPER`` (the
        paper's asin allocation, attitude-reference derivatives zero).
    att : ndarray (NATT,)
        Output: U1 [N], φd, φ̇d, φ̈d, θd, θ̇d, θ̈d [rad, rad/s, rad/s²] (``ATT_*`` slots).
    lane : None or bool
        True in a lane pass (``MODE_EXACT`` only): no library call, and the attitude-mode
        and paper branches are left out; returns False where the lane must be redone by
        the law (an attitude-mode row, a fast function that does
        not hold, a filter not started).

    Returns
    -------
    bool
        True (always, unless ``lane``).
    """
    phi = xm[X_PHI]
    theta = xm[X_THETA]
    psi = xm[X_PSI]
    if lane is not None and lane:
        ok = allocate(ax, ay, az, psi, pm, att, lane)
        ok = ok & (r[R_ATT_MODE] == 0.0) & (mode == MODE_EXACT)
        phi_raw = att[AL_PHI]
        theta_raw = att[AL_THETA]
        ok = ok & command_filter(phi_raw, wn, dtc, mem, plain(M_FILT_PHI), att, plain(ATT_PHI),
                                 lane)
        return ok & command_filter(theta_raw, wn, dtc, mem, plain(M_FILT_THETA), att,
                                   plain(ATT_THETA), lane)
    if r[R_ATT_MODE] != 0.0:
        # Attitude regulation: exact targets with zero derivatives; thrust holds altitude.
        bz = az + pm[P_G]
        att[ATT_THRUST] = pm[P_M] * bz / (math.cos(phi) * math.cos(theta))
        att[ATT_PHI] = r[R_PHI]
        att[ATT_DPHI] = 0.0
        att[ATT_DDPHI] = 0.0
        att[ATT_THETA] = r[R_THETA]
        att[ATT_DTHETA] = 0.0
        att[ATT_DDTHETA] = 0.0
        return True
    if mode == MODE_PAPER:
        allocate_paper(ax, ay, az, phi, theta, psi, pm, att)
        att[ATT_THETA] = att[AL_THETA]
        att[ATT_DPHI] = 0.0
        att[ATT_DDPHI] = 0.0
        att[ATT_DTHETA] = 0.0
        att[ATT_DDTHETA] = 0.0
        return True
    allocate(ax, ay, az, psi, pm, att)
    phi_raw = att[AL_PHI]
    theta_raw = att[AL_THETA]
    # plain slots: one compile of the filter for both calls (quadbench._jit.plain)
    command_filter(phi_raw, wn, dtc, mem, plain(M_FILT_PHI), att, plain(ATT_PHI))
    command_filter(theta_raw, wn, dtc, mem, plain(M_FILT_THETA), att, plain(ATT_THETA))
    return True


@njit(cache=True, forceinline=True, error_model="numpy")
def remember_input(u, pm, mem):
    """Store the residual rotor speed [rad/s] the model predicts for command ``u``."""
    ikf = pm[P_INV_KF]
    a = u[U_THRUST] * (0.25 * ikf)
    b = u[U_ROLL] * (0.5 * ikf)
    c = u[U_PITCH] * (0.5 * ikf)
    d = u[U_YAW] * (0.25 * pm[P_INV_KM])
    # Same formula as mixer.mix_sq/omega_residual, on scalars (no allocation per step).
    mem[M_OMR] = (sqrt(max(a + c - d, 0.0)) - sqrt(max(a - b + d, 0.0))
                  + sqrt(max(a - c - d, 0.0)) - sqrt(max(a + b + d, 0.0)))


@njit(cache=True, forceinline=True, error_model="numpy")
def attitude_model(xm, pm, mem):
    """Return the model terms f(x) of roll, pitch and yaw [rad/s²] (docs/model.md §1, §5).

    ``f_φ = a1 θ̇ψ̇ − a2 θ̇ Ωr``, ``f_θ = a3 φ̇ψ̇ + a4 φ̇ Ωr``, ``f_ψ = a5 φ̇θ̇``, with Ωr the
    residual rotor speed implied by the previous command.
    """
    dphi = xm[X_DPHI]
    dth = xm[X_DTHETA]
    dpsi = xm[X_DPSI]
    omr = mem[M_OMR]
    return (pm[P_A1] * dth * dpsi - pm[P_A2] * dth * omr,
            pm[P_A3] * dphi * dpsi + pm[P_A4] * dphi * omr,
            pm[P_A5] * dphi * dth)


@njit(cache=True, forceinline=True, error_model="numpy")
def publish_targets(aux, att, r):
    """Log the attitude targets φd, θd (from ``outer_to_attitude``) and ψd in ``aux``."""
    aux[A_PHID] = att[ATT_PHI]
    aux[A_THETAD] = att[ATT_THETA]
    aux[A_PSID] = r[R_PSI]
