"""The tilt limit is a cone on the real tilt, and the feasibility bound holds (issue 13).

Geometry is checked against rotation matrices built here; breaking points against the
analytical bound they must respect: a controller cannot hold a force that the thrust
cone cannot, so its breaking scale (bisection to 1 %) is at most the bound (+5 % for the
resolution and the 2 m collapse criterion), and just past the bound every controller must
leave the tube.
"""

import math

import numpy as np
import pytest

import quadbench as qb
from quadbench.control.allocation import allocate_paper, cone_angles
from quadbench.control.lqr import LQRGains, lqr_design
from quadbench.experiments.breaking import breaking_point, feasibility_bound, tracking_bound
from quadbench.experiments.paper import LOSS_RADIUS, SETTINGS, real_tilt_deg, setting_tilt
from quadbench.layout import NREF, R_P, X_X, X_Y, X_Z
from quadbench.params import P_TILT
from quadbench.sim import IDEAL_TILT, prepare

CONTROLLERS = qb.controllers()
PAPER = qb.QuadParams.paper()


def _body_z(phi, theta, psi=0.0):
    """Third column of Rz(ψ) Ry(θ) Rx(φ), from the matrices (not the closed form)."""
    cx, sx = math.cos(phi), math.sin(phi)
    cy, sy = math.cos(theta), math.sin(theta)
    cz, sz = math.cos(psi), math.sin(psi)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return (rz @ ry @ rx)[:, 2]


def _bound(setting):
    return feasibility_bound(PAPER, setting_tilt(setting),
                             thrust_limit=SETTINGS[setting]["actuators"] == "physical")["s_max"]


# -- geometry of the cone ------------------------------------------------------------------

def test_cone_angles_put_the_thrust_direction_on_the_cone_with_its_heading():
    rng = np.random.default_rng(0)
    tilt = math.radians(40.0)
    inside = outside = 0
    for _ in range(2000):
        phi, theta = rng.uniform(-1.5, 1.5, 2)
        b0 = _body_z(phi, theta)
        p2, t2 = cone_angles(phi, theta, tilt)
        b = _body_z(p2, t2)
        if math.acos(b0[2]) <= tilt:
            inside += 1
            assert (p2, t2) == (phi, theta)
        else:
            outside += 1
            assert math.acos(b[2]) == pytest.approx(tilt, abs=1e-12)
            assert math.atan2(b[1], b[0]) == pytest.approx(math.atan2(b0[1], b0[0]), abs=1e-12)
    assert inside > 100 and outside > 100
    # separate clipping of each angle to 40° would leave this target at a real tilt of 54°
    p2, t2 = cone_angles(0.7, 0.7, tilt)
    assert math.degrees(math.acos(math.cos(0.7) ** 2)) > 50
    assert math.acos(math.cos(p2) * math.cos(t2)) == pytest.approx(tilt, abs=1e-12)


def test_paper_allocation_keeps_the_target_inside_the_cone():
    pm = PAPER.to_array()
    tilt = pm[P_TILT]
    rng = np.random.default_rng(1)
    out = np.zeros(3)
    on = 0
    for _ in range(2000):
        ax, ay = rng.normal(0, 10, 2)
        az = rng.normal(0, 3)
        phi, theta = rng.uniform(-0.6, 0.6, 2)  # measured attitude enters U1
        psi = rng.uniform(-math.pi, math.pi)
        allocate_paper(ax, ay, az, phi, theta, psi, pm, out)
        b = _body_z(out[1], out[2], psi)
        real = math.acos(b[2])
        assert real <= tilt + 1e-12
        if real > tilt - 1e-9:
            on += 1
            # heading of the commanded horizontal acceleration is kept
            assert math.atan2(b[1], b[0]) == pytest.approx(math.atan2(ay, ax), abs=1e-9)
    assert on > 100


def test_lqr_is_the_linear_law_inside_the_cone_and_leans_at_most_the_cone_outside():
    """Inside the cone u must be v = v_ff − K δx computed here with NumPy; far from the
    reference the attitude target the law drives to must lie on the cone."""
    from quadbench.sim import run_setup

    k = lqr_design(LQRGains(), PAPER)["K"]
    hover = qb.Scenario("h", 1, "hover", qb.scenario("hover").trajectory, 0.002)
    for offset, on_cone in ((0.2, False), (8.0, True)):
        x0 = np.zeros(12)
        x0[X_Z] = 1.0
        x0[X_X] = offset
        x0[X_Y] = -0.5 * offset
        res = run_setup(prepare("lqr", hover, x0=x0, duration=0.001, dt=0.001,
                                actuators="physical"), log_every=1)
        u = res.u[0]
        phid, thetad = res.aux[0, 0], res.aux[0, 1]
        real = math.acos(math.cos(phid) * math.cos(thetad))
        if not on_cone:
            dx = x0.copy()
            dx[X_Z] -= 1.0
            v = -k @ dx
            assert u[0] == pytest.approx(PAPER.m * (PAPER.g + v[0]), rel=1e-12)
            assert u[1] == pytest.approx(v[1] * PAPER.Ixx / PAPER.l, rel=1e-9)
            assert u[2] == pytest.approx(v[2] * PAPER.Iyy / PAPER.l, rel=1e-9)
            assert real < PAPER.max_tilt
        else:
            assert real == pytest.approx(PAPER.max_tilt, abs=1e-12)


