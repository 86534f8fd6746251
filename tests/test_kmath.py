"""The kernels' own sin, cos, atan, atan2 and asin against mpmath (200-bit reference values).

:mod:`quadbench._jit.kmath` claims 1 ulp for atan and asin, 2 ulp for atan2, sin and cos (and, near
the zeros of sin and cos, an absolute error below 1e-30·(1 + |x|) from the reduction by
π/2), the C library's values outside the range it reduces, and the same results compiled
and as plain Python.
"""

import math

import mpmath
import numpy as np
import pytest

from quadbench._jit.kmath import fast_asin, fast_atan, fast_atan2, fast_sincos

mpmath.mp.prec = 200

RNG = np.random.default_rng(20261219)  # drawn from at import only: inputs fixed per run
SIGN = RNG.choice([-1.0, 1.0], 3000)
ATAN_X = np.concatenate([
    RNG.uniform(-3.0, 3.0, 4000),
    SIGN * 10.0 ** RNG.uniform(-12.0, 12.0, 3000),
    # both sides of the reduction's boundaries (0.66 and tan 3π/8) and of 1
    [b * (1.0 + k * 2.0 ** -52) for b in (0.66, 2.414213562373095, 1.0) for k in range(-20, 21)],
    [5e-324, 1e-308, 1.7976931348623157e308],
])
SINCOS_X = np.concatenate([
    RNG.uniform(-7.0, 7.0, 4000),
    SIGN * 10.0 ** RNG.uniform(-12.0, 6.0, 3000),
    # the doubles nearest k·π/2, where sin or cos is tiny
    [float(mpmath.pi / 2 * k) for k in (1, 2, 3, 4, 5, 7, 11, 100, 1001, 12345, 600000)],
    [-float(mpmath.pi / 2 * k) for k in (1, 2, 3, 99999)],
])
ASIN_X = np.concatenate([
    RNG.uniform(-0.625, 0.625, 4000),
    SIGN[:1000] * 10.0 ** RNG.uniform(-12.0, -0.21, 1000),
    # both sides of 0.625, where the library takes over, and the ends of the domain
    [s * 0.625 * (1.0 + k * 2.0 ** -52) for s in (1.0, -1.0) for k in range(-20, 21)],
    RNG.uniform(-1.0, 1.0, 500), [1.0, -1.0, 0.0, -0.0, 5e-324, -1e-300],
])
_WIDE = RNG.choice([-1.0, 1.0], (2, 1000)) * 10.0 ** RNG.uniform(-9, 9, (2, 1000))
ATAN2_Y = np.concatenate([RNG.uniform(-5.0, 5.0, 3000), _WIDE[0]])
ATAN2_X = np.concatenate([RNG.uniform(-5.0, 5.0, 3000), _WIDE[1]])
FAR_X = np.concatenate([[1.0000001e6, -3e7, 1e300], SIGN[:40] * 10.0 ** RNG.uniform(6.01, 9, 40)])
ATAN2_SPECIAL = [(0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (0.0, 0.0), (-0.0, -0.0),
                 (1.0, 0.0), (-1.0, -0.0), (math.inf, math.inf), (-math.inf, math.inf),
                 (math.inf, -math.inf), (math.inf, 1.0), (1.0, math.inf), (-1.0, -math.inf),
                 (1e308, 1e-308), (math.nan, 1.0), (1.0, math.nan)]


def ulp_error(got, exact):
    """|got − exact| in units of the last place of the double nearest ``exact``."""
    return float(abs(mpmath.mpf(got) - exact) / math.ulp(float(exact)))


def test_atan_within_one_ulp():
    worst = max(ulp_error(fast_atan(x), mpmath.atan(mpmath.mpf(x))) for x in ATAN_X)
    assert worst <= 1.0, worst


def test_asin_within_one_ulp_and_the_library_beyond_its_range():
    worst = 0.0
    for x in ASIN_X:
        got = fast_asin(x)
        if abs(x) > 0.625:
            assert got == math.asin(x), x
        else:
            worst = max(worst, ulp_error(got, mpmath.asin(mpmath.mpf(x))))
    assert worst <= 1.0, worst
    assert math.copysign(1.0, fast_asin(-0.0)) == -1.0
    assert math.isnan(fast_asin(math.nan)) and math.isnan(fast_asin(1.5))


def test_atan2_within_two_ulp_in_every_quadrant():
    worst = 0.0
    for yi, xi in zip(ATAN2_Y, ATAN2_X, strict=True):
        exact = mpmath.atan2(mpmath.mpf(yi), mpmath.mpf(xi))
        worst = max(worst, ulp_error(fast_atan2(yi, xi), exact))
    assert worst <= 2.0, worst


@pytest.mark.parametrize("y, x", ATAN2_SPECIAL)
def test_atan2_special_values_as_the_library(y, x):
    got, want = fast_atan2(y, x), math.atan2(y, x)
    assert (math.isnan(got) and math.isnan(want)) or (got == want
                                                       and math.copysign(1, got)
                                                       == math.copysign(1, want))


def test_atan_special_values():
    assert fast_atan(math.inf) == math.pi / 2 and fast_atan(-math.inf) == -math.pi / 2
    assert math.copysign(1.0, fast_atan(-0.0)) == -1.0 and fast_atan(0.0) == 0.0
    assert math.isnan(fast_atan(math.nan))


def test_sin_and_cos_within_two_ulp_or_the_reduction_error():
    worst = 0.0
    for x in SINCOS_X:
        s, c = fast_sincos(x)
        bound = 1e-30 * (1.0 + abs(x))
        for got, exact in ((s, mpmath.sin(mpmath.mpf(x))), (c, mpmath.cos(mpmath.mpf(x)))):
            err = abs(mpmath.mpf(got) - exact)
            if err > bound:
                worst = max(worst, ulp_error(got, exact))
    assert worst <= 2.0, worst


def test_sin_and_cos_far_out_and_non_finite_are_the_library_values():
    for x in FAR_X:
        assert fast_sincos(x) == (math.sin(x), math.cos(x)), x
    for x in (math.inf, -math.inf, math.nan):
        assert all(math.isnan(v) for v in fast_sincos(x))


def test_same_results_compiled_and_as_plain_python():
    # the engine's bit-identity of batch rows and single runs, and of runs with the JIT
    # disabled, needs this: no fused multiply-add, no reassociation
    def same(a, b):
        return all(u == v or (math.isnan(u) and math.isnan(v)) for u, v in zip(a, b, strict=True))

    for x in np.concatenate([ATAN_X[::7], SINCOS_X[::7], FAR_X, [math.inf, -math.inf, math.nan]]):
        assert same([fast_atan(x)], [fast_atan.py_func(x)]), x
        assert same(fast_sincos(x), fast_sincos.py_func(x)), x
    for x in ASIN_X:
        assert same([fast_asin(x)], [fast_asin.py_func(x)]), x
    # every quadrant and the special values, x = 0 included (y / x must not be reached)
    for y, x in [*zip(ATAN2_Y[::7], ATAN2_X[::7], strict=True), *ATAN2_SPECIAL]:
        assert same([fast_atan2(y, x)], [fast_atan2.py_func(y, x)]), (y, x)


def _same_bits(a, b):
    return np.array_equal(np.array(a, dtype=float).view(np.int64),
                          np.array(b, dtype=float).view(np.int64))


def test_lane_forms_give_the_same_bits_where_they_hold_and_say_where_they_do_not():
    # the branch-free forms of lane passes against the forms for one value: equal bit for
    # bit where ok (every quadrant of the reduction, ±0), not ok exactly where the
    # one-value form goes to the library; compiled and as plain Python
    from quadbench._jit.kmath import fast_asin_ok, fast_atan2_ok, fast_sincos_ok

    xs = [*SINCOS_X, *FAR_X, 0.0, -0.0, 1e6, -1e6, math.inf, -math.inf, math.nan]
    for f in (fast_sincos_ok, fast_sincos_ok.py_func):
        for x in xs:
            s, c, ok = f(x)
            assert ok == (abs(x) <= 1e6), x
            if ok:
                assert _same_bits((s, c), fast_sincos(x)), x
    pairs = [*zip(ATAN2_Y, ATAN2_X, strict=True), *ATAN2_SPECIAL]
    for f in (fast_atan2_ok, fast_atan2_ok.py_func):
        for y, x in pairs:
            v, ok = f(y, x)
            assert ok == (x > 0.0 and not math.isnan(y / x)), (y, x)
            if ok:
                assert _same_bits([v], [fast_atan2(y, x)]), (y, x)
    for f in (fast_asin_ok, fast_asin_ok.py_func):
        for x in [*ASIN_X, math.inf, -math.inf, math.nan]:
            v, ok = f(x)
            assert ok == (abs(x) <= 0.625), x
            if ok:
                assert _same_bits([v], [fast_asin(x)]), x
