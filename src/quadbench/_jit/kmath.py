"""Kernel trigonometry: library sin and cos, angle addition, and fast sin, cos, atan, asin.

The plant's right-hand sides need sin and cos of three angles at every RK4 stage. The
engine takes them from the C library (:func:`sin_cos`) only now and then, and otherwise
by angle addition from known values (:func:`sincos_series`): straight-line arithmetic
that LLVM vectorises across lanes, accurate to a few ulp for a step of at most
:data:`NEAR` rad.

The control laws, the analytic references and the full plant's attitude conversion
evaluate sin, cos, atan and atan2 at every control step; the C library's versions cost
11–16 ns each there (about a quarter of a ``bsc`` batch run-step). :func:`fast_sincos`,
:func:`fast_atan` and :func:`fast_atan2` are Cephes-style polynomial and rational
approximations, within 2 ulp of the exact values (tested against mpmath; sin and cos near
their zeros within 1e-30·(1 + |x|) absolute, the error of the reduction by π/2), and
:func:`fast_asin` within 1 ulp for ``|x| ≤ 0.625`` (the library's beyond). Their
polynomials use Estrin's scheme, since a law waits for each result: in a dependent chain
sin and cos together cost 12 ns against the library's 22, atan 16 against 19, atan2 20
against 18; over independent arguments (which LLVM can overlap or vectorise) a quarter to
a half of the library's cost.

The results are the same compiled, vectorised, or as plain Python
(``NUMBA_DISABLE_JIT=1``): the engine relies on that for batch runs that equal single
runs bit for bit.

For lane passes (:mod:`quadbench._core.lanepass`), where a loop over runs must stay SIMD code,
:func:`fast_sincos_ok`, :func:`fast_atan2_ok` and :func:`fast_asin_ok` are branch-free
forms without the library fallback: they return an ``ok`` flag, and where it is true the
very values of :func:`fast_sincos`, :func:`fast_atan2` and :func:`fast_asin`.
:func:`sqrt` is the square root as the LLVM intrinsic (Numba's ``math.sqrt`` is an opaque
call to the C library, which keeps a loop from being vectorised).
"""

from __future__ import annotations

import math
from typing import Any

from numba import njit, types
from numba.extending import intrinsic, overload

__all__ = ["NEAR", "fast_asin", "fast_asin_flag", "fast_asin_ok", "fast_atan", "fast_atan2",
           "fast_atan2_flag", "fast_atan2_ok", "fast_sincos", "fast_sincos_flag", "fast_sincos_ok",
           "sin_cos", "sincos_series", "sqrt"]


@intrinsic
def _llvm_sqrt(typingctx: Any, x: Any) -> Any:
    if x != types.float64:
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        fn = builder.module.declare_intrinsic("llvm.sqrt", [args[0].type])
        return builder.call(fn, [args[0]])

    return types.float64(x), codegen


def sqrt(x: float) -> float:
    """Return the square root of ``x >= 0`` (correctly rounded, as :func:`math.sqrt`).

    Compiled, the LLVM intrinsic (one instruction) rather than the C library's ``sqrt``,
    which Numba calls as an opaque function: a loop over lanes with such a call cannot
    become SIMD code. NaN for a negative ``x`` when compiled (plain Python raises).
    """
    return math.sqrt(x)


@overload(sqrt)
def _sqrt_overload(x: Any) -> Any:
    if x == types.float64:
        def impl(x: Any) -> Any:
            return _llvm_sqrt(x)  # type: ignore[call-arg]
        return impl
    return None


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


# atan: rational approximation P(z²)/Q(z²) on |z| ≤ 0.66 after reduction by π/4 or π/2
# (S. L. Moshier's Cephes library, relative error 1.8e-16 there)
_AP = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
       -1.228866684490136173410e2, -6.485021904942025371773e1)
_AQ = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
       4.853903996359136964868e2, 1.945506571482613964425e2)
