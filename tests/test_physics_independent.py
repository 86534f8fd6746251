"""Issue 14, item 1: the plant models against physics written out by hand.

The references live in ``newton_euler.py`` (Newton–Euler in vector form, rotations from
scipy, rotor forces from the rotor geometry); nothing here compares quadbench with itself.
The rotors spin (Ωr ≠ 0) at every random state, so the gyroscopic terms are as large as the
Coriolis ones, and every term takes both signs.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import quadbench as qb
from conftest import open_loop
from newton_euler import (
    E3,
    SPIN,
    full_rhs_ref,
    geometry_matrix,
    paper_rhs_ref,
    rot_zyx,
    rotation_of,
    total_angular_momentum_world,
)
from quadbench.disturbances import DrydenWind
from quadbench.dynamics import (
    full_dynamics,
    full_state_from_paper,
    mix,
    paper_state_from_full,
    unmix,
)
from quadbench.dynamics.mixer import omega_residual

PARAMS = {"paper": qb.QuadParams.paper().with_physical_drag(),
          "os4": replace(qb.QuadParams.os4(), kt=0.05, kr=2e-4),
          "no-lag": replace(qb.QuadParams.crazyflie(), tau_m=0.0, kt=0.002, kr=1e-6)}


def _random_paper_state(rng):
    x = np.empty(12)
    x[[0, 2]] = rng.uniform(-1.2, 1.2, 2)  # large angles: the thrust direction is exact
    x[4] = rng.uniform(-math.pi, math.pi)
    x[[1, 3, 5]] = rng.uniform(0.5, 3.0, 3) * rng.choice([-1.0, 1.0], 3)
    x[[6, 8, 10]] = rng.normal(0.0, 3.0, 3)
    x[[7, 9, 11]] = rng.normal(0.0, 2.0, 3)
    return x


@pytest.mark.parametrize("preset", list(PARAMS))
def test_paper_model_matches_newton_euler_with_spinning_rotors(preset):
    p = PARAMS[preset]
    rng = np.random.default_rng(14)
    gyro_vs_coriolis = []
    for _ in range(300):
        x = _random_paper_state(rng)
        u = np.array([rng.uniform(-0.5, 3.0) * p.m * p.g, *rng.normal(0.0, 0.05 * p.m * p.g, 2),
                      rng.normal(0.0, 1e-3 * p.m * p.g)])
        force = rng.normal(0.0, 0.5 * p.m * p.g, 3)
        omega_r = rng.uniform(0.05, 0.2) * p.hover_omega * rng.choice([-1.0, 1.0])
        got = qb.paper_dynamics(x, u, p, force=force, omega_r=omega_r)
        want = paper_rhs_ref(x, u, p, force=force, omega_r=omega_r)
        scale = np.abs(want) + 1e-12 * (1.0 + np.abs(want).max())
        assert np.all(np.abs(got - want) <= 1e-10 * scale + 1e-12), (x, u, got - want)
        # the gyroscopic moment is of the size of the Coriolis one (roll row)
        gyro_vs_coriolis.append(abs(p.jr * x[3] * omega_r)
                                / abs((p.Iyy - p.Izz) * x[3] * x[5]))
    assert 0.1 < np.median(gyro_vs_coriolis) < 10.0


def test_paper_gyroscopic_moment_has_the_sign_of_minus_omega_cross_h(paper):
    # h = Jr Ωr e3 along +z_b; a pitch rate q gives −ω × h = −q Jr Ωr e1 (roll down for
    # Ωr > 0), a roll rate p gives +p Jr Ωr e2
    w_r = 200.0
    u = (paper.m * paper.g, 0.0, 0.0, 0.0)
    x = np.zeros(12)
    x[3] = 1.0
    d = qb.paper_dynamics(x, u, paper, omega_r=w_r)
    assert d[1] == pytest.approx(-paper.jr * w_r / paper.Ixx, rel=1e-14)
    assert d[3] == 0.0 and d[5] == 0.0
    x = np.zeros(12)
    x[1] = 1.0
    d = qb.paper_dynamics(x, u, paper, omega_r=w_r)
    assert d[3] == pytest.approx(paper.jr * w_r / paper.Iyy, rel=1e-14)
    assert d[1] == 0.0


def _random_full_state(rng, p):
    s = np.zeros(17)
    s[0:3] = rng.normal(0.0, 3.0, 3)
    s[3:6] = rng.normal(0.0, 2.0, 3)
    q = Rotation.random(random_state=rng).as_quat()  # (x, y, z, w)
    s[6:10] = [q[3], q[0], q[1], q[2]]
    s[10:13] = rng.uniform(0.5, 4.0, 3) * rng.choice([-1.0, 1.0], 3)
    # unequal rotor speeds: Ωr of either sign, of the order of 10 % of hover
    s[13:17] = p.hover_omega * rng.uniform(0.7, 1.3, 4)
    return s


@pytest.mark.parametrize("preset", list(PARAMS))
@pytest.mark.parametrize("reaction", [False, True])
def test_full_model_matches_newton_euler(preset, reaction):
    p = PARAMS[preset]
    rng = np.random.default_rng(7)
    signs = set()
    for _ in range(300):
        s = _random_full_state(rng, p)
        cmd = p.hover_omega * rng.uniform(0.5, 1.5, 4)
        force = rng.normal(0.0, 0.5 * p.m * p.g, 3)
        torque = rng.normal(0.0, 1e-3, 3) * p.Ixx / 2.5e-4
        got = full_dynamics(s, cmd, p, force=force, torque=torque, rotor_reaction=reaction)
        want = full_rhs_ref(s, cmd, p, force=force, torque=torque, rotor_reaction=reaction)
        scale = np.abs(want) + 1e-12 * (1.0 + np.abs(want).max())
        assert np.all(np.abs(got - want) <= 1e-10 * scale + 1e-12), (s, got - want)
        signs.add(bool(SPIN @ s[13:17] > 0))
    assert signs == {True, False}  # Ωr took both signs


@pytest.mark.parametrize("reaction", [False, True])
def test_angular_momentum_balance_of_body_and_rotors(reaction):
    """d/dt of R(Iω + Jr Ωr e3) equals the external moment: rotor thrusts about the centre
    of mass, the air's drag torque on the rotors, body drag and the disturbance torque.

    With the rotor reaction on the balance holds exactly; without it the body misses the
    reaction −Jr dΩr/dt e3 of the accelerating rotors, and the residual is exactly that.
    """
    p = PARAMS["paper"]
    rng = np.random.default_rng(3)
    for _ in range(100):
        s = _random_full_state(rng, p)
        cmd = p.hover_omega * rng.uniform(0.5, 1.5, 4)
        torque = rng.normal(0.0, 1e-3, 3)
        d = full_dynamics(s, cmd, p, torque=torque, rotor_reaction=reaction)
        r = rotation_of(s[6:10])
        w = s[10:13]
        i_b = np.diag([p.Ixx, p.Iyy, p.Izz])
        h = p.jr * (SPIN @ s[13:17]) * E3
        hdot = p.jr * (SPIN @ d[13:17]) * E3
        # world-frame derivative of R L_B is R (dL_B/dt + ω × L_B)
        dl_w = r @ (i_b @ d[10:13] + hdot + np.cross(w, i_b @ w + h))
        om2 = s[13:17] ** 2
        arm = np.array([p.l * p.kf * (om2[3] - om2[1]), p.l * p.kf * (om2[0] - om2[2]), 0.0])
        air = -p.km * (SPIN @ om2) * E3
        m_ext = r @ (arm + air - p.kr * w + torque)
        resid = dl_w - m_ext
        if reaction:
            assert np.linalg.norm(resid) <= 1e-12 * np.linalg.norm(m_ext) + 1e-15
        else:
            np.testing.assert_allclose(resid, r @ hdot, rtol=1e-9, atol=1e-15)
            assert np.linalg.norm(hdot) > 1e-4


def test_tumbling_body_with_spinning_rotors_keeps_its_total_angular_momentum():
    # No gravity, no drag, no net rotor moment (Ω1 = Ω3, Ω2 = Ω4 and a negligible drag
    # torque), but Ωr ≠ 0: the body tumbles about a non-principal axis while the rotors'
    # angular momentum turns with it. Total angular momentum (world) and the body's kinetic
    # energy (the gyroscopic moment does no work) are conserved; the rotors do change the
    # motion (compare with Jr = 0).
    p = replace(qb.QuadParams.paper(), g=0.0, km=1e-30, tau_m=0.0)
    w2 = np.array([1500.0, 1000.0, 1500.0, 1000.0]) ** 2
    u = unmix(w2, p)
    x0 = np.zeros(12)
    x0[[1, 3, 5]] = (2.0, -1.0, 1.5)
    res = open_loop(u, plant="full", x0=x0, duration=3.0, params=p)
    assert res.ok
    np.testing.assert_allclose(res.s[:, 13:17], np.sqrt(w2) * np.ones((len(res.t), 1)),
                               rtol=1e-12)
    lw = np.array([total_angular_momentum_world(s, p) for s in res.s])
    assert np.max(np.linalg.norm(lw - lw[0], axis=1)) < 1e-9 * np.linalg.norm(lw[0])
    w = res.s[:, 10:13]
    energy = 0.5 * (w**2 @ np.array([p.Ixx, p.Iyy, p.Izz]))
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-9
    still = open_loop(u, plant="full", x0=x0, duration=3.0, params=replace(p, jr=0.0))
    assert np.max(np.abs(still.s[:, 10:13] - w)) > 0.1


def test_small_angle_models_agree_on_angular_accelerations_with_spinning_rotors():
    # At φ = θ = 0 the Euler rates are the body rates, so the paper model's angular rows
    # must equal the full model's ω̇ for the same rotor speeds (and the same Ωr).
    p = replace(qb.QuadParams.paper(), tau_m=0.0)
    rng = np.random.default_rng(5)
    for _ in range(50):
        x = np.zeros(12)
        x[4] = rng.uniform(-3, 3)
        x[[1, 3, 5]] = rng.uniform(-3, 3, 3)
        om = p.hover_omega * rng.uniform(0.7, 1.3, 4)
        u = unmix(om**2, p)
        s = full_state_from_paper(x, om)
        a = qb.paper_dynamics(x, u, p, omega_r=float(SPIN @ om))
        b = full_dynamics(s, om, p)
        np.testing.assert_allclose(a[[1, 3, 5]], b[10:13], rtol=1e-9, atol=1e-12)


def test_euler_and_quaternion_conventions_match_scipy():
    rng = np.random.default_rng(11)
    for _ in range(200):
        phi, theta = rng.uniform(-1.4, 1.4, 2)
        psi = rng.uniform(-math.pi, math.pi)
        x = np.zeros(12)
        x[[0, 2, 4]] = phi, theta, psi
        s = full_state_from_paper(x)
        want = Rotation.from_euler("ZYX", [psi, theta, phi])
        np.testing.assert_allclose(rotation_of(s[6:10]), want.as_matrix(), atol=1e-13)
        # and R = Rz(ψ) Ry(θ) Rx(φ) written out: the third column is the thrust direction
        c, sn = np.cos, np.sin
        col3 = [c(phi) * sn(theta) * c(psi) + sn(phi) * sn(psi),
                c(phi) * sn(theta) * sn(psi) - sn(phi) * c(psi), c(phi) * c(theta)]
        np.testing.assert_allclose(want.as_matrix()[:, 2], col3, atol=1e-14)
        # angles back from a rotation made by scipy (not by quadbench)
        q = Rotation.from_euler("ZYX", [psi, theta, phi]).as_quat()
        s2 = np.zeros(17)
        s2[6:10] = [q[3], q[0], q[1], q[2]]
        back = paper_state_from_full(s2)
        np.testing.assert_allclose(back[[0, 2, 4]], [phi, theta, psi], atol=1e-10)
    # nose straight up or down: sin θ = −R31 rounds just past ±1 and is clamped, sign kept
    c = math.sqrt(0.5)
    for sign in (1.0, -1.0):
        s = np.zeros(17)
        s[6:10] = [c, 0.0, sign * c, 0.0]
        assert paper_state_from_full(s)[2] == sign * math.pi / 2


def test_body_rates_from_euler_rates_match_the_rotation_derivative():
    # ω_B = vee(Rᵀ Ṙ), Ṙ by central differences of R(η + η̇ t): independent of the W(η) map
    rng = np.random.default_rng(12)
    h = 1e-6
    for _ in range(100):
        eta = np.array([rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)])
        deta = rng.uniform(-2.0, 2.0, 3)
        x = np.zeros(12)
        x[[0, 2, 4]] = eta
        x[[1, 3, 5]] = deta
        s = full_state_from_paper(x)
        r0 = rot_zyx(*eta)
        rdot = (rot_zyx(*(eta + h * deta)) - rot_zyx(*(eta - h * deta))) / (2 * h)
        skew = r0.T @ rdot
        w = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        np.testing.assert_allclose(s[10:13], w, atol=1e-7)
        # and the controller's view: Euler rates back from (q, ω)
        s_fd = np.zeros(17)
        s_fd[6:10] = s[6:10]
        s_fd[10:13] = w
        np.testing.assert_allclose(paper_state_from_full(s_fd)[[1, 3, 5]], deta, atol=1e-6)


def test_mixer_matches_the_matrix_written_from_the_rotor_geometry(paper):
    a = geometry_matrix(paper)
    # the geometry gives exactly docs/model.md §1's signs
    kf, km = paper.kf, paper.km
    np.testing.assert_allclose(a, [[kf, kf, kf, kf], [0, -kf, 0, kf], [kf, 0, -kf, 0],
                                   [-km, km, -km, km]], rtol=1e-15, atol=0)
    rng = np.random.default_rng(2)
    for _ in range(50):
        w2 = rng.uniform(0.5, 1.5, 4) * paper.hover_omega**2
        np.testing.assert_allclose(unmix(w2, paper), a @ w2, rtol=1e-12)
        u = np.array([rng.uniform(1, 4), *rng.normal(0, 0.05, 2), rng.normal(0, 1e-3)])
        np.testing.assert_allclose(mix(u, paper), np.linalg.solve(a, u), rtol=1e-9)
        assert omega_residual(w2) == pytest.approx(SPIN @ np.sqrt(w2), rel=1e-12)
    # a stopped or "negative" rotor (ideal actuators) contributes nothing to Ωr
    assert omega_residual(np.array([0.25, 0.0, 4.0, -1.0])) == 2.5
    assert omega_residual(np.array([0.0, 0.36, -4.0, 0.0])) == -0.6
    assert omega_residual(np.array([-0.5, 0.0, 0.09, -0.2])) == 0.3


def test_ideal_actuators_flag_any_negative_squared_speed_or_thrust(paper):
    # ideal actuators pass U unchanged, but a command that needs Ω² < 0 on any rotor, or a
    # negative total thrust, is not physical: flagged, however small the excess
    from quadbench.dynamics.mixer import FLAG_NONPHYSICAL, FLAG_SATURATED, actuate

    p, eff = paper.to_array(), np.ones(4)
    hover = np.full(4, paper.hover_omega**2)

    def flags(u):
        w2, out = np.zeros(4), np.zeros(4)
        f = actuate(np.asarray(u, dtype=float), p, False, eff, w2, out)
        assert np.array_equal(out, u)  # passed on unchanged
        return f

    assert flags(unmix(hover, paper)) == 0
    for i in range(4):
        w2 = hover.copy()
        w2[i] = -0.25  # rad²/s²: a hair below zero
        assert flags(unmix(w2, paper)) == FLAG_NONPHYSICAL, i
    assert flags([-1e-3, 0.0, 0.0, 0.0]) & FLAG_NONPHYSICAL
    assert not flags([-1e-3, 0.0, 0.0, 0.0]) & FLAG_SATURATED


def test_rotor_loss_of_effectiveness_scales_each_rotor_in_the_geometry_matrix(paper):
    from quadbench.dynamics.mixer import actuate

    a = geometry_matrix(paper)
    pa = paper.to_array()
    rng = np.random.default_rng(9)
    for physical in (False, True):
        for _ in range(20):
            eff = np.where(rng.uniform(size=4) < 0.5, 1.0, rng.uniform(0.3, 1.0, 4))
            u = np.array([paper.m * paper.g * rng.uniform(0.5, 1.5), *rng.normal(0, 0.02, 2),
                          rng.normal(0, 5e-4)])
            w2, out = np.zeros(4), np.zeros(4)
            flags = actuate(u, pa, physical, eff, w2, out)
            np.testing.assert_allclose(w2, np.linalg.solve(a, u), rtol=1e-9)
            np.testing.assert_allclose(out, a @ (eff * w2), rtol=1e-9, atol=1e-15)
            assert flags == 0


def test_paper_dynamics_rejects_bad_input_naming_it(paper):
    ok = (np.zeros(12), (paper.m * paper.g, 0, 0, 0))
    for x, u, kw, name in [
        (np.zeros(11), ok[1], {}, "x"), (ok[0], (1.0, 0, 0), {}, "u"),
        (np.full(12, np.nan), ok[1], {}, "x"), (ok[0], (np.inf, 0, 0, 0), {}, "u"),
        (ok[0], ok[1], {"force": (0, 0)}, "force"), (ok[0], ok[1], {"force": (0, 0, np.nan)},
                                                      "force"),
        (ok[0], ok[1], {"omega_r": np.nan}, "omega_r"),
    ]:
        with pytest.raises(qb.InvalidParameterError, match=name):
            qb.paper_dynamics(x, u, paper, **kw)


def test_full_state_conversion_keeps_the_rotor_speeds_and_positions():
    x = np.arange(12.0) * 0.1
    s = full_state_from_paper(x, omega=[1.0, 2.0, 3.0, 4.0])
    assert list(s[13:17]) == [1.0, 2.0, 3.0, 4.0]
    assert list(full_state_from_paper(x)[13:17]) == [0.0] * 4
    np.testing.assert_array_equal(s[0:6], x[[8, 10, 6, 9, 11, 7]])
    back = paper_state_from_full(s)
    np.testing.assert_array_equal(back[6:12], x[6:12])


def _wind(v):
    return DrydenWind(mean=tuple(v), sigma=(0.0, 0.0, 0.0))


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_steady_wind_drags_the_vehicle_along_with_the_analytic_response(plant):
    # Hover thrust, level, at rest in a steady wind v_w: m v̇ = kt (v_w − v), so
    # v(t) = v_w (1 − e^{−t/τ}) and p(t) = p0 + v_w (t − τ (1 − e^{−t/τ})), τ = m/kt.
    p = replace(qb.QuadParams.paper(), kt=0.04, tau_m=0.0)
    v_w = np.array([3.0, -2.0, 0.5])
    x0 = np.zeros(12)
    x0[[8, 10, 6]] = (1.0, -1.0, 2.0)
    res = open_loop((p.m * p.g, 0, 0, 0), plant=plant, x0=x0, duration=2.0, params=p,
                    disturbances=(_wind(v_w),))
    tau = p.m / p.kt
    t = res.t[:, None]
    v_th = v_w * (1.0 - np.exp(-t / tau))
    p_th = x0[[8, 10, 6]] + v_w * (t - tau * (1.0 - np.exp(-t / tau)))
    np.testing.assert_allclose(res.x[:, [9, 11, 7]], v_th, rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.x[:, [8, 10, 6]], p_th, rtol=0, atol=1e-10)
    assert np.all(res.x[-1, [9, 11, 7]] * v_w > 0)  # carried with the wind, not against it


def test_drag_opposes_the_velocity_and_balances_a_constant_force_at_terminal_speed():
    p = replace(qb.QuadParams.paper(), kt=0.03)
    f = np.array([0.12, -0.09, 0.06])
    v_term = f / p.kt
    x = np.zeros(12)
    x[[9, 11, 7]] = v_term
    d = qb.paper_dynamics(x, (p.m * p.g, 0, 0, 0), p, force=f)
    np.testing.assert_allclose(d[[9, 11, 7]], 0.0, atol=1e-14)
    d = qb.paper_dynamics(x, (p.m * p.g, 0, 0, 0), p)
    np.testing.assert_allclose(d[[9, 11, 7]], -p.kt * v_term / p.m, rtol=1e-14)
    s = full_state_from_paper(x, [p.hover_omega] * 4)
    d = full_dynamics(s, [p.hover_omega] * 4, p, force=f)
    np.testing.assert_allclose(d[3:6], 0.0, atol=1e-13)
    d = full_dynamics(s, [p.hover_omega] * 4, p)
    np.testing.assert_allclose(d[3:6], -p.kt * v_term / p.m, rtol=1e-12)
