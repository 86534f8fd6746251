"""Compiled dispatch from a controller id to its kernel.

Numba's on-disk cache does not hit for functions that take other compiled functions as
arguments (each process recompiles the caller; checked with numba 0.68), so the engine
calls controllers through this integer switch instead, which caches and lets a batch mix
controllers in one call.
"""

from __future__ import annotations

from numba import njit

from .bsc import bsc_compute, bsc_paper_compute
from .dobsc import dobsc_compute
from .ibs import ibs_compute
from .lqr import lqr_compute
from .openloop import openloop_compute
from .pd import pd_compute, pd_hover_compute
from .pid import pid_compute
from .se3 import se3_compute
from .smc import smc_compute

__all__ = [
    "C_BSC", "C_BSC_PAPER", "C_DOBSC", "C_IBS", "C_LQR", "C_OPEN_LOOP", "C_PD", "C_PD_HOVER",
    "C_PID", "C_SE3", "C_SMC", "NWORK", "control_step",
]

C_OPEN_LOOP = 0
C_PD = 1
C_PD_HOVER = 2
C_PID = 3
C_BSC = 4
C_BSC_PAPER = 5
C_SMC = 6
C_IBS = 7
C_DOBSC = 8
C_SE3 = 9
C_LQR = 10

NWORK = 64
"""Size of the scratch array handed to controllers."""


@njit(cache=True, error_model="numpy")
def control_step(cid, t, xm, r, g, pm, mem, dtc, u, aux, work):
    """Evaluate controller ``cid`` once: write U (4,) into ``u`` and extras into ``aux``.

    Parameters
    ----------
    cid : int
        Controller id (``C_*``).
    t : float
        Time [s].
    xm : ndarray (12,)
        Measured paper-order state.
    r : ndarray (NREF,)
        Reference row at ``t``.
    g : ndarray
        Gains array of that controller.
    pm : ndarray (NP,)
        The controller's model of the vehicle (may differ from the plant).
    mem : ndarray (NMEM,)
        Controller memory, zero at the start of a run.
    dtc : float
        Control period [s].
    u, aux, work : ndarray
        Outputs (4,), (NAUX,) and scratch space (NWORK,).
    """
    if cid == C_BSC:
        bsc_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_PD:
        pd_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_PD_HOVER:
        pd_hover_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_BSC_PAPER:
        bsc_paper_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_SMC:
        smc_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_PID:
        pid_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_IBS:
        ibs_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_DOBSC:
        dobsc_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_SE3:
        se3_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_LQR:
        lqr_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    else:
        openloop_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
