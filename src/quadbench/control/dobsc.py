"""Disturbance-observer backstepping (`dobsc`, docs/model.md §5).

``bsc`` plus a linear extended state observer per channel (Han 2009; Gao 2003 bandwidth
parametrisation): states x̂1, x̂2 and the lumped disturbance d̂ of
``ẋ2 = w + d`` with ``w`` the commanded second derivative::

    e = x1 − x̂1
    x̂1' = x̂2 + 3ωo e,   x̂2' = w + d̂ + 3ωo² e,   d̂' = ωo³ e

The law subtracts d̂: ``w = v_bs − d̂`` (positions: commanded acceleration; attitude:
``U = (w − f)/b``). A constant or slowly varying force is rejected without offset.
"""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from .._jit.plain import plain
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
from .allocation import wrap_angle
from .bsc import BSCGains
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
from .channels import bs_channel
from .gains import gain, slots

__all__ = ["DOBSCGains", "dobsc_compute"]

_O_X, _O_Y, _O_Z, _O_PHI, _O_THETA, _O_PSI = 0, 3, 6, 9, 12, 15
"""First memory slot of each channel's observer, after ``M_FREE``."""
_X1, _X2, _D = 0, 1, 2
"""An observer's slots, from its first: x̂1, x̂2 and the disturbance estimate d̂."""
_NO = 3
"""Memory slots per observer."""
_M_INIT = M_FREE + _O_PSI + _NO
"""Memory slot of the flag "observers started", after the last observer."""


@dataclass(frozen=True)
class DOBSCGains(BSCGains):
    """Backstepping gains (those of :class:`BSCGains`) plus observer bandwidths ωo [rad/s]."""

    wo_pos: float = gain(15.0, "rad/s", tune=(2.0, 60.0))
    wo_att: float = gain(40.0, "rad/s", tune=(5.0, 150.0))


G = slots(DOBSCGains)
"""Slots of :class:`DOBSCGains` in the kernel's gains array: ``g[G.wo_pos]``."""


@njit(cache=True, forceinline=True, error_model="numpy")
def _eso_update(mem, i, err, w, wo, dtc):
    """Advance one channel's observer by ``dtc`` (forward Euler; ωo·dtc ≪ 1)."""
    x2 = mem[i + _X2]
    d = mem[i + _D]
    mem[i + _X1] += dtc * (x2 + 3.0 * wo * err)
    mem[i + _X2] += dtc * (w + d + 3.0 * wo * wo * err)
    mem[i + _D] += dtc * (wo * wo * wo * err)


@njit(cache=True, forceinline=True, error_model="numpy")
def dobsc_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Backstepping with ESO compensation; observer i at ``mem[M_FREE + _NO·i :][:_NO]``.

    Channel order x, y, z, φ, θ, ψ. ``aux[A_S]`` is the x-channel d̂ [m/s²].
    """
    m0 = plain(M_FREE)  # plain: each helper below compiles once (quadbench._jit.plain)
    if mem[_M_INIT] == 0.0:
        mem[_M_INIT] = 1.0
        # start each observer on the measured state, with no disturbance estimate
        for j, i in enumerate((X_X, X_Y, X_Z, X_PHI, X_THETA, X_PSI)):
            mem[m0 + _NO * j + _X1] = xm[i]
            mem[m0 + _NO * j + _X2] = xm[i + 1]  # the rate: each X_D* slot follows its X_*
            mem[m0 + _NO * j + _D] = 0.0
    wp = g[G.wo_pos]
    wa = g[G.wo_att]
    ax = bs_channel(r[R_P] - xm[X_X], r[R_V], r[R_A], xm[X_DX], g[G.k1_xy],
                    g[G.k2_xy]) - mem[m0 + _O_X + _D]
    ay = bs_channel(r[R_P + 1] - xm[X_Y], r[R_V + 1], r[R_A + 1], xm[X_DY], g[G.k1_xy],
                    g[G.k2_xy]) - mem[m0 + _O_Y + _D]
    az = bs_channel(r[R_P + 2] - xm[X_Z], r[R_V + 2], r[R_A + 2], xm[X_DZ], g[G.k1_z],
                    g[G.k2_z]) - mem[m0 + _O_Z + _D]
    outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, att, None)
    u[U_THRUST] = att[ATT_THRUST]
    dphi = xm[X_DPHI]
    dth = xm[X_DTHETA]
    dpsi = xm[X_DPSI]
    f_phi, f_th, f_psi = attitude_model(xm, pm, mem)
    w_phi = bs_channel(att[ATT_PHI] - xm[X_PHI], att[ATT_DPHI], att[ATT_DDPHI], dphi,
                       g[G.k1_att], g[G.k2_att]) - mem[m0 + _O_PHI + _D]
    w_th = bs_channel(att[ATT_THETA] - xm[X_THETA], att[ATT_DTHETA], att[ATT_DDTHETA], dth,
                      g[G.k1_att], g[G.k2_att]) - mem[m0 + _O_THETA + _D]
    w_psi = bs_channel(wrap_angle(r[R_PSI] - xm[X_PSI]), r[R_DPSI], r[R_DDPSI], dpsi,
                       g[G.k1_yaw], g[G.k2_yaw]) - mem[m0 + _O_PSI + _D]
    u[U_ROLL] = (w_phi - f_phi) * pm[P_INV_B1]
    u[U_PITCH] = (w_th - f_th) * pm[P_INV_B2]
    u[U_YAW] = (w_psi - f_psi) * pm[P_INV_B3]
    _eso_update(mem, m0 + _O_X, xm[X_X] - mem[m0 + _O_X + _X1], ax, wp, dtc)
    _eso_update(mem, m0 + _O_Y, xm[X_Y] - mem[m0 + _O_Y + _X1], ay, wp, dtc)
    _eso_update(mem, m0 + _O_Z, xm[X_Z] - mem[m0 + _O_Z + _X1], az, wp, dtc)
    _eso_update(mem, m0 + _O_PHI, xm[X_PHI] - mem[m0 + _O_PHI + _X1], w_phi, wa, dtc)
    _eso_update(mem, m0 + _O_THETA, xm[X_THETA] - mem[m0 + _O_THETA + _X1], w_th, wa, dtc)
    _eso_update(mem, m0 + _O_PSI, wrap_angle(xm[X_PSI] - mem[m0 + _O_PSI + _X1]), w_psi, wa,
                dtc)
    publish_targets(aux, att, r)
    aux[A_S] = mem[m0 + _O_X + _D]
    remember_input(u, pm, mem)
