"""Issue 2 acceptance: models, mixer, engine, determinism, bad parameters."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import quadbench as qb
from conftest import batch_of, open_loop, with_and_without_jit
from newton_euler import SPIN, geometry_matrix, paper_rhs_ref, rotation_of
from quadbench.dynamics.mixer import actuate, mix, unmix
from quadbench.dynamics.rigid_body import full_state_from_paper, paper_state_from_full
from quadbench.metrics import finalize
from quadbench.sim import prepare, run_setup


def test_hover_is_exactly_constant(paper):
    x0 = np.zeros(12)
    x0[[6, 8, 10]] = (1.0, 2.0, 3.0)
    res = open_loop((paper.m * paper.g, 0, 0, 0), x0=x0, duration=10.0)
    assert res.ok
    assert np.array_equal(res.x, np.tile(x0, (res.x.shape[0], 1)))
    assert res.t[-1] == pytest.approx(10.0 - 1e-3)


def test_free_fall(paper):
    # logged rows are control instants; a 2.001 s run logs the state at t = 2 s
    res = open_loop((0, 0, 0, 0), duration=2.001)
    i = int(np.argmin(np.abs(res.t - 2.0)))
    assert res.t[i] == pytest.approx(2.0)
    assert abs(res.x[i, 6] - (-0.5 * paper.g * 4.0)) < 1e-9


def _excited(paper):
    """Open-loop case with nonzero rates, torques, gyroscopic and yaw coupling."""
    u = (paper.m * paper.g * 1.01, 2e-4, -1.5e-4, 2e-6)
    x0 = np.zeros(12)
    x0[[1, 3, 5]] = (0.3, -0.2, 0.5)
    x0[[7, 9, 11]] = (0.1, 0.4, -0.3)
    return u, x0


def _final_state(u, x0, dt, duration):
    # log only the final row: the engine logs states at control instants, and the last one is
    # the state after n-1 steps; run one extra step and read the logged row at `duration`.
    res = open_loop(u, x0=x0, duration=duration + dt, dt=dt)
    return res.x[-1]


def test_rk4_fourth_order_and_matches_dop853(paper):
    u, x0 = _excited(paper)
    T = 2.0
    dts = [1e-2, 5e-3, 2.5e-3]  # errors 1e-10..1e-12, above the round-off floor
    ref = _final_state(u, x0, dts[-1] / 16, T)
    errs = [np.linalg.norm(_final_state(u, x0, dt, T) - ref) for dt in dts]
    ratios = [errs[i] / errs[i + 1] for i in range(len(errs) - 1)]
    for r in ratios:
        assert 13.0 <= r <= 19.0, ratios

    # DOP853 on the Newton-Euler equations written out by hand (not on the code's own
    # right-hand side), with Ωr from the rotor speeds computed from the geometry matrix
    w2 = np.linalg.solve(geometry_matrix(paper), u)
    omega_r = float(SPIN @ np.sqrt(w2))
    sol = solve_ivp(lambda t, x: paper_rhs_ref(x, u, paper, omega_r=omega_r), (0, 5.0), x0,
                    method="DOP853", rtol=1e-11, atol=1e-13)
    ours = _final_state(u, x0, 1e-3, 5.0)
    assert np.max(np.abs(ours - sol.y[:, -1])) < 1e-6


def test_full_model_conserves_energy_and_momentum():
    p = replace(qb.QuadParams.paper(), g=0.0)
    x0 = np.zeros(12)
    x0[[1, 3, 5]] = (2.0, -1.0, 1.5)  # spin about a non-principal axis
    res = open_loop((0, 0, 0, 0), plant="full", x0=x0, duration=10.0, params=p)
    assert res.ok
    w = res.s[:, 10:13]
    inertia = np.array([p.Ixx, p.Iyy, p.Izz])
    energy = 0.5 * np.sum(inertia * w**2, axis=1)
    momentum = np.linalg.norm(inertia * w, axis=1)
    assert np.max(np.abs(energy / energy[0] - 1)) < 1e-9
    assert np.max(np.abs(momentum / momentum[0] - 1)) < 1e-9
    # the motion is not trivial: the rates really change
    assert np.ptp(w[:, 0]) > 0.1


def test_full_model_reduces_to_paper_model():
    p = replace(qb.QuadParams.paper(), tau_m=0.0)
    # ~0.6° roll and pitch at 1 s; the models differ at second order in the angles (the
    # paper's Euler-rate dynamics drop terms like φ·θ̇ in ψ̇), ~3e-4 rad at 1.5°
    u = (p.m * p.g, 6e-5, 5e-5, 1.2e-6)
    a = open_loop(u, plant="paper", duration=1.0, params=p)
    b = open_loop(u, plant="full", duration=1.0, params=p)
    assert math.radians(0.5) < np.max(np.abs(a.x[:, [0, 2]])) < math.radians(2.0)
    pos = [6, 8, 10]
    ang = [0, 2, 4]
    assert np.max(np.abs(a.x[:, pos] - b.x[:, pos])) < 1e-4
    assert np.max(np.abs(a.x[:, ang] - b.x[:, ang])) < 1e-4


def test_state_conversion_round_trip():
    # a round trip alone would hide a convention error shared by both directions: the
    # quaternion is checked against scipy's Z-Y-X rotation (more in test_physics_independent)
    from scipy.spatial.transform import Rotation

    x = np.array([0.3, 0.2, -0.4, 0.1, 2.0, -0.3, 1, 2, 3, 4, 5, 6.0])
    s = full_state_from_paper(x)
    want = Rotation.from_euler("ZYX", [x[4], x[2], x[0]]).as_matrix()
    assert np.allclose(rotation_of(s[6:10]), want, atol=1e-14)
    assert np.allclose(s[[0, 1, 2, 3, 4, 5]], x[[8, 10, 6, 9, 11, 7]])
    assert np.allclose(paper_state_from_full(s), x, atol=1e-12)


def test_mixer_round_trip_and_flags(paper):
    pa = paper.to_array()
    u = np.array([2.5, 0.05, -0.03, 0.002])
    # against the matrix built from the rotor geometry, not a round trip
    assert np.allclose(mix(u, paper), np.linalg.solve(geometry_matrix(paper), u), rtol=1e-9)
    w2 = np.zeros(4)
    out = np.zeros(4)
    # physical clipping: a huge roll command saturates, and U is recomputed from clipped speeds
    big = np.array([2.5, 3.0, 0.0, 0.0])
    flags = actuate(big, pa, True, np.ones(4), w2, out)
    assert flags & 1
    assert np.all(w2 >= paper.omega_min**2) and np.all(w2 <= paper.omega_max**2)
    assert np.allclose(out, unmix(w2, paper))
    assert out[1] < big[1]
    # ideal actuators pass U through but flag negative thrust as non-physical
    neg = np.array([-0.5, 0.0, 0.0, 0.0])
    flags = actuate(neg, pa, False, np.ones(4), w2, out)
    assert flags & 2 and np.array_equal(out, neg)
    assert actuate(u, pa, False, np.ones(4), w2, out) == 0


def test_saturation_is_counted_in_runs(paper):
    # a roll command beyond the rotor limits saturates every step
    res = open_loop((paper.m * paper.g, 3.0, 0, 0), duration=0.2, actuators="physical")
    assert res.metrics["sat_fraction"] == 1.0
    res = open_loop((-0.1, 0, 0, 0), duration=0.2)
    assert res.metrics["nonphysical_steps"] == res.metrics["u1_negative_steps"] == 200


def test_unstable_run_collapses_without_raising(paper):
    res = qb.simulate("open-loop", "hover", gains=qb.controller_spec("open-loop").gains_type(
        u1=paper.m * paper.g, u2=1e-3), duration=5.0)
    assert res.status is qb.ExitStatus.COLLAPSED
    assert 0.0 < res.collapse_time < 5.0
    assert np.all(np.isfinite(res.x))
    # steady-state error is undefined when the run ends before its final 10 %, and the peak
    # after the start-up transient when it ends before the grace time: NaN, not a number
    # that looks like a result; everything else is finite
    assert all(math.isnan(v) == (k.startswith("sse_") or k == "max_err_pos_settled")
               for k, v in res.metrics.items())
    assert res.metrics["t_end"] == pytest.approx(res.collapse_time)
    # a non-finite state is "diverged", also without an exception
    res = qb.simulate("open-loop", "hover", gains=qb.controller_spec("open-loop").gains_type(
        u1=1.0, u2=1e308), duration=1.0)
    assert res.status is qb.ExitStatus.DIVERGED
    assert res.status.failed and res.collapse_time is not None


def test_deterministic_and_batch_matches_single():
    kw = dict(duration=3.0, noise_std=(1e-3,) * 12)
    a = qb.simulate("pd", "paper-ramp", seed=7, **kw)
    b = qb.simulate("pd", "paper-ramp", seed=7, **kw)
    c = qb.simulate("pd", "paper-ramp", seed=8, **kw)
    assert a.metrics == b.metrics and np.array_equal(a.x, b.x)
    assert a.metrics != c.metrics

    setups = [prepare("pd", "paper-ramp", seed=s, disturbance_scale=0.01 * s, **kw)
              for s in range(4)]
    acc, status, stop = batch_of(setups)
    for i, s in enumerate(setups):
        single = run_setup(s, log_every=0)
        assert single.metrics == finalize(acc[i], s.onset)


_SCRIPT = """
import json, quadbench as qb
r = qb.simulate("pd", "paper-ramp", duration=2.0, seed=3, noise_std=(1e-3,) * 12,
                disturbance_scale=0.05, plant={plant!r}, actuators="physical")
