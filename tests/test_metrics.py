"""Metrics against hand-computed values and the engine's sums against NumPy on the log."""

import math

import numpy as np
import pytest

import quadbench as qb
from conftest import batch_of
from quadbench.experiments import breaking_point, feasibility_bound
from quadbench.layout import R_P, R_PSI, R_V
from quadbench.metrics import (
    M_EFFORT_HOVER,
    M_N,
    M_POS_MAX,
    M_POS_MAX_SETTLED,
    M_SSE_ALONG,
    M_SSE_CROSS,
    M_SSE_H,
    M_SSE_N,
    M_TC,
    NMET,
    finalize,
    metrics_from_log,
    total_variation,
)
from quadbench.sim import prepare, run_setup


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


NEW_METRICS = ("sse_h", "sse_along", "sse_cross", "max_err_pos_settled", "effort_u1_hover")


def _log_metrics(res):
    # the NumPy metrics of a logged run on paper-ramp (12 s): the window t >= 0.9 T = 10.8 s,
    # the start-up transient until the default collapse grace time 5 s, the plant's m g
    err = np.column_stack([res.ref[:, R_P] - res.x[:, 8], res.ref[:, R_P + 1] - res.x[:, 10],
                           res.ref[:, R_P + 2] - res.x[:, 6], res.ref[:, R_PSI] - res.x[:, 4]])
    p = res.config["params"]
    return metrics_from_log(res.t, err, res.u, 1e-3, sse_start=10.8,
                            vref=res.ref[:, R_V:R_V + 2], weight=p["m"] * p["g"],
                            settle_start=5.0)


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_engine_sums_match_numpy_on_the_log(plant):
    # on the helix with the ramp disturbance: a single run, and the same runs in a batch
    # (two lanes with their own disturbance scale and start point); 12 s: the ramp from
    # 10 s is in the steady-state window (this test also runs without the JIT, tests/mutants)
    kw = dict(plant=plant, actuators="physical", duration=12.0)
    setups = [prepare("smc", "paper-ramp", disturbance_scale=0.05, **kw),
              prepare("smc", "paper-ramp", disturbance_scale=0.03,
                      x0=np.r_[np.zeros(8), 0.6, 0.0, 7.2, 0.0], **kw)]
    acc, status, stop = batch_of(setups)
    assert not status.any()  # both reach the steady-state window
    for i, s in enumerate(setups):
        res = run_setup(s)
        ref = _log_metrics(res)
        assert set(NEW_METRICS) <= set(ref)
        for key, value in ref.items():
            assert res.metrics[key] == pytest.approx(value, rel=1e-9, abs=1e-15), key
        assert res.metrics == finalize(acc[i], s.onset, status[i] != 0), i
    # the second run's peak is its start-up transient (it starts 1 m off), not the settled
    # peak; U1 stays near the hover thrust
    m = finalize(acc[1], setups[1].onset)
    assert m["max_err_pos_settled"] < 0.9 < m["max_err_pos"]
    assert 0.0 < m["effort_u1_hover"] < 0.02 * m["effort_u1"]


def test_finalize_of_the_new_accumulators_by_hand():
    acc = np.zeros(NMET)
    acc[M_N], acc[M_SSE_N], acc[M_TC] = 10.0, 4.0, 0.01
    acc[M_SSE_H], acc[M_SSE_ALONG], acc[M_SSE_CROSS] = 2.0, -1.0, 0.6
    acc[M_POS_MAX], acc[M_POS_MAX_SETTLED] = 3.0, 0.25
    acc[M_EFFORT_HOVER] = 7.0
    m = finalize(acc)
    assert (m["sse_h"], m["sse_along"], m["sse_cross"]) == (0.5, -0.25, 0.15)
    assert (m["max_err_pos"], m["max_err_pos_settled"]) == (3.0, 0.25)
    assert m["effort_u1_hover"] == pytest.approx(0.07, rel=1e-15)
    acc[M_SSE_N] = 0.0  # no steady-state window: undefined
    acc[M_POS_MAX_SETTLED] = -1.0  # the engine's start value: no instant after the grace
    m = finalize(acc)
    assert all(math.isnan(m[k]) for k in ("sse_h", "sse_along", "sse_cross",
                                          "max_err_pos_settled"))
    acc[M_POS_MAX_SETTLED] = 0.0  # a run that settled exactly on the reference
    assert finalize(acc)["max_err_pos_settled"] == 0.0


