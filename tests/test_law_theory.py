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


def _free_response(a, x0, t):
    """States of ẋ = A x from x0 at the uniform times t (rows)."""
    step = scipy.linalg.expm(np.asarray(a) * (t[1] - t[0]))
    out = np.empty((len(t), len(x0)))
    out[0] = x0
    for i in range(1, len(t)):
        out[i] = step @ out[i - 1]
    return out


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
    # no feedforward: on z = v t, e1 → (k1 + k2) v / (1 + k1 k2) (docs/model.md §5 law, ẋ1d = 0)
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
    theory = _free_response(a, [phi0, 0.0], res.t)[:, 0]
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


def test_dobsc_publishes_its_x_disturbance_estimate():
    # aux[A_S] is the x-channel estimate d̂ [m/s²]: under a constant force along x it
    # settles on F/m (the y channel, with no force, estimates nothing)
    from quadbench.layout import A_S

    fx = 0.2
    x0 = np.zeros(12)
    x0[6] = Z_REF
    res = qb.simulate("dobsc", "hover", x0=x0, duration=3.0, trajectory=Hover(z=Z_REF),
                      disturbances=(ConstantForce(force=(fx, 0.0, 0.0)),))
    assert res.aux[0, A_S] == 0.0
    assert res.aux[-1, A_S] == pytest.approx(fx / P.m, rel=0.02)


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
    theory = _free_response(a, [phi0, 0.0], res.t)[:, 0]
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
    theory = _free_response(a, [psi0, 0.0], res.t)[:, 0]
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


# -- more channels: altitude of se3 and lqr, yaw of every law, attitude under a torque ------


def _lqr_double_integrator(q1, q2, r):
    """Closed-form LQR gains of ẍ = u with cost q1 x² + q2 ẋ² + r u²."""
    k1 = math.sqrt(q1 / r)
    return k1, math.sqrt(q2 / r + 2.0 * k1)


@pytest.mark.parametrize("controller", ["se3", "lqr"])
def test_se3_and_lqr_altitude_step_responses(controller):
    fz = 0.2
    if controller == "se3":
        kp, kd = 5.0, 3.0
        gains = {"kx_z": kp, "kv_z": kd}
    else:
        gains = {"q_z": 30.0, "q_vz": 4.0, "r_z": 2.0}
        kp, kd = _lqr_double_integrator(30.0, 4.0, 2.0)
    res = _altitude_run(controller, gains, force_z=fz, duration=8.0)
    e = Z_REF - res.x[:, 6]
    theory = -(fz / P.m) * _response([1.0], [1.0, kd, kp], res.t)
    _assert_follows(e, theory, 0.003)


def _companion(den):
    """State matrix of y^(n) + den[1] y^(n-1) + ... = 0 on (y, ẏ, ...)."""
    n = len(den) - 1
    a = np.zeros((n, n))
    a[:-1, 1:] = np.eye(n - 1)
    a[-1] = -np.asarray(den[:0:-1], dtype=float)
    return a


def _yaw_run(controller, gains, psi0, torque_z=0.0, duration=1.5, dt=2.5e-4):
    x0 = np.zeros(12)
    x0[4] = psi0
    x0[6] = Z_REF
    return qb.simulate(controller, "hover", gains=gains, x0=x0, duration=duration, dt=dt,
                       trajectory=Hover(z=Z_REF),
                       disturbances=(ConstantForce(torque=(0.0, 0.0, torque_z)),))


# yaw regulation from ψ0: each law's closed loop on (ψ, ψ̇) or, with an integral, on
# (∫ψ, ψ, ψ̇): initial state and state matrix from the gains
def _yaw_theory(controller, g, psi0):
    if controller in ("bsc", "dobsc"):
        k1, k2 = g["k1_yaw"], g["k2_yaw"]
        return _companion([1.0, k1 + k2, 1.0 + k1 * k2]), [psi0, 0.0], 0
    if controller == "pd":
        return _companion([1.0, g["kd_yaw"], g["kp_yaw"]]), [psi0, 0.0], 0
    if controller == "pid":
        den = [1.0, g["kd_yaw"], g["kp_yaw"], g["ki_yaw"]]
        return _companion(den), [0.0, psi0, 0.0], 1
    if controller == "lqr":
        k1, k2 = _lqr_double_integrator(g["q_yaw"], g["q_yaw_rate"], g["r_yaw"])
        return _companion([1.0, k2, k1]), [psi0, 0.0], 0
    if controller == "smc":  # inside the boundary layer: poles −λ and −(K/Φ + η)
        kappa = g["k_yaw"] / g["phi_att"] + g["eta_yaw"]
        lam = g["lam_yaw"]
        return _companion([1.0, lam + kappa, lam * kappa]), [psi0, 0.0], 0
    # ibs, on (χ, e1, e2) with e1 = −ψ, e2 = c1 e1 + λχ − ψ̇
    c1, c2, lam = g["c1_yaw"], g["c2_yaw"], g["lam_yaw"]
    a = np.array([[0.0, 1.0, 0.0], [-lam, -c1, 1.0], [0.0, -1.0, -c2]])
    return -a, [0.0, -psi0, -c1 * psi0], -1


