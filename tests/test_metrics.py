"""Metrics against hand-computed values and the engine's sums against NumPy on the log."""

import math

import numpy as np
import pytest

import quadbench as qb
from quadbench.experiments import breaking_point, feasibility_bound
from quadbench.layout import R_P, R_PSI
from quadbench.metrics import metrics_from_log, total_variation


def _synthetic(e_fn, n=4000, tc=1e-3):
    t = np.arange(n) * tc
    err = np.zeros((n, 4))
    err[:, 0] = e_fn(t)
    return t, err, np.zeros((n, 4)), tc


def test_rmse_of_a_sine():
    amp, f = 0.3, 2.0  # 8 whole periods in 4 s
    t, err, u, tc = _synthetic(lambda t: amp * np.sin(2 * np.pi * f * t))
    m = metrics_from_log(t, err, u, tc, sse_start=3.6)
    assert m["rmse_x"] == pytest.approx(amp / math.sqrt(2), rel=1e-12)
    assert m["max_err_x"] == pytest.approx(amp, rel=1e-6)


def test_itae_of_a_ramp():
    t, err, u, tc = _synthetic(lambda t: t)
    n = len(t)
    m = metrics_from_log(t, err, u, tc, sse_start=3.6)
    # sum_k (k tc)(k tc) tc = tc^3 (n-1) n (2n-1) / 6, and -> T^3/3 as tc -> 0
    assert m["itae_x"] == pytest.approx(tc**3 * (n - 1) * n * (2 * n - 1) / 6, rel=1e-12)
    assert m["itae_x"] == pytest.approx((n * tc) ** 3 / 3, rel=1e-3)
    assert m["iae_x"] == pytest.approx(tc**2 * (n - 1) * n / 2, rel=1e-12)


def test_total_variation_of_a_square_wave():
    k = np.arange(1000)
    square = np.where((k // 50) % 2 == 0, 1.5, -1.5)  # 19 transitions of height 3
    assert total_variation(square) == pytest.approx(19 * 3.0)


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_engine_sums_match_numpy_on_the_log(plant):
    res = qb.simulate("smc", "paper-ramp", disturbance_scale=0.05, plant=plant,
                      actuators="physical", duration=20.0)
    err = np.column_stack([res.ref[:, R_P] - res.x[:, 8], res.ref[:, R_P + 1] - res.x[:, 10],
                           res.ref[:, R_P + 2] - res.x[:, 6], res.ref[:, R_PSI] - res.x[:, 4]])
    ref = metrics_from_log(res.t, err, res.u, 1e-3, sse_start=18.0)
    for key, value in ref.items():
        assert res.metrics[key] == pytest.approx(value, rel=1e-9, abs=1e-15), key


def test_feasibility_bound_matches_hand_calculation():
    p = qb.QuadParams.paper()
    w = 0.2 * 9.81  # 1.962 N
    ta = math.tan(math.radians(40.0))
    hand_tilt = w * ta / (9 * math.sqrt(2) + 9 * ta)  # F_h <= (mg - F_z) tan(a)
    b = feasibility_bound(p, math.radians(40.0))
    assert b["s_tilt"] == pytest.approx(hand_tilt, rel=1e-12)
    assert b["s_tilt"] == pytest.approx(0.0812, abs=1e-4)  # docs/model.md §8: 0.081
    assert b["s_thrust_up"] == pytest.approx(w / 9)  # 0.218
    assert b["s_max"] == b["s_tilt"]
    # thrust bound: (9 s sqrt 2)^2 + (mg - 9 s)^2 = Tmax^2 at s_thrust_max
    s = b["s_thrust_max"]
    assert (9 * s * math.sqrt(2)) ** 2 + (w - 9 * s) ** 2 == pytest.approx(p.thrust_max**2)


@pytest.mark.parametrize("controller", ["pd", "bsc"])
def test_breaking_point_agrees_with_grid_scan(controller):
    step = 0.005
    grid = np.arange(0.05, 0.25, step)
    first = next(s for s in grid if qb.simulate(controller, "paper-ramp", disturbance_scale=s,
                                                log_every=0).status.failed)
    bp = breaking_point(controller, "paper-ramp", rel_tol=0.01)
    assert abs(bp.scale - first) <= step
    assert bp.bracket[0] < bp.scale and bp.runs < 20


def test_seeds():
    a = qb.simulate("pd", "helix-noise", seed=1, duration=5.0, log_every=0)
    b = qb.simulate("pd", "helix-noise", seed=1, duration=5.0, log_every=0)
    c = qb.simulate("pd", "helix-noise", seed=2, duration=5.0, log_every=0)
    assert a.metrics == b.metrics
    assert a.metrics["tv_u2"] != c.metrics["tv_u2"]
    from quadbench.disturbances import DrydenWind
    t = np.arange(1000) * 1e-3
    w1, w2 = DrydenWind(seed=3).sample(t), DrydenWind(seed=4).sample(t)
    assert np.array_equal(w1, DrydenWind(seed=3).sample(t)) and not np.array_equal(w1, w2)
