"""Open-loop input (`open-loop`): U held constant, for model tests and plant studies."""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from .gains import Gains, gain

__all__ = ["OpenLoopInput", "openloop_compute"]


@dataclass(frozen=True)
class OpenLoopInput(Gains):
    """Constant inputs ``U = [u1, u2, u3, u4]`` [N, N, N, N·m]."""

    u1: float = gain(0.0, "N", minimum=-1e300)
    u2: float = gain(0.0, "N", minimum=-1e300)
    u3: float = gain(0.0, "N", minimum=-1e300)
    u4: float = gain(0.0, "N·m", minimum=-1e300)


@njit(cache=True, forceinline=True, error_model="numpy")
def openloop_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Write the constant input ``g[0:4]`` into ``u``."""
    for i in range(4):
        u[i] = g[i]