print(json.dumps({{"m": r.metrics, "x": r.x[-1].tolist(), "u": r.u[-1].tolist()}}))
"""


@pytest.mark.parametrize("plant", ["paper", "full"])
def test_same_numbers_without_jit(plant):
    out = with_and_without_jit(_SCRIPT.format(plant=plant))
    assert out["0"] == out["1"]


@pytest.mark.parametrize(("field", "value"), [
    ("m", -1.0), ("Ixx", float("nan")), ("Izz", 0.0), ("kf", float("inf")), ("jr", -1e-6),
])
def test_invalid_parameters_name_the_field(field, value):
    with pytest.raises(qb.InvalidParameterError, match=rf"QuadParams\.{field}\b"):
        replace(qb.QuadParams.paper(), **{field: value})


def test_omega_limits_validated():
    with pytest.raises(qb.InvalidParameterError, match="omega_max"):
        replace(qb.QuadParams.paper(), omega_max=0.0)
    with pytest.raises(ValueError, match="omega_max"):
        replace(qb.QuadParams.paper(), omega_min=3000.0)


def test_presets_are_consistent():
    for name in ("paper", "crazyflie", "os4"):
        p = getattr(qb.QuadParams, name)()
        assert p.thrust_max > p.m * p.g  # can hover
        assert np.allclose(qb.QuadParams.from_array(p.to_array()).to_array(), p.to_array())
    assert qb.QuadParams.paper().hover_omega == pytest.approx(1279, abs=1)


def test_paper_dynamics_public_contract(paper):
    x = np.zeros(12)
    d = qb.paper_dynamics(x, (paper.m * paper.g, 0, 0, 0), paper)
    assert d.shape == (12,) and np.all(d == 0)
    d = qb.paper_dynamics(x, (paper.m * paper.g, 0, 0, 0), paper, force=(0.2, 0, 0))
    assert d[9] == pytest.approx(1.0)
    with pytest.raises(qb.InvalidParameterError, match="x must have shape"):
        qb.paper_dynamics(np.zeros(3), (0, 0, 0, 0), paper)


def test_unmanaged_view_reads_and_writes_the_same_memory():
    """The engine's unmanaged views (no reference counting) alias the owner's data."""
    from numba import njit

    from quadbench._jit.nrt import unmanaged

    @njit
    def poke(a):
        v = unmanaged(a)
        w = v[2:5]
        w[0] = -1.0
        total = 0.0
        for i in range(v.shape[0]):
            total += v[i]
        a[0] = a[0]  # keep the owner alive past the views (as the engine does)
        return total

    a = np.arange(6.0)
    assert poke(a) == pytest.approx(15.0 - 2.0 - 1.0)
    assert a[2] == -1.0
    assert poke.py_func(np.arange(6.0)) == pytest.approx(12.0)


def test_bench_plain_python_twin_gives_the_compiled_engines_numbers():
    # `quadbench bench` times this twin against the compiled single-run engine: it must do
    # the same work (the same call, the same lane-less path), so the same numbers
    from dataclasses import replace

    from quadbench.metrics import M_N
    from quadbench.sim import engine_call
    from quadbench.sim.bench import python_engine_call

    s = prepare("pd", "paper-ramp")
    run, args = engine_call(replace(s, n_steps=300), 0)
    run(*args)
    py_run, py_args = python_engine_call(s, 300)
    py_run(*py_args)
    acc, py_acc = args.acc, py_args.acc  # the metric accumulators
    assert acc[0, M_N] == 300 and np.array_equal(acc, py_acc)  # it ran, 1 kHz control
