"""The lane pass (issue 17): a law's lane form for all lanes of a batch group at once.

The lane form must perform exactly the law's operations where it holds, flag the lanes
where it does not (they are redone by the law from their memory as it was), and batches
that use it must still equal single runs bit for bit, also when lanes take the rare paths.
"""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from numba import njit

import quadbench as qb
from conftest import batch_of, with_and_without_jit
from quadbench._core.kernels import LANES, lanes_address
from quadbench._core.lanepass import lane_block_size, lane_pass, lane_rows
from quadbench.control.bsc import BSC_LANE_MEM, bsc_compute, bsc_lane
from quadbench.control.contract import NMEM, NWORK
from quadbench.control.pd import PD_LANE_MEM, pd_compute, pd_lane
from quadbench.control.registry import controller_spec
from quadbench.control.se3 import SE3_LANE_MEM, se3_compute, se3_lane
from quadbench.control.smc import SMC_LANE_MEM, smc_compute, smc_lane
from quadbench.layout import NAUX, NREF, NU, NX, R_ATT_MODE, R_PSI, X_PHI, X_PSI, X_X, X_Y
from quadbench.metrics import finalize
from quadbench.params import NP
from quadbench.sim import prepare, run_setup
from quadbench.trajectories import AttitudeHold

L = LANES


# name: (law, lane form, memory slots it writes)
FORMS = {"bsc": (bsc_compute, bsc_lane, BSC_LANE_MEM), "pd": (pd_compute, pd_lane, PD_LANE_MEM),
         "smc": (smc_compute, smc_lane, SMC_LANE_MEM), "se3": (se3_compute, se3_lane, SE3_LANE_MEM)}


def _passer(name):
    lane_law, nmem = FORMS[name][1], FORMS[name][2]

    @njit(error_model="numpy")
    def run(b, t, ng, dtc):
        lane_pass(lane_law, t, b, L, ng, dtc, nmem)
    return run


def _block(setup, xm, mem, r):
    ng = setup.gains.size
    b = np.zeros(lane_block_size(L, ng))
    XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G = lane_rows(L)
    for l in range(L):
        b[XM + l:XM + l + NX * L:L] = xm[l]
        b[MEM + l:MEM + l + NMEM * L:L] = mem[l]
        b[PM + l:PM + l + NP * L:L] = setup.p_ctrl
        b[G + l:G + l + ng * L:L] = setup.gains
    b[R:R + NREF] = r
    return b


def _law_state(setup, law):
    # eight measured states near the helix start and memories after one law call (the
    # command filters started), as the engine has them from the second instant on
    rng = np.random.default_rng(3)
    xm = setup.x0 + rng.normal(0.0, 0.05, (L, NX))
    r = np.zeros(NREF)
    r[0:3] = (0.1, 0.2, 0.3)
    mem = np.zeros((L, NMEM))
    for l in range(L):
        law(0.0, xm[l], r, setup.gains, setup.p_ctrl, mem[l], 0.001, np.zeros(NU),
            np.zeros(NAUX), np.zeros(NWORK))
    return xm, mem, r


def _cascade_rare(xm, mem):
    xm[2, X_PSI] = 3.4  # yaw error -3.4 rad: needs the wrap (a float modulo)
    xm[5, X_PSI] = -3.3
    mem[6, 2] = 0.0  # roll filter not started: needs the library's exp
    return [1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0]


def _se3_rare(xm, mem):
    xm[2, X_PSI] = 2e6  # beyond the fast sine's reduction: the library's
    xm[5, X_PHI] = np.nan  # a NaN angle: the library's NaN
    # the target 5 m ahead in x only: thrust tilted to the cone's edge in pitch, so θd lies
    # past the 38.7° of the lane form's asin
    xm[7, X_X], xm[7, X_Y] = -5.0, 0.2
    return [1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0]


RARE = {"bsc": _cascade_rare, "pd": _cascade_rare, "smc": _cascade_rare, "se3": _se3_rare}


@pytest.mark.parametrize("name", sorted(FORMS))
def test_lane_form_equals_the_law_and_flags_the_lanes_it_cannot_do(name):
    law, lane_law, nmem = FORMS[name]
    setup = prepare(name, "paper-nominal")
    xm, mem, r = _law_state(setup, law)
    r[0:3] += 0.05  # the next reference: the targets move, and the filters with them
    expected = RARE[name](xm, mem)
    b = _block(setup, xm, mem, r)
    _passer(name)(b, 0.001, setup.gains.size, 0.001)
    XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G = lane_rows(L)
    assert b[OK:OK + L].tolist() == expected
    for l in range(L):
        m = mem[l].copy()
        u, aux = np.zeros(NU), np.zeros(NAUX)
        law(0.001, xm[l], r, setup.gains, setup.p_ctrl, m, 0.001, u, aux, np.zeros(NWORK))
        got_mem = b[MEM + l:MEM + l + NMEM * L:L]
        if b[OK + l] == 1.0:  # the law's numbers, bit for bit
            assert np.array_equal(b[U + l:U + l + NU * L:L], u), l
            assert np.array_equal(b[AUX + l:AUX + l + NAUX * L:L], aux), l
            assert np.array_equal(got_mem, m), l
            assert np.array_equal(m[nmem:], mem[l, nmem:])  # it keeps to its slots
            if nmem:
                assert not np.array_equal(m, mem[l])  # the filters moved
        else:  # left for the law: the memory as it was before the pass
            assert np.array_equal(got_mem, mem[l]), l


