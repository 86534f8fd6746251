"""A small deterministic random generator usable inside compiled kernels.

L'Ecuyer's (1988) combined multiplicative congruential generator: every product fits
in 64-bit integers, so compiled and pure-Python runs give bit-identical streams, and each
run owns its state (no global generator, no dependence on thread scheduling).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["rng_init", "rng_normal", "rng_uniform", "seed_key"]

_M1 = 2147483563
_A1 = 40014
_M2 = 2147483399
_A2 = 40692


def seed_key(seed: int) -> int:
    """Return the kernel's int64 generator key of a user seed."""
    return int(seed)


@njit(cache=True, forceinline=True, error_model="numpy")
def rng_init(seed, state):
    """Seed ``state`` (int64 array of 4: two LCG states, spare flag, spare bits)."""
    s = seed % 2147483647
    if s < 0:
        s += 2147483647
    state[0] = 1 + (s * 48271 + 12345) % (_M1 - 1)
    state[1] = 1 + (s * 69621 + 54321) % (_M2 - 1)
    state[2] = 0
    state[3] = 0
    for _ in range(8):  # decorrelate nearby seeds
        rng_uniform(state)


@njit(cache=True, forceinline=True, error_model="numpy")
def rng_uniform(state):
    """Return a uniform variate in (0, 1) and advance ``state``."""
    state[0] = (_A1 * state[0]) % _M1
    state[1] = (_A2 * state[1]) % _M2
    z = state[0] - state[1]
    if z < 1:
        z += _M1 - 1
    return z / _M1


@njit(cache=True, forceinline=True, error_model="numpy")
def rng_normal(state, spare):
    """Return a standard normal variate (Box–Muller); ``spare`` (float array of 1) caches one."""
    if state[2] == 1:
        state[2] = 0
        return spare[0]
    u1 = rng_uniform(state)
    u2 = rng_uniform(state)
    rad = math.sqrt(-2.0 * math.log(u1))
    spare[0] = rad * math.sin(2.0 * math.pi * u2)
    state[2] = 1
    return rad * math.cos(2.0 * math.pi * u2)

