"""Issue 14, item 3 (phase 1 part): logic at its edges, in runs constructed so that the
expected outcome is known exactly.

Open-loop inputs on the paper model give polynomial motions that RK4 integrates exactly: a
constant roll (pitch) torque from rest gives φ = ½ b1 U2 t² (θ = ½ b2 U3 t²), zero thrust
gives free fall, hover thrust holds any offset. From those the collapse step, the metrics,
the tuning objective and the breaking scale follow by hand.
"""

import dataclasses
import json
import math
import os
from dataclasses import replace

import numpy as np
import pytest

import quadbench as qb
from quadbench.control.openloop import OpenLoopInput
from quadbench.disturbances import ConstantForce
from quadbench.experiments.breaking import breaking_point, feasibility_bound
from quadbench.experiments.summary import load_rows
from quadbench.experiments.sweep import SweepSpec, run_sweep
from quadbench.experiments.tune import (
    CONSTRAINT_PENALTY,
    TuneObjective,
    TuneSpec,
    evaluate,
    parse_scenarios,
    tune,
)
from quadbench.scenarios import Scenario
from quadbench.trajectories import Hover

P = qb.QuadParams.paper()
DT = 1.0 / 1024.0  # binary step: k·dt is exact, so are grace instants
REF = (0.0, 0.0, 1.0)
HOVER = Hover(x=REF[0], y=REF[1], z=REF[2])


def _open(u, x0=None, duration=1.0, dt=DT, params=P, **kw):
    if x0 is None:
        x0 = np.zeros(12)
        x0[[8, 10, 6]] = REF
    return qb.simulate("open-loop", "hover", gains=OpenLoopInput(*map(float, u)),
                       trajectory=HOVER, x0=np.asarray(x0, dtype=float), dt=dt,
                       duration=duration, params=params, **kw)


def _first_step_at_or_above(t_cross, dt=DT):
    k = math.ceil(t_cross / dt)
    frac = t_cross / dt - math.floor(t_cross / dt)
    assert 0.05 < frac < 0.95, "the crossing must not sit on a step: pick other numbers"
    return k * dt


# -- collapse -----------------------------------------------------------------------------


@pytest.mark.parametrize("axis", ["roll", "pitch"])
@pytest.mark.parametrize("tilt_deg", [None, 30.0, 61.0])
def test_tilt_collapse_at_the_exact_step_for_roll_and_for_pitch(axis, tilt_deg):
    torque = 5.85e-3  # U2 or U3 [N]; every crossing falls mid-step
    if axis == "roll":
        u, acc = (P.m * P.g, torque, 0.0, 0.0), P.l * torque / P.Ixx
    else:
        u, acc = (P.m * P.g, 0.0, torque, 0.0), P.l * torque / P.Iyy
    kw = {} if tilt_deg is None else {"collapse_tilt": tilt_deg}
    limit = math.radians(90.0 if tilt_deg is None else tilt_deg)
    t_cross = math.sqrt(2.0 * limit / acc)
    res = _open(u, duration=2.0, collapse_radius=1e9, **kw)
    assert res.status is qb.ExitStatus.COLLAPSED
    assert res.collapse_time == _first_step_at_or_above(t_cross)
    angle = res.x[:, 0 if axis == "roll" else 2]
    assert np.max(np.abs(angle)) < limit <= abs(0.5 * acc * res.collapse_time**2)
    # the other angle moves only through the gyroscopic coupling (Ωr ≠ 0): the collapse
    # is this axis's alone
    assert np.max(np.abs(res.x[:, 2 if axis == "roll" else 0])) < 1e-3


def test_tilt_below_the_threshold_is_no_collapse():
    acc = P.l * 2e-3 / P.Ixx
    t_end = 1.0
    peak = 0.5 * acc * t_end**2  # largest roll reached [rad]
    res = _open((P.m * P.g, 2e-3, 0, 0), duration=t_end, collapse_radius=1e9,
                collapse_tilt=math.degrees(peak) * 1.01)
    assert res.ok and res.collapse_time is None


@pytest.mark.parametrize("axis", ["roll", "pitch"])
def test_full_plant_tilt_collapse_at_the_exact_step(axis):
    # rotor speeds give the torque; without motor lag or drag the rate grows linearly
    p = replace(P, tau_m=0.0)
    torque = 2e-3
    u = (p.m * p.g, torque, 0.0, 0.0) if axis == "roll" else (p.m * p.g, 0.0, torque, 0.0)
    acc = p.l * torque / (p.Ixx if axis == "roll" else p.Iyy)
    t_cross = math.sqrt(2.0 * math.radians(45.0) / acc)
    res = _open(u, duration=2.0, plant="full", params=p, collapse_radius=1e9,
                collapse_tilt=45.0)
    assert res.status is qb.ExitStatus.COLLAPSED
    assert res.collapse_time == _first_step_at_or_above(t_cross)


def test_radius_collapse_in_free_fall_at_the_exact_step():
    # U1 = 0 from rest on the reference: the error is ½ g t²
    radius = 0.3
    res = _open((0, 0, 0, 0), collapse_grace=0.0, collapse_radius=radius)
    assert res.status is qb.ExitStatus.COLLAPSED
    assert res.collapse_time == _first_step_at_or_above(math.sqrt(2 * radius / P.g))


@pytest.mark.parametrize(("grace", "expected"), [(0.25, 0.25), (0.3, 308 / 1024)])
def test_radius_collapse_waits_for_the_grace_period(grace, expected):
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = (REF[0] + 3.0, REF[1], REF[2])  # 3 m off, held there by hover thrust
    res = _open((P.m * P.g, 0, 0, 0), x0=x0, collapse_grace=grace)
    assert res.status is qb.ExitStatus.COLLAPSED and res.collapse_time == expected
    early = _open((P.m * P.g, 0, 0, 0), x0=x0, collapse_grace=grace, duration=0.2)
    assert early.ok


@pytest.mark.parametrize("axis", [0, 2])
def test_tilt_collapse_at_exactly_the_threshold(axis):
    # |φ| or |θ| >= the collapse angle collapses, at the first check
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = REF
    x0[axis] = math.radians(30.0)
    res = _open((P.m * P.g, 0, 0, 0), x0=x0, collapse_tilt=30.0, collapse_radius=1e9)
    assert res.status is qb.ExitStatus.COLLAPSED and res.collapse_time == 0.0
    x0[axis] = np.nextafter(math.radians(30.0), 0.0)
    res = _open((P.m * P.g, 0, 0, 0), x0=x0, collapse_tilt=30.0, collapse_radius=1e9,
                duration=2 * DT)
    assert res.ok


def test_radius_collapse_needs_the_error_strictly_above_the_radius():
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = (REF[0] + 2.0, REF[1], REF[2])  # held exactly on the 2 m radius
    assert _open((P.m * P.g, 0, 0, 0), x0=x0, collapse_grace=0.0, duration=0.1).ok
    x0[8] = REF[0] + np.nextafter(2.0, 3.0)
    res = _open((P.m * P.g, 0, 0, 0), x0=x0, collapse_grace=0.0, duration=0.1)
    assert res.status is qb.ExitStatus.COLLAPSED and res.collapse_time == 0.0


