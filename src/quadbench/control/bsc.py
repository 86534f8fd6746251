"""Backstepping (`bsc`, docs/model.md §5) and its paper-faithful variant (`bsc-paper`).

Law per channel (Lyapunov ``V = ½e1² + ½e2²``, ``V̇ = −k1e1² − k2e2²``)::

    x2d = ẋ1d + k1 e1,  e2 = x2d − x2,
    U = (1/b) [e1 + k2 e2 − f(x) + ẍ1d + k1 (ẋ1d − x2)]

Roll ``f = a1 θ̇ψ̇ − a2 θ̇ Ωr, b = b1``; pitch ``f = a3 φ̇ψ̇ + a4 φ̇ Ωr, b = b2``; yaw
``f = a5 φ̇θ̇, b = b3``; positions give commanded accelerations to the shared allocation.
Equivalent to PD with ``Kp = 1 + k1k2, Kd = k1 + k2`` plus feedforward and cancellation,
so a constant force leaves ``e1 → −(F/m)/(1 + k1k2)``.

``bsc-paper`` keeps the paper's omissions (Saibi et al., eqs. 19–29, with the sign and index
errors of docs/model.md §9 corrected): no reference feedforward anywhere, the paper's asin
allocation, zero attitude-reference derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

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
from .allocation import wrap_angle_flag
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
    MODE_PAPER,
    attitude_model,
    outer_to_attitude,
    publish_targets,
    remember_input,
)
from .channels import bs_channel
from .gains import Gains, gain, slots

__all__ = ["BSCGains", "BSC_LANE_MEM", "attitude_bs", "bsc_compute", "bsc_lane",
           "bsc_paper_compute"]

BSC_LANE_MEM = M_FREE
"""Memory slots :func:`bsc_lane` writes: the cascade's (command filters, residual speed)."""


@dataclass(frozen=True)
class BSCGains(Gains):
    """Backstepping gains [1/s]; attitude ωn ≈ 20 rad/s, position ≈ 3.2 rad/s."""

    k1_att: float = gain(20.0, "1/s", tune=(3.0, 80.0))
    k2_att: float = gain(20.0, "1/s", tune=(3.0, 80.0))
    k1_yaw: float = gain(10.0, "1/s", tune=(2.0, 40.0))
    k2_yaw: float = gain(10.0, "1/s", tune=(2.0, 40.0))
    k1_z: float = gain(3.0, "1/s", tune=(0.5, 15.0))
    k2_z: float = gain(3.0, "1/s", tune=(0.5, 15.0))
    k1_xy: float = gain(3.0, "1/s", tune=(0.5, 15.0))
    k2_xy: float = gain(3.0, "1/s", tune=(0.5, 15.0))
    filter_wn: float = gain(50.0, "rad/s")

    def bandwidths(self) -> tuple[float, float]:
        """Slowest attitude pole vs fastest position pole [rad/s] (poles ≈ −k1, −k2)."""
        return (min(self.k1_att, self.k2_att),
                max(self.k1_z, self.k2_z, self.k1_xy, self.k2_xy))


G = slots(BSCGains)
"""Slots of :class:`BSCGains` in the kernel's gains array: ``g[G.k1_xy]``."""


@njit(cache=True, forceinline=True, error_model="numpy")
def attitude_bs(xm, att, dpsid, ddpsid, psid, k1a, k2a, k1y, k2y, pm, mem, u, lane=None):
    """Backstepping attitude laws with model cancellation; writes U2, U3, U4 into ``u``.

    Returns False only in a lane pass (``lane`` True) where the yaw error needs
    wrapping (the lane is then redone).
    """
    f_phi, f_th, f_psi = attitude_model(xm, pm, mem)
    v = bs_channel(att[ATT_PHI] - xm[X_PHI], att[ATT_DPHI], att[ATT_DDPHI], xm[X_DPHI], k1a,
                   k2a)
    u[U_ROLL] = (v - f_phi) * pm[P_INV_B1]
    v = bs_channel(att[ATT_THETA] - xm[X_THETA], att[ATT_DTHETA], att[ATT_DDTHETA],
                   xm[X_DTHETA], k1a, k2a)
    u[U_PITCH] = (v - f_th) * pm[P_INV_B2]
    e_psi, ok = wrap_angle_flag(psid - xm[X_PSI], lane)
    v = bs_channel(e_psi, dpsid, ddpsid, xm[X_DPSI], k1y, k2y)
    u[U_YAW] = (v - f_psi) * pm[P_INV_B3]
    return ok


# inlined by Numba (not LLVM): compiled once, inside the law or its lane form; ``lane`` None
# in the law leaves the lane branches out of the compile (quadbench._jit.kmath.fast_sincos_flag)
@njit(cache=True, inline="always", error_model="numpy")
def _bsc(xm, r, g, pm, mem, dtc, u, aux, att, ff, mode, lane=None):
    ax = bs_channel(r[R_P] - xm[X_X], ff * r[R_V], ff * r[R_A], xm[X_DX], g[G.k1_xy],
                    g[G.k2_xy])
    ay = bs_channel(r[R_P + 1] - xm[X_Y], ff * r[R_V + 1], ff * r[R_A + 1], xm[X_DY],
                    g[G.k1_xy], g[G.k2_xy])
    az = bs_channel(r[R_P + 2] - xm[X_Z], ff * r[R_V + 2], ff * r[R_A + 2], xm[X_DZ],
                    g[G.k1_z], g[G.k2_z])
    ok = outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, g[G.filter_wn], mode, att, lane)
    u[U_THRUST] = att[ATT_THRUST]
    ok = ok & attitude_bs(xm, att, ff * r[R_DPSI], ff * r[R_DDPSI], r[R_PSI], g[G.k1_att],
                          g[G.k2_att], g[G.k1_yaw], g[G.k2_yaw], pm, mem, u, lane)
    publish_targets(aux, att, r)
    remember_input(u, pm, mem)
    return ok


@njit(cache=True, forceinline=True, error_model="numpy")
def bsc_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Backstepping with reference feedforward and exact allocation."""
    _bsc(xm, r, g, pm, mem, dtc, u, aux, att, 1.0, MODE_EXACT, None)


@njit(cache=True, forceinline=True, error_model="numpy")
def bsc_lane(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """:func:`bsc_compute` for a lane pass: no library call; False where it must be redone.

    Where it returns True its outputs and memory equal :func:`bsc_compute`'s bit for bit
    (the same operations); elsewhere they are to be discarded and the lane redone with
    :func:`bsc_compute` from the memory as it was before.
    """
    return _bsc(xm, r, g, pm, mem, dtc, u, aux, att, 1.0, MODE_EXACT, True)


@njit(cache=True, forceinline=True, error_model="numpy")
def bsc_paper_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Paper-faithful backstepping: no feedforward, asin allocation, zero reference rates."""
    _bsc(xm, r, g, pm, mem, dtc, u, aux, att, 0.0, MODE_PAPER, None)