YAW_GAINS = {
    "bsc": {"k1_yaw": 6.0, "k2_yaw": 9.0},
    "dobsc": {"k1_yaw": 6.0, "k2_yaw": 9.0, "wo_att": 30.0},
    "pd": {"kp_yaw": 80.0, "kd_yaw": 15.0},
    "pid": {"kp_yaw": 80.0, "kd_yaw": 15.0, "ki_yaw": 30.0},
    "lqr": {"q_yaw": 5000.0, "q_yaw_rate": 50.0, "r_yaw": 0.5},
    "smc": {"lam_yaw": 8.0, "k_yaw": 1.0, "eta_yaw": 6.0, "phi_att": 2.0, "switching": 1.0},
    "ibs": {"c1_yaw": 6.0, "c2_yaw": 9.0, "lam_yaw": 15.0},
}


@pytest.mark.parametrize("controller", list(YAW_GAINS))
def test_yaw_regulation_is_the_closed_loop_of_the_yaw_gains(controller):
    g = YAW_GAINS[controller]
    psi0 = 0.05
    res = _yaw_run(controller, g, psi0)
    a, x0, slot = _yaw_theory(controller, g, psi0)
    if slot == -1:  # ibs: a holds −A, the state is (χ, e1, e2), ψ = −e1
        traj = -_free_response(-a, x0, res.t)[:, 1]
    else:
        traj = _free_response(a, x0, res.t)[:, slot]
    _assert_follows(res.x[:, 4], traj, 0.004)
    assert np.max(np.abs(res.x[:, [0, 2]])) < 1e-12


def _attitude_torque_run(controller, gains, axis, tau, duration=1.0, dt=2.5e-4):
    torque = [0.0, 0.0, 0.0]
    torque[axis] = tau
    x0 = np.zeros(12)
    x0[6] = Z_REF
    return qb.simulate(controller, "hover", trajectory=AttitudeHold(z=Z_REF), x0=x0,
                       gains=gains, duration=duration, dt=dt,
                       disturbances=(ConstantForce(torque=tuple(torque)),))


ATT_GAINS = {
    "bsc": {"k1_att": 15.0, "k2_att": 25.0, "k1_yaw": 6.0, "k2_yaw": 9.0},
    "ibs": {"c1_att": 15.0, "c2_att": 25.0, "lam_att": 60.0, "c1_yaw": 6.0, "c2_yaw": 9.0,
            "lam_yaw": 15.0},
    "dobsc": {"k1_att": 15.0, "k2_att": 25.0, "wo_att": 30.0, "k1_yaw": 6.0, "k2_yaw": 9.0},
    "pd": {"kp_att": 300.0, "kd_att": 25.0, "kp_yaw": 80.0, "kd_yaw": 15.0},
}


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("controller", list(ATT_GAINS))
def test_attitude_loops_reject_a_torque_step_as_their_gains_predict(controller, axis):
    # d = τ/I in the angle's second derivative; E(s) for a step D = d/s:
    # bsc −d/(s Q), Q = s² + (k1+k2) s + 1 + k1k2;  pd −d/(s (s² + kd s + kp));
    # ibs −d/P (P its cubic);  dobsc −d (s² + 3ωo s + 3ωo²)/((s + ωo)³ Q)
    g = ATT_GAINS[controller]
    inertia = (P.Ixx, P.Iyy, P.Izz)[axis]
    tau = 4e-4
    d = tau / inertia
    yaw = axis == 2
    sfx = "yaw" if yaw else "att"
    res = _attitude_torque_run(controller, g, axis, tau)
    e = -res.x[:, (0, 2, 4)[axis]]
    if controller in ("bsc", "dobsc"):
        k1, k2 = g[f"k1_{sfx}"], g[f"k2_{sfx}"]
        q = [1.0, k1 + k2, 1.0 + k1 * k2]
        if controller == "bsc":
            theory = -d * _response([1.0], q, res.t)
        else:
            wo = g["wo_att"]
            den = np.polymul(np.poly([-wo, -wo, -wo]), q)
            theory = -d * _response([1.0, 3 * wo, 3 * wo**2], den, res.t, "impulse")
    elif controller == "pd":
        theory = -d * _response([1.0], [1.0, g[f"kd_{sfx}"], g[f"kp_{sfx}"]], res.t)
    else:
        c1, c2, lam = g[f"c1_{sfx}"], g[f"c2_{sfx}"], g[f"lam_{sfx}"]
        den = [1.0, c1 + c2, c1 * c2 + 1.0 + lam, lam * c2]
        theory = -d * _response([1.0], den, res.t, "impulse")
    _assert_follows(e, theory, 0.006)


