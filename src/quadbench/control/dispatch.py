"""Compiled dispatch from a controller id to its kernel.

Numba's on-disk cache does not hit for functions that take other compiled functions as
arguments (each process recompiles the caller; checked with numba 0.68), so the engine
calls controllers through this integer switch instead, which caches and lets a batch mix
controllers in one call.
"""

from __future__ import annotations

from numba import njit

from .openloop import openloop_compute
from .pd import pd_compute, pd_hover_compute

__all__ = ["C_OPEN_LOOP", "C_PD", "C_PD_HOVER", "control_step"]

C_OPEN_LOOP = 0
C_PD = 1
C_PD_HOVER = 2


@njit(cache=True, inline="always")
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
        Outputs (4,), (NAUX,) and scratch space.
    """
    if cid == C_PD:
        pd_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    elif cid == C_PD_HOVER:
        pd_hover_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
    else:
        openloop_compute(t, xm, r, g, pm, mem, dtc, u, aux, work)
