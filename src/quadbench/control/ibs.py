"""Integral backstepping (`ibs`; Bouabdallah & Siegwart, IROS 2007), docs/model.md §5.

Per channel, with ``χ = ∫e1 dt``::

    x2d = ẋ1d + c1 e1 + λχ,  e2 = x2d − x2,
    U = (1/b) [−f + ẍ1d + (1 − c1² + λ) e1 + (c1 + c2) e2 − c1 λ χ]

``V = ½e1² + ½e2² + ½λχ²`` gives ``V̇ = −c1e1² − c2e2²``; a constant disturbance leaves no
steady offset (``e1 → 0``, ``χ`` absorbs it).
"""

from __future__ import annotations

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
    attitude_model,
    outer_to_attitude,
    publish_targets,
    remember_input,
)
from .channels import ibs_channel
from .gains import Gains, gain, slots

__all__ = ["IBSGains", "ibs_compute"]


@dataclass(frozen=True)
class IBSGains(Gains):
    """Gains; position poles of s³+(c1+c2)s²+(c1c2+1+λ)s+λc2 at −1 and −1.5 ± 1.3j."""

    c1_att: float = gain(20.0, "1/s", tune=(3.0, 80.0))
    c2_att: float = gain(20.0, "1/s", tune=(3.0, 80.0))
    lam_att: float = gain(100.0, "1/s²", strict=False, tune=(5.0, 1000.0))
    c1_yaw: float = gain(10.0, "1/s", tune=(2.0, 40.0))
    c2_yaw: float = gain(10.0, "1/s", tune=(2.0, 40.0))
    lam_yaw: float = gain(20.0, "1/s²", strict=False, tune=(1.0, 200.0))
    c1_z: float = gain(2.0, "1/s", tune=(0.3, 15.0))
    c2_z: float = gain(2.0, "1/s", tune=(0.3, 15.0))
    lam_z: float = gain(2.0, "1/s²", strict=False, tune=(0.05, 30.0))
    c1_xy: float = gain(2.0, "1/s", tune=(0.3, 15.0))
    c2_xy: float = gain(2.0, "1/s", tune=(0.3, 15.0))
    lam_xy: float = gain(2.0, "1/s²", strict=False, tune=(0.05, 30.0))
    filter_wn: float = gain(50.0, "rad/s")

    def bandwidths(self) -> tuple[float, float]:
        """Slowest attitude vs fastest position gain [rad/s]."""
        return (min(self.c1_att, self.c2_att),
                max(self.c1_z, self.c2_z, self.c1_xy, self.c2_xy))


G = slots(IBSGains)
"""Slots of :class:`IBSGains` in the kernel's gains array: ``g[G.c1_xy]``."""

_I_X, _I_Y, _I_Z, _I_PHI, _I_THETA, _I_PSI = range(6)
"""Memory slots of the channels' integrals χ, after ``M_FREE``: ``mem[M_FREE + _I_X]``."""


@njit(cache=True, forceinline=True, error_model="numpy")
def _channel(mem, i, e1, dx1d, ddx1d, x2, c1, c2, lam, dtc):
    v = ibs_channel(e1, mem[i], dx1d, ddx1d, x2, c1, c2, lam)
    mem[i] += e1 * dtc
    return v


@njit(cache=True, forceinline=True, error_model="numpy")
def ibs_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Integral backstepping on all six channels (integrals in ``mem[M_FREE:M_FREE+6]``)."""
    m0 = plain(M_FREE)  # plain: each helper below compiles once (quadbench._jit.plain)
    ax = _channel(mem, m0 + _I_X, r[R_P] - xm[X_X], r[R_V], r[R_A], xm[X_DX], g[G.c1_xy],
                  g[G.c2_xy], g[G.lam_xy], dtc)
    ay = _channel(mem, m0 + _I_Y, r[R_P + 1] - xm[X_Y], r[R_V + 1], r[R_A + 1], xm[X_DY],
                  g[G.c1_xy], g[G.c2_xy], g[G.lam_xy], dtc)
    az = _channel(mem, m0 + _I_Z, r[R_P + 2] - xm[X_Z], r[R_V + 2], r[R_A + 2], xm[X_DZ],
                  g[G.c1_z], g[G.c2_z], g[G.lam_z], dtc)
    outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, att, None)
    u[U_THRUST] = att[ATT_THRUST]
    dphi = xm[X_DPHI]
    dth = xm[X_DTHETA]
    dpsi = xm[X_DPSI]
    f_phi, f_th, f_psi = attitude_model(xm, pm, mem)
    v = _channel(mem, m0 + _I_PHI, att[ATT_PHI] - xm[X_PHI], att[ATT_DPHI], att[ATT_DDPHI],
                 dphi, g[G.c1_att], g[G.c2_att], g[G.lam_att], dtc)
    u[U_ROLL] = (v - f_phi) * pm[P_INV_B1]
    v = _channel(mem, m0 + _I_THETA, att[ATT_THETA] - xm[X_THETA], att[ATT_DTHETA],
                 att[ATT_DDTHETA], dth, g[G.c1_att], g[G.c2_att], g[G.lam_att], dtc)
    u[U_PITCH] = (v - f_th) * pm[P_INV_B2]
    v = _channel(mem, m0 + _I_PSI, wrap_angle(r[R_PSI] - xm[X_PSI]), r[R_DPSI], r[R_DDPSI], dpsi,
                 g[G.c1_yaw], g[G.c2_yaw], g[G.lam_yaw], dtc)
    u[U_YAW] = (v - f_psi) * pm[P_INV_B3]
    publish_targets(aux, att, r)
    remember_input(u, pm, mem)
