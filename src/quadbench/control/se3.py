"""Geometric tracking on SE(3) (`se3`; Lee, Leok & McClamroch, CDC 2010).

Written for z up and acceleration-normalised gains::

    a = −kx e_x − kv e_v + ẍd,  F = m (a + g e3),  U1 = F·(R e3)
    b3d = F/‖F‖,  b2d = b3d × b1c / ‖·‖ (b1c = [cψd, sψd, 0]),  b1d = b2d × b3d
    e_R = ½ (Rdᵀ R − Rᵀ Rd)^∨,  e_Ω = Ω − Rᵀ Rd Ωd
    M = J(−kR e_R − kΩ e_Ω) + Ω × JΩ − J Ω̂ Rᵀ Rd Ωd

The desired body rate Ωd is the flatness feedforward of Mellinger & Kumar (ICRA 2011):
``h = (m/‖F‖)(ȷd − (b3d·ȷd) b3d)``, ``Ωd = (−h·b2d, h·b1d, ψ̇d b3d·e3)``; the Ω̇d term is
omitted. Measured Euler angles and rates are turned into R and Ω exactly (Z-Y-X).

Tilt cone: ``F_z`` is floored at ``m·ACC_Z_FLOOR`` and, when ``‖F_h‖ > F_z tan α``, the
horizontal part of F is scaled down to ``F_z tan α`` keeping its heading. The desired
body axis ``b3d = F/‖F‖`` then makes at most the angle α with world z, i.e. the real tilt
``acos(cφd cθd)`` of the target is at most ``max_tilt``: the same cone, applied the same
way (vertical force kept), as in the shared allocation of the cascade controllers.

:func:`se3_lane` is the law's lane form, for batches (:mod:`quadbench._core.lanepass`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from .._jit.kmath import fast_asin_flag, fast_atan2_flag, fast_sincos_flag, sqrt
from ..layout import (
    A_PHID,
    A_PSID,
    A_THETAD,
    R_A,
    R_DPSI,
    R_J,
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
from ..params import P_G, P_IXX, P_IYY, P_IZZ, P_L, P_M, P_TAN_TILT
from .allocation import ACC_Z_FLOOR
from .gains import Gains, gain, slots

__all__ = ["SE3Gains", "SE3_LANE_MEM", "se3_compute", "se3_lane"]

SE3_LANE_MEM = 0
"""Memory slots :func:`se3_lane` writes: none (the law keeps no state)."""


@dataclass(frozen=True)
class SE3Gains(Gains):
    """Gains normalised by mass and inertia; position loop matches `bsc` (Kp 10, Kd 6)."""

    kx_xy: float = gain(10.0, "1/s²", tune=(1.0, 80.0))
    kv_xy: float = gain(6.0, "1/s", tune=(0.5, 30.0))
    kx_z: float = gain(10.0, "1/s²", tune=(1.0, 80.0))
    kv_z: float = gain(6.0, "1/s", tune=(0.5, 30.0))
    kr_att: float = gain(400.0, "1/s²", tune=(50.0, 3000.0))
    kw_att: float = gain(40.0, "1/s", tune=(5.0, 150.0))
    kr_yaw: float = gain(100.0, "1/s²", tune=(10.0, 1000.0))
    kw_yaw: float = gain(20.0, "1/s", tune=(2.0, 80.0))

    def bandwidths(self) -> tuple[float, float]:
        """Attitude vs position natural frequency √k [rad/s]."""
        return math.sqrt(self.kr_att), math.sqrt(max(self.kx_z, self.kx_xy))


G = slots(SE3Gains)
"""Slots of :class:`SE3Gains` in the kernel's gains array: ``g[G.kx_xy]``."""


