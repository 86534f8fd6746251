"""Sliding-mode cascade (`smc`, docs/model.md §5; the paper's SMC with its sign switching).

Per channel: surface ``s = ė1 + λ e1``, reaching law ``ṡ = −K sw(s) − η s``::

    U = (1/b) [ẍ1d + λ(ẋ1d − x2) − f(x) + K sw(s) + η s]

``sw`` is sign (default, as in the paper: it chatters), sat(s/Φ) (boundary layer) or
tanh(s/Φ). A matched disturbance is rejected only while K exceeds its bound in the
channel's acceleration units (Utkin 1977; Slotine & Li 1991, ch. 7).
"""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from ..layout import (
    A_S,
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
    attitude_model,
    outer_to_attitude,
    publish_targets,
    remember_input,
)
from .channels import SW_TANH, smc_channel
from .gains import Gains, gain, slots

__all__ = ["SMCGains", "SMC_LANE_MEM", "SWITCHING", "smc_compute", "smc_lane"]

SMC_LANE_MEM = M_FREE
"""Memory slots :func:`smc_lane` writes: the cascade's (command filters, residual speed)."""

SWITCHING = {"sign": 0.0, "sat": 1.0, "tanh": 2.0}


@dataclass(frozen=True)
class SMCGains(Gains):
    """Sliding-mode gains. ``switching``: 0 sign, 1 sat, 2 tanh (see :data:`SWITCHING`)."""

    lam_att: float = gain(20.0, "1/s", tune=(3.0, 80.0))
    k_att: float = gain(2.0, "rad/s²", tune=(0.1, 20.0))
    eta_att: float = gain(20.0, "1/s", strict=False, tune=(1.0, 80.0))
    lam_yaw: float = gain(10.0, "1/s", tune=(2.0, 40.0))
    k_yaw: float = gain(1.0, "rad/s²", tune=(0.05, 10.0))
    eta_yaw: float = gain(10.0, "1/s", strict=False, tune=(1.0, 40.0))
    lam_z: float = gain(2.0, "1/s", tune=(0.3, 15.0))
    k_z: float = gain(0.5, "m/s²", tune=(0.02, 5.0))
    eta_z: float = gain(2.0, "1/s", strict=False, tune=(0.3, 15.0))
    lam_xy: float = gain(2.0, "1/s", tune=(0.3, 15.0))
    k_xy: float = gain(0.5, "m/s²", tune=(0.02, 5.0))
    eta_xy: float = gain(2.0, "1/s", strict=False, tune=(0.3, 15.0))
    phi_att: float = gain(0.05, "rad/s")
    phi_pos: float = gain(0.05, "m/s")
    switching: float = gain(0.0, "-", minimum=0.0, strict=False)
    filter_wn: float = gain(50.0, "rad/s")

    def bandwidths(self) -> tuple[float, float]:
        """Slowest attitude vs fastest position surface/reaching rate [rad/s]."""
        return (min(self.lam_att, self.eta_att) if self.eta_att > 0 else self.lam_att,
                max(self.lam_z, self.lam_xy, self.eta_z, self.eta_xy))

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.switching not in SWITCHING.values():
            from ..errors import InvalidParameterError

            raise InvalidParameterError(
                f"SMCGains.switching must be 0 (sign), 1 (sat) or 2 (tanh), got {self.switching!r}"
            )


G = slots(SMCGains)
"""Slots of :class:`SMCGains` in the kernel's gains array: ``g[G.lam_xy]``."""


# inlined by Numba (not LLVM): compiled once, inside the law or its lane form; ``lane`` None
# in the law leaves the lane branches out of the compile (quadbench._jit.kmath.fast_sincos_flag)
@njit(cache=True, inline="always", error_model="numpy")
def _smc(xm, r, g, pm, mem, dtc, u, aux, att, lane=None):
    mode = int(g[G.switching])
    php = g[G.phi_pos]
    ax, _ = smc_channel(r[R_P] - xm[X_X], r[R_V], r[R_A], xm[X_DX], g[G.lam_xy], g[G.k_xy],
                        g[G.eta_xy], php, mode, lane)
    ay, _ = smc_channel(r[R_P + 1] - xm[X_Y], r[R_V + 1], r[R_A + 1], xm[X_DY], g[G.lam_xy],
                        g[G.k_xy], g[G.eta_xy], php, mode, lane)
    az, _ = smc_channel(r[R_P + 2] - xm[X_Z], r[R_V + 2], r[R_A + 2], xm[X_DZ], g[G.lam_z],
                        g[G.k_z], g[G.eta_z], php, mode, lane)
    ok = outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, att,
                           lane)
    u[U_THRUST] = att[ATT_THRUST]
    dphi = xm[X_DPHI]
    dth = xm[X_DTHETA]
    dpsi = xm[X_DPSI]
    f_phi, f_th, f_psi = attitude_model(xm, pm, mem)
    pha = g[G.phi_att]
    v, s_phi = smc_channel(att[ATT_PHI] - xm[X_PHI], att[ATT_DPHI], att[ATT_DDPHI], dphi,
                           g[G.lam_att], g[G.k_att], g[G.eta_att], pha, mode, lane)
    u[U_ROLL] = (v - f_phi) * pm[P_INV_B1]
    v, _ = smc_channel(att[ATT_THETA] - xm[X_THETA], att[ATT_DTHETA], att[ATT_DDTHETA], dth,
                       g[G.lam_att], g[G.k_att], g[G.eta_att], pha, mode, lane)
    u[U_PITCH] = (v - f_th) * pm[P_INV_B2]
    e_psi, ok_psi = wrap_angle_flag(r[R_PSI] - xm[X_PSI], lane)
    v, _ = smc_channel(e_psi, r[R_DPSI], r[R_DDPSI], dpsi, g[G.lam_yaw], g[G.k_yaw],
                       g[G.eta_yaw], pha, mode, lane)
    u[U_YAW] = (v - f_psi) * pm[P_INV_B3]
    publish_targets(aux, att, r)
    aux[A_S] = s_phi
    remember_input(u, pm, mem)
    return ok & ok_psi & (mode != SW_TANH)  # tanh: a library call (see channels.switch)


@njit(cache=True, forceinline=True, error_model="numpy")
def smc_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Sliding-mode law on all six channels; ``aux[A_S]`` is the roll surface s [rad/s]."""
    _smc(xm, r, g, pm, mem, dtc, u, aux, att, None)


@njit(cache=True, forceinline=True, error_model="numpy")
def smc_lane(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """:func:`smc_compute` for a lane pass: no library call; False where it must be redone.

    It does not hold for tanh switching (a library call). Where it returns True its outputs
    and memory equal :func:`smc_compute`'s bit for bit (the same operations); it writes the
    cascade's memory slots only (:data:`SMC_LANE_MEM`).
    """
    return _smc(xm, r, g, pm, mem, dtc, u, aux, att, True)