@pytest.mark.parametrize("switching", [1.0, 2.0])
def test_smc_boundary_layer_makes_the_surface_decay_at_k_over_phi_plus_eta(switching):
    # inside |s| < Φ, sat(s/Φ) = s/Φ (tanh ≈ s/Φ for small s): ṡ = −(K/Φ + η) s
    lam, k, eta, phi = 3.0, 0.8, 1.5, 0.05
    e0 = 0.2 * phi / lam  # s0 = λ e0 = 0.2 Φ
    res = _altitude_run("smc", {"lam_z": lam, "k_z": k, "eta_z": eta, "phi_pos": phi,
                                "switching": switching}, z0=Z_REF - e0, duration=0.3)
    e = Z_REF - res.x[:, 6]
    s = -res.x[:, 7] + lam * e
    rate = k / phi + eta
    np.testing.assert_allclose(s, lam * e0 * np.exp(-rate * res.t), atol=0.01 * lam * e0)


def test_command_filter_is_the_exact_critically_damped_step_response():
    from quadbench.control.filters import command_filter

    wn, dt, u = 40.0, 1e-3, 0.3
    mem = np.zeros(4)
    out = np.zeros(3)
    command_filter(0.0, wn, dt, mem, 0, out, 0)  # starts at rest on the first target
    assert tuple(out) == (0.0, 0.0, 0.0)
    rows = []
    for _ in range(200):
        command_filter(u, wn, dt, mem, 0, out, 0)
        rows.append(out.copy())
    rows = np.array(rows)
    t = dt * np.arange(1, 201) - dt  # the outputs hold the values before each step
    wt = wn * t
    np.testing.assert_allclose(rows[:, 0], u * (1 - (1 + wt) * np.exp(-wt)), atol=1e-14)
    np.testing.assert_allclose(rows[:, 1], u * wn * wt * np.exp(-wt), atol=1e-12)
    np.testing.assert_allclose(rows[:, 2], u * wn**2 * (1 - wt) * np.exp(-wt), atol=1e-10)


@pytest.mark.parametrize("form", ["exact", "paper"])
def test_allocation_reproduces_the_commanded_acceleration_below_the_tilt_limit(form):
    # the thrust U1 along R(φd, θd, ψ) e3 (scipy's Z-Y-X rotation) gives m (a + g e3); the
    # paper's form uses the measured angles for U1, so it is exact at its fixed point
    from newton_euler import rot_zyx
    from quadbench.control.allocation import allocate, allocate_paper

    pm = P.to_array()
    rng = np.random.default_rng(8)
    out = np.zeros(3)
    for _ in range(200):
        ax, ay = rng.normal(0.0, 2.0, 2)
        az = rng.normal(0.0, 1.5)
        psi = rng.uniform(-math.pi, math.pi)
        if form == "exact":
            allocate(ax, ay, az, psi, pm, out)
        else:
            phi = theta = 0.0
            for _ in range(60):
                allocate_paper(ax, ay, az, phi, theta, psi, pm, out)
                phi, theta = out[1], out[2]
        if max(abs(out[1]), abs(out[2])) > 0.9 * P.max_tilt:
            continue  # the limit is another test's (issue 13)
        thrust = out[0] * rot_zyx(out[1], out[2], psi)[:, 2]
        np.testing.assert_allclose(thrust, P.m * np.array([ax, ay, az + P.g]), atol=1e-9)