_T3P8 = 2.41421356237309504880  # tan 3π/8
_MOREBITS = 6.123233995736765886130e-17  # π/2 − fl(π/2)
_PIO2 = 1.57079632679489661923
_PIO4 = 7.85398163397448309616e-1


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_atan(x):
    """Return ``atan x`` [rad] within 1 ulp; ±0, ±inf and NaN as the C library gives them."""
    a = abs(x)
    if a > _T3P8:  # atan a = π/2 − atan(1/a)
        y = _PIO2
        extra = _MOREBITS
        z = -1.0 / a
    elif a <= 0.66:
        y = 0.0
        extra = 0.0
        z = a
    else:  # atan a = π/4 + atan((a − 1)/(a + 1)); NaN lands here and stays NaN
        y = _PIO4
        extra = 0.5 * _MOREBITS
        z = (a - 1.0) / (a + 1.0)
    zz = z * z
    z4 = zz * zz
    # Estrin's scheme: half the dependent steps of Horner's (the law waits for this)
    p = (_AP[4] + _AP[3] * zz) + z4 * ((_AP[2] + _AP[1] * zz) + z4 * _AP[0])
    q = (_AQ[4] + _AQ[3] * zz) + z4 * ((_AQ[2] + _AQ[1] * zz) + z4 * (_AQ[0] + zz))
    r = y + (((z * zz) * p / q + z) + extra)
    if x < 0.0:
        return -r
    if x > 0.0:
        return r
    return x  # ±0 keeps its sign, NaN stays NaN


# asin: x + x·z·P(z)/Q(z), z = x², for |x| ≤ 0.625 (Cephes, relative error 1.2e-18 there)
_ASP = (4.253011369004428248960e-3, -6.019598008014123785661e-1, 5.444622390564711410273e0,
        -1.626247967210700244449e1, 1.956261983317594739197e1, -8.198089802484824371615e0)
_ASQ = (-1.474091372988853791896e1, 7.049610280856842141659e1, -1.471791292232726029859e2,
        1.395105614657485689735e2, -4.918853881490881290097e1)  # monic: z⁵ + …
_ASIN_MAX = 0.625
"""Largest ``|x|`` whose asin :func:`fast_asin` evaluates itself (beyond: the C library)."""


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_asin_ok(x):
    """Return ``(asin x, ok)`` without a library call; the value holds only where ``ok``.

    ``ok``: ``|x| ≤ 0.625`` (false for NaN), where the rational form is within 1 ulp.
    Branch-free, for lane passes; the lanes where ``ok`` is false are redone with
    :func:`fast_asin`. Odd in ``x`` exactly (``z`` is the same for ``±x``).
    """
    z = x * x
    z2 = z * z
    z4 = z2 * z2
    # Estrin's scheme, as for atan
    p = (_ASP[5] + _ASP[4] * z) + z2 * (_ASP[3] + _ASP[2] * z) + z4 * (_ASP[1] + _ASP[0] * z)
    q = (_ASQ[4] + _ASQ[3] * z) + z2 * (_ASQ[2] + _ASQ[1] * z) + z4 * (_ASQ[0] + z)
    return x + x * (z * p / q), abs(x) <= _ASIN_MAX


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_asin(x):
    """Return ``asin x`` [rad] within 1 ulp for ``|x| ≤ 0.625``, else the C library's value.

    NaN for NaN and for ``|x| > 1``, as the library (compiled; plain Python raises there).
    """
    v, ok = fast_asin_ok(x)
    if ok:
        return v
    return math.asin(x)


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_asin_flag(x, lane=None):
    """Return ``(asin x, ok)``: :func:`fast_asin_ok` where ``lane`` is True, else :func:`fast_asin`.

    ``lane`` as for :func:`fast_sincos_flag`.
    """
    if lane is not None and lane:
        return fast_asin_ok(x)
    return fast_asin(x), True


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_atan2_ok(y, x):
    """Return ``(atan2(y, x), ok)`` without a library call; the value holds only where ``ok``.

    ``ok`` is the right half-plane (``x > 0``) with a ratio that is a number (not
    ``inf/inf``): there ``atan2 = atan(y/x)``. Branch-free (selects), so a loop over lanes
    stays SIMD code; the lanes where ``ok`` is false are redone with :func:`fast_atan2`.
    """
    pos = x > 0.0
    q = y / (x if pos else 1.0)  # the select first: plain Python raises on y / 0
    return fast_atan(q), pos & (q == q)


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_atan2(y, x):
    """Return ``atan2(y, x)`` [rad] within 2 ulp.

    The right half-plane (``x > 0``, the case of a thrust direction or a level attitude) is
    ``atan(y/x)``; the rest, and a NaN ratio (``inf/inf``), go to the C library.
    """
    v, ok = fast_atan2_ok(y, x)
    if ok:
        return v
    return math.atan2(y, x)


# sin and cos: Cody–Waite reduction by π/2 in three parts (the first two short enough that
# j·part is exact for |j| < 2^30), then Cephes's polynomials on [−π/4, π/4]
_DP1 = 1.57079625129699707031
_DP2 = 7.54978941586159635336e-8
_DP3 = 5.39030285815811905290e-15
_TWO_OVER_PI = 0.636619772367581343076
_SP = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
       -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_CP = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
       2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)
_REDUCE_MAX = 1.0e6
"""Largest ``|x|`` [rad] reduced here; beyond it the C library's sin and cos are used."""


