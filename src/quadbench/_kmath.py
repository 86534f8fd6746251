"""Kernel math that the compiler can vectorise: ``sincos`` without a library call.

The plant's right-hand sides need sin and cos of three angles at every RK4 stage. The
C library's ``sincos`` is an opaque call, so a loop over several runs ("lanes") that
calls it cannot be turned into SIMD instructions; this version is straight-line
arithmetic and selects (no branches, no calls), which LLVM vectorises across lanes.

Method: Cody–Waite reduction ``x = q·π/2 + r``, ``|r| ≤ π/4``, with π/2 split into
four parts, then minimax polynomials of degree 13 (sin r) and 14 (cos r), rotated by the
quadrant ``q mod 4``. Measured against ``mpmath``: at most 1 ulp for ``|x| ≤ 10⁷`` rad
(a test checks 2 ulp); beyond that the reduction loses accuracy, far outside any
attitude a run reaches. The results are the same compiled, vectorised, or as plain
Python (``NUMBA_DISABLE_JIT=1``): the engine relies on that for batch runs that equal
single runs bit for bit.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["NEAR", "sin_cos", "sincos", "sincos_near", "sincos_series"]

_PI_A = 3.1415926218032836914
_PI_B = 3.1786509424591713469e-08
_PI_C = 1.2246467864107188502e-16
_PI_D = 1.2736634327021899816e-24
_TWO_OVER_PI = 0.6366197723675814


@njit(cache=True, forceinline=True, error_model="numpy")
def sincos(x):
    """Return ``(sin x, cos x)`` [-]; ``x`` in rad. See the module docstring."""
    q = math.floor(x * _TWO_OVER_PI + 0.5) * 1.0
    r = x - q * (0.5 * _PI_A)
    r = r - q * (0.5 * _PI_B)
    r = r - q * (0.5 * _PI_C)
    r = r - q * (0.5 * _PI_D)
    r2 = r * r
    s = 1.58938307283228937328511e-10
    s = s * r2 - 2.50506943502539773349318e-08
    s = s * r2 + 2.75573131776846360512547e-06
    s = s * r2 - 0.000198412698278911770864914
    s = s * r2 + 0.0083333333333191845961746
    s = s * r2 - 0.166666666666666130709393
    s = r + r * r2 * s
    c = -1.13596475577881948265e-11
    c = c * r2 + 2.08757232129817482790e-09
    c = c * r2 - 2.75573143513906633035e-07
    c = c * r2 + 2.48015872894767294178e-05
    c = c * r2 - 1.38888888888730564116e-03
    c = c * r2 + 4.16666666666665929218e-02
    c = c * r2 - 0.5
    c = 1.0 + r2 * c
    # quadrant q mod 4 in floating point (exact): odd quadrants swap sin and cos,
    # quadrants 2, 3 negate sin and 1, 2 negate cos; selects, not branches
    q4 = q - 4.0 * math.floor(q * 0.25)
    swap = q4 - 2.0 * math.floor(q4 * 0.5) == 1.0
    sn = c if swap else s
    cs = s if swap else c
    m = q4 + 1.0
    m = m - 4.0 * math.floor(m * 0.25)
    sgn_s = -1.0 if q4 >= 2.0 else 1.0
    sgn_c = -1.0 if m >= 2.0 else 1.0
    return sn * sgn_s, cs * sgn_c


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
"""Largest step ``|dx|`` [rad] that :func:`sincos_near` takes from the series."""


@njit(cache=True, forceinline=True, error_model="numpy")
def sincos_near(x, s0, c0, dx):
    """Return ``(sin x, cos x)`` for ``x = x0 + dx`` from ``s0 = sin x0``, ``c0 = cos x0``.

    Angle addition with the series of sin dx and cos dx (truncation error below 1e-19
    relative for ``|dx| ≤ NEAR``), about a third of a library ``sincos``; larger steps
    call the library. The RK4 stages of the plant use it: their angles differ from the
    step's start by ``h·θ̇``, a few milliradians.
    """
    if abs(dx) <= NEAR:
        return sincos_series(s0, c0, dx)
    return sin_cos(x)


@njit(cache=True, forceinline=True, error_model="numpy")
def sincos_series(s0, c0, dx):
    """Return (sin x, cos x) by the series of :func:`sincos_near`, for ``|dx| ≤ NEAR`` only.

    Straight-line arithmetic, so that a loop over lanes vectorises; the caller replaces
    the lanes whose step is larger (or not finite) by the library's values.
    """
    d2 = dx * dx
    sd = dx * (1.0 - d2 * (_S3 - d2 * (_S5 - d2 * _S7)))
    cd = 1.0 - d2 * (0.5 - d2 * (_C4 - d2 * _C6))
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd
