"""The streaming metrics of the steady horizontal error, the settled peak and the hover
effort (docs/model.md §8.1): ``sse_h``, ``sse_along``, ``sse_cross``,
``max_err_pos_settled`` and ``effort_u1_hover``, in the engine, against analytic values."""

import cmath
import math
from dataclasses import replace

import numpy as np
import pytest

import quadbench as qb
from conftest import open_loop, with_and_without_jit
from quadbench.layout import R_P, R_V
from quadbench.metrics import O_SSE_START
from quadbench.sim import prepare
from quadbench.trajectories import Circle, Helix

P = qb.QuadParams.paper()
FAR = dict(collapse_radius=1e12, collapse_tilt=1e6)


def _window(res, *args):
    # the engine's steady-state window of the run prepared from ``args``
    return res.t >= prepare(*args).opts[O_SSE_START]


def _e_h(res):
    return (res.ref[:, R_P] - res.x[:, 8], res.ref[:, R_P + 1] - res.x[:, 10])


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_a_vehicle_at_the_centre_of_the_paper_helix_is_inside_it(plant):
    # hovering at the centre with U1 = m g exactly: e_h = the reference's horizontal
    # position, radius 8 m pointing outward. The helix x = 8 sin(0.1 t), y = 8 cos(0.1 t)
    # turns clockwise seen from above, so its left normal ẑ × t̂ points outward: the
    # vehicle inside the circle has sse_cross = +8 m, and no error along the path.
    res = open_loop((P.m * P.g, 0, 0, 0), plant=plant, x0=np.zeros(12), duration=10.0,
                    trajectory=Helix(), **FAR)
    m = res.metrics
    assert m["sse_h"] == pytest.approx(8.0, rel=1e-12)
    assert m["sse_cross"] == pytest.approx(8.0, rel=1e-12)
    assert m["sse_along"] == pytest.approx(0.0, abs=1e-12)
    assert m["effort_u1_hover"] == 0.0  # U1 − m g is exactly zero
    # and the circle, counter-clockwise: its left normal points inward
    res = open_loop((P.m * P.g, 0, 0, 0), plant=plant, x0=np.r_[np.zeros(6), 1.0, 0.0,
                                                                np.zeros(4)],
                    duration=10.0, trajectory=Circle(radius=2.0, omega=0.5), **FAR)
    assert res.metrics["sse_cross"] == pytest.approx(-2.0, rel=1e-12)
    assert res.metrics["sse_along"] == pytest.approx(0.0, abs=1e-12)
    assert res.metrics["sse_h"] == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_path_frame_is_the_world_frame_on_a_hover_reference(plant):
    # the reference (0, 0, 0) does not move: along = e_x, cross = e_y
    x0 = np.zeros(12)
    x0[8], x0[10] = 0.3, -0.4
    m = open_loop((P.m * P.g, 0, 0, 0), plant=plant, x0=x0, duration=2.0, collapse_grace=1.0,
                  **FAR).metrics
    assert m["sse_along"] == pytest.approx(-0.3, rel=1e-12)
    assert m["sse_cross"] == pytest.approx(0.4, rel=1e-12)
    assert m["sse_h"] == pytest.approx(0.5, rel=1e-12)
    assert m["max_err_pos_settled"] == pytest.approx(0.5, rel=1e-9)
    assert m["effort_u1_hover"] == 0.0


def test_hover_effort_uses_the_plants_weight():
    # the controller's model (ctrl_params) is 50 % heavier: the hover effort still uses
    # the plant's m g; a constant excess thrust d gives d² T
    kw = dict(x0=np.zeros(12), duration=2.0, ctrl_params=replace(P, m=1.5 * P.m), **FAR)
    assert open_loop((P.m * P.g, 0, 0, 0), **kw).metrics["effort_u1_hover"] == 0.0
    heavy = replace(P, m=0.3)
    assert open_loop((heavy.m * heavy.g, 0, 0, 0), params=heavy,
                     **kw).metrics["effort_u1_hover"] == 0.0
    d = 0.1 * P.m * P.g
    m = open_loop((P.m * P.g + d, 0, 0, 0), **kw).metrics
    assert m["effort_u1_hover"] == pytest.approx(d * d * 2.0, rel=1e-9)
    assert m["effort_u1"] == pytest.approx((P.m * P.g + d) ** 2 * 2.0, rel=1e-9)


@pytest.mark.parametrize("grace", [2.0, 3.5])
def test_settled_peak_of_a_decaying_error_is_the_error_at_the_grace_time(grace):
    # PD on altitude, overdamped (s² + 5 s + 4: poles −1, −4), released at rest 1 m below
    # the hover point (0, 0, 1): e(t) = (4 e^−t − e^−4t)/3 decreases, so its largest value
    # from the grace time on is e(grace); max_err_pos is the start, 1 m
    x0 = np.zeros(12)
    res = qb.simulate("pd", "hover", gains={"kp_z": 4.0, "kd_z": 5.0}, x0=x0, duration=8.0,
                      collapse_grace=grace)
    m = res.metrics
    ex, ey = _e_h(res)
    ez = res.ref[:, R_P + 2] - res.x[:, 6]
    e = np.sqrt(ex * ex + ey * ey + ez * ez)
    first = np.argmax(res.t >= grace)
    assert m["max_err_pos_settled"] == e[first]
    assert m["max_err_pos_settled"] == pytest.approx(
        (4.0 * math.exp(-grace) - math.exp(-4.0 * grace)) / 3.0, rel=3e-3)
    assert m["max_err_pos"] == 1.0
    # a run that ends before the grace time has no settled peak
    short = qb.simulate("pd", "hover", x0=x0, duration=1.0, collapse_grace=grace,
                        log_every=0)
    assert math.isnan(short.metrics["max_err_pos_settled"])


