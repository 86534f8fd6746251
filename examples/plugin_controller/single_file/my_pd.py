"""A single-file controller plugin: the PD cascade of quadbench, written as a plugin.

Load it with ``quadbench run --plugin my_pd.py -c my-pd -s paper-nominal`` (or list the
file in ``QUADBENCH_PLUGINS``). It registers ``my-pd``, which computes exactly what the
built-in ``pd`` computes: the suite checks that both give the same metrics bit for bit.

The law follows the contract of :mod:`quadbench.control.contract`: a ``numba.njit`` function
``(t, x, r, g, pm, mem, dtc, u, aux, work)`` that writes U into ``u``. It also brings a lane
form, ``my_pd_lane``, which batches evaluate for 8 runs at once as SIMD code (see
docs/plugins.md): the same body with a ``lane`` flag that leaves out the yaw wrap's float
modulo (and, inside the shared allocation, the library calls), returning False for a run
that must be redone by the law.
"""

from dataclasses import dataclass

from numba import njit

import quadbench as qb
from quadbench.control.allocation import wrap_angle_flag
from quadbench.control.cascade import M_FREE, MODE_EXACT, outer_to_attitude, publish_targets
from quadbench.control.gains import Gains, gain, slots
from quadbench.layout import (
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


@dataclass(frozen=True)
class MyPDGains(Gains):
    """PD gains: attitude (ωn ≈ 20 rad/s), yaw, altitude and horizontal position loops."""

    kp_att: float = gain(400.0, "1/s²", tune=(50.0, 3000.0))
    kd_att: float = gain(40.0, "1/s", tune=(5.0, 150.0))
    kp_yaw: float = gain(100.0, "1/s²", tune=(10.0, 1000.0))
    kd_yaw: float = gain(20.0, "1/s", tune=(2.0, 80.0))
    kp_z: float = gain(4.0, "1/s²", tune=(0.5, 60.0))
    kd_z: float = gain(4.0, "1/s", tune=(0.5, 20.0))
    kp_xy: float = gain(4.0, "1/s²", tune=(0.5, 60.0))
    kd_xy: float = gain(4.0, "1/s", tune=(0.5, 20.0))
    filter_wn: float = gain(50.0, "rad/s")

    def bandwidths(self) -> tuple[float, float]:
        """Attitude and position natural frequencies √kp [rad/s] (the tuner's cascade rule)."""
        return self.kp_att ** 0.5, max(self.kp_z, self.kp_xy) ** 0.5


G = slots(MyPDGains)  # G.kp_xy is the slot of kp_xy in the gains array


@njit(cache=True, forceinline=True, error_model="numpy")
def _pd(x, r, g, pm, mem, dtc, u, aux, work, lane):
    """PD cascade: a = Kp e + Kd ė (world frame), shared allocation, PD attitude loops.

    ``lane``: True in the lane form; None in the law, so that Numba leaves the lane
    branches of the shared functions out of the law's compile.
    """
    ax = g[G.kp_xy] * (r[R_P] - x[X_X]) + g[G.kd_xy] * (r[R_V] - x[X_DX])
    ay = g[G.kp_xy] * (r[R_P + 1] - x[X_Y]) + g[G.kd_xy] * (r[R_V + 1] - x[X_DY])
    az = g[G.kp_z] * (r[R_P + 2] - x[X_Z]) + g[G.kd_z] * (r[R_V + 2] - x[X_DZ])
    # thrust U1 and the command-filtered roll and pitch targets with their rates (in a lane
    # pass, False where a library call was needed)
    ok = outer_to_attitude(ax, ay, az, x, r, pm, mem, dtc, g[G.filter_wn], MODE_EXACT, work,
                           lane)
    u[0] = work[0]
    u[1] = (g[G.kp_att] * (work[1] - x[X_PHI]) + g[G.kd_att] * (work[2] - x[X_DPHI])) \
        * pm[P_INV_B1]
    u[2] = (g[G.kp_att] * (work[4] - x[X_THETA]) + g[G.kd_att] * (work[5] - x[X_DTHETA])) \
        * pm[P_INV_B2]
    # the yaw error: in a lane pass without the float modulo of the wrap (False past ±π)
    e_psi, ok_psi = wrap_angle_flag(r[R_PSI] - x[X_PSI], lane)
    u[3] = (g[G.kp_yaw] * e_psi + g[G.kd_yaw] * (r[R_DPSI] - x[X_DPSI])) * pm[P_INV_B3]
    publish_targets(aux, work, r)
    return ok & ok_psi


@njit(cache=True, error_model="numpy")
def my_pd(t, x, r, g, pm, mem, dtc, u, aux, work):
    """Compute the PD law (see _pd)."""
    _pd(x, r, g, pm, mem, dtc, u, aux, work, None)


@njit(cache=True, error_model="numpy")
def my_pd_lane(t, x, r, g, pm, mem, dtc, u, aux, work):
    """Compute the lane form of my_pd: True where it did exactly what my_pd does."""
    return _pd(x, r, g, pm, mem, dtc, u, aux, work, True)


# the lane form writes the cascade's memory slots only (its command filters): 0 .. M_FREE - 1
qb.register_controller("my-pd", my_pd, MyPDGains,
                       summary="PD cascade written as a single-file plugin (equals pd)",
                       lane_law=my_pd_lane, lane_mem=M_FREE)
