"""Open-loop input (`open-loop`): U held constant, for model tests and plant studies."""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from ..layout import U_PITCH, U_ROLL, U_THRUST, U_YAW
from .gains import Gains, gain, slots

__all__ = ["OpenLoopInput", "openloop_compute"]


@dataclass(frozen=True)
class OpenLoopInput(Gains):
    """Constant inputs ``U = [u1, u2, u3, u4]`` [N, N, N, N·m]."""

    u1: float = gain(0.0, "N", minimum=-1e300)
    u2: float = gain(0.0, "N", minimum=-1e300)
    u3: float = gain(0.0, "N", minimum=-1e300)
    u4: float = gain(0.0, "N·m", minimum=-1e300)


G = slots(OpenLoopInput)
"""Slots of :class:`OpenLoopInput` in the kernel's gains array: ``g[G.u1]``."""


@njit(cache=True, forceinline=True, error_model="numpy")
def openloop_compute(t, xm, r, g, pm, mem, dtc, u, aux, att):
    """Write the constant inputs ``g[G.u1]`` .. ``g[G.u4]`` into ``u``."""
    u[U_THRUST] = g[G.u1]
    u[U_ROLL] = g[G.u2]
    u[U_PITCH] = g[G.u3]
    u[U_YAW] = g[G.u4]
