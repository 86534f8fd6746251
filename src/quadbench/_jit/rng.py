"""A small deterministic random generator usable inside compiled kernels.

L'Ecuyer's (1988) combined multiplicative congruential generator: every product fits
in 64-bit integers, so compiled and pure-Python runs give bit-identical streams, and each
run owns its state (no global generator, no dependence on thread scheduling).

A user's seed (any integer ``0 <= seed < 2**64``) reaches the kernels as a *key*:
:func:`seed_key` hashes it with NumPy's ``SeedSequence`` into 63 bits, and
:func:`rng_init` takes the two generator states from the key's low 32 and next 31 bits.
Distinct seeds therefore give distinct streams (up to the hash's ~2^-62 collision chance),
including seeds that differ by the generators' moduli, which a reduction of the seed
itself modulo ``2**31 - 1`` would map onto one stream.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from ..errors import InvalidParameterError, quote

# the kernels (rng_init, rng_uniform, rng_normal) are internal: they read their state
# arrays without bounds checks and only the engine calls them
__all__ = ["SEED_LIMIT", "check_seed", "seed_key"]

SEED_LIMIT = 2**64
"""Seeds are integers in ``[0, SEED_LIMIT)``."""

_M1 = 2147483563
_A1 = 40014
_M2 = 2147483399
_A2 = 40692


def check_seed(seed: Any, name: str = "seed") -> int:
    """Return ``seed`` as a Python int; refuse anything but an integer in ``[0, 2**64)``.

    NumPy integers are accepted; bools, floats and strings are not.
    """
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer):
        raise InvalidParameterError(f"{name} must be an integer in [0, 2**64), "
                                    f"got {quote(seed)}")
    value = int(seed)
    if not 0 <= value < SEED_LIMIT:
        raise InvalidParameterError(f"{name} must be in [0, 2**64), got {quote(value)}")
    return value


def seed_key(seed: Any, name: str = "seed") -> int:
    """Return the kernel key (an int in ``[0, 2**63)``, fits int64) of a user's seed.

    The key is the first 64-bit word of ``numpy.random.SeedSequence(seed)``, shifted to 63
    bits; :func:`rng_init` derives both generator states from it. Used by
    ``simulate.prepare``, the sweep and the Gymnasium environment alike.
    """
    value = check_seed(seed, name)
    word = int(np.random.SeedSequence(value).generate_state(1, dtype=np.uint64)[0])
    return word >> 1


@njit(cache=True, forceinline=True, error_model="numpy")
def rng_init(key, state):
    """Seed ``state`` (int64 array of 4: two LCG states, spare flag, spare bits).

    ``key`` is a :func:`seed_key` (0 <= key < 2**63): its low 32 bits give the first
    generator's state and the next 31 bits the second's, each mapped into its range.
    """
    lo = key & 0xFFFFFFFF
    hi = (key >> 32) & 0x7FFFFFFF
    state[0] = 1 + lo % (_M1 - 1)
    state[1] = 1 + hi % (_M2 - 1)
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