def test_backstepping_lyapunov_decrease_with_gyroscopic_coupling():
    # roll, pitch and yaw at once: the model terms a1 θ̇ψ̇ − a2 θ̇ Ωr, ... (Ωr of the held
    # command) are cancelled, so V = Σ ½(e1² + e2²) over the three channels has
    # V̇ = −Σ (k1 e1² + k2 e2²)
    k1, k2, k1y, k2y = 15.0, 25.0, 6.0, 9.0
    x0 = np.zeros(12)
    x0[[0, 2, 4, 5]] = (math.radians(20), math.radians(-15), 0.3, 2.0)
    dt = 2.5e-4
    res = qb.simulate("bsc", "hover", trajectory=AttitudeHold(), x0=x0, duration=0.5, dt=dt,
                      gains={"k1_att": k1, "k2_att": k2, "k1_yaw": k1y, "k2_yaw": k2y})
    ks = [(k1, k2, 0), (k1, k2, 2), (k1y, k2y, 4)]
    v = np.zeros(len(res.t))
    pred = np.zeros(len(res.t))
    for a, b, i in ks:
        e1 = -res.x[:, i]
        e2 = a * e1 - res.x[:, i + 1]
        v += 0.5 * (e1**2 + e2**2)
        pred -= a * e1**2 + b * e2**2
    dv = np.diff(v) / dt
    mid = 0.5 * (pred[1:] + pred[:-1])
    live = v[:-1] > 1e-4 * v[0]
    assert live.sum() > 500
    assert np.max(np.abs(dv[live] / mid[live] - 1)) < 0.02


# -- horizontal loops through the cascade: steady offsets under a constant force ------------

PSI_HOLD = 0.7  # a yawed vehicle: the allocation must rotate the commands
F_H = np.array([0.03, -0.04, 0.0])  # [N]; F/m = (0.15, −0.2) m/s², below smc's K = 0.5


def _lqr_offset(gains, d_world):
    # steady state of the FD-linearised closed loop with d' = Rz(−ψ) d in the yaw frame
    _, a, b = _fd_hover_model(P)
    k = qb.controller_spec("lqr").prepare(gains, P).reshape(4, 12)
    c, s = math.cos(PSI_HOLD), math.sin(PSI_HOLD)
    forcing = np.zeros(12)
    forcing[9] = c * d_world[0] + s * d_world[1]
    forcing[11] = -s * d_world[0] + c * d_world[1]
    x_ss = -np.linalg.solve(a - b @ k, forcing)
    dx, dy = x_ss[8], x_ss[10]
    return -np.array([c * dx - s * dy, s * dx + c * dy])  # error = reference − position


OFFSETS = {
    "bsc": ({"k1_xy": 2.0, "k2_xy": 4.0}, lambda g, d: -d / (1 + g["k1_xy"] * g["k2_xy"])),
    "bsc-paper": ({"k1_xy": 2.0, "k2_xy": 4.0},
                  lambda g, d: -d / (1 + g["k1_xy"] * g["k2_xy"])),
    "pd": ({"kp_xy": 4.0, "kd_xy": 4.0}, lambda g, d: -d / g["kp_xy"]),
    "pd-hover": ({"kp_xy": 4.0, "kd_xy": 4.0}, lambda g, d: -d / g["kp_xy"]),
    "se3": ({"kx_xy": 6.0, "kv_xy": 5.0}, lambda g, d: -d / g["kx_xy"]),
    "lqr": ({"q_xy": 60.0}, None),
    "pid": ({}, lambda g, d: 0 * d),
    "ibs": ({}, lambda g, d: 0 * d),
    "dobsc": ({}, lambda g, d: 0 * d),
    # boundary layer: ṡ = −(K/Φ + η) s − d inside it, so s → −d/(K/Φ + η) and e = s/λ
    "smc": ({"switching": 1.0, "lam_xy": 2.5},
            lambda g, d: -d / (g["lam_xy"] * (g["k_xy"] / g["phi_pos"] + g["eta_xy"]))),
}


