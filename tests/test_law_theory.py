"""Issue 14, item 2: every control law against its own closed-loop theory.

Altitude is the channel where a law meets the plant exactly: level, with the allocation's
``U1 = m (az + g)``, the paper model gives ``z̈ = az + F_z/m``, so the error of each law obeys
the linear closed loop that its gains define. Each test predicts that response from the
gains alone (the characteristic polynomial of the design, the reaching law, the observer's
triple pole, a Riccati solution for a finite-difference Jacobian, ...) and compares it with
the simulation, using gains that differ from each other so that a swapped gain shows.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg
from scipy import signal

import quadbench as qb
from quadbench.disturbances import ConstantForce
from quadbench.trajectories import AttitudeHold, Helix, Hover

P = qb.QuadParams.paper()
Z_REF = 1.0


def _altitude_run(controller, gains, force_z=0.0, duration=6.0, z0=Z_REF, **kw):
    x0 = np.zeros(12)
    x0[6] = z0
    return qb.simulate(controller, "hover", gains=gains, x0=x0, duration=duration,
                       trajectory=Hover(z=Z_REF),
                       disturbances=(ConstantForce(force=(0.0, 0.0, force_z)),), **kw)


def _response(num, den, t, kind="step"):
    sys = signal.TransferFunction(num, den)
    if kind == "step":
        _, y = signal.step(sys, T=t)
    else:
        _, y = signal.impulse(sys, T=t)
    return y


def _assert_follows(sim, theory, rel):
    peak = np.max(np.abs(theory))
    assert peak > 1e-3
    err = np.max(np.abs(sim - theory))
    assert err <= rel * peak, (err, peak)


# -- integral backstepping --------------------------------------------------------------


def test_ibs_removes_a_constant_force_with_the_poles_its_gains_predict():
    # χ̇ = e1, e2 = c1 e1 + λχ − ż, closed loop (Bouabdallah & Siegwart 2007):
    # E1(s) = −D s / P(s), P(s) = s³ + (c1 + c2) s² + (c1 c2 + 1 + λ) s + λ c2;
    # for a step D = d/s the error is −d times the impulse response of 1/P.
    c1, c2, lam = 2.5, 1.5, 3.0
    g = {"c1_z": c1, "c2_z": c2, "lam_z": lam}
    fz = 0.3
    res = _altitude_run("ibs", g, force_z=fz, duration=12.0)
    e = Z_REF - res.x[:, 6]
    den = [1.0, c1 + c2, c1 * c2 + 1.0 + lam, lam * c2]
    theory = -(fz / P.m) * _response([1.0], den, res.t, "impulse")
    _assert_follows(e, theory, 0.004)
    assert abs(e[-1]) < 2e-3 * np.max(np.abs(e))  # no steady offset (the integral took it)
    # the slowest pole sets the final decay: fit log|e| over the tail
    poles = np.roots(den)
    slow = poles[np.argmax(poles.real)]
    assert abs(slow.imag) < 1e-9  # here the slowest pole is real
    tail = (res.t > 6.0) & (res.t < 11.0)
    rate = np.polyfit(res.t[tail], np.log(np.abs(e[tail])), 1)[0]
    assert rate == pytest.approx(slow.real, rel=0.02)


# -- PID -------------------------------------------------------------------------------


def test_pid_integral_removes_a_constant_force_with_the_predicted_poles():
    # ë = −(kp e + kd ė + ki χ) − d: E(s) = −d / (s³ + kd s² + kp s + ki) for a step d
    kp, kd, ki = 8.0, 5.0, 6.0
    g = {"kp_z": kp, "kd_z": kd, "ki_z": ki, "i_limit": 3.0}
    fz = 0.3  # d = 1.5 m/s², below the integral limit
    res = _altitude_run("pid", g, force_z=fz, duration=10.0)
    e = Z_REF - res.x[:, 6]
    theory = -(fz / P.m) * _response([1.0], [1.0, kd, kp, ki], res.t, "impulse")
    _assert_follows(e, theory, 0.004)
    assert abs(e[-1]) < 1e-3 * np.max(np.abs(e))


def test_pid_anti_windup_leaves_the_offset_of_the_clamped_integral():
    # d = 5 m/s² exceeds i_limit = 3: the clamped integral supplies 3, proportional action
    # the rest, e → −(d − i_limit)/kp
    kp, kd, ki, lim = 8.0, 5.0, 6.0, 3.0
    fz = 1.0
    res = _altitude_run("pid", {"kp_z": kp, "kd_z": kd, "ki_z": ki, "i_limit": lim},
                        force_z=fz, duration=15.0, log_every=0)
    assert res.metrics["sse_z"] == pytest.approx((fz / P.m - lim) / kp, rel=1e-3)


# -- backstepping and PD: second-order loops --------------------------------------------


@pytest.mark.parametrize("controller", ["bsc", "bsc-paper"])
def test_backstepping_altitude_step_response_has_kp_1_plus_k1k2_kd_k1_plus_k2(controller):
    k1, k2 = 2.0, 4.0
    fz = 0.25
    res = _altitude_run(controller, {"k1_z": k1, "k2_z": k2}, force_z=fz, duration=6.0)
    e = Z_REF - res.x[:, 6]
    theory = -(fz / P.m) * _response([1.0], [1.0, k1 + k2, 1.0 + k1 * k2], res.t)
    _assert_follows(e, theory, 0.003)


def test_paper_backstepping_lags_a_ramp_by_k1_plus_k2_over_1_plus_k1k2():
    # no feedforward: on z = v t, e1 → (k1 + k2) v / (1 + k1 k2) (SPEC §5 law, ẋ1d = 0)
    k1, k2 = 2.0, 4.0
    v = Helix().climb
    res = qb.simulate("bsc-paper", "paper-nominal", gains={"k1_z": k1, "k2_z": k2},
                      duration=12.0, log_every=0)
    assert res.metrics["sse_z"] == pytest.approx((k1 + k2) * v / (1 + k1 * k2), rel=1e-3)
    ff = qb.simulate("bsc", "paper-nominal", gains={"k1_z": k1, "k2_z": k2}, duration=12.0,
                     log_every=0)
    assert ff.metrics["sse_z"] < 1e-3 * res.metrics["sse_z"]  # feedforward removes it


@pytest.mark.parametrize("controller", ["pd", "pd-hover"])
def test_pd_altitude_step_response(controller):
    kp, kd = 5.0, 3.0
    fz = 0.2
    res = _altitude_run(controller, {"kp_z": kp, "kd_z": kd}, force_z=fz, duration=8.0)
    e = Z_REF - res.x[:, 6]
    theory = -(fz / P.m) * _response([1.0], [1.0, kd, kp], res.t)
    _assert_follows(e, theory, 0.003)
    assert e[-1] == pytest.approx(-(fz / P.m) / kp, rel=2e-3)


def _roll_regulation(controller, gains, phi0, duration=0.6, dt=2.5e-4, **kw):
    x0 = np.zeros(12)
    x0[0] = phi0
    return qb.simulate(controller, "hover", trajectory=AttitudeHold(), x0=x0, gains=gains,
                       duration=duration, dt=dt, **kw)


@pytest.mark.parametrize("controller", ["pd", "pid"])
def test_pd_attitude_loop_is_the_second_order_system_of_its_gains(controller):
    kp, kd = 300.0, 25.0
    phi0 = 0.2
    res = _roll_regulation(controller, {"kp_att": kp, "kd_att": kd}, phi0)
    a = np.array([[0.0, 1.0], [-kp, -kd]])
    theory = np.array([(scipy.linalg.expm(a * t) @ [phi0, 0.0])[0] for t in res.t])
    _assert_follows(res.x[:, 0], theory, 0.004)


# -- sliding mode -----------------------------------------------------------------------


def test_smc_surface_follows_its_reaching_law_then_slides():
    # s = ė + λ e, ṡ = −K sign(s) − η s: from s0 > 0, s(t) = (s0 + K/η) e^{−ηt} − K/η until
    # it reaches 0 at t_r = ln(1 + η s0/K)/η; then e decays as e^{−λ (t − t_r)}
    lam, k, eta = 3.0, 0.8, 1.5
    e0 = 0.5
    res = _altitude_run("smc", {"lam_z": lam, "k_z": k, "eta_z": eta}, z0=Z_REF - e0,
                        duration=4.0)
    e = Z_REF - res.x[:, 6]
    s = -res.x[:, 7] + lam * e
    s0 = lam * e0
    t_r = math.log(1.0 + eta * s0 / k) / eta
    reach = res.t < t_r - 0.01
    theory = (s0 + k / eta) * np.exp(-eta * res.t) - k / eta
    np.testing.assert_allclose(s[reach], theory[reach], atol=2e-3 * s0)
    # the reaching condition ṡ·s ≤ −η s² − K|s| holds (to the hold's O(dt) error) outside
    # the switching band
    ds = np.gradient(s, res.t)
    out = np.abs(s) > 0.02
    margin = ds[out] * s[out] + eta * s[out] ** 2 + k * np.abs(s[out])
    assert np.all(margin <= 0.02 * k * np.abs(s[out]))
    t_hit = res.t[np.argmax(s <= 0.0)]
    assert t_hit == pytest.approx(t_r, abs=3e-3)
    slide = res.t > t_r + 0.2
    assert np.max(np.abs(s[slide])) < 2 * k * 1e-3 + 1e-6  # within the discrete band K·Tc
    i_r = np.argmax(res.t > t_r + 0.2)
    np.testing.assert_allclose(e[slide], e[i_r] * np.exp(-lam * (res.t[slide] - res.t[i_r])),
                               atol=2e-3 * e[i_r] + 1e-5)


# -- disturbance observer ---------------------------------------------------------------


def test_dobsc_observer_converges_at_its_bandwidth():
    # ESO error dynamics have a triple pole at −ωo: for a step d, the estimate is
    # d̂ = d [1 − e^{−ωo t}(1 + ωo t + (ωo t)²/2)] and the altitude error is the bsc loop
    # driven by d − d̂: E1 = −d (s² + 3ωo s + 3ωo²) / ((s + ωo)³ (s² + (k1+k2) s + 1 + k1k2))
    k1, k2, wo = 2.0, 4.0, 12.0
    fz = 0.3
    d = fz / P.m
    res = _altitude_run("dobsc", {"k1_z": k1, "k2_z": k2, "wo_pos": wo}, force_z=fz,
                        duration=4.0)
    e = Z_REF - res.x[:, 6]
    den = np.polymul(np.poly([-wo, -wo, -wo]), [1.0, k1 + k2, 1.0 + k1 * k2])
    theory = -d * _response([1.0, 3 * wo, 3 * wo**2], den, res.t, "impulse")
    _assert_follows(e, theory, 0.01)
    # the estimate itself, read back from the thrust: az = v_bs − d̂ and U1 = m (az + g)
    v_bs = (1 + k1 * k2) * e - (k1 + k2) * res.x[:, 7]
    d_hat = v_bs - (res.u[:, 0] / P.m - P.g)
    wt = wo * res.t
    np.testing.assert_allclose(d_hat, d * (1 - np.exp(-wt) * (1 + wt + wt**2 / 2)),
                               atol=0.02 * d)
    assert d_hat[-1] == pytest.approx(d, rel=1e-3)


# -- geometric SE(3) --------------------------------------------------------------------


def test_se3_roll_error_decays_at_the_rate_of_kr_and_kw():
    # e_R = sin φ e1 for a pure roll, so φ̈ = −kR sin φ − kΩ φ̇ ≈ −kR φ − kΩ φ̇. Position
    # gains tiny so that the thrust direction stays vertical during the 0.6 s.
    kr, kw = 300.0, 25.0
    phi0 = 0.05
    tiny = {"kx_xy": 1e-6, "kv_xy": 1e-6, "kx_z": 1e-6, "kv_z": 1e-6}
    x0 = np.zeros(12)
    x0[0] = phi0
    x0[6] = Z_REF
    res = qb.simulate("se3", "hover", gains={"kr_att": kr, "kw_att": kw, **tiny}, x0=x0,
                      duration=0.6, dt=2.5e-4)
    a = np.array([[0.0, 1.0], [-kr, -kw]])
    theory = np.array([(scipy.linalg.expm(a * t) @ [phi0, 0.0])[0] for t in res.t])
    _assert_follows(res.x[:, 0], theory, 0.004)


def test_se3_yaw_error_decays_at_the_rate_of_its_yaw_gains():
    kr, kw = 150.0, 18.0
    psi0 = 0.05
    x0 = np.zeros(12)
    x0[4] = psi0
    x0[6] = Z_REF
    res = qb.simulate("se3", "hover", gains={"kr_yaw": kr, "kw_yaw": kw}, x0=x0,
                      duration=1.0, dt=2.5e-4)
    a = np.array([[0.0, 1.0], [-kr, -kw]])
    theory = np.array([(scipy.linalg.expm(a * t) @ [psi0, 0.0])[0] for t in res.t])
    _assert_follows(res.x[:, 4], theory, 0.004)
    assert np.max(np.abs(res.x[:, [0, 2]])) < 1e-12  # yaw alone: no roll or pitch


# -- LQR ----------------------------------------------------------------------------------


def _fd_hover_model(p):
    """Jacobians of quadbench.paper_dynamics at hover, inputs v = [z̈, φ̈, θ̈, ψ̈] mapped to
    U by the law's documented normalisation (U1 = m (g + v0)/(cφ cθ), U2 = v1 Ixx/l, ...),
    by central finite differences."""
    x_h = np.zeros(12)
    x_h[6] = Z_REF

    def f(x, v):
        u1 = p.m * (p.g + v[0]) / (math.cos(x[0]) * math.cos(x[2]))
        u = (u1, v[1] * p.Ixx / p.l, v[2] * p.Iyy / p.l, v[3] * p.Izz)
        return qb.paper_dynamics(x, u, p)

    h = 1e-6
    a = np.zeros((12, 12))
    b = np.zeros((12, 4))
    for i in range(12):
        dx = np.zeros(12)
        dx[i] = h
        a[:, i] = (f(x_h + dx, np.zeros(4)) - f(x_h - dx, np.zeros(4))) / (2 * h)
    for j in range(4):
        dv = np.zeros(4)
        dv[j] = h
        b[:, j] = (f(x_h, dv) - f(x_h, -dv)) / (2 * h)
    return x_h, a, b


def _lqr_weights(g):
    q = np.diag([g.q_att, g.q_rate, g.q_att, g.q_rate, g.q_yaw, g.q_yaw_rate, g.q_z, g.q_vz,
                 g.q_xy, g.q_vxy, g.q_xy, g.q_vxy])
    return q, np.diag([g.r_z, g.r_att, g.r_att, g.r_yaw])


def test_lqr_gains_are_those_of_a_finite_difference_jacobian_and_the_closed_loop_matches():
    spec = qb.controller_spec("lqr")
    gains = spec.gains_type().with_values(q_xy=50.0, q_vz=4.0, q_att=200.0)
    x_h, a, b = _fd_hover_model(P)
    q, r = _lqr_weights(gains)
    pr = scipy.linalg.solve_continuous_are(a, b, q, r)
    k_fd = np.linalg.solve(r, b.T @ pr)
    k_code = spec.prepare(gains, P).reshape(4, 12)
    np.testing.assert_allclose(k_code, k_fd, rtol=1e-6, atol=1e-6 * np.abs(k_fd).max())
    # the simulated closed loop from a small offset is the sampled linear one, x⁺ = (Φ − ΓK) x
    dt = 1e-3
    rng = np.random.default_rng(4)
    dx0 = rng.normal(0.0, 1.0, 12) * np.array([5e-3, 2e-2] * 3 + [1e-2, 2e-2] * 3)
    res = qb.simulate("lqr", "hover", gains=gains, x0=x_h + dx0, duration=2.0, dt=dt)
    m = scipy.linalg.expm(np.block([[a, b], [np.zeros((4, 16))]]) * dt)
    phi, gam = m[:12, :12], m[:12, 12:]
    cl = phi - gam @ k_fd
    pred = np.empty((len(res.t), 12))
    pred[0] = dx0
    for i in range(1, len(res.t)):
        pred[i] = cl @ pred[i - 1]
    dev = res.x - x_h
    scale = np.max(np.abs(pred), axis=0)
    assert np.all(np.max(np.abs(dev - pred), axis=0) <= 0.02 * scale + 1e-9)
    # the default weights place the poles where LQRGains documents them
    k_def = spec.prepare(spec.gains_type(), P).reshape(4, 12)
    poles = np.linalg.eigvals(a - b @ k_def)
    for want in (-99.0, -9.6, -10.0, -2.7 + 1.7j, -2.7 + 1.6j):
        assert np.min(np.abs(poles - want)) < 0.05 * abs(want), (want, poles)


def test_lqr_jacobian_has_the_hover_couplings_g_theta_and_minus_g_phi():
    _, a, b = _fd_hover_model(replace(P, g=9.81))
    assert a[9, 2] == pytest.approx(9.81, rel=1e-8)  # ẍ = g θ
    assert a[11, 0] == pytest.approx(-9.81, rel=1e-8)  # ÿ = −g φ
    np.testing.assert_allclose(b[[7, 1, 3, 5]], np.eye(4), atol=1e-8)