def test_diverged_run_collapse_status_in_simulate_and_in_a_sweep(tmp_path):
    # gains far too large blow the state up to infinity: "diverged", never an exception
    gains = (("bsc", (("k1_att", 1e150), ("k2_att", 1e150))),)
    spec = _spec(controllers=("bsc",), seeds=1, grid=(("initial_offset", (0.5,)),),
                 gains=gains)
    (row,) = load_rows(run_sweep(spec, tmp_path / "s"))
    assert row["status"] == "diverged" and 0.0 <= row["collapse_time"] < 0.5
    x0 = np.zeros(12)
    x0[[0, 6]] = (0.1, 1.0)
    res = qb.simulate("bsc", "hover", gains={"k1_att": 1e150, "k2_att": 1e150}, x0=x0,
                      duration=0.5)
    assert res.status is qb.ExitStatus.DIVERGED and res.status.failed
    assert np.all(np.isfinite(res.x)) and res.collapse_time == res.metrics["t_end"]


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_diverged_position_is_seen_at_the_first_check_with_a_finite_attitude(plant):
    # a force that overflows to infinity moves the position only: the attitude and its
    # sines and cosines stay finite, so only a check of every state slot sees it, at once
    res = qb.simulate("pd", "hover", disturbances=(ConstantForce(force=(1e10, 0.0, 0.0)),),
                      disturbance_scale=1e300, duration=0.05, plant=plant)
    assert res.status is qb.ExitStatus.DIVERGED
    assert res.collapse_time == res.config["dt"]  # the check after the first step


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_a_diverging_lane_of_a_batch_is_told_apart_from_its_neighbours(plant):
    # lanes side by side in one buffer: the divergence check must read its own lane. Runs
    # 3 and 9 (second lane group) diverge, the others hover; each ends with its own status
    from quadbench._core.engine import ST_DIVERGED, ST_OK
    from quadbench.sim import prepare, run_batch

    # ideal actuators: nothing limits the rotor speeds, so the state blows up to infinity
    s = prepare("bsc", "hover", duration=0.3, plant=plant, actuators="ideal")
    n = 11
    gains = np.tile(s.gains, (n, 1))
    names = [f.name for f in dataclasses.fields(type(qb.controller_spec("bsc").default_gains()))]
    for run in (3, 9):
        gains[run, names.index("k1_att")] = gains[run, names.index("k2_att")] = 1e150
    x0 = np.tile(s.x0, (n, 1))
    x0[:, 0] = 0.1  # a roll error: the huge gains act at once
    _, status, stop = run_batch(s, gains, np.tile(s.p_ctrl, (n, 1)), x0,
                                np.tile(s.dist_scale, (n, 1)), np.tile(s.noise_std, (n, 1)),
                                np.arange(n, dtype=np.int64))
    want = [ST_DIVERGED if run in (3, 9) else ST_OK for run in range(n)]
    assert status.tolist() == want
    assert all(stop[run] < s.n_steps for run in (3, 9))
    assert all(stop[run] == s.n_steps for run in range(n) if run not in (3, 9))


def test_default_radius_and_grace_are_2_m_and_5_s():
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = (REF[0] + 1.5, REF[1] + 1.5, REF[2])  # ‖e‖ = 2.12 m > 2 m
    res = _open((P.m * P.g, 0, 0, 0), x0=x0, duration=6.0, dt=1e-3)
    assert res.status is qb.ExitStatus.COLLAPSED and res.collapse_time == 5.0
    x0[[8, 10]] = (REF[0] + 1.4, REF[1] + 1.4)  # ‖e‖ = 1.98 m: inside, although |ex| + |ey| > 2
    assert _open((P.m * P.g, 0, 0, 0), x0=x0, duration=6.0, dt=1e-3).ok


# -- metrics of a run whose errors are known in closed form --------------------------------


def test_metrics_of_free_fall_and_a_yaw_spin_by_hand():
    u4 = 2e-6
    n = 640
    t_end = n * DT
    res = _open((0, 0, 0, u4), duration=t_end, collapse_grace=1e9, collapse_radius=1e9)
    t = np.arange(n) * DT  # the control instants, all of which enter the metrics
    e = np.zeros((n, 4))
    e[:, 2] = 0.5 * P.g * t**2  # z falls below the reference
    e[:, 3] = -0.5 * (u4 / P.Izz) * t**2  # ψ grows past ψd = 0
    m = res.metrics
    for i, ax in enumerate(("x", "y", "z", "psi")):
        a = np.abs(e[:, i])
        assert m[f"rmse_{ax}"] == pytest.approx(math.sqrt(np.mean(a**2)), rel=1e-9, abs=1e-15)
        assert m[f"iae_{ax}"] == pytest.approx(np.sum(a) * DT, rel=1e-9, abs=1e-15)
        assert m[f"ise_{ax}"] == pytest.approx(np.sum(a**2) * DT, rel=1e-9, abs=1e-15)
        assert m[f"itae_{ax}"] == pytest.approx(np.sum(t * a) * DT, rel=1e-9, abs=1e-15)
        assert m[f"max_err_{ax}"] == pytest.approx(a.max(), rel=1e-9, abs=1e-15)
        late = t >= 0.9 * t_end
        assert m[f"sse_{ax}"] == pytest.approx(a[late].mean(), rel=1e-9, abs=1e-15)
    assert m["rmse_pos"] == pytest.approx(m["rmse_z"], rel=1e-12)
    assert m["max_err_pos"] == pytest.approx(m["max_err_z"], rel=1e-12)
    assert m["effort_u1"] == 0.0 and m["effort_u4"] == pytest.approx(u4**2 * t_end, rel=1e-12)
    assert m["tv_u4"] == 0.0 and m["t_end"] == t_end
    assert m["max_roll_pitch_deg"] == 0.0 and m["sat_fraction"] == 0.0


def test_negative_thrust_and_saturation_counts():
    res = _open((-0.1, 0, 0, 0), duration=100 * DT, collapse_grace=1e9)
    assert res.metrics["u1_negative_steps"] == res.metrics["nonphysical_steps"] == 100
    assert res.metrics["effort_u1"] == pytest.approx(0.01 * 100 * DT, rel=1e-12)
    hover = _open((P.m * P.g, 0, 0, 0), duration=100 * DT, actuators="physical")
    assert hover.metrics["sat_fraction"] == 0.0 and hover.metrics["nonphysical_steps"] == 0
    sat = _open((P.m * P.g, 3.0, 0, 0), duration=100 * DT, actuators="physical",
                collapse_tilt=1e6, collapse_radius=1e9)
    assert sat.metrics["sat_fraction"] == 1.0
    assert sat.metrics["nonphysical_steps"] == 0 and sat.metrics["tv_u4"] == 0.0
    assert res.metrics["sat_fraction"] == 0.0