# inlined by Numba (not LLVM): compiled once, inside the law or its lane form; ``lane`` None
# in the law leaves the lane branches out of the compile (quadbench._jit.kmath.fast_sincos_flag)
@njit(cache=True, inline="always", error_model="numpy")
def _se3(xm, r, g, pm, u, aux, w, lane=None):
    m = pm[P_M]
    grav = pm[P_G]
    sphi, cphi, ok0 = fast_sincos_flag(xm[X_PHI], lane)
    sth, cth, ok1 = fast_sincos_flag(xm[X_THETA], lane)
    spsi, cpsi, ok2 = fast_sincos_flag(xm[X_PSI], lane)
    # R = Rz(ψ)Ry(θ)Rx(φ), entries rIJ; held in locals, not in ``w``: the compiler cannot
    # tell ``w`` from ``u`` and ``aux``, so scratch stores and reloads would stay in the code
    r00 = cpsi * cth
    r01 = cpsi * sth * sphi - spsi * cphi
    r02 = cpsi * sth * cphi + spsi * sphi
    r10 = spsi * cth
    r11 = spsi * sth * sphi + cpsi * cphi
    r12 = spsi * sth * cphi - cpsi * sphi
    r20 = -sth
    r21 = cth * sphi
    r22 = cth * cphi
    # body rates from Euler rates (docs/model.md §2)
    dphi, dth, dpsi = xm[X_DPHI], xm[X_DTHETA], xm[X_DPSI]
    om0 = dphi - sth * dpsi
    om1 = cphi * dth + sphi * cth * dpsi
    om2 = -sphi * dth + cphi * cth * dpsi
    # translational law
    fx = m * (-g[G.kx_xy] * (xm[X_X] - r[R_P]) - g[G.kv_xy] * (xm[X_DX] - r[R_V]) + r[R_A])
    fy = m * (-g[G.kx_xy] * (xm[X_Y] - r[R_P + 1]) - g[G.kv_xy] * (xm[X_DY] - r[R_V + 1])
              + r[R_A + 1])
    fz = m * (-g[G.kx_z] * (xm[X_Z] - r[R_P + 2]) - g[G.kv_z] * (xm[X_DZ] - r[R_V + 2])
              + r[R_A + 2] + grav)
    if fz < m * ACC_Z_FLOOR:
        fz = m * ACC_Z_FLOOR
    fh = sqrt(fx * fx + fy * fy)
    lim = fz * pm[P_TAN_TILT]
    if fh > lim:
        fx *= lim / fh
        fy *= lim / fh
    u[U_THRUST] = fx * r02 + fy * r12 + fz * r22
    fn = sqrt(fx * fx + fy * fy + fz * fz)
    b3x, b3y, b3z = fx / fn, fy / fn, fz / fn
    c1y, c1x, ok3 = fast_sincos_flag(r[R_PSI], lane)
    # b2d = b3d × b1c, b1c = (c1x, c1y, 0)
    b2x = -b3z * c1y
    b2y = b3z * c1x
    b2z = b3x * c1y - b3y * c1x
    n2 = sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
    b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
    b1x = b2y * b3z - b2z * b3y
    b1y = b2z * b3x - b2x * b3z
    b1z = b2x * b3y - b2y * b3x
    # Rd has columns b1d, b2d, b3d; E = Rᵀ Rd, E_ij = Σ_k R_ki Rd_kj
    e00 = r00 * b1x + r10 * b1y + r20 * b1z
    e01 = r00 * b2x + r10 * b2y + r20 * b2z
    e02 = r00 * b3x + r10 * b3y + r20 * b3z
    e10 = r01 * b1x + r11 * b1y + r21 * b1z
    e11 = r01 * b2x + r11 * b2y + r21 * b2z
    e12 = r01 * b3x + r11 * b3y + r21 * b3z
    e20 = r02 * b1x + r12 * b1y + r22 * b1z
    e21 = r02 * b2x + r12 * b2y + r22 * b2z
    e22 = r02 * b3x + r12 * b3y + r22 * b3z
    # e_R = ½ (Rdᵀ R − Rᵀ Rd)^∨ = ½ (Eᵀ − E)^∨
    er0 = 0.5 * (e12 - e21)
    er1 = 0.5 * (e20 - e02)
    er2 = 0.5 * (e01 - e10)
    # feedforward body rate from jerk (Mellinger & Kumar 2011)
    jx, jy, jz = r[R_J], r[R_J + 1], r[R_J + 2]
    jb = jx * b3x + jy * b3y + jz * b3z
    hx = m / fn * (jx - jb * b3x)
    hy = m / fn * (jy - jb * b3y)
    hz = m / fn * (jz - jb * b3z)
    wd0 = -(hx * b2x + hy * b2y + hz * b2z)
    wd1 = hx * b1x + hy * b1y + hz * b1z
    wd2 = r[R_DPSI] * b3z
    # Rᵀ Rd Ωd
    q0 = e00 * wd0 + e01 * wd1 + e02 * wd2
    q1 = e10 * wd0 + e11 * wd1 + e12 * wd2
    q2 = e20 * wd0 + e21 * wd1 + e22 * wd2
    ew0, ew1, ew2 = om0 - q0, om1 - q1, om2 - q2
    ixx, iyy, izz = pm[P_IXX], pm[P_IYY], pm[P_IZZ]
    # M = J(−kR eR − kΩ eΩ) + Ω × JΩ − J (Ω × RᵀRdΩd)
    mx = (ixx * (-g[G.kr_att] * er0 - g[G.kw_att] * ew0) + (om1 * izz * om2 - om2 * iyy * om1)
          - ixx * (om1 * q2 - om2 * q1))
    my = (iyy * (-g[G.kr_att] * er1 - g[G.kw_att] * ew1) + (om2 * ixx * om0 - om0 * izz * om2)
          - iyy * (om2 * q0 - om0 * q2))
    mz = (izz * (-g[G.kr_yaw] * er2 - g[G.kw_yaw] * ew2) + (om0 * iyy * om1 - om1 * ixx * om0)
          - izz * (om0 * q1 - om1 * q0))
    u[U_ROLL] = mx / pm[P_L]
    u[U_PITCH] = my / pm[P_L]
    u[U_YAW] = mz
    # the targets' Euler angles (logged): Rd = Rz(ψd)Ry(θd)Rx(φd), so Rd₂₀ = −sin θd
    # (the lane form's asin holds for |θd| ≤ 38.7°, sin 38.7° = 0.625; the law redoes a
    # steeper target)
    phi_d, ok4 = fast_atan2_flag(b2z, b3z, lane)
    theta_d, ok5 = fast_asin_flag(-max(-1.0, min(1.0, b1z)), lane)
    aux[A_PHID] = phi_d
    aux[A_THETAD] = theta_d
    aux[A_PSID] = r[R_PSI]
    return ok0 & ok1 & ok2 & ok3 & ok4 & ok5


@njit(cache=True, forceinline=True, error_model="numpy")
def se3_compute(t, xm, r, g, pm, mem, dtc, u, aux, w):
    """Geometric SE(3) law; it uses no scratch (``w`` is left as it is)."""
    _se3(xm, r, g, pm, u, aux, w, None)


@njit(cache=True, forceinline=True, error_model="numpy")
def se3_lane(t, xm, r, g, pm, mem, dtc, u, aux, w):
    """:func:`se3_compute` for a lane pass: no library call; False where it must be redone.

    Where it returns True its outputs equal :func:`se3_compute`'s bit for bit (the same
    operations); it writes no memory (:data:`SE3_LANE_MEM`).
    """
    return _se3(xm, r, g, pm, u, aux, w, True)
