"""An installable quadbench plugin: ``pd-ff``, a PD cascade with reference feedforward.

After ``pip install .`` quadbench finds it through the ``quadbench.controllers`` entry point
(see ``pyproject.toml``): ``quadbench list`` shows it and ``quadbench run -c pd-ff ...``,
sweeps, tuning and ``quadbench paper --controllers pd-ff,pd,smc,bsc-paper`` use it.

Compared with the paper's PD it feeds the reference's acceleration forward in the position
loops and its yaw acceleration in the yaw loop, and uses the command-filtered attitude
rates and accelerations in the attitude loop, so it tracks the moving helix without the
PD's lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from quadbench.control.allocation import wrap_angle
from quadbench.control.cascade import MODE_EXACT, outer_to_attitude, publish_targets
from quadbench.control.gains import Gains, gain, slots
from quadbench.layout import (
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
from quadbench.params import P_INV_B1, P_INV_B2, P_INV_B3

__all__ = ["PDFFGains", "pd_ff", "register"]


@dataclass(frozen=True)
class PDFFGains(Gains):
    """Gains [1/s², 1/s]; attitude ωn = 20 rad/s, position ωn = 2.4 rad/s (ζ ≈ 1)."""

    kp_att: float = gain(400.0, "1/s²", tune=(50.0, 3000.0))
    kd_att: float = gain(40.0, "1/s", tune=(5.0, 150.0))
    kp_yaw: float = gain(100.0, "1/s²", tune=(10.0, 1000.0))
    kd_yaw: float = gain(20.0, "1/s", tune=(2.0, 80.0))
    kp_z: float = gain(6.0, "1/s²", tune=(0.5, 60.0))
    kd_z: float = gain(5.0, "1/s", tune=(0.5, 20.0))
    kp_xy: float = gain(6.0, "1/s²", tune=(0.5, 60.0))
    kd_xy: float = gain(5.0, "1/s", tune=(0.5, 20.0))
    filter_wn: float = gain(50.0, "rad/s")

    def bandwidths(self) -> tuple[float, float]:
        """Attitude vs position natural frequency √kp [rad/s] (the tuner's cascade rule)."""
        return math.sqrt(self.kp_att), math.sqrt(max(self.kp_z, self.kp_xy))


G = slots(PDFFGains)


@njit(error_model="numpy")
def pd_ff(t, x, r, g, pm, mem, dtc, u, aux, work):
    """PD with feedforward: a = ẍd + Kp e + Kd ė; attitude with filtered φ̈d, θ̈d."""
    ax = r[R_A] + g[G.kp_xy] * (r[R_P] - x[X_X]) + g[G.kd_xy] * (r[R_V] - x[X_DX])
    ay = r[R_A + 1] + g[G.kp_xy] * (r[R_P + 1] - x[X_Y]) + g[G.kd_xy] * (r[R_V + 1] - x[X_DY])
    az = r[R_A + 2] + g[G.kp_z] * (r[R_P + 2] - x[X_Z]) + g[G.kd_z] * (r[R_V + 2] - x[X_DZ])
    # work[0:7] = U1, φd, φ̇d, φ̈d, θd, θ̇d, θ̈d from the shared allocation and filter
    outer_to_attitude(ax, ay, az, x, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, work)
    u[0] = work[0]
    u[1] = (work[3] + g[G.kp_att] * (work[1] - x[X_PHI])
            + g[G.kd_att] * (work[2] - x[X_DPHI])) * pm[P_INV_B1]
    u[2] = (work[6] + g[G.kp_att] * (work[4] - x[X_THETA])
            + g[G.kd_att] * (work[5] - x[X_DTHETA])) * pm[P_INV_B2]
    e_psi = wrap_angle(r[R_PSI] - x[X_PSI])
    u[3] = (r[R_DDPSI] + g[G.kp_yaw] * e_psi + g[G.kd_yaw] * (r[R_DPSI] - x[X_DPSI])) \
        * pm[P_INV_B3]
    publish_targets(aux, work, r)


def register() -> None:
    """Register ``pd-ff`` with quadbench (called through the entry point)."""
    import quadbench as qb

    qb.register_controller("pd-ff", pd_ff, PDFFGains, feedforward=True,
                           summary="PD cascade with reference feedforward (example plugin)")