def test_peak_after_onset_and_steady_error_window():
    # hover at the reference; a constant down force from t0: e_z = ½ a (t − t0)² afterwards
    f = 0.02
    t0 = 128 * DT
    n = 512
    res = _open((P.m * P.g, 0, 0, 0), duration=n * DT, collapse_grace=1e9,
                disturbances=(ConstantForce(force=(0.0, 0.0, -f), t0=t0),),
                recovery_band=10.0)
    t_last = (n - 1) * DT
    a = f / P.m
    # (rel 2e-3: RK4's last stage before t0 already samples the force at t0)
    assert res.metrics["peak_after_onset"] == pytest.approx(0.5 * a * (t_last - t0) ** 2,
                                                            rel=2e-3)
    assert res.metrics["recovery_time"] == 0.0  # never left the (wide) band
    assert res.metrics["max_err_z"] == pytest.approx(res.metrics["peak_after_onset"], rel=1e-12)
    # a narrow band: the error leaves it and is still outside at the last control instant,
    # so the run never recovered (NaN), although it did not collapse
    out = _open((P.m * P.g, 0, 0, 0), duration=n * DT, collapse_grace=1e9,
                disturbances=(ConstantForce(force=(0.0, 0.0, -f), t0=t0),),
                recovery_band=1e-3)
    assert out.ok and 0.5 * a * (t_last - t0) ** 2 > 1e-3
    assert math.isnan(out.metrics["recovery_time"])
    # a collapse before the final 10 % leaves sse undefined
    crash = _open((0, 0, 0, 0), collapse_grace=0.0, collapse_radius=0.3)
    assert all(math.isnan(crash.metrics[f"sse_{ax}"]) for ax in ("x", "y", "z", "psi"))
    assert crash.metrics["t_end"] == crash.collapse_time


def test_peak_and_recovery_after_a_force_pulse_follow_the_closed_loop():
    # PD altitude loop (poles −1, −4: no overshoot) and a 0.2 s force pulse from t0 = 1 s:
    # the error is the loop's response to the pulse; peak and last exit from the band
    # follow from that response
    from scipy import signal

    from quadbench.disturbances import Impulse

    kp, kd, f, t0, width, band = 4.0, 5.0, 0.5, 1.0, 0.2, 0.05
    x0 = np.zeros(12)
    x0[6] = 1.0
    res = qb.simulate("pd", "hover", gains={"kp_z": kp, "kd_z": kd}, x0=x0, duration=8.0,
                      disturbances=(Impulse(force=(0.0, 0.0, f), t0=t0, width=width),),
                      recovery_band=band)
    d = np.where((res.t >= t0) & (res.t < t0 + width), f / P.m, 0.0)
    _, e, _ = signal.lsim(([-1.0], [1.0, kd, kp]), d, res.t)
    peak = np.max(np.abs(e))
    last_out = res.t[np.nonzero(np.abs(e) > band)[0][-1]]
    assert res.metrics["peak_after_onset"] == pytest.approx(peak, rel=3e-3)
    assert res.metrics["recovery_time"] == pytest.approx(last_out - t0, abs=5e-3)
    assert 0.5 < res.metrics["recovery_time"] < 6.0  # it left the band, and came back


def test_metric_names_are_the_documented_ones():
    axes = ("x", "y", "z", "psi")
    want = {f"{m}_{a}" for m in ("rmse", "iae", "ise", "itae", "max_err", "sse") for a in axes}
    want |= {f"{m}_u{i}" for m in ("effort", "tv") for i in range(1, 5)}
    want |= {"rmse_pos", "max_err_pos", "sat_fraction", "nonphysical_steps",
             "u1_negative_steps", "max_roll_pitch_deg", "t_end", "sse_h", "sse_along",
             "sse_cross", "max_err_pos_settled", "effort_u1_hover"}
    assert set(_open((P.m * P.g, 0, 0, 0), duration=0.1).metrics) == want
    with_onset = _open((P.m * P.g, 0, 0, 0), duration=0.1,
                       disturbances=(ConstantForce(t0=0.05),))
    assert set(with_onset.metrics) == want | {"peak_after_onset", "recovery_time"}


def test_rotor_reaction_is_on_by_default_in_the_full_plant_and_reaches_it():
    # a controller that changes the rotor speeds: the reaction of the accelerating rotors
    # turns the body about z. The full plant models it by default (docs/model.md §2).
    x0 = np.zeros(12)
    x0[[4, 6]] = (0.3, 1.0)
    kw = dict(plant="full", actuators="ideal", x0=x0, duration=1.0, log_every=0)
    default = qb.simulate("bsc", "hover", **kw)
    off = qb.simulate("bsc", "hover", rotor_reaction=False, **kw)
    on = qb.simulate("bsc", "hover", rotor_reaction=True, **kw)
    assert default.metrics == on.metrics
    assert default.config["rotor_reaction"] is True
    assert on.metrics["rmse_psi"] != off.metrics["rmse_psi"]


# -- tuning objective ----------------------------------------------------------------------


def _objective_spec(**w):
    base = {"w_ise": 0.0, "w_itae": 0.0, "w_yaw": 0.0, "w_effort": 0.0, "collapse_penalty": 0.0}
    base.update(w)
    return TuneObjective(**base)


def test_tune_objective_terms_by_hand_for_a_held_offset():
    # hover thrust holds x0 = ref + (ex, ey, ez) and ψ0: every error is constant
    ex, ey, ez, epsi = 0.1, -0.2, 0.05, 0.03
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = (REF[0] - ex, REF[1] - ey, REF[2] - ez)
    x0[4] = -epsi
    n = 400
    res = _open((P.m * P.g, 0, 0, 0), x0=x0, duration=n * DT)
    t_end = n * DT
    assert res.ok
    pos = ex**2 + ey**2 + ez**2
    itae = (abs(ex) + abs(ey) + abs(ez)) * (n - 1) / (2 * n)  # Σ k dt·dt / T² = (n−1)/2n
    assert _objective_spec(w_ise=2.0).of_run(res, t_end) == pytest.approx(2 * pos, rel=1e-12)
    assert _objective_spec(w_itae=0.5).of_run(res, t_end) == pytest.approx(0.5 * itae,
                                                                           rel=1e-12)
    assert _objective_spec(w_yaw=3.0).of_run(res, t_end) == pytest.approx(3 * epsi**2,
                                                                          rel=1e-12)
    w = TuneObjective(w_ise=2.0, w_itae=0.5, w_yaw=3.0, w_effort=7.0, collapse_penalty=1e3)
    assert w.of_run(res, t_end) == pytest.approx(2 * pos + 0.5 * itae + 3 * epsi**2,
                                                 rel=1e-12)


def test_tune_objective_effort_term_by_hand():
    u2, u3, u4 = 1e-5, -2e-5, 3e-7  # tiny: a short run stays far from any collapse
    n = 64
    res = _open((P.m * P.g, u2, u3, u4), duration=n * DT)
    assert res.ok
    want = 0.01 * (u2**2 + u3**2 + u4**2)  # E/T = U² for a constant input
    assert _objective_spec(w_effort=0.01).of_run(res, n * DT) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("penalty", [100.0, 37.5])