# -- bounds ----------------------------------------------------------------------------------

def test_ideal_bound_has_no_thrust_limit_and_hover_tracking_matches_the_closed_form():
    ideal = feasibility_bound(PAPER, IDEAL_TILT, thrust_limit=False)
    assert ideal["s_thrust_max"] == math.inf
    assert ideal["s_max"] == pytest.approx(ideal["s_tilt"])
    # at rest (zero reference acceleration and velocity) the tracking bound is the
    # constant-force bound, computed by a different route (bisection on sampled thrust)
    t = np.linspace(0, 20, 201)
    ref = np.zeros((t.size, NREF))
    force = np.tile([9.0, 9.0, 9.0], (t.size, 1))
    for tilt, limit in ((math.radians(40), True), (IDEAL_TILT, False), (math.radians(89), True)):
        closed = feasibility_bound(PAPER, tilt, thrust_limit=limit)["s_max"]
        assert tracking_bound(PAPER, tilt, ref, force, thrust_limit=limit) == pytest.approx(
            closed, rel=1e-12)
    # a horizontal force with a wide cone: the thrust limit is what binds
    side = feasibility_bound(PAPER, math.radians(89), (9.0, 9.0, 0.0))
    assert side["s_max"] == side["s_thrust_max"] < side["s_tilt"]
    assert tracking_bound(PAPER, math.radians(89), ref, np.tile([9.0, 9.0, 0.0], (t.size, 1))
                          ) == pytest.approx(side["s_max"], rel=1e-12)
    helix = prepare("pd", "paper-ramp", plant="full", actuators="physical")
    tb = tracking_bound(PAPER, PAPER.max_tilt, helix.reference(helix.grid(10)),
                        helix.disturbance(helix.grid(10))[:, 0:3], kt=0.01)
    assert 0.95 * _bound("physical") < tb < _bound("physical")


# -- breaking points against the bound -------------------------------------------------------

@pytest.fixture(scope="module")
def breaking():
    return {(s, c): breaking_point(c, "paper-ramp", rel_tol=0.01, **kw)
            for s, kw in SETTINGS.items() for c in CONTROLLERS}


@pytest.mark.parametrize("setting", list(SETTINGS))
def test_every_breaking_point_is_at_or_below_the_bound(breaking, setting):
    bound = _bound(setting)
    over = {c: breaking[(setting, c)].scale for c in CONTROLLERS
            if not breaking[(setting, c)].scale <= bound * 1.05}
    assert not over, f"{setting}: bound {bound:.4f}, breaking scales above it: {over}"
    for c in CONTROLLERS:
        b = breaking[(setting, c)]
        assert b.bracket[1] - b.bracket[0] <= 0.01 * b.bracket[1] + 1e-12


@pytest.mark.parametrize("setting", list(SETTINGS))
def test_past_the_bound_every_controller_leaves_the_tube(setting):
    s = 1.1 * _bound(setting)
    held = [c for c in CONTROLLERS
            if qb.simulate(c, "paper-ramp", disturbance_scale=s, log_every=0,
                           **SETTINGS[setting]).ok]
    assert not held, f"{setting}: {held} still inside the 2 m tube at 1.1 × the bound"
    # and they lose control: the force cannot be held, so the error leaves a 20 m tube too
    held = [c for c in CONTROLLERS
            if qb.simulate(c, "paper-ramp", disturbance_scale=s, log_every=0,
                           collapse_radius=LOSS_RADIUS, **SETTINGS[setting]).ok]
    assert not held, f"{setting}: {held} still inside the 20 m tube at 1.1 × the bound"


def test_dobsc_tracks_the_helix_at_0_9_times_the_physical_bound():
    res = qb.simulate("dobsc", "paper-ramp", disturbance_scale=0.9 * _bound("physical"),
                      **SETTINGS["physical"])
    e = np.linalg.norm(res.ref[:, R_P:R_P + 3] - res.x[:, [X_X, X_Y, X_Z]], axis=1)
    assert res.ok
    assert e.max() < 0.25 and e[res.t > 15.0].max() < 0.01


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_real_tilt_stays_in_the_cone_in_the_physical_setting(controller):
    """Paper scenarios in the physical setting, from the nominal helix to twice the bound
    (every scale the breaking search visits): the attitude follows the 40° cone with at
    most 3° of transient overshoot."""
    cone = math.degrees(PAPER.max_tilt)
    bound = _bound("physical")
    cases = [("paper-nominal", 1.0), ("paper-ramp", 0.05)] + [
        ("paper-ramp", f * bound) for f in (0.9, 1.0, 1.1, 2.0)]
    worst = {}
    for scn, s in cases:
        res = qb.simulate(controller, scn, disturbance_scale=s, **SETTINGS["physical"])
        worst[(scn, round(s, 4))] = float(real_tilt_deg(res).max()) - cone
    assert max(worst.values()) <= 3.0, worst
    assert max(worst.values()) > -3.0  # the cone was reached: the check is not vacuous
