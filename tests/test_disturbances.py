"""Disturbance profiles and scenario registry."""

import numpy as np
import pytest

import quadbench as qb
from quadbench.disturbances import ConstantForce, Impulse, PaperRamp, Sinusoid
from quadbench.layout import D_F, D_TAU, D_WIND


def test_paper_ramp_profile():
    t = np.array([0.0, 10.0, 10.5, 11.0, 30.0])
    f = PaperRamp().sample(t)[:, D_F:D_F + 3]
    assert np.allclose(f[:, 0], [0, 0, 4.5, 9, 9]) and np.allclose(f[:, 0:1], f)


def test_step_impulse_sinusoid_torque():
    t = np.linspace(0, 10, 10001)
    step = ConstantForce(force=(0, 1, 0), torque=(0, 0, 1e-3), t0=2).sample(t)
    assert step[t < 2, D_F + 1].max() == 0 and np.all(step[t >= 2, D_F + 1] == 1)
    assert np.all(step[t >= 2, D_TAU + 2] == 1e-3)
    imp = Impulse(force=(2, 0, 0), t0=5, width=0.1).sample(t)
    assert np.sum(imp[:, D_F]) * (t[1] - t[0]) == pytest.approx(0.2, rel=0.02)
    sin = Sinusoid(force=(0.5, 0, 0), freq=1.0).sample(t)
    assert sin[:, D_F].max() == pytest.approx(0.5, rel=1e-4)
    assert sin[:, D_WIND:].max() == 0


def test_motor_loss_and_mass_mismatch_change_the_run():
    healthy = qb.simulate("bsc", "hover-motor-loss", rotor_effectiveness=(1, 1, 1, 1),
                          log_every=0)
    lossy = qb.simulate("bsc", "hover-motor-loss", log_every=0)
    assert lossy.metrics["max_err_pos"] > 10 * healthy.metrics["max_err_pos"] + 1e-6
    nominal = qb.simulate("bsc", "paper-nominal", log_every=0)
    mism = qb.simulate("bsc", "helix-mass-mismatch", log_every=0)
    # believing m is 20 % low: 0.8 (az + g) = g in steady state, az = 0.25 g = Kp e_z
    # with Kp = 1 + k1 k2 = 10, so e_z ≈ 0.245 m
    assert mism.metrics["sse_z"] == pytest.approx(0.2 * 9.81 / 0.8 / 10, rel=0.05)
    assert nominal.metrics["sse_z"] < 1e-3


def test_every_scenario_is_named_versioned_and_runs():
    for name in qb.scenarios():
        scn = qb.scenario(name)
        assert scn.name == name and scn.version >= 1 and scn.description
        assert qb.simulate("dobsc", name, duration=2.0, log_every=0).ok