def test_tune_collapse_penalty_is_penalty_times_one_plus_the_unflown_fraction(penalty):
    radius = 0.3
    duration = 2.0  # not 1 s: the flown fraction t_c / T differs from t_c · T
    res = _open((0, 0, 0, 0), duration=duration, collapse_grace=0.0, collapse_radius=radius)
    t_c = _first_step_at_or_above(math.sqrt(2 * radius / P.g))
    assert res.collapse_time == t_c
    obj = _objective_spec(collapse_penalty=penalty)
    assert obj.of_run(res, duration) == pytest.approx(penalty * (1 + (duration - t_c) / duration),
                                                      rel=1e-12)
    # the default penalty is 100
    assert TuneObjective().collapse_penalty == 100.0
    full = TuneObjective(collapse_penalty=penalty)
    tracking = TuneObjective(collapse_penalty=0.0).of_run(res, duration)
    assert full.of_run(res, duration) == pytest.approx(
        tracking + penalty * (2 - t_c / duration), rel=1e-12)
    # a collapse at the first control instant has flown nothing: twice the penalty
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = REF
    x0[0] = math.radians(95.0)  # beyond the collapse tilt (90°) from the start
    at_once = _open((0, 0, 0, 0), x0=x0, duration=duration)
    assert at_once.collapse_time == 0.0
    assert TuneObjective(collapse_penalty=penalty, w_ise=0.0, w_itae=0.0, w_yaw=0.0,
                         w_effort=0.0).of_run(at_once, duration) == 2.0 * penalty


def _quick_spec(controller="bsc", **kw):
    kw.setdefault("scenarios", (("hover", 1.0),))
    kw.setdefault("duration", 0.5)
    return TuneSpec(controller, **kw)


def test_tune_cascade_rule_penalty_value_and_boundary():
    spec = _quick_spec(separation=3.0)
    base = qb.controller_spec("bsc").default_gains()
    slow = base.with_values(k1_att=5.0, k2_att=6.0)  # bandwidths (5, 3): 5 < 3·3
    assert evaluate(spec, slow) == pytest.approx(CONSTRAINT_PENALTY * (2 - 5.0 / 9.0),
                                                 rel=1e-12)
    edge = base.with_values(k1_att=9.0, k2_att=9.0)  # exactly 3 × 3: allowed, simulated
    assert evaluate(spec, edge) < 1.0


def test_tune_evaluate_adds_the_scenarios_and_passes_their_scales():
    g = qb.controller_spec("bsc").default_gains()
    a = evaluate(_quick_spec(scenarios=(("hover-gust", 1.0),), duration=6.0), g)
    b = evaluate(_quick_spec(scenarios=(("hover", 1.0),), duration=6.0), g)
    both = evaluate(_quick_spec(scenarios=(("hover-gust", 1.0), ("hover", 1.0)),
                                duration=6.0), g)
    assert both == pytest.approx(a + b, rel=1e-12)
    # hover-gust scaled to zero is plain hover (same trajectory and length)
    zero = evaluate(_quick_spec(scenarios=(("hover-gust", 0.0),), duration=6.0), g)
    assert zero == pytest.approx(b, rel=1e-12) and a > 2 * b
    # the physical setting runs the full plant: another number
    phys = evaluate(_quick_spec(scenarios=(("hover-gust", 1.0),), duration=6.0,
                                setting="physical"), g)
    assert phys != a
    # the spec's duration is the runs' duration: the gust starts at 5 s, so 4 s is plain hover
    short = evaluate(_quick_spec(scenarios=(("hover-gust", 1.0),), duration=4.0), g)
    hover4 = evaluate(_quick_spec(scenarios=(("hover", 1.0),), duration=4.0), g)
    assert short == pytest.approx(hover4, abs=1e-12) and a > 0.0


def test_tune_spec_and_scenario_list_reject_bad_values():
    for kw in ({"trials": 0}, {"trials": True}, {"sampler": "grid"}, {"setting": "real"},
               {"separation": 0.5}, {"duration": -1.0}, {"duration": 0.0},
               {"scenarios": ()}):
        with pytest.raises(qb.QuadbenchError):
            _quick_spec(**kw)
    with pytest.raises(qb.QuadbenchError):
        TuneSpec("open-loop")  # nothing to tune
    for text in ("hover:-1", "hover:inf", "hover:nan"):
        with pytest.raises(qb.QuadbenchError, match="scale"):
            parse_scenarios(text)
    assert parse_scenarios("hover, hover-gust:0") == (("hover", 1.0), ("hover-gust", 0.0))
    with pytest.raises(qb.QuadbenchError):
        TuneObjective(w_ise=-1.0)


def test_tune_defaults_are_the_documented_objective_and_sampler():
    import optuna

    from quadbench.experiments.tune import _sampler

    # docs/files.md spells the objective out with these weights
    assert TuneObjective() == TuneObjective(w_ise=1.0, w_itae=1.0, w_yaw=1.0, w_effort=0.01,
                                            collapse_penalty=100.0)
    assert _quick_spec(separation=1.0).separation == 1.0  # "must be >= 1": 1 is allowed
    assert isinstance(_sampler(_quick_spec(sampler="tpe")), optuna.samplers.TPESampler)
    assert isinstance(_sampler(_quick_spec(sampler="cmaes")), optuna.samplers.CmaEsSampler)
    assert TuneSpec("bsc").sampler == "tpe"
    with pytest.raises(dataclasses.FrozenInstanceError):  # part of a study's fingerprint
        TuneObjective().w_ise = 2.0  # type: ignore[misc]


def test_tune_runs_the_defaults_first_and_reports_the_best_trial(tmp_path):
    spec = _quick_spec("pd", trials=4, seed=3)
    r = tune(spec, f"sqlite:///{tmp_path / 's.db'}")
    import optuna

    study = optuna.load_study(study_name="pd", storage=f"sqlite:///{tmp_path / 's.db'}")
    trials = sorted(study.get_trials(), key=lambda t: t.number)
    assert len(trials) == 4 and r.trials == 4
    defaults = qb.controller_spec("pd").default_gains()
    assert trials[0].params == {k: getattr(defaults, k) for k in defaults.search_space()}
    assert r.default_objective == trials[0].value
    assert r.best_objective == min(t.value for t in trials)
    assert r.best_gains == defaults.with_values(**min(trials, key=lambda t: t.value).params)
    # the stored study refuses another objective
    with pytest.raises(qb.QuadbenchError, match="other settings"):
        tune(_quick_spec("pd", trials=4, duration=0.25), f"sqlite:///{tmp_path / 's.db'}")
    # and a finished budget adds nothing
    assert tune(spec, f"sqlite:///{tmp_path / 's.db'}").trials == 4
    # a larger budget adds exactly the missing trials, one included
    assert tune(replace(spec, trials=5), f"sqlite:///{tmp_path / 's.db'}").trials == 5
    # with parallel trials too (their loop tops the budget up)
    assert tune(replace(spec, trials=6), f"sqlite:///{tmp_path / 's.db'}", jobs=2).trials == 6
    # the record names every seed of a shared study, and only then
    one = r.tuning_record(spec)
    assert one["seed"] == 3 and "seeds" not in one
    shared = tune(replace(spec, trials=7, seed=4), f"sqlite:///{tmp_path / 's.db'}")
    assert shared.tuning_record(spec)["seeds"] == ["3", "4"]