def _circle_log(radius, omega, phase, along, cross, n=4000, tc=1e-3, start=3.6):
    # a vehicle offset by a constant vector (along, cross) in the path frame of a circle
    # (clockwise for omega < 0) from ``start`` on: e = along t̂ + cross ẑ × t̂; before it,
    # by another (a start-up transient outside the steady-state window)
    t = np.arange(n) * tc
    along = np.where(t < start, 2.0 + along, along)
    cross = np.where(t < start, -1.0 + cross, cross)
    ang = omega * t + phase
    vx, vy = -radius * omega * np.sin(ang), radius * omega * np.cos(ang)
    speed = np.hypot(vx, vy)
    tx, ty = vx / speed, vy / speed
    err = np.zeros((n, 4))
    err[:, 0] = along * tx - cross * ty
    err[:, 1] = along * ty + cross * tx
    return t, err, np.zeros((n, 4)), tc, np.column_stack([vx, vy])


@pytest.mark.parametrize("omega", [2.0, -2.0])
def test_path_frame_metrics_of_a_constant_offset_on_a_circle(omega):
    a, c = 0.3, -0.1
    sse_x = []
    for phase in np.linspace(0.0, 2.0 * np.pi, 9)[:-1]:
        t, err, u, tc, v = _circle_log(1.5, omega, phase, a, c)
        m = metrics_from_log(t, err, u, tc, sse_start=3.6, vref=v)
        assert m["sse_along"] == pytest.approx(a, abs=1e-14)
        assert m["sse_cross"] == pytest.approx(c, abs=1e-14)
        assert m["sse_h"] == pytest.approx(math.hypot(a, c), abs=1e-14)
        sse_x.append(m["sse_x"])
    # the world-frame sse_x of the same offset depends on where on the circle the window is
    assert np.ptp(sse_x) > 0.3 * math.hypot(a, c)


def test_path_frame_is_the_world_frame_where_the_reference_hovers():
    n, tc = 1000, 1e-3
    t = np.arange(n) * tc
    err = np.zeros((n, 4))
    err[:, 0], err[:, 1] = -0.2, 0.5
    v = np.zeros((n, 2))
    v[: n // 2, 0] = 1e-10  # below 1e-9 m/s: still hovering
    m = metrics_from_log(t, err, np.zeros((n, 4)), tc, sse_start=0.0, vref=v)
    assert m["sse_along"] == pytest.approx(-0.2, abs=1e-15)
    assert m["sse_cross"] == pytest.approx(0.5, abs=1e-15)
    # the old call gives the metrics that need no extra input, and only those
    old = metrics_from_log(t, err, np.zeros((n, 4)), tc, 0.0)
    assert "sse_h" in old and not {"sse_along", "sse_cross", "max_err_pos_settled",
                                   "effort_u1_hover"} & set(old)


def test_settled_peak_and_hover_effort_from_the_log():
    n, tc = 1000, 1e-2
    t = np.arange(n) * tc
    err = np.zeros((n, 4))
    err[:, 2] = np.exp(-t) * (1.0 + 0.5 * np.sin(3.0 * t))
    u = np.zeros((n, 4))
    u[:, 0] = 2.0 + 0.1 * np.cos(t)
    m = metrics_from_log(t, err, u, tc, 9.0, weight=2.0, settle_start=5.0)
    assert m["max_err_pos_settled"] == np.max(err[t >= 5.0, 2]) < 0.01 < m["max_err_pos"]
    assert m["effort_u1_hover"] == pytest.approx(tc * np.sum((0.1 * np.cos(t)) ** 2),
                                                 rel=1e-12)
    assert math.isnan(metrics_from_log(t, err, u, tc, 9.0, settle_start=20.0)[
        "max_err_pos_settled"])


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
