"""PID cascade (`pid`): PD plus integral action with anti-windup, and feedforward.

Position: ``a = ẍd + Kp e + Kd ė + Ki χ`` with ``χ = ∫e dt`` clamped so that
``|Ki χ| ≤ i_limit`` (clamping anti-windup, Åström & Hägglund 2006, §3.5); yaw likewise.
Attitude: ``U = (1/b)(φ̈d + Kp e1 + Kd ė1)`` with command-filtered references.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from .._jit.plain import plain
from ..layout import (
    R_A,
    R_DDPSI,
    R_DPSI,
    R_P,
    R_PSI,
    R_V,
    U_PITCH,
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
from ..params import P_INV_B1, P_INV_B2, P_INV_B3
from .allocation import wrap_angle
from .cascade import (
    ATT_DDPHI,
    ATT_DDTHETA,
    ATT_DPHI,
    ATT_DTHETA,
    ATT_PHI,
    ATT_THETA,
    ATT_THRUST,
    M_FREE,
    MODE_EXACT,
    outer_to_attitude,
    publish_targets,
)
from .gains import Gains, gain, slots

__all__ = ["PIDGains", "pid_compute"]


@dataclass(frozen=True)
class PIDGains(Gains):
    """PID gains; position loop s³ + Kd s² + Kp s + Ki is stable (Kd·Kp > Ki)."""

    kp_att: float = gain(400.0, "1/s²", tune=(50.0, 3000.0))
    kd_att: float = gain(40.0, "1/s", tune=(5.0, 150.0))
    kp_yaw: float = gain(100.0, "1/s²", tune=(10.0, 1000.0))
    kd_yaw: float = gain(20.0, "1/s", tune=(2.0, 80.0))
    ki_yaw: float = gain(20.0, "1/s³", strict=False, tune=(0.5, 200.0))
    kp_z: float = gain(6.0, "1/s²", tune=(0.5, 60.0))
    kd_z: float = gain(5.0, "1/s", tune=(0.5, 20.0))
    ki_z: float = gain(4.0, "1/s³", strict=False, tune=(0.1, 50.0))
    kp_xy: float = gain(6.0, "1/s²", tune=(0.5, 60.0))
    kd_xy: float = gain(5.0, "1/s", tune=(0.5, 20.0))
    ki_xy: float = gain(4.0, "1/s³", strict=False, tune=(0.1, 50.0))
    i_limit: float = gain(3.0, "m/s² (rad/s² for yaw)")
    filter_wn: float = gain(50.0, "rad/s")

    def bandwidths(self) -> tuple[float, float]:
        """Attitude vs position natural frequency √kp [rad/s]."""
        return math.sqrt(self.kp_att), math.sqrt(max(self.kp_z, self.kp_xy))


G = slots(PIDGains)
"""Slots of :class:`PIDGains` in the kernel's gains array: ``g[G.kp_xy]``."""

_I_X, _I_Y, _I_Z, _I_PSI = 0, 1, 2, 3
"""Memory slots of the integrators χ, after ``M_FREE``: ``mem[M_FREE + _I_X]``."""


@njit(cache=True, forceinline=True, error_model="numpy")
def _integrate(mem, i, e, ki, dtc, lim):
    # Clamp the integral so its contribution ki·χ stays within ±lim (no windup).
    chi = mem[i] + e * dtc
    if ki > 0.0:
        bound = lim / ki
        if chi > bound:
            chi = bound
        elif chi < -bound:
            chi = -bound
    mem[i] = chi
    return ki * chi


@njit(cache=True, forceinline=True, error_model="numpy")
def pid_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """PID law; integrators live in ``mem[M_FREE:M_FREE+4]`` (x, y, z, ψ)."""
    lim = g[G.i_limit]
    ex = r[R_P] - xm[X_X]
    ey = r[R_P + 1] - xm[X_Y]
    ez = r[R_P + 2] - xm[X_Z]
    # a plain first slot: _integrate compiles once for all four calls (quadbench._jit.plain)
    ax = r[R_A] + g[G.kp_xy] * ex + g[G.kd_xy] * (r[R_V] - xm[X_DX]) + _integrate(
        mem, plain(M_FREE + _I_X), ex, g[G.ki_xy], dtc, lim)
    ay = r[R_A + 1] + g[G.kp_xy] * ey + g[G.kd_xy] * (r[R_V + 1] - xm[X_DY]) + _integrate(
        mem, M_FREE + _I_Y, ey, g[G.ki_xy], dtc, lim)
    az = r[R_A + 2] + g[G.kp_z] * ez + g[G.kd_z] * (r[R_V + 2] - xm[X_DZ]) + _integrate(
        mem, M_FREE + _I_Z, ez, g[G.ki_z], dtc, lim)
    outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, att, None)
    u[U_THRUST] = att[ATT_THRUST]
    u[U_ROLL] = (att[ATT_DDPHI] + g[G.kp_att] * (att[ATT_PHI] - xm[X_PHI])
            + g[G.kd_att] * (att[ATT_DPHI] - xm[X_DPHI])) * pm[P_INV_B1]
    u[U_PITCH] = (att[ATT_DDTHETA] + g[G.kp_att] * (att[ATT_THETA] - xm[X_THETA])
            + g[G.kd_att] * (att[ATT_DTHETA] - xm[X_DTHETA])) * pm[P_INV_B2]
    epsi = wrap_angle(r[R_PSI] - xm[X_PSI])
    u[U_YAW] = (r[R_DDPSI] + g[G.kp_yaw] * epsi + g[G.kd_yaw] * (r[R_DPSI] - xm[X_DPSI])
            + _integrate(mem, M_FREE + _I_PSI, epsi, g[G.ki_yaw], dtc, lim)) * pm[P_INV_B3]
    publish_targets(aux, att, r)