def test_tune_resuming_an_exclusive_study_with_another_seed_names_the_stored_one(tmp_path):
    url = f"sqlite:///{tmp_path / 's.db'}"
    tune(_quick_spec("pd", trials=1, seed=7), url, exclusive=True)
    with pytest.raises(qb.QuadbenchError, match="started with seed 7; resume it with --seed 7 "):
        tune(_quick_spec("pd", trials=2, seed=8), url, exclusive=True)


def test_tune_owner_liveness_check_sends_no_signal_and_sees_the_process_end():
    import socket
    import subprocess
    import sys

    from quadbench.experiments.tune import _owner_dead, _start_time

    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        start = _start_time(child.pid)
        # field 22 of /proc/PID/stat: clock ticks since boot, so a process started just now
        # started about /proc/uptime seconds after boot
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        assert start is not None and abs(int(start) / os.sysconf("SC_CLK_TCK") - uptime) < 30
        owner = f"{socket.gethostname()}|{child.pid}|{start}"
        assert not _owner_dead(owner)
        with pytest.raises(subprocess.TimeoutExpired):
            child.wait(timeout=0.5)  # still running: the check sent no signal
        assert _owner_dead(f"{socket.gethostname()}|{child.pid}|{int(start) + 1}")  # reused
    finally:
        child.kill()
        child.wait()
    assert _owner_dead(owner)


# -- breaking point ------------------------------------------------------------------------


def _sinking_scenario(force):
    return Scenario("sinking", 1, "hover thrust, a constant down force", HOVER, 1.0,
                    disturbances=(ConstantForce(force=(0.0, 0.0, -force)),))


def test_breaking_point_brackets_the_analytic_scale():
    # hover thrust and a down force s·F: e_z(T) = ½ (s F/m) T² crosses the radius R at
    # s* = 2 R m / (F T²) (the last collapse check is at T itself)
    force, radius, t_end = 0.5, 0.31, 0.5
    s_star = 2 * radius * P.m / (force * t_end**2)
    kw = dict(gains=OpenLoopInput(P.m * P.g, 0, 0, 0), params=P, duration=t_end, dt=DT,
              collapse_grace=0.0, collapse_radius=radius)
    for s_start in (0.01, 5.0):  # doubling up, or halving down
        bp = breaking_point("open-loop", _sinking_scenario(force), rel_tol=0.01,
                            s_start=s_start, **kw)
        lo, hi = bp.bracket
        assert math.isfinite(hi) and lo < s_star <= hi and bp.scale == hi
        assert hi - lo <= 0.01 * hi
        assert bp.runs <= 2 + math.ceil(math.log2(max(s_star, s_start) / min(s_star, s_start))
                                        ) + math.ceil(math.log2(100))
    # the default cap is 16: from 8.5 the first doubling (17) already exceeds it
    never = breaking_point("open-loop", _sinking_scenario(force * 1e-3), s_start=8.5, **kw)
    assert never.scale == math.inf and never.bracket == (8.5, math.inf) and never.runs == 1
    capped = breaking_point("open-loop", _sinking_scenario(force), s_cap=s_star / 2, **kw)
    assert capped.scale == math.inf and capped.bracket[1] == math.inf
    assert capped.bracket[0] < s_star / 2
    # no thrust at all: every scale collapses, and the halving stops at its 1e-6 floor
    falling = dict(kw, gains=OpenLoopInput(0.0, 0, 0, 0))
    floor = breaking_point("open-loop", _sinking_scenario(force), s_start=4e-6, **falling)
    assert floor.samples[:3] == tuple((s, True, floor.samples[i][2])
                                      for i, s in enumerate((4e-6, 2e-6, 1e-6)))
    # then it bisects [5e-7, 1e-6] (everything fails, so the upper end comes down)
    assert floor.samples[3][0] == 0.5 * (5e-7 + 1e-6) and floor.bracket[0] == 5e-7
    with pytest.raises(qb.QuadbenchError):
        breaking_point("open-loop", _sinking_scenario(force), rel_tol=1.5, **kw)
    with pytest.raises(qb.QuadbenchError):
        breaking_point("open-loop", _sinking_scenario(force), rel_tol=0.0, **kw)


def test_breaking_point_searches_over_radii_share_the_runs_that_held(monkeypatch):
    # s*(R) = 2 R m / (F T²) for every radius; a run that held with a smaller radius is
    # the same run with a larger one, so the searches share it and find the same points
    import quadbench.experiments.breaking as B

    force, t_end = 0.5, 0.5
    radii = (0.21, 0.31, 0.43)
    kw = dict(gains=OpenLoopInput(P.m * P.g, 0, 0, 0), params=P, duration=t_end, dt=DT,
              collapse_grace=0.0, rel_tol=0.05)
    simulated = []
    real = B.simulate
    monkeypatch.setattr(B, "simulate", lambda *a, **k: simulated.append(k) or real(*a, **k))

    def searches(order, shared):
        return {r: breaking_point("open-loop", _sinking_scenario(force), collapse_radius=r,
                                  shared=shared, **kw) for r in order}

    alone = {r: breaking_point("open-loop", _sinking_scenario(force), collapse_radius=r, **kw)
             for r in radii}
    n_alone = len(simulated)
    simulated.clear()
    assert searches(radii, {}) == alone  # scales, brackets, run counts and samples
    assert len(simulated) < n_alone
    for r, bp in alone.items():
        assert bp.bracket[0] < 2 * r * P.m / (force * t_end**2) <= bp.bracket[1]
    # the larger radii first: their runs that held say nothing about a smaller radius
    simulated.clear()
    assert searches(radii[::-1], {}) == alone and len(simulated) == n_alone
    with pytest.raises(qb.QuadbenchError, match="collapse_radius"):
        breaking_point("open-loop", _sinking_scenario(force), shared={}, params=P)


def test_feasibility_bound_of_a_horizontal_force_by_hand():
    w = P.m * P.g
    alpha = math.radians(30.0)
    b = feasibility_bound(P, alpha, (3.0, 4.0, 0.0))  # |F_h| = 5 N per unit scale
    assert b["s_thrust_up"] == math.inf
    assert b["s_tilt"] == pytest.approx(w * math.tan(alpha) / 5.0, rel=1e-12)
    assert b["s_thrust_max"] == pytest.approx(math.sqrt(P.thrust_max**2 - w**2) / 5.0,
                                              rel=1e-12)
    assert b["s_max"] == min(b["s_tilt"], b["s_thrust_max"])
    up = feasibility_bound(P, alpha, (0.0, 0.0, 1.0))  # pure lift: limited by weight
    assert up["s_thrust_up"] == pytest.approx(w, rel=1e-12)
    assert up["s_tilt"] == pytest.approx(w, rel=1e-12)
    assert up["s_max"] == pytest.approx(w, rel=1e-12)
    assert up["s_thrust_max"] == pytest.approx(w + P.thrust_max, rel=1e-12)
    # down and sideways: tilting into the push helps, the tilt bound is
    # 2 s <= (w + 3 s) tan α
    side = feasibility_bound(P, alpha, (2.0, 0.0, -3.0))
    assert side["s_tilt"] == pytest.approx(w * math.tan(alpha) / (2 - 3 * math.tan(alpha)),
                                           rel=1e-12)
    tiny = feasibility_bound(P, alpha, (0.01, 0.0, 0.0))
    assert tiny["s_thrust_max"] == pytest.approx(math.sqrt(P.thrust_max**2 - w**2) / 0.01,
                                                 rel=1e-12)
    none = feasibility_bound(P, alpha, (0.0, 0.0, 0.0))  # no force: nothing binds
    assert all(v == math.inf for v in none.values())
    down = feasibility_bound(P, alpha, (0.0, 0.0, -1.0))  # pushes down: thrust limit only
    assert down["s_thrust_up"] == math.inf and down["s_tilt"] == math.inf
    assert down["s_thrust_max"] == pytest.approx(P.thrust_max - w, rel=1e-12)