@njit(cache=True, forceinline=True, error_model="numpy")
def _sincos_core(z):
    # sin and cos of z ∈ [−π/4, π/4] (Cephes's polynomials, Estrin's scheme: half the
    # dependent steps of Horner's)
    zz = z * z
    z4 = zz * zz
    ps = (_SP[5] + _SP[4] * zz) + z4 * ((_SP[3] + _SP[2] * zz) + z4 * (_SP[1] + _SP[0] * zz))
    pc = (_CP[5] + _CP[4] * zz) + z4 * ((_CP[3] + _CP[2] * zz) + z4 * (_CP[1] + _CP[0] * zz))
    return z + (z * zz) * ps, (1.0 - 0.5 * zz) + z4 * pc


@njit(cache=True, forceinline=True, error_model="numpy")
def _sincos_poly(z, quadrant):
    # _sincos_core rotated by ``quadrant`` quarter turns, with selects (for lane passes)
    s, c = _sincos_core(z)
    odd = (quadrant & 1) != 0
    s1 = c if odd else s
    c1 = -s if odd else c
    flip = (quadrant & 2) != 0
    return (-s1 if flip else s1), (-c1 if flip else c1)


@njit(cache=True, forceinline=True, error_model="numpy")
def _reduce(x, j):
    # x − j·π/2 in three parts (Cody–Waite); exactly x for j = 0
    return ((x - j * _DP1) - j * _DP2) - j * _DP3


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_sincos_ok(x):
    """Return ``(sin x, cos x, ok)`` without a library call; the values hold where ``ok``.

    ``ok``: ``|x| ≤ 1e6`` (false for NaN and ±inf). Branch-free (selects), so a loop over
    lanes stays SIMD code; the lanes where ``ok`` is false are redone with
    :func:`fast_sincos`, whose values it equals bit for bit where ``ok``.
    """
    a = abs(x)
    ok = a <= _REDUCE_MAX
    # |x| ≤ π/4 (attitude angles) is not reduced: j = 0 gives z = x exactly. The select
    # comes before floor and int, which plain Python refuses for NaN.
    j = math.floor(x * _TWO_OVER_PI + 0.5) if ok & (a > _PIO4) else 0.0
    s, c = _sincos_poly(_reduce(x, j), int(j) & 3)
    return s, c, ok


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_sincos(x):
    """Return ``(sin x, cos x)``; NaN for a non-finite ``x``.

    Within 2 ulp of the exact values, or (near the zeros of sin and cos, where the reduced
    argument is tiny) within 1e-30·(1 + |x|) absolute; the C library's values for
    ``|x| > 1e6``. For one value at a time: branches, so that an attitude angle
    (``|x| ≤ π/4``, the usual case) skips the reduction's dependent steps.
    """
    a = abs(x)
    if a <= _PIO4:
        z = x
        quadrant = 0
    elif a <= _REDUCE_MAX:
        j = math.floor(x * _TWO_OVER_PI + 0.5)
        z = _reduce(x, j)
        quadrant = int(j) & 3
    else:
        return sin_cos(x)  # also NaN
    s, c = _sincos_core(z)
    # the quarter turns by branches, not _sincos_poly's selects: for one value at a time
    # (a yaw angle past π/4 keeps its quadrant from step to step) they cost less (measured
    # 3 % of pd-hover's law); the same values
    if quadrant == 0:
        return s, c
    if quadrant == 1:
        return c, -s
    if quadrant == 2:
        return -s, -c
    return -c, s


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_sincos_flag(x, lane=None):
    """Return ``(sin x, cos x, ok)``, as a lane form or as the law needs them.

    :func:`fast_sincos_ok` where ``lane`` is True (a lane form), else :func:`fast_sincos`
    with ``ok`` True. A law passes ``None`` (or nothing), not False: Numba then leaves the
    lane branch out of the law's compile (it prunes a branch on ``is None`` only, not one
    on a constant bool). False gives the same numbers, compiling both branches.
    """
    if lane is not None and lane:
        return fast_sincos_ok(x)
    s, c = fast_sincos(x)
    return s, c, True


@njit(cache=True, forceinline=True, error_model="numpy")
def fast_atan2_flag(y, x, lane=None):
    """Return ``(atan2(y, x), ok)``, as a lane form or as the law needs it.

    :func:`fast_atan2_ok` where ``lane`` is True, else :func:`fast_atan2` with ``ok``
    True; ``lane`` as for :func:`fast_sincos_flag`.
    """
    if lane is not None and lane:
        return fast_atan2_ok(y, x)
    return fast_atan2(y, x), True
