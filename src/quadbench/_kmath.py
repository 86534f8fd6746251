"""Kernel trigonometry: the C library's sin and cos, and the angle-addition series.

The plant's right-hand sides need sin and cos of three angles at every RK4 stage. The
engine takes them from the C library (:func:`sin_cos`) only now and then, and otherwise
by angle addition from known values (:func:`sincos_series`): straight-line arithmetic
that LLVM vectorises across lanes, accurate to a few ulp for a step of at most
:data:`NEAR` rad. The results are the same compiled, vectorised, or as plain Python
(``NUMBA_DISABLE_JIT=1``): the engine relies on that for batch runs that equal single
runs bit for bit.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["NEAR", "sin_cos", "sincos_series"]


@njit(cache=True, forceinline=True, error_model="numpy")
def sin_cos(x):
    """Return ``(sin x, cos x)`` from the C library; NaN for a non-finite ``x``.

    Compiled code gets NaN from the library anyway; plain Python's ``math.sin(inf)`` would
    raise, so a diverging run would not end as ``diverged`` without the JIT.
    """
    if math.isfinite(x):
        return math.sin(x), math.cos(x)
    return math.nan, math.nan


_S3 = 1.0 / 6.0
_S5 = 1.0 / 120.0
_S7 = 1.0 / 5040.0
_C4 = 1.0 / 24.0
_C6 = 1.0 / 720.0
NEAR = 0.015625
"""Largest step ``|dx|`` [rad] that the engine takes from :func:`sincos_series`."""


@njit(cache=True, forceinline=True, error_model="numpy")
def sincos_series(s0, c0, dx):
    """Return ``(sin x, cos x)`` for ``x = x0 + dx`` from ``s0 = sin x0``, ``c0 = cos x0``.

    Angle addition with the series of sin dx and cos dx, truncation error below 1e-19
    relative for ``|dx| ≤ NEAR``; straight-line arithmetic, so that a loop over lanes
    vectorises. The caller replaces the lanes whose step is larger (or not finite) by the
    library's values.
    """
    d2 = dx * dx
    sd = dx * (1.0 - d2 * (_S3 - d2 * (_S5 - d2 * _S7)))
    cd = 1.0 - d2 * (0.5 - d2 * (_C4 - d2 * _C6))
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd
