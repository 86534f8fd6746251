"""PD cascade (`pd`): the paper's baseline, no model cancellation, no feedforward.

Position: ``a = Kp e + Kd ė`` (gravity compensated in the allocation); attitude:
``U = (1/b)(Kp e1 + Kd ė1)`` with ``e1`` the angle error and ``ė1`` its rate error
(docs/model.md §5; the paper's "PDC").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from .._jit.kmath import fast_sincos
from ..layout import (
    A_PHID,
    A_PSID,
    A_THETAD,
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
from ..params import P_COS_TILT, P_G, P_INV_B1, P_INV_B2, P_INV_B3, P_M, P_SIN_TILT
from .allocation import cone_angles_cs, wrap_angle, wrap_angle_flag
from .cascade import (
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

__all__ = ["PDGains", "PDHoverGains", "PD_LANE_MEM", "pd_compute", "pd_hover_compute", "pd_lane"]

PD_LANE_MEM = M_FREE
"""Memory slots :func:`pd_lane` writes: the cascade's (command filters)."""


@dataclass(frozen=True)
class PDHoverGains(Gains):
    """Gains of the near-hover linear PD; attitude bandwidth ≈ √kp_att = 20 rad/s."""

    kp_att: float = gain(400.0, "1/s²", tune=(50.0, 3000.0))
    kd_att: float = gain(40.0, "1/s", tune=(5.0, 150.0))
    kp_yaw: float = gain(100.0, "1/s²", tune=(10.0, 1000.0))
    kd_yaw: float = gain(20.0, "1/s", tune=(2.0, 80.0))
    kp_z: float = gain(4.0, "1/s²", tune=(0.5, 60.0))
    kd_z: float = gain(4.0, "1/s", tune=(0.5, 20.0))
    kp_xy: float = gain(4.0, "1/s²", tune=(0.5, 60.0))
    kd_xy: float = gain(4.0, "1/s", tune=(0.5, 20.0))

    def bandwidths(self) -> tuple[float, float]:
        """Return attitude and position natural frequencies √kp [rad/s]."""
        return math.sqrt(self.kp_att), math.sqrt(max(self.kp_z, self.kp_xy))


@dataclass(frozen=True)
class PDGains(PDHoverGains):
    """Gains of the PD cascade: those of the near-hover PD plus the command filter."""

    filter_wn: float = gain(50.0, "rad/s")


G = slots(PDGains)
"""Slots of :class:`PDGains` in the kernel's gains array (the PD cascade): ``g[G.kp_xy]``."""

GH = slots(PDHoverGains)
"""Slots of :class:`PDHoverGains` (the near-hover PD): ``g[GH.kp_xy]``."""


# inlined by Numba (not LLVM): compiled once, inside the law or its lane form; ``lane`` None
# in the law leaves the lane branches out of the compile (quadbench._jit.kmath.fast_sincos_flag)
@njit(cache=True, inline="always", error_model="numpy")
def _pd(xm, r, g, pm, mem, dtc, u, aux, att, lane=None):
    ax = g[G.kp_xy] * (r[R_P] - xm[X_X]) + g[G.kd_xy] * (r[R_V] - xm[X_DX])
    ay = g[G.kp_xy] * (r[R_P + 1] - xm[X_Y]) + g[G.kd_xy] * (r[R_V + 1] - xm[X_DY])
    az = g[G.kp_z] * (r[R_P + 2] - xm[X_Z]) + g[G.kd_z] * (r[R_V + 2] - xm[X_DZ])
    ok = outer_to_attitude(ax, ay, az, xm, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, att,
                           lane)
    u[U_THRUST] = att[ATT_THRUST]
    u[U_ROLL] = (g[G.kp_att] * (att[ATT_PHI] - xm[X_PHI])
            + g[G.kd_att] * (att[ATT_DPHI] - xm[X_DPHI])) * pm[P_INV_B1]
    u[U_PITCH] = (g[G.kp_att] * (att[ATT_THETA] - xm[X_THETA])
            + g[G.kd_att] * (att[ATT_DTHETA] - xm[X_DTHETA])) * pm[P_INV_B2]
    e_psi, ok_psi = wrap_angle_flag(r[R_PSI] - xm[X_PSI], lane)
    u[U_YAW] = (g[G.kp_yaw] * e_psi + g[G.kd_yaw] * (r[R_DPSI] - xm[X_DPSI])) * pm[P_INV_B3]
    publish_targets(aux, att, r)
    return ok & ok_psi


@njit(cache=True, forceinline=True, error_model="numpy")
def pd_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """PD law; see the module docstring. Writes ``u`` (4,) and ``aux``."""
    _pd(xm, r, g, pm, mem, dtc, u, aux, att, None)


@njit(cache=True, forceinline=True, error_model="numpy")
def pd_lane(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """:func:`pd_compute` for a lane pass: no library call; False where it must be redone.

    Where it returns True its outputs and memory equal :func:`pd_compute`'s bit for bit
    (the same operations); it writes the cascade's memory slots only (:data:`PD_LANE_MEM`).
    """
    return _pd(xm, r, g, pm, mem, dtc, u, aux, att, True)


@njit(cache=True, forceinline=True, error_model="numpy")
def pd_hover_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Near-hover linear PD (`pd-hover`), the minimal baseline.

    Small-angle allocation linearized about hover: ``θd = (ax cψ + ay sψ)/g``,
    ``φd = (ax sψ − ay cψ)/g``, brought inside the tilt cone ``acos(cφd cθd) ≤ max_tilt``
    by :func:`~quadbench.control.allocation.cone_angles` (the target's thrust direction is
    tilted back onto the cone, heading kept), ``U1 = m (g + az)``; attitude
    ``U = (1/b)(Kp e1 − Kd x2)`` with no reference-rate terms.
    """
    ax = g[GH.kp_xy] * (r[R_P] - xm[X_X]) + g[GH.kd_xy] * (r[R_V] - xm[X_DX])
    ay = g[GH.kp_xy] * (r[R_P + 1] - xm[X_Y]) + g[GH.kd_xy] * (r[R_V + 1] - xm[X_DY])
    az = g[GH.kp_z] * (r[R_P + 2] - xm[X_Z]) + g[GH.kd_z] * (r[R_V + 2] - xm[X_DZ])
    grav = pm[P_G]
    spsi, cpsi = fast_sincos(xm[X_PSI])
    phi_d, theta_d = cone_angles_cs((ax * spsi - ay * cpsi) / grav,
                                    (ax * cpsi + ay * spsi) / grav, pm[P_COS_TILT],
                                    pm[P_SIN_TILT])
    u[U_THRUST] = pm[P_M] * (grav + az)
    u[U_ROLL] = (g[GH.kp_att] * (phi_d - xm[X_PHI]) - g[GH.kd_att] * xm[X_DPHI]) * pm[P_INV_B1]
    u[U_PITCH] = (g[GH.kp_att] * (theta_d - xm[X_THETA])
                  - g[GH.kd_att] * xm[X_DTHETA]) * pm[P_INV_B2]
    e_psi = wrap_angle(r[R_PSI] - xm[X_PSI])
    u[U_YAW] = (g[GH.kp_yaw] * e_psi + g[GH.kd_yaw] * (r[R_DPSI] - xm[X_DPSI])) * pm[P_INV_B3]
    aux[A_PHID] = phi_d
    aux[A_THETAD] = theta_d
    aux[A_PSID] = r[R_PSI]