@pytest.mark.parametrize("name", ["bsc", "pd", "smc"])
def test_lane_form_gives_way_in_attitude_mode(name):
    law = FORMS[name][0]
    setup = prepare(name, "paper-nominal")
    xm, mem, r = _law_state(setup, law)
    r[R_ATT_MODE] = 1.0
    b = _block(setup, xm, mem, r)
    _passer(name)(b, 0.001, setup.gains.size, 0.001)
    XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G = lane_rows(L)
    assert not b[OK:OK + L].any()
    for l in range(L):
        assert np.array_equal(b[MEM + l:MEM + l + NMEM * L:L], mem[l])


@pytest.mark.parametrize("switching, holds", [(0.0, True), (1.0, True), (2.0, False)])
def test_smc_lane_form_holds_for_sign_and_sat_switching_only(switching, holds):
    # tanh is a library call: no lane pass for it, every lane goes to the law
    setup = prepare("smc", "paper-nominal", gains={"switching": switching, "phi_att": 0.5,
                                                   "phi_pos": 0.5})
    xm, mem, r = _law_state(setup, smc_compute)
    b = _block(setup, xm, mem, r)
    _passer("smc")(b, 0.001, setup.gains.size, 0.001)
    XM, R, U, AUX, WK, OK, MEM, SAVE, PM, G = lane_rows(L)
    assert b[OK:OK + L].tolist() == [1.0 if holds else 0.0] * L


def test_only_controllers_with_a_lane_form_get_a_lane_pass():
    for name in FORMS:
        assert lanes_address(controller_spec(name)) != 0, name
    for name in ("bsc-paper", "pd-hover", "pid", "ibs", "dobsc", "lqr"):
        assert lanes_address(controller_spec(name)) == 0, name


def _batch_vs_single(controller, scenario, plant, x0_edit, n=11, duration=4.0, **kw):
    rng = np.random.default_rng(11)
    actuators = "physical" if plant == "full" else "ideal"
    setups = [prepare(controller, scenario, plant=plant, actuators=actuators, duration=duration,
                      disturbance_scale=float(s), seed=int(seed), **kw)
              for s, seed in zip(rng.uniform(0.0, 0.3, n), rng.integers(0, 2**40, n),
                                 strict=True)]
    x0 = np.stack([s.x0 for s in setups])
    x0[:, [8, 10, 6]] += rng.uniform(-0.3, 0.3, (n, 3))
    x0_edit(x0)
    acc, status, stop = batch_of(setups, x0)
    for i, s in enumerate(setups):
        single = run_setup(prepare(controller, scenario, plant=plant, actuators=actuators,
                                   duration=duration, disturbance_scale=s.config[
                                       "disturbance_scale"], seed=s.seed, x0=x0[i], **kw),
                           log_every=0)
        assert single.metrics == finalize(acc[i], s.onset, status[i] != 0), i
        assert (single.collapse_time is None) == (status[i] == 0), i
    return status


def _yaw_far_off(x0):
    # yaw errors past ±π (the lane form cannot wrap them) in lanes of both groups; the
    # controller turns them through the short way, so the wrap is needed for a while. (On
    # the full plant the measured yaw comes from the attitude in (−π, π]: no wrap there;
    # its lanes go to the law in attitude mode, below.)
    for i, psi in ((1, 3.5), (4, -3.6), (9, 3.3)):
        x0[i, X_PSI] = psi


SAT = {"switching": 1.0, "phi_att": 0.5, "phi_pos": 0.5}
TANH = {"switching": 2.0, "phi_att": 0.5, "phi_pos": 0.5}
CASES = [("bsc", "paper", {}), ("bsc", "full", {}), ("pd", "paper", {}), ("pd", "full", {}),
         ("smc", "paper", {}), ("smc", "paper", SAT), ("smc", "full", TANH),
         ("se3", "paper", {}), ("se3", "full", {})]


@pytest.mark.parametrize("controller, plant, gains", CASES)
def test_batch_rows_equal_single_runs_when_lanes_need_the_law(controller, plant, gains):
    status = _batch_vs_single(controller, "paper-ramp", plant, _yaw_far_off,
                              noise_std=(1e-3,) * 12, gains=gains)
    assert status.size == 11


