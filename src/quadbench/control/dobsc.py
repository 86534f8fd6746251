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

_M_INIT = M_FREE + 18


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
    x2 = mem[i + 1]
    d = mem[i + 2]
    mem[i] += dtc * (x2 + 3.0 * wo * err)
    mem[i + 1] += dtc * (w + d + 3.0 * wo * wo * err)
    mem[i + 2] += dtc * (wo * wo * wo * err)


@njit(cache=True, forceinline=True, error_model="numpy")
def dobsc_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Backstepping with ESO compensation; observer i at ``mem[M_FREE + 3i : +3]``.

    Channel order x, y, z, φ, θ, ψ. ``aux[A_S]`` is the x-channel d̂ [m/s²].
    """
    m0 = plain(M_FREE)  # plain: each helper below compiles once (quadbench._jit.plain)
    if mem[_M_INIT] == 0.0:
        mem[_M_INIT] = 1.0
        # start each observer on the measured state, with no disturbance estimate
        for j, i in enumerate((X_X, X_Y, X_Z, X_PHI, X_THETA, X_PSI)):
            mem[m0 + 3 * j] = xm[i]
            mem[m0 + 3 * j + 1] = xm[i + 1]
            mem[m0 + 3 * j + 2] = 0.0
    wp = g[G.wo_pos]
    wa = g[G.wo_att]
    ax = bs_channel(r[R_P] - xm[X_X], r[R_V], r[R_A], xm[X_DX], g[G.k1_xy],
                    g[G.k2_xy]) - mem[m0 + 2]
    ay = bs_channel(r[R_P + 1] - xm[X_Y], r[R_V + 1], r[R_A + 1], xm[X_DY], g[G.k1_xy],
                    g[G.k2_xy]) - mem[m0 + 5]
    az = bs_channel(r[R_P + 2] - xm[X_Z], r[R_V + 2], r[R_A + 2], xm[X_DZ], g[G.k1_z],
                    g[G.k2_z]) - mem[m0 + 8]
    outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, att, None)
    u[0] = att[0]
    dphi = xm[X_DPHI]
    dth = xm[X_DTHETA]
    dpsi = xm[X_DPSI]
    f_phi, f_th, f_psi = attitude_model(xm, pm, mem)
    w_phi = bs_channel(att[1] - xm[X_PHI], att[2], att[3], dphi, g[G.k1_att],
                       g[G.k2_att]) - mem[m0 + 11]
    w_th = bs_channel(att[4] - xm[X_THETA], att[5], att[6], dth, g[G.k1_att],
                      g[G.k2_att]) - mem[m0 + 14]
    w_psi = bs_channel(wrap_angle(r[R_PSI] - xm[X_PSI]), r[R_DPSI], r[R_DDPSI], dpsi,
                       g[G.k1_yaw], g[G.k2_yaw]) - mem[m0 + 17]
    u[1] = (w_phi - f_phi) * pm[P_INV_B1]
    u[2] = (w_th - f_th) * pm[P_INV_B2]
    u[3] = (w_psi - f_psi) * pm[P_INV_B3]
    _eso_update(mem, m0, xm[X_X] - mem[m0], ax, wp, dtc)
    _eso_update(mem, m0 + 3, xm[X_Y] - mem[m0 + 3], ay, wp, dtc)
    _eso_update(mem, m0 + 6, xm[X_Z] - mem[m0 + 6], az, wp, dtc)
    _eso_update(mem, m0 + 9, xm[X_PHI] - mem[m0 + 9], w_phi, wa, dtc)
    _eso_update(mem, m0 + 12, xm[X_THETA] - mem[m0 + 12], w_th, wa, dtc)
    _eso_update(mem, m0 + 15, wrap_angle(xm[X_PSI] - mem[m0 + 15]), w_psi, wa, dtc)
    publish_targets(aux, att, r)
    aux[A_S] = mem[m0 + 2]
    remember_input(u, pm, mem)
