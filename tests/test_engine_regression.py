"""The rebuilt engine (issues 16, 17): same numbers as before, batches equal single runs.

``tests/data/reference_metrics_pre_issue17.json`` holds metrics of ``simulate`` computed
at commit 9b8b5d1 (the engine before the rebuild, with the reference and disturbances
sampled into tables in NumPy) by ``tests/data/make_reference_metrics.py``.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import quadbench as qb
from quadbench.metrics import finalize
from quadbench.sim import prepare, run_setup

DATA = Path(__file__).parent / "data"
sys.path.insert(0, str(DATA))
from make_mixer_reference import CASES as MIXER_CASES  # noqa: E402
from make_mixer_reference import X0 as MIXER_X0  # noqa: E402  (the cases' default x0)
from make_reference_metrics import CASES  # noqa: E402

from conftest import batch_of  # noqa: E402

REF = json.loads((DATA / "reference_metrics_pre_issue17.json").read_text())
MIXER_REF = json.loads((DATA / "reference_metrics_mixer.json").read_text())


@pytest.mark.parametrize("name", sorted(CASES))
def test_same_numbers_as_before_the_rebuild(name):
    # The reference and the disturbances are now evaluated in the loop (a user's trajectory
    # still from its own NumPy code, Dryden wind from its table) and the RK4 stages share
    # their sines and cosines by angle addition: the numbers agree to round-off, not bit
    # for bit (the stored metrics are sums over up to 20 000 steps).
    controller, scn, kw = CASES[name]
    res = qb.simulate(controller, scn, log_every=0, **kw)
    old = REF["cases"][name]
    assert str(res.status) == old["status"]
    assert old["metrics"], name
    for k, v in old["metrics"].items():
        assert res.metrics[k] == pytest.approx(v, rel=1e-7, abs=1e-13), k


@pytest.mark.parametrize("name", sorted(MIXER_CASES))
def test_paper_plant_mixer_same_numbers_as_before_it_became_a_lane_pass(name):
    # tests/data/reference_metrics_mixer.json: computed at the commit it names, where the
    # paper plant's mixer ran lane by lane (dynamics.mixer.actuate). Rotors clip, a rotor
    # is weak, ideal actuators are asked for negative squared speeds.
    controller, scn, kw = MIXER_CASES[name]
    old = MIXER_REF["cases"][name]
    res = qb.simulate(controller, scn, duration=6.0, log_every=0, **{"x0": MIXER_X0, **kw})
    assert str(res.status) == old["status"]
    flags = ("sat_fraction", "nonphysical_steps")
    assert any(old["metrics"][k] > 0 for k in flags)  # the case exercises the mixer
    for k, v in old["metrics"].items():
        assert res.metrics[k] == pytest.approx(v, rel=1e-9, abs=1e-15), k


def _variations(controller, scn, plant, n, **kw):
    rng = np.random.default_rng(5)
    setups = [prepare(controller, scn, plant=plant,
                      actuators="physical" if plant == "full" else "ideal",
                      disturbance_scale=float(s), seed=int(seed), **kw)
              for s, seed in zip(rng.uniform(0.0, 0.3, n), rng.integers(0, 2**40, n),
                                 strict=True)]
    x0 = np.stack([s.x0 for s in setups])
    x0[:, [8, 10, 6]] += rng.uniform(-0.3, 0.3, (n, 3))
    return setups, x0


@pytest.mark.parametrize("plant", ["paper", "full"])
@pytest.mark.parametrize("controller", ["bsc", "smc", "lqr"])
def test_batch_rows_equal_single_runs_bit_for_bit(controller, plant):
    # 11 runs: one full lane group and a partial one; sensor noise, different disturbance
    # scales and initial offsets, so some lanes collapse while the others go on
    setups, x0 = _variations(controller, "paper-ramp", plant, 11, duration=15.0,
                             noise_std=(1e-3,) * 12)
    acc, status, stop = batch_of(setups, x0)
    assert len(set(status.tolist())) > 1  # collapsed and finished lanes side by side
    for i, s in enumerate(setups):
        single = run_setup(prepare(controller, "paper-ramp", plant=plant,
                                   actuators="physical" if plant == "full" else "ideal",
                                   disturbance_scale=s.config["disturbance_scale"],
                                   seed=s.seed, duration=15.0, noise_std=(1e-3,) * 12,
                                   x0=x0[i]), log_every=0)
        assert single.metrics == finalize(acc[i], s.onset, status[i] != 0), i
        assert (single.collapse_time is None) == (status[i] == 0)


@pytest.mark.parametrize("fast", [(1,), (0, 3, 9), tuple(range(8))])
def test_batch_rows_equal_single_runs_when_some_lanes_spin_fast(fast):
    # The RK4 stages of a batch take their sines and cosines from a series in one pass
    # over the lanes, then recompute with the library the lanes whose angles moved more
    # than NEAR in a half step; a single run decides the same per run. Lanes spinning at
    # 40-70 rad/s (0.02-0.035 rad per half step) about one axis (roll, pitch or yaw by
    # lane) sit next to slow ones.
    setups, x0 = _variations("bsc", "paper-ramp", "paper", 11, duration=3.0)
    for i in fast:
        x0[i, (1, 3, 5)[i % 3]] = 70.0 - 3.0 * i
    acc, status, stop = batch_of(setups, x0)
    for i, s in enumerate(setups):
        single = run_setup(prepare("bsc", "paper-ramp", disturbance_scale=s.config[
            "disturbance_scale"], seed=s.seed, duration=3.0, x0=x0[i]), log_every=0)
        assert single.metrics == finalize(acc[i], s.onset, status[i] != 0), i
        assert (single.collapse_time is None) == (status[i] == 0), i


@pytest.mark.parametrize("rates, calls", [((3.0, -2.0, 4.0), 400), ((0.0, 0.0, 300.0), 20)])
def test_rk4_carried_sines_and_cosines_stay_within_a_few_ulp_of_the_library(rates, calls):
    # The paper plant's RK4 carries sin and cos of φ, θ, ψ from step to step by angle
    # addition and takes them from the library every ANCHOR steps. A plant tumbling about
    # all three axes (ψ passes 60 rad) for 14,800 steps, in calls of 37 steps that keep
    # the carried values between calls: every value within 4e-15 of the library's (an
    # unanchored chain drifts to 1e-14, a chain over the computed increments instead of
    # the steps the state took to 4e-14). Spinning at 300 rad/s (0.3 rad per step) the
    # series would be off by 5e-11: steps larger than NEAR take the library's values.
    from quadbench._core.interface import PLANT_PAPER
    from quadbench.layout import NS
    from quadbench.params import P_G, P_M
    from quadbench.sim.stepper import step_lanes

    s = prepare("open-loop", "hover", duration=30.0)
    st = np.zeros((1, NS))
    st[0, :12] = s.x0
    st[0, [1, 3, 5]] = rates
    trig = np.zeros((1, 6))
    u = np.array([[s.p_plant[P_M] * s.p_plant[P_G], 0.0, 0.0, 0.0]])
    flags = np.zeros(1, dtype=np.int64)
    k, worst = 0, 0.0
    for _ in range(calls):
        step_lanes(PLANT_PAPER, s.physical, s.p_plant, s.eff, st, trig, u, s.dprog, s.dtable,
                   2 * k, s.dist_scale[None, :], s.dt, 37, False, k == 0, flags)
        k += 37
        ang = st[0, [0, 2, 4]]
        lib = np.ravel(np.column_stack([np.sin(ang), np.cos(ang)]))
        worst = max(worst, float(np.max(np.abs(trig[0] - lib))))
    assert abs(st[0, 4]) > 50.0 and np.all(np.isfinite(st[0]))
    assert worst <= 4e-15, worst


def test_a_batch_is_the_same_with_one_thread_or_two():
    setups, x0 = _variations("pid", "paper-ramp", "paper", 20, duration=8.0)
    one = batch_of(setups, x0, threads=1)
    two = batch_of(setups, x0, threads=2)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b)


def test_log_is_what_the_run_saw():
    res = qb.simulate("bsc", "paper-ramp", disturbance_scale=0.05, duration=5.0)
    # the reference rows are those of the trajectory at the logged instants
    np.testing.assert_array_equal(res.ref, qb.scenario("paper-ramp").trajectory.sample(res.t))
    assert res.s is res.x  # the paper plant's state is the paper state
    full = qb.simulate("bsc", "paper-nominal", plant="full", duration=2.0)
    assert full.s.shape == (full.t.size, 17)
    # position of the full state and of the Euler state agree
    np.testing.assert_array_equal(full.s[:, 0], full.x[:, 8])