@pytest.mark.parametrize("controller", ["bsc", "pd", "smc"])
@pytest.mark.parametrize("plant", ["paper", "full"])
def test_batch_rows_equal_single_runs_in_attitude_mode(controller, plant):
    # every instant of every lane goes to the law (attitude-mode reference rows)
    scn = qb.Scenario("tilt-hold", 1, "hold 0.2 rad roll", AttitudeHold(phi=0.2, z=1.0), 4.0)
    _batch_vs_single(controller, scn, plant, lambda x0: None)


def test_attitude_mode_rows_carry_the_flag():
    # the test above relies on it
    s = prepare("bsc", qb.Scenario("tilt-hold", 1, "", AttitudeHold(phi=0.2), 1.0))
    r = np.zeros(NREF)
    from quadbench.trajectories import ref_eval

    ref_eval(s.traj, s.tdata, s.ref_table, 0, 0.0, r)
    assert r[R_ATT_MODE] == 1.0 and r[R_PSI] == 0.0


_SCRIPT = """
import json
import numpy as np
from quadbench.sim import prepare, run_batch
out = []
for controller, plant in (("bsc", "paper"), ("se3", "full")):
    setups = [prepare(controller, "paper-ramp", plant=plant, duration=0.3, seed=s,
                      disturbance_scale=0.1 * s, noise_std=(1e-3,) * 12) for s in range(3)]
    x0 = np.stack([s.x0 for s in setups])
    x0[1, 4] = 3.5
    acc, status, stop = run_batch(
        setups[0], np.stack([s.gains for s in setups]), np.stack([s.p_ctrl for s in setups]),
        x0, np.stack([s.dist_scale for s in setups]), np.stack([s.noise_std for s in setups]),
        np.array([s.seed_key for s in setups]))
    out.append(acc.tolist())
print(json.dumps(out))
"""


def test_lane_pass_same_numbers_without_jit():
    out = with_and_without_jit(_SCRIPT)
    assert out["0"] == out["1"]


@pytest.mark.parametrize("x", [0.3, 2.5, 4.0e6, np.inf, np.nan])
def test_flag_forms_treat_false_as_the_law_and_true_as_the_lane_form(x):
    # None prunes the lane branch at compile time; False must give the law's numbers too
    # (a plugin may pass it), True the *_ok forms
    from quadbench._jit.kmath import (
        fast_asin,
        fast_asin_flag,
        fast_asin_ok,
        fast_atan2,
        fast_atan2_flag,
        fast_atan2_ok,
        fast_sincos,
        fast_sincos_flag,
        fast_sincos_ok,
    )
    from quadbench.control.allocation import wrap_angle, wrap_angle_flag, wrap_angle_ok

    a = math.sin(x) if math.isfinite(x) else x  # asin's argument: in [-1, 1] or NaN
    law = np.array([*fast_sincos(x), 1.0, fast_atan2(-x, -1.0), 1.0, wrap_angle(x), 1.0,
                    fast_asin(a), 1.0])
    lane = np.array([*fast_sincos_ok(x), *fast_atan2_ok(-x, -1.0), *wrap_angle_ok(x),
                     *fast_asin_ok(a)])
    for flag, want in ((None, law), (False, law), (True, lane)):
        got = np.array([*fast_sincos_flag(x, flag), *fast_atan2_flag(-x, -1.0, flag),
                        *wrap_angle_flag(x, flag), *fast_asin_flag(a, flag)])
        np.testing.assert_array_equal(got, want)
    assert lane[4] == 0.0  # atan2 at x < 0: its lane form does not hold, so True differs


_PRUNED = """
import json
import math
from quadbench.control.registry import controller_spec
from quadbench._core.kernels import law_address
for name in ("pd", "pid", "bsc", "smc", "se3"):
    law_address(controller_spec(name))
from quadbench._jit import kmath as _kmath
from quadbench.control import allocation, cascade
print(json.dumps({f.py_func.__name__: [str(s[-1]) for s in f.signatures] for f in (
    _kmath.fast_sincos_ok, allocation.wrap_angle_ok, cascade.outer_to_attitude)}))
"""


def test_law_kernels_compile_without_the_lane_branches(tmp_path):
    # the laws pass lane=None: Numba prunes the lane branches, so a law kernel neither
    # compiles the lane-only functions nor a second copy of the shared cascade
    env = dict(os.environ, QUADBENCH_CACHE_DIR=str(tmp_path), NUMBA_DISABLE_JIT="0")
    proc = subprocess.run([sys.executable, "-c", _PRUNED], env=env, capture_output=True,
                          text=True, check=True, timeout=600)
    sigs = json.loads(proc.stdout)
    assert sigs == {"fast_sincos_ok": [], "wrap_angle_ok": [], "outer_to_attitude": ["none"]}
