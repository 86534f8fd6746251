"""Issue 3 acceptance: every controller on every trajectory, offsets against theory,
Lyapunov decrease, chattering, disturbance rejection, SE(3) tracking (the laws' own
closed-loop theory, LQR included, is in test_law_theory.py).

Checks 2-6 run on the paper plant with ideal actuators and again on the full plant with
physical actuators (issue 3, item 7); where the paper-model theory needs lag-free motors
(Lyapunov, switching band), the full plant uses tau_m = 0.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

import quadbench as qb
from quadbench.disturbances import ConstantForce
from quadbench.trajectories import (
    AttitudeHold,
    Circle,
    Helix,
    Hover,
    Lemniscate,
    Step,
    Waypoints,
)

FEEDFORWARD = ("bsc", "ibs", "dobsc", "smc", "se3", "lqr", "pid")
TRAJECTORIES = {
    "helix": Helix(),
    "hover": Hover(x=1.0, y=-1.0, z=2.0),
    "step": Step(start_point=(0.0, 0.0, 0.0), end_point=(1.0, 1.0, 1.0), t_step=2.0),
    "circle": Circle(radius=2.0, omega=0.5, z=1.0),
    "lemniscate": Lemniscate(amplitude=2.0, omega=0.5, z=1.0),
    "waypoints": Waypoints(points=((0, 0, 0), (2, 0, 1), (2, 2, 2), (0, 2, 1), (0, 0, 0)),
                           times=(0.0, 4.0, 8.0, 12.0, 16.0)),
}
SETTINGS = {"paper-ideal": dict(plant="paper", actuators="ideal"),
            "full-physical": dict(plant="full", actuators="physical")}


def test_registry_has_the_issue_controllers():
    assert set(FEEDFORWARD) | {"bsc-paper", "pd"} <= set(qb.controllers())
    for name in qb.controllers():
        spec = qb.controller_spec(name)
        assert spec.summary and spec.gains_type.__doc__


@pytest.mark.parametrize("traj", list(TRAJECTORIES))
@pytest.mark.parametrize("controller", qb.controllers())
def test_every_controller_tracks_every_trajectory(controller, traj):
    kw = dict(trajectory=TRAJECTORIES[traj], duration=20.0, log_every=0)
    a = qb.simulate(controller, "paper-nominal", **kw)
    b = qb.simulate(controller, "paper-nominal", **kw)
    assert a.status is qb.ExitStatus.OK, (controller, traj, a.collapse_time)
    assert a.metrics == b.metrics
    assert a.metrics["max_err_pos"] < 2.0


@pytest.mark.parametrize("setting", list(SETTINGS))
def test_paper_nominal_rmse(setting):
    rmse = {c: qb.simulate(c, "paper-nominal", log_every=0, **SETTINGS[setting]).metrics[
        "rmse_pos"] for c in qb.controllers()}
    for c in FEEDFORWARD:
        assert rmse[c] < 0.02, (c, rmse[c])
    # no feedforward: bounded but visibly worse. bsc-paper keeps the paper's offsets,
    # k1 v/(1 + k1 k2) = 3·0.8/10 = 0.24 m in x and y and 3·0.2/10 = 0.06 m in z
    assert rmse["pd"] < 0.1 and 0.2 < rmse["bsc-paper"] < 1.0


def _tail_error(res):
    n = len(res.t)
    tail = slice(int(0.9 * n), None)
    return (res.ref[tail][:, 0:3] - res.x[tail][:, [8, 10, 6]]).mean(axis=0)


@pytest.mark.parametrize("setting", list(SETTINGS))
@pytest.mark.parametrize("scenario", ["hover", "paper-nominal"])
def test_constant_force_offsets(setting, scenario):
    force = ConstantForce(force=(0.3, 0.3, 0.3))
    kw = dict(disturbances=(force,), **SETTINGS[setting])
    if scenario == "hover":
        kw["duration"] = 30.0
    g = qb.controller_spec("bsc").default_gains()
    m = qb.QuadParams.paper().m
    theory = -(0.3 / m) / np.array([1 + g.k1_xy * g.k2_xy, 1 + g.k1_xy * g.k2_xy,
                                    1 + g.k1_z * g.k2_z])
    e = _tail_error(qb.simulate("bsc", scenario, **kw))
    assert np.all(np.abs(e / theory - 1) < 0.03), (e, theory)
    for c in ("ibs", "dobsc"):
        e = _tail_error(qb.simulate(c, scenario, **kw))
        assert np.all(np.abs(e) < 1e-3), (c, e)


def _lag_free(setting):
    kw = dict(SETTINGS[setting])
    if kw["plant"] == "full":
        kw["params"] = replace(qb.QuadParams.paper(), tau_m=0.0).with_physical_drag()
    return kw


@pytest.mark.parametrize("setting", list(SETTINGS))
def test_backstepping_lyapunov_decrease(setting):
    x0 = np.zeros(12)
    x0[0] = math.radians(20.0)
    # the full plant's run uses dt = 0.5 ms: there the hold's share at 1 ms reaches 5.1 %
    dt = 1e-3 if setting == "paper-ideal" else 5e-4
    res = qb.simulate("bsc", "hover", trajectory=AttitudeHold(), x0=x0, duration=1.0, dt=dt,
                      **_lag_free(setting))
    g = qb.controller_spec("bsc").default_gains()
    k1, k2 = g.k1_att, g.k2_att
    e1 = -res.x[:, 0]
    e2 = k1 * e1 - res.x[:, 1]
    v = 0.5 * (e1**2 + e2**2)
    assert np.all(np.diff(v) <= 1e-15 * v[0])
    dv = np.diff(v) / dt
    pred = -(k1 * e1**2 + k2 * e2**2)
    pred_mid = 0.5 * (pred[1:] + pred[:-1])
    live = v[:-1] > 1e-6 * v[0]  # six decades, then round-off and couplings dominate
    assert live.sum() > 100
    assert np.max(np.abs(dv[live] / pred_mid[live] - 1)) < 0.05


@pytest.mark.parametrize("setting", list(SETTINGS))
def test_smc_sign_chatters_and_sat_stays_in_layer(setting):
    kw = SETTINGS[setting]
    sign = qb.simulate("smc", "paper-nominal", gains={"switching": 0.0}, **kw)
    sat = qb.simulate("smc", "paper-nominal", gains={"switching": 1.0}, **kw)
    assert sign.metrics["tv_u2"] >= 10 * sat.metrics["tv_u2"]
    g = qb.controller_spec("smc").default_gains()
    late = sat.t > 2.0
    assert np.max(np.abs(sat.aux[late, 3])) <= g.phi_att
    # sign switching in attitude regulation: after reaching, s stays within the discrete
    # switching band K·Tc (one control period of full switching)
    x0 = np.zeros(12)
    x0[0] = math.radians(20.0)
    reg = qb.simulate("smc", "hover", trajectory=AttitudeHold(), x0=x0, duration=3.0,
                      gains={"switching": 0.0}, **_lag_free(setting))
    late = reg.t > 1.0
    assert np.max(np.abs(reg.aux[late, 3])) <= g.k_att * 1e-3


@pytest.mark.parametrize("setting", list(SETTINGS))
def test_dobsc_rejects_feasible_ramp_bsc_shows_offset(setting):
    kw = dict(disturbance_scale=0.05, **SETTINGS[setting])
    res = qb.simulate("dobsc", "paper-ramp", **kw)
    after = res.t >= 12.0
    err = np.linalg.norm(res.ref[after][:, 0:3] - res.x[after][:, [8, 10, 6]], axis=1)
    assert res.ok and err.max() < 0.05
    g = qb.controller_spec("bsc").default_gains()
    theory = -(9.0 * 0.05 / 0.2) / (1 + g.k1_xy * g.k2_xy)
    e = _tail_error(qb.simulate("bsc", "paper-ramp", **kw))
    assert np.all(np.abs(e / theory - 1) < 0.03), (e, theory)


@pytest.mark.parametrize("setting", list(SETTINGS))
def test_se3_tracks_aggressive_lemniscate_better_than_pd(setting):
    lem = Lemniscate(amplitude=3.0, omega=1.0, z=0.0)
    ref0 = lem.sample(np.zeros(1))[0]
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = ref0[0:3]
    x0[[9, 11, 7]] = ref0[3:6]  # start on the path at its speed
    kw = dict(trajectory=lem, duration=20.0, x0=x0, **SETTINGS[setting])
    se3 = qb.simulate("se3", "hover", **kw)
    pd = qb.simulate("pd", "hover", **kw)
    tilt = np.degrees(np.arccos(np.cos(se3.x[:, 0]) * np.cos(se3.x[:, 2])))
    assert se3.ok and tilt.max() >= 30.0
    assert se3.metrics["rmse_pos"] < 0.05
    assert pd.metrics["rmse_pos"] > 5 * se3.metrics["rmse_pos"]


@pytest.mark.parametrize("seed", range(3))
def test_exact_allocation_matches_geometry(seed):
    """allocate() against its targets' geometry (docs/model.md §4), inside and on the tilt cone.

    Independent check: the body z axis of R = Rz(ψ)Ry(θd)Rx(φd), computed from the rotation
    matrix, must be the commanded direction (ax, ay, az + g) inside the cone; outside it
    must lie exactly on the cone, with the commanded horizontal heading and the commanded
    vertical acceleration U1 (R e3)_z/m = az + g.
    """
    from quadbench.control.allocation import ACC_Z_FLOOR, allocate
    from quadbench.params import P_G, P_M, P_TILT

    pm = qb.QuadParams.paper().to_array()
    tilt, m = pm[P_TILT], pm[P_M]
    rng = np.random.default_rng(seed)
    out = np.zeros(3)
    on_cone = inside = 0
    for _ in range(400):
        ax, ay = rng.normal(0.0, 8.0, 2)
        az = rng.normal(0.0, 3.0)
        psi = rng.uniform(-math.pi, math.pi)
        allocate(ax, ay, az, psi, pm, out)
        bz = max(az + pm[P_G], ACC_Z_FLOOR)
        u1, ph, th = out
        b = (_rz(psi) @ _ry(th) @ _rx(ph))[:, 2]  # body z in the world frame
        a = np.array([ax, ay, bz])
        if math.hypot(ax, ay) <= bz * math.tan(tilt):
            inside += 1
            assert b == pytest.approx(a / np.linalg.norm(a), abs=1e-14)
            assert u1 == pytest.approx(m * np.linalg.norm(a), rel=1e-13)
        else:
            on_cone += 1
            assert math.acos(b[2]) == pytest.approx(tilt, abs=1e-12)
            assert math.atan2(b[1], b[0]) == pytest.approx(math.atan2(ay, ax), abs=1e-12)
            assert u1 * b[2] / m == pytest.approx(bz, rel=1e-13)
    assert on_cone > 10 and inside > 10  # both branches were exercised


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
