"""The report's explanations are computed, and agree with theory and with the runs (issue 29).

Which breaking scale a law's is (tube exit or loss of control), what a switching law does
when the ramp exceeds its switching gain, why se3's yaw moves under the ramp, and the
inputs' amplitude spectrum: each checked against a closed form or an independent
computation.
"""

import math

import numpy as np
import pytest

import quadbench as qb
from quadbench.experiments.breaking import BreakingPoint
from quadbench.experiments.paper import (
    ALT_RADII,
    COLLAPSE_RADIUS,
    RAMP_SCALE,
    SETTINGS,
    PaperResults,
    amplitude_spectrum,
    breaking_reading,
    fmt,
    input_trace,
)
from quadbench.experiments.paper.readings import (
    se3_yaw_reading,
    switching_reading,
    yaw_of_lee_attitude,
)


def _bp(scale, width=0.01):
    return BreakingPoint(scale, (scale * (1 - width), scale), 10)


def _res(tube, loss):
    res = PaperResults(controllers=("pd",))
    res.breaking[("ideal", "pd")] = _bp(tube[COLLAPSE_RADIUS])
    for r in ALT_RADII:
        res.breaking_alt[("ideal", "pd", r)] = _bp(tube[r])
    res.loss[("ideal", "pd")] = _bp(loss)
    res.feasibility["ideal"] = {"s_max": 0.1745}
    return res


def test_a_scale_proportional_to_the_radius_is_a_tube_exit():
    k = 0.05125  # pd's S/R in the ideal setting
    res = _res({r: k * r for r in (1.5, 2.0, 3.0)}, 0.1745)
    kind, text = breaking_reading(res, "ideal", "pd")
    assert kind == "tube exit"
    assert "proportional to the radius" in text
    assert f"{fmt(1 / k, 3)} m per unit scale" in text
    # pd's theory: F/(m kp) per axis, kp = 4 1/s², m = 0.2 kg, F = 9 N per unit scale
    assert f"= {fmt(9 / (0.2 * 4) * 3**0.5, 3)} m per unit scale" in text
    assert "within 2 % of the feasibility bound" in text


def test_a_scale_equal_at_every_radius_and_at_20_m_is_a_loss_of_control():
    res = _res({r: 0.17 for r in (1.5, 2.0, 3.0)}, 0.17)
    kind, text = breaking_reading(res, "ideal", "pd")
    assert kind == "loss of control" and "same at every radius" in text
    # the same at every radius but below the loss of control: a tube exit
    res = _res({r: 0.079 for r in (1.5, 2.0, 3.0)}, 0.0812)
    kind, text = breaking_reading(res, "ideal", "pd")
    assert kind == "tube exit" and "is the same at every radius" in text
    # not proportional, not equal to the loss: a tube exit that grows with the radius
    res = _res({1.5: 0.10, 2.0: 0.12, 3.0: 0.14}, 0.17)
    kind, text = breaking_reading(res, "ideal", "pd")
    assert kind == "tube exit" and "not in proportion" in text
    assert f"{fmt(100 * (1 - 0.12 / 0.17), 2)} % below the scale at which it loses" in text
    assert f"{fmt(0.17 / 0.1745, 3)}× the feasibility bound" in text


def test_the_amplitude_spectrum_reads_a_sinusoids_amplitude_at_its_frequency():
    step = 1e-3
    t = np.arange(20000) * step
    u = np.column_stack([0.7 * np.sin(2 * np.pi * 125.0 * t) + 3.0,
                         0.2 * np.sin(2 * np.pi * 40.0 * t + 1.0),
                         np.zeros_like(t), np.cos(2 * np.pi * 500.0 * t)])
    f, a = amplitude_spectrum(u, step)
    assert f[1] == pytest.approx(1.0) and f[-1] == pytest.approx(500.0)
    assert a[np.argmin(abs(f - 125)), 0] == pytest.approx(0.7, rel=1e-9)
    assert a[np.argmin(abs(f - 40)), 1] == pytest.approx(0.2, rel=1e-9)
    assert a[0, 0] < 1e-9  # the mean is removed
    assert np.all(a[:, 2] == 0.0)
    # away from its tone (the periodic Hann window's lobe is ±1 bin) a channel is empty
    far = abs(f - 125) > 1.5
    assert a[far, 0].max() < 1e-9