# -- sweep resume and its guard --------------------------------------------------------------


def _spec(**kw):
    base = dict(name="edges", controllers=("bsc", "pd"), scenarios=("hover",), seeds=2,
                duration=0.5, chunk_size=4,
                grid=(("disturbance_scale", (0.0, 1.0)), ("mass_error", (-0.2, 0.2))))
    base.update(kw)
    return SweepSpec(**base)


def _files(folder):
    return {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _age(folder):
    # push every file's time into the past, so that any rewrite shows in its mtime
    for p in folder.rglob("*"):
        if p.is_file():
            os.utime(p, ns=(1_000_000_000, 1_000_000_000))


def test_sweep_resume_skips_finished_chunks(tmp_path):
    spec = _spec()
    out = tmp_path / "s"
    ticks = []
    run_sweep(spec, out, progress=lambda d, t: ticks.append((d, t)))
    assert ticks[0] == (0, 16) and ticks[-1] == (16, 16)
    rows = load_rows(out)
    assert [r["run_id"] for r in rows] == list(range(16))
    _age(out)
    before = _files(out)
    assert sum(p.suffix == ".parquet" for p in before) == 4
    ticks.clear()
    run_sweep(spec, out, progress=lambda d, t: ticks.append((d, t)))
    assert _files(out) == before  # nothing recomputed, nothing rewritten
    assert ticks == [(16, 16)]
    # lose one chunk: only that one is computed again, and it is the same
    victim = sorted(p for p in before if p.suffix == ".parquet")[2]
    victim.unlink()
    ticks.clear()
    run_sweep(spec, out, progress=lambda d, t: ticks.append((d, t)))
    after = _files(out)
    assert after[victim][1] == before[victim][1] and after[victim][0] != before[victim][0]
    assert {p: v for p, v in after.items() if p != victim} == {
        p: v for p, v in before.items() if p != victim}
    assert ticks == [(12, 16), (16, 16)]
    assert load_rows(out) == rows


def test_sweep_refuses_a_folder_holding_another_sweep(tmp_path):
    out = tmp_path / "s"
    run_sweep(_spec(), out)
    _age(out)
    before = _files(out)
    for other in (_spec(controllers=("bsc",)), _spec(duration=0.25), _spec(seeds=3)):
        with pytest.raises(qb.QuadbenchError):
            run_sweep(other, out)
        assert _files(out) == before


def _tiny_sweep(**kw):
    return _spec(controllers=("pd",), seeds=1, grid=(("disturbance_scale", (0.0, 1.0)),),
                 duration=0.1, **kw)


def test_sweep_rewrites_an_empty_description_file_of_its_own_folder(tmp_path):
    from quadbench.experiments import dataset

    spec = _tiny_sweep()
    out = tmp_path / "s"
    run_sweep(spec, out)
    rows = load_rows(out)
    (out / dataset.META).write_bytes(b"")  # e.g. a crash on a filesystem without rename
    run_sweep(spec, out)
    assert json.loads((out / dataset.META).read_text())["config_hash"] == spec.config_hash()
    assert load_rows(out) == rows


def test_sweep_resumes_an_old_format_folder_and_migrates_its_names(tmp_path):
    from quadbench.experiments import dataset
    from quadbench.files.outdir import MANIFEST_NAME

    spec = _tiny_sweep(chunk_size=1)
    out = tmp_path / "s"
    run_sweep(spec, out)
    rows = load_rows(out)
    # the layout of an earlier quadbench: sweep.json and summary.html, no manifest
    (out / dataset.META).rename(out / dataset.LEGACY_META)
    (out / dataset.LEGACY_SUMMARY).write_text("<html><!-- quadbench sweep summary -->")
    (out / MANIFEST_NAME).unlink()
    chunks = sorted(out.glob("chunk-*.parquet"))
    chunks[-1].unlink()  # one chunk to compute again
    run_sweep(spec, out)
    names = {p.name for p in out.iterdir()}
    assert dataset.META in names and dataset.LEGACY_META not in names
    assert load_rows(out) == rows


def test_sweep_refuses_a_foreign_folder_with_an_empty_chunk_named_file(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "chunk-000000.parquet").write_bytes(b"")  # not ours, even if empty
    with pytest.raises(qb.QuadbenchError, match="not a quadbench"):
        run_sweep(_tiny_sweep(), out)
    assert [(p.name, p.read_bytes()) for p in out.iterdir()] == [("chunk-000000.parquet", b"")]


@pytest.mark.parametrize("address", ["tcp://user@host:8786", "tcp://:pw@host:8786",
                                     "tcp://user:pw@host:8786", "tcp://host:8786#x"])
def test_sweep_scheduler_address_with_credentials_or_a_fragment_is_refused(address):
    from quadbench.experiments.sweep import check_scheduler

    assert check_scheduler("tcp://host:8786") == "tcp://host:8786"
    with pytest.raises(qb.QuadbenchError, match="expected tcp://HOST:PORT"):
        check_scheduler(address)


def test_sweep_memory_estimate_bounds_what_a_chunk_allocates():
    # the estimate is checked against the allocation it bounds: the peak of computing one
    # chunk of a sweep whose runs need sampled tables (Dryden wind), measured by tracemalloc
    import tracemalloc

    from quadbench.experiments.sweep import check_sweep, chunk_runs, run_chunk

    spec = _spec(controllers=("pd", "bsc"), scenarios=("lemniscate-dryden",), seeds=1,
                 grid=(("disturbance_scale", (0.0,)),), duration=0.3, chunk_size=2)
    items = check_sweep(spec)
    runs = chunk_runs(spec, 0)
    run_chunk(spec, runs)  # imports and caches first: they are not the chunk's memory
    tracemalloc.start()
    try:
        run_chunk(spec, runs)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    bound = items["chunk tables"] + items["chunk rows"]
    assert peak <= bound <= 6 * peak, (peak, items)  # a bound, and not a vacuous one


def test_sweep_rows_are_the_runs_that_simulate_gives(tmp_path):
    spec = _spec(controllers=("bsc",), seeds=1,
                 grid=(("mass_error", (-0.2, 0.2)), ("inertia_error", (0.0, 0.5)),
                       ("kf_error", (0.0, -0.3)), ("disturbance_scale", (0.0, 3.0))),
                 scenarios=("hover-gust",), duration=6.0, chunk_size=5)
    rows = load_rows(run_sweep(spec, tmp_path / "s"))
    assert len(rows) == 16
    base = qb.scenario("hover-gust").params
    for r in rows:
        model = replace(base, m=base.m * (1 + r["mass_error"]),
                        Ixx=base.Ixx * (1 + r["inertia_error"]),
                        Iyy=base.Iyy * (1 + r["inertia_error"]),
                        Izz=base.Izz * (1 + r["inertia_error"]), kf=base.kf * (1 + r["kf_error"]))
        res = qb.simulate("bsc", "hover-gust", duration=6.0, ctrl_params=model,
                          disturbance_scale=r["disturbance_scale"], log_every=0)
        assert r["status"] == str(res.status)
        assert r["collapse_time"] == res.collapse_time
        for k in ("rmse_pos", "itae_z", "effort_u1", "max_err_pos"):
            assert r[k] == pytest.approx(res.metrics[k], rel=1e-12), (r, k)
    pushed = [r["rmse_pos"] for r in rows if r["disturbance_scale"] > 0]
    assert len(set(pushed)) == 8  # every model error changes the run


def test_sweep_initial_offset_has_the_swept_length(tmp_path):
    spec = _spec(controllers=("bsc",), seeds=3, grid=(("initial_offset", (0.0, 0.3)),))
    rows = load_rows(run_sweep(spec, tmp_path / "s"))
    on = [r for r in rows if r["initial_offset"] == 0.3]
    # the largest position error is the initial one: bsc's altitude and position loops
    # (poles −3 ± 1j) barely overshoot
    assert all(r["max_err_pos"] == pytest.approx(0.3, rel=1e-9) for r in on)
    assert len({r["rmse_x"] for r in on}) == 3  # seeds pick different directions
    assert all(r["max_err_pos"] == 0.0 for r in rows if r["initial_offset"] == 0.0)


def test_sweep_collapsed_runs_are_rows_with_status_and_time(tmp_path):
    spec = _spec(controllers=("pd",), scenarios=("paper-ramp",), seeds=1, duration=14.0,
                 grid=(("disturbance_scale", (0.02, 1.0)),))
    rows = load_rows(run_sweep(spec, tmp_path / "s"))
    ok, crash = rows
    direct = qb.simulate("pd", "paper-ramp", duration=14.0, disturbance_scale=1.0, log_every=0)
    assert ok["status"] == "ok" and ok["collapse_time"] is None
    assert crash["status"] == "collapsed" == str(direct.status)
    assert crash["collapse_time"] == direct.collapse_time and 10.0 < crash["collapse_time"] < 14
    assert crash["sse_x"] is None  # NaN metrics are stored as nulls


# -- the Gymnasium environment: action scaling, reward, terminated and truncated -------------


def _env(**kw):
    from quadbench.envs import TrackingEnv

    kw.setdefault("initial_offset", 0.0)
    env = TrackingEnv(**kw)
    env.reset(seed=0)
    return env


def test_env_u_actions_scale_to_the_documented_inputs():
    # one control period of the env equals the open-loop run of U = (m g (1 + a0),
    # a1 m g/4, a2 m g/4, a3 (m g/4) l)
    a = np.array([0.1, 0.2, -0.3, 0.4], dtype=np.float32)
    env = _env(scenario="hover", control_period=0.01)
    obs, *_ = env.step(a)
    mg = P.m * P.g
    u = (mg * (1 + float(a[0])), float(a[1]) * mg / 4, float(a[2]) * mg / 4,
         float(a[3]) * mg / 4 * P.l)
    ref = qb.simulate("open-loop", "hover", gains=OpenLoopInput(*u), duration=0.011,
                      collapse_radius=1e9)
    x = ref.x[np.argmin(np.abs(ref.t - 0.01))]
    np.testing.assert_allclose(obs[6:9], x[[0, 2, 4]] * [1, 1, -1], rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(obs[9:12], x[[1, 3, 5]], rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(obs[12:15], x[[8, 10, 6]], rtol=1e-6, atol=1e-9)


def test_env_reward_is_the_documented_sum_and_the_episode_truncates_at_the_end():
    env = _env(scenario="hover", control_period=0.01, duration=0.1, initial_offset=0.3)
    env.reset(seed=5)
    flags = []
    for _ in range(10):
        a = np.array([0.05, 0.01, -0.02, 0.03], dtype=np.float32)
        obs, r, term, trunc, info = env.step(a)
        err = info["position_error"]
        assert err == pytest.approx(float(np.linalg.norm(obs[0:3])), rel=1e-6)
        want = -(err**2 + 0.1 * float(obs[8]) ** 2 + 1e-3 * float(a @ a))
        assert r == pytest.approx(want, rel=1e-6, abs=1e-12)
        flags.append((term, trunc))
    assert flags == [(False, False)] * 9 + [(False, True)]


def test_env_terminates_on_a_tilt_collapse_with_the_penalty():
    # full roll action: φ = ½ (l m g/4 / Ixx) t², past 90° within the 14th period of 10 ms
    env = _env(scenario="hover", control_period=0.01)
    acc = P.l * (P.m * P.g / 4) / P.Ixx
    k_cross = math.ceil(math.sqrt(2 * (math.pi / 2) / acc) / 0.01)
    a = np.array([0.0, 1.0, 0.0, 0.0], dtype=np.float32)
    for k in range(1, k_cross + 1):
        obs, r, term, trunc, info = env.step(a)
        if k < k_cross:
            assert not term and r > -100.0
    assert term and not trunc and r < -100.0
    assert r == pytest.approx(-100.0 - (info["position_error"] ** 2 + 0.1 * float(obs[8]) ** 2
                                        + 1e-3), rel=1e-6)


# -- sweep expansion, file parsing, axes that reach the engine ---------------------------------


def test_sweep_file_maps_every_key_and_the_grid_expands_in_order():
    from quadbench.experiments.sweep import parse_sweep, sweep_runs

    spec = parse_sweep({"name": "n", "controllers": ["pd", "bsc"], "scenarios": ["hover"],
                        "seeds": 2, "duration": 0.5, "dt": 2e-3, "plant": "full",
                        "actuators": "physical", "chunk_size": 7,
                        "grid": {"mass_error": [-0.1, 0.1], "disturbance_scale": 2.0}})
    assert (spec.name, spec.controllers, spec.scenarios, spec.seeds, spec.duration, spec.dt,
            spec.plant, spec.actuators, spec.chunk_size, spec.mode) == (
        "n", ("pd", "bsc"), ("hover",), 2, 0.5, 2e-3, "full", "physical", 7, "grid")
    runs = list(sweep_runs(spec))
    assert spec.n_runs == len(runs) == 8
    assert [r["run_id"] for r in runs] == list(range(8))
    # scenario, controller, grid cell, seed: the seed varies fastest
    assert [(r["controller"], r["mass_error"], r["seed"]) for r in runs] == [
        (c, m, s) for c in ("pd", "bsc") for m in (-0.1, 0.1) for s in (0, 1)]
    # unswept axes take their neutral values
    assert all(r["disturbance_scale"] == 2.0 and r["wind_scale"] == 1.0
               and r["noise_scale"] == 1.0 and r["inertia_error"] == 0.0
               and r["kf_error"] == 0.0 and r["initial_offset"] == 0.0 for r in runs)
    rand = parse_sweep({"controllers": ["bsc"], "scenarios": ["hover", "hover-gust"],
                        "mode": "random", "samples": 5, "sample_seed": 4, "seeds": 3,
                        "grid": {"wind_scale": [0.5, 2.0]}})
    runs = list(sweep_runs(rand))
    assert rand.n_runs == len(runs) == 2 * 5 * 3
    assert all(0.5 <= r["wind_scale"] <= 2.0 and r["mass_error"] == 0.0 for r in runs)
    assert len({r["wind_scale"] for r in runs}) == 5  # 5 draws, shared by scenarios and seeds
    again = list(sweep_runs(rand))
    assert runs == again
    other = list(sweep_runs(replace(rand, sample_seed=5)))
    assert [r["wind_scale"] for r in other] != [r["wind_scale"] for r in runs]


def test_sweep_spec_defaults_are_the_sweep_file_defaults():
    # a SweepSpec built in Python and one read from a minimal file mean the same sweep
    from dataclasses import fields

    from quadbench.experiments.sweep import parse_sweep

    direct = SweepSpec(name="sweep", controllers=("bsc",), scenarios=("hover",))
    parsed = parse_sweep({"controllers": ["bsc"], "scenarios": ["hover"]})
    for f in fields(SweepSpec):
        assert getattr(direct, f.name) == getattr(parsed, f.name), f.name
    assert direct.config_hash() == parsed.config_hash() and direct.n_runs == 1


def test_sweep_chunks_hold_chunk_size_runs_and_a_last_short_one(tmp_path):
    import pyarrow.parquet as pq

    spec = _spec(chunk_size=5)  # 16 runs: 5 + 5 + 5 + 1
    out = run_sweep(spec, tmp_path / "s")
    files = sorted(out.glob("*.parquet"))
    sizes = [pq.read_table(f).num_rows for f in files]
    assert sizes == [5, 5, 5, 1]
    ids = [pq.read_table(f).to_pydict()["run_id"] for f in files]
    assert ids == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9], [10, 11, 12, 13, 14], [15]]
    rows = load_rows(out)
    assert {r["sweep"] for r in rows} == {"edges"}
    assert {r["config_hash"] for r in rows} == {spec.config_hash()}
    assert {r["version"] for r in rows} == {qb.__version__}


def test_sweep_wind_noise_and_gains_axes_are_the_runs_they_name(tmp_path):
    from quadbench.disturbances import DrydenWind

    spec = _spec(controllers=("bsc",), scenarios=("lemniscate-dryden",), seeds=1,
                 duration=3.0, grid=(("wind_scale", (0.0, 2.0)),),
                 gains=(("bsc", (("k1_xy", 4.0),)),))
    calm, windy = load_rows(run_sweep(spec, tmp_path / "w"))
    scn = qb.scenario("lemniscate-dryden")
    (wind,) = scn.disturbances
    kw = dict(duration=3.0, gains={"k1_xy": 4.0}, log_every=0)
    still = qb.simulate("bsc", scn, disturbances=(), **kw)
    double = qb.simulate("bsc", scn, disturbances=(replace(
        wind, mean=tuple(2 * np.asarray(wind.mean)), sigma=tuple(2 * np.asarray(wind.sigma))),),
        **kw)
    assert isinstance(wind, DrydenWind)
    assert calm["rmse_pos"] == pytest.approx(still.metrics["rmse_pos"], rel=1e-12)
    assert windy["rmse_pos"] == pytest.approx(double.metrics["rmse_pos"], rel=1e-12)
    spec = _spec(controllers=("pd",), scenarios=("helix-noise",), seeds=1, duration=2.0,
                 grid=(("noise_scale", (0.5,)),))
    (row,) = load_rows(run_sweep(spec, tmp_path / "n"))
    half = qb.simulate("pd", "helix-noise", duration=2.0, log_every=0,
                       noise_std=tuple(0.5 * np.asarray(qb.scenario("helix-noise").noise_std)))
    assert row["tv_u2"] == pytest.approx(half.metrics["tv_u2"], rel=1e-12)


# -- tune: parallel trials, samplers, storage, provenance ----------------------------------


def test_tune_jobs_samplers_and_progress():
    seen = []
    r = tune(_quick_spec("pd", trials=3, sampler="cmaes"), None,
             progress=lambda d, t, b: seen.append((d, t, b)))
    assert r.trials == 3 and [s[:2] for s in seen] == [(1, 3), (2, 3), (3, 3)]
    assert seen[-1][2] == r.best_objective and seen[0][2] == r.default_objective
    assert tune(_quick_spec("pd", trials=3), None, jobs=2).trials == 3
    for bad in (0, True, 1.5):
        with pytest.raises(qb.QuadbenchError, match="jobs"):
            tune(_quick_spec("pd", trials=1), None, jobs=bad)
    with pytest.raises(qb.QuadbenchError, match="cannot be opened"):
        tune(_quick_spec("pd", trials=1), "nosuchdb://x")


def test_tune_jobs_goes_on_after_optunas_double_tell_race(monkeypatch):
    # With threads, Optuna was seen running one enqueued trial in two threads; the second
    # result then fails in the storage (UpdateFinishedTrialError) and ends the optimize
    # call. The trial is finished: tune tops the budget up and completes it.
    import optuna

    real = optuna.study.Study.optimize
    calls = []

    def racy(self, func, n_trials=None, n_jobs=1, **kw):
        calls.append(n_trials)
        if len(calls) == 1:
            real(self, func, n_trials=1, n_jobs=1, **kw)
            raise optuna.exceptions.UpdateFinishedTrialError(
                "Trial#0 has already finished and can not be updated.")
        return real(self, func, n_trials=n_trials, n_jobs=n_jobs, **kw)

    monkeypatch.setattr(optuna.study.Study, "optimize", racy)
    assert tune(_quick_spec("pd", trials=3), None, jobs=2).trials == 3
    assert calls == [3, 2]


def test_tune_record_and_fingerprint_name_what_was_tuned():
    spec = _quick_spec("bsc", trials=2, seed=7, sampler="tpe", separation=4.0)
    r = tune(spec, None)
    rec = r.tuning_record(spec)
    assert rec["trials"] == 2 and rec["seed"] == 7 and rec["sampler"] == "tpe"
    assert rec["separation"] == 4.0 and rec["scenarios"] == ["hover:1.0"]
    assert rec["objective"] == r.best_objective and rec["default_objective"] == r.default_objective
    assert rec["setting"] == "ideal" and rec["study"] == "bsc" and rec["version"] == qb.__version__
    fp = spec.fingerprint()
    for other in (replace(spec, separation=5.0), replace(spec, setting="physical"),
                  replace(spec, scenarios=(("hover", 0.5),)), replace(spec, duration=0.25),
                  replace(spec, objective=TuneObjective(w_yaw=2.0))):
        assert other.fingerprint() != fp
    assert replace(spec, trials=9, seed=1, sampler="cmaes").fingerprint() == fp