@pytest.fixture(scope="module")
def bsc_paper():
    return qb.simulate("bsc-paper", "paper-nominal")


def test_paper_backstepping_steady_helix_error_in_the_path_frame(bsc_paper):
    # bsc-paper has no reference feedforward: each horizontal channel is PD with
    # Kp = 1 + k1k2, Kd = k1 + k2 acting on e, so on x = R sin ωt the steady error is
    # H R with H = (−ω² + jKdω)/(Kp − ω² + jKdω) (it lags by the velocity term); the
    # same constant vector in the path frame, ahead of the vehicle by arg H − π/2
    res = bsc_paper
    m = res.metrics
    k1 = k2 = 3.0  # BSCGains k1_xy, k2_xy
    kp, kd, w, r = 1.0 + k1 * k2, k1 + k2, 0.1, 8.0
    h = (-w * w + 1j * kd * w) / (kp - w * w + 1j * kd * w)
    lead = cmath.phase(h) - math.pi / 2
    assert m["sse_h"] == pytest.approx(r * abs(h), rel=1e-3)
    assert m["sse_along"] == pytest.approx(r * abs(h) * math.cos(lead), rel=1e-3)
    # (x, y) = (Im, Re) of the phasors mirrors the plane: the error turns to the left
    assert m["sse_cross"] == pytest.approx(-r * abs(h) * math.sin(lead), rel=2e-3)
    assert m["sse_cross"] > 0.0  # the lagging vehicle flies inside the circle


def test_sse_h_is_the_mean_logged_horizontal_error_norm(bsc_paper):
    res = bsc_paper
    m = res.metrics
    ex, ey = _e_h(res)
    late = _window(res, "bsc-paper", "paper-nominal")
    assert late.sum() == pytest.approx(0.1 * res.t.size, abs=2)
    assert m["sse_h"] == pytest.approx(np.mean(np.hypot(ex, ey)[late]), rel=1e-12)
    # a constant vector in the path frame: its norm is the norm of its mean
    assert m["sse_h"] == pytest.approx(math.hypot(m["sse_along"], m["sse_cross"]), rel=1e-4)
    # on this clockwise helix the cross component is the outward radial one
    outward = (res.ref[:, R_P] * ex + res.ref[:, R_P + 1] * ey) / np.hypot(
        res.ref[:, R_P], res.ref[:, R_P + 1])
    assert m["sse_cross"] == pytest.approx(np.mean(outward[late]), rel=1e-9)
    v = res.ref[:, R_V:R_V + 2] / np.hypot(res.ref[:, R_V], res.ref[:, R_V + 1])[:, None]
    assert m["sse_along"] == pytest.approx(np.mean((ex * v[:, 0] + ey * v[:, 1])[late]),
                                           rel=1e-12)


def test_steady_horizontal_error_does_not_depend_on_where_the_run_ends(bsc_paper):
    ref = bsc_paper.metrics
    for duration in (50.0, 55.0):
        m = qb.simulate("bsc-paper", "paper-nominal", duration=duration, log_every=0).metrics
        for key in ("sse_h", "sse_along", "sse_cross"):
            assert m[key] == pytest.approx(ref[key], rel=1e-5), (duration, key)
        assert m["sse_x"] != pytest.approx(ref["sse_x"], rel=0.1)  # world frame: it does


def test_settled_peak_leaves_out_the_start_up_transient():
    # bsc has feedforward: on the helix its error after the start (at rest, while the
    # reference already moves at 0.8 m/s) is orders of magnitude below that transient
    m = qb.simulate("bsc", "paper-nominal", log_every=0).metrics
    assert m["max_err_pos"] > 0.1
    assert m["max_err_pos_settled"] < 1e-3 * m["max_err_pos"]
    assert m["max_err_pos_settled"] >= m["sse_h"]


_SCRIPT = """
import json
import numpy as np
import quadbench as qb
from quadbench.disturbances import ConstantForce
from quadbench.metrics import finalize
from quadbench.sim import prepare, run_batch
keys = ("sse_h", "sse_along", "sse_cross", "max_err_pos_settled", "effort_u1_hover")
out = {}
for plant in ("paper", "full"):
    kw = dict(plant=plant, actuators="physical", duration=1.0, collapse_grace=0.4,
              disturbances=(ConstantForce(force=(0.5, -0.3, 0.2), t0=0.2),))
    r = qb.simulate("pd", "paper-nominal", log_every=0, **kw)
    s = [prepare("smc", "paper-nominal", seed=i, disturbance_scale=0.5 * i,
                 noise_std=(1e-3,) * 12, **kw) for i in range(3)]
    acc, status, stop = run_batch(
        s[0], np.stack([x.gains for x in s]), np.stack([x.p_ctrl for x in s]),
        np.stack([x.x0 for x in s]), np.stack([x.dist_scale for x in s]),
        np.stack([x.noise_std for x in s]), np.array([x.seed_key for x in s]))
    out[plant] = [{k: r.metrics[k] for k in keys}] + [
        {k: finalize(a, x.onset)[k] for k in keys} for a, x in zip(acc, s)]
print(json.dumps(out))
"""


def test_new_metrics_same_numbers_without_jit():
    out = with_and_without_jit(_SCRIPT)
    assert out["0"] == out["1"]
    for rows in out["0"].values():
        for row in rows:
            assert all(math.isfinite(v) for v in row.values()), row