@pytest.mark.parametrize("controller", list(OFFSETS))
def test_horizontal_force_leaves_the_offset_of_the_position_loop(controller):
    g, rule = OFFSETS[controller]
    x0 = np.zeros(12)
    x0[[4, 6]] = (PSI_HOLD, Z_REF)
    res = qb.simulate(controller, "hover", gains=g, x0=x0, duration=15.0, log_every=0,
                      trajectory=Hover(z=Z_REF, psi=PSI_HOLD),
                      disturbances=(ConstantForce(force=tuple(F_H)),))
    assert res.ok
    d = F_H[:2] / P.m
    full = qb.controller_spec(controller).gains_type().with_values(**g)
    want = _lqr_offset(full, d) if rule is None else rule(full.as_dict(), d)
    got = np.array([res.metrics["sse_x"], res.metrics["sse_y"]])  # mean |e| over the tail
    np.testing.assert_allclose(got, np.abs(want), rtol=2e-3, atol=2e-4 * np.abs(d).max())


# -- gains and registry ------------------------------------------------------------------


def test_default_gains_keep_attitude_well_above_position_bandwidth():
    for name in qb.controllers():
        bw = qb.controller_spec(name).default_gains().bandwidths()
        if bw is not None:
            assert bw[0] >= 3.0 * bw[1], (name, bw)
    g = qb.controller_spec("bsc").gains_type(k1_att=30.0, k2_att=25.0, k1_z=2.0, k2_z=4.5,
                                              k1_xy=3.5, k2_xy=1.0)
    assert g.bandwidths() == (25.0, 4.5)  # slowest attitude, fastest position pole


def test_gain_bounds_units_and_search_space():
    from quadbench.control.gains import gain
    from quadbench.control.ibs import IBSGains
    from quadbench.control.smc import SMCGains

    bsc = qb.controller_spec("bsc").gains_type
    with pytest.raises(qb.InvalidParameterError, match=r"BSCGains\.k1_att must be > 0"):
        bsc(k1_att=0.0)
    assert IBSGains(lam_z=0.0).lam_z == 0.0  # non-strict: 0 allowed
    with pytest.raises(qb.InvalidParameterError, match=r"IBSGains\.lam_z must be >= 0"):
        IBSGains(lam_z=-1e-9)
    for bad in (0.5, 3.0, -1.0):
        with pytest.raises(qb.InvalidParameterError, match="switching"):
            SMCGains(switching=bad)
    assert SMCGains(switching=2.0).switching == 2.0
    with pytest.raises(ValueError, match="tune bounds"):
        gain(5.0, "1/s", tune=(6.0, 10.0))
    with pytest.raises(ValueError, match="tune bounds"):
        gain(5.0, "1/s", tune=(0.0, 10.0))
    space = bsc.search_space()
    assert space["k1_att"] == (3.0, 80.0) and "filter_wn" not in space
    g = bsc().with_values(k1_z=2.5)
    assert g.k1_z == 2.5 and g.to_array()[4] == 2.5 and g.as_dict()["k1_z"] == 2.5
    np.testing.assert_array_equal(g.to_array(), list(g.as_dict().values()))
    with pytest.raises(qb.InvalidParameterError, match="unknown gain 'k9'.*k1_att"):
        g.with_values(k9=1.0)


def test_registry_names_and_kernel_arrays():
    # the built-in laws (a plugin another test registered is listed too, after them)
    names = [n for n in qb.controllers() if qb.controller_spec(n).builtin]
    assert "open-loop" not in names and len(names) == len(set(names)) == 10
    with pytest.raises(qb.QuadbenchError, match="nope.*bsc"):
        qb.controller_spec("nope")
    for name in names:
        spec = qb.controller_spec(name)
        assert type(spec.default_gains()) is spec.gains_type and spec.name == name
        arr = spec.prepare(spec.default_gains(), P)
        if name == "lqr":
            assert arr.shape == (48,)
        else:
            np.testing.assert_array_equal(arr, spec.default_gains().to_array())
    with pytest.raises(TypeError):
        qb.controller_spec("lqr").prepare(qb.controller_spec("bsc").default_gains(), P)