def test_a_sign_switching_law_chatters_at_high_frequency_and_a_smooth_one_does_not():
    runs = {c: qb.simulate(c, "paper-nominal", log_every=1, duration=5.0, **SETTINGS["ideal"])
            for c in ("smc", "bsc")}
    tr = {c: input_trace(r) for c, r in runs.items()}
    hi = tr["smc"].freq > 50
    assert tr["smc"].amp[hi, 1].max() > 1e3 * tr["bsc"].amp[hi, 1].max()



def test_the_amplitude_spectrum_of_white_noise_holds_its_variance():
    # Parseval with the Hann window's equivalent noise bandwidth: Σ amp²/2 = ENBW · σ²
    rng = np.random.default_rng(7)
    u = rng.normal(0.0, 0.3, size=(50000, 1))
    _f, a = amplitude_spectrum(u, 1e-3)
    enbw = 1.5  # of the Hann window [bins]
    assert np.sum(a[1:, 0] ** 2) / 2 / enbw == pytest.approx(0.09, rel=0.03)


def test_smc_steady_error_under_the_ramp_is_the_reaching_law_balance():
    kw = SETTINGS["ideal"]
    run = qb.simulate("smc", "paper-ramp", disturbance_scale=RAMP_SCALE, log_every=10, **kw)
    res = PaperResults(controllers=("smc",))
    res.runs[("ideal", "paper-ramp", "smc")] = run
    text = switching_reading(res, "ideal", "smc")
    g = qb.controller_spec("smc").default_gains().as_dict()
    a = 9 * RAMP_SCALE / qb.QuadParams.paper().m
    pred = (a - g["k_z"]) / (g["eta_z"] * g["lam_z"])
    assert pred == pytest.approx(0.4375)
    assert run.metrics["sse_z"] == pytest.approx(pred, rel=0.02)  # theory meets the run
    assert f"{fmt(pred, 4)} m in z" in text and "never reached" in text
    assert switching_reading(res, "ideal", "pd") is None


def test_the_yaw_of_lee_s_attitude_construction():
    assert yaw_of_lee_attitude(np.array([0.0, 0.0, 1.0]), 0.3) == pytest.approx(0.3)
    assert yaw_of_lee_attitude(np.array([0.4, 0.0, 1.0]), 0.0) == pytest.approx(0.0)
    # leaning along x and y: b1 = b2 × b3 has a y part −b3x b3y, and ψ = atan2(−ab, c² + b²)
    a, b, c = -0.45, -0.45, 1.512
    n = math.sqrt(a * a + b * b + c * c)
    want = math.atan2(-(a / n) * (b / n), (c / n) ** 2 + (b / n) ** 2)
    assert yaw_of_lee_attitude(np.array([a, b, c]), 0.0) == pytest.approx(want)
    assert math.degrees(want) == pytest.approx(-4.67, abs=0.05)


def test_se3_yaw_under_the_ramp_is_its_heading_convention():
    run = qb.simulate("se3", "paper-ramp", disturbance_scale=RAMP_SCALE, log_every=10,
                      **SETTINGS["ideal"])
    res = PaperResults(controllers=("se3",))
    res.runs[("ideal", "paper-ramp", "se3")] = run
    text = se3_yaw_reading(res, "ideal")
    pred = float(text.split("that attitude's yaw is ψ = ")[1].split("°")[0])
    meas = math.degrees(run.x[-1, 4])
    assert abs(meas) > 1.0  # the effect is there
    assert pred == pytest.approx(meas, abs=0.05 * abs(meas))


def test_pd_holds_a_steady_offset_in_proportion_to_the_force_below_the_bound():
    """The two breaking scales of docs/model.md §8.3 on pd: at 0.95 of the ideal bound pd
    stays inside 20 m with a steady offset 19.5 m per unit scale (its 2 m tube exit at
    S = 0.1025 is this offset), and at 1.1 of the bound it loses control."""
    kw = SETTINGS["ideal"]
    bound = 0.1745
    held = qb.simulate("pd", "paper-ramp", disturbance_scale=0.95 * bound, log_every=10,
                       collapse_radius=20.0, **kw)
    assert held.ok
    e = np.linalg.norm(held.ref[:, 0:3] - held.x[:, [8, 10, 6]], axis=1)
    late, mid = e[held.t > 56.0], e[(held.t > 30.0) & (held.t < 50.0)]
    assert late.max() == pytest.approx(mid.max(), rel=0.05)  # steady, not growing
    assert late.mean() == pytest.approx(0.95 * bound * 2.0 / 0.1025, rel=0.1)
    lost = qb.simulate("pd", "paper-ramp", disturbance_scale=1.1 * bound, log_every=0,
                       collapse_radius=20.0, **kw)
    assert lost.status.failed