def test_se3_flatness_feedforward_removes_the_circle_tracking_error():
    # On a circle the body rates the path needs (from the jerk, Mellinger & Kumar) are fed
    # forward; without them (the same circle with jerk and snap zeroed) the attitude lags
    # and the steady error is ~40 times larger. The omitted Ω̇d term leaves well under 1 mm.
    from dataclasses import dataclass

    from quadbench.layout import R_J, R_S
    from quadbench.trajectories import Circle

    @dataclass(frozen=True)
    class NoJerk(Circle):
        def sample(self, t):
            rows = super().sample(t)
            rows[:, R_J:R_S + 3] = 0.0
            return rows

    def tail_rms(traj):
        r0 = traj.sample(np.zeros(1))[0]
        x0 = np.zeros(12)
        x0[[8, 10, 6]] = r0[0:3]
        x0[[9, 11, 7]] = r0[3:6]
        res = qb.simulate("se3", "hover", trajectory=traj, x0=x0, duration=8.0)
        tail = res.t > 4.0
        e = res.ref[tail][:, 0:3] - res.x[tail][:, [8, 10, 6]]
        return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))

    kw = dict(radius=2.0, omega=1.0, z=1.0)
    with_ff, without = tail_rms(Circle(**kw)), tail_rms(NoJerk(**kw))
    assert with_ff < 1e-3 and with_ff < 0.05 * without


def test_cascade_model_terms_are_eulers_equations_with_the_commanded_rotor_speeds():
    # the residual rotor speed remembered from a command is that of the rotor speeds the
    # geometry gives for it, and the model terms f(x) are Euler's equations' gyroscopic and
    # Coriolis accelerations with it (paper model: Euler rates as body rates)
    from newton_euler import SPIN, geometry_matrix
    from quadbench.control.cascade import M_OMR, NMEM, attitude_model, remember_input

    pm = P.to_array()
    rng = np.random.default_rng(6)
    for _ in range(50):
        u = np.array([P.m * P.g * rng.uniform(0.6, 1.6), *rng.normal(0, 0.03, 2),
                      rng.normal(0, 8e-4)])
        mem = np.zeros(NMEM)
        remember_input(u, pm, mem)
        w2 = np.linalg.solve(geometry_matrix(P), u)
        assert mem[M_OMR] == pytest.approx(SPIN @ np.sqrt(np.maximum(w2, 0)), rel=1e-9)
        xm = np.zeros(12)
        p_, q_, r_ = rng.uniform(-3, 3, 3)
        xm[[1, 3, 5]] = p_, q_, r_
        w = np.array([p_, q_, r_])
        inertia = np.array([P.Ixx, P.Iyy, P.Izz])
        h = P.jr * mem[M_OMR] * np.array([0.0, 0.0, 1.0])
        want = (-np.cross(w, inertia * w) - np.cross(w, h)) / inertia
        np.testing.assert_allclose(attitude_model(xm, pm, mem), want, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("controller", ["bsc", "bsc-paper", "ibs", "dobsc", "pid", "pd", "smc",
                                        "se3", "lqr"])
def test_yaw_ramp_is_tracked_without_lag_by_the_laws_that_feed_the_rate_forward(controller):
    # ψd = Ω t: laws that feed ψ̇d forward (through their rate error, or SE(3)'s desired body
    # rate ψ̇d b3d·e3) track it without a steady lag; bsc-paper, without feedforward, lags by
    # (k1 + k2) Ω / (1 + k1 k2), as on the altitude ramp
    from dataclasses import dataclass

    from quadbench.layout import R_DPSI, R_PSI

    rate = 0.4

    @dataclass(frozen=True)
    class YawRamp(Hover):
        def sample(self, t):
            rows = super().sample(t)
            rows[:, R_PSI] = rate * t
            rows[:, R_DPSI] = rate
            return rows

    x0 = np.zeros(12)
    x0[6] = Z_REF
    # smc inside its boundary layer; pid with an integral pole that is not slow
    gains = {"smc": {"switching": 1.0, "phi_att": 2.0}, "pid": {"ki_yaw": 500.0}}.get(
        controller, {})
    res = qb.simulate(controller, "hover", trajectory=YawRamp(z=Z_REF), x0=x0, gains=gains,
                      duration=6.0, log_every=0)
    assert res.ok
    if controller == "bsc-paper":
        g = qb.controller_spec(controller).default_gains()
        want = (g.k1_yaw + g.k2_yaw) * rate / (1 + g.k1_yaw * g.k2_yaw)
        assert res.metrics["sse_psi"] == pytest.approx(want, rel=1e-3)
    else:
        assert res.metrics["sse_psi"] < 1e-4 * rate
