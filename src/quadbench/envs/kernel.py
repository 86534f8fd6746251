"""The compiled step of the tracking environments: N worlds in one call.

:func:`env_step` advances ``N`` independent worlds one environment step each (``n_sub``
physics steps of the compiled plant), with the action held; in the attitude action mode
a PD attitude loop runs inside the physics steps. It then evaluates the reference at each
world's own time, the collapse checks, the reward and the measured observation. The
single environment calls it with ``N = 1`` and the vector environment with all its
worlds, so both compute the same numbers.

Observation (18): position error ``p_ref − p`` [m] and velocity error ``v_ref − v``
[m/s] (world frame), roll, pitch and the yaw error ``wrap(ψ_ref − ψ)`` [rad], the Euler
rates [rad/s], position [m] and velocity [m/s]; from the measured state (sensor noise of
the scenario, drawn by the per-world generator of :mod:`quadbench._jit.rng`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._core.integrate import (
    ANCHOR,
    NTRIG,
    actuate_lane,
    blocks,
    half_step_forces,
    rk4_full,
    rk4_paper,
)
from .._core.interface import PAPER, PLANT_FULL
from .._jit.nrt import unmanaged
from .._jit.plain import plain
from .._jit.rng import rng_init, rng_normal
from ..dynamics.rigid_body import paper_to_state_lane, state_to_paper_lane
from ..layout import NREF, NS, NX, R_P, R_PSI, R_V, X_X, X_Y, X_Z
from ..metrics import O_COLLAPSE_GRACE, O_COLLAPSE_RADIUS, O_COLLAPSE_TILT
from ..params import NP, P_G, P_IXX, P_IYY, P_IZZ, P_KT, P_L, P_M, P_TILT
from ..trajectories import ref_eval

__all__ = ["COLLAPSE_PENALTY", "MODE_ATTITUDE", "MODE_U", "NOBS", "OBS_BOUND",
           "actions_finite", "env_observe", "env_seed", "env_step"]

MODE_U = 0
MODE_ATTITUDE = 1
NOBS = 18
OBS_BOUND = 1e6
COLLAPSE_PENALTY = 100.0
_POS = (8, 10, 6)  # x, y, z slots of the paper state
_VEL = (9, 11, 7)
# the attitude mode's inner loop: ωn 10 rad/s, critically damped; yaw rate ±2 rad/s
_KP = 100.0
_KD = 20.0
_YAW_RATE = 2.0


@njit(cache=True, error_model="numpy")
def env_seed(keys, rng):
    """Seed the per-world generators ``rng`` (N, 4) from ``keys`` (N,) int64."""
    for w in range(keys.shape[0]):
        rng_init(keys[w], rng[w])


@njit(cache=True, error_model="numpy", fastmath={"reassoc"})
def actions_finite(actions):
    """Whether every value of ``actions`` (N, 4) float64, C order, is finite.

    ``v * 0`` is 0 for a finite ``v`` and NaN for a NaN or an infinity, so the sum is 0
    exactly when all are finite: it cannot overflow, raises no floating-point warning, and
    (reassociated) vectorises. About 0.25 µs for 1 or 16 worlds and 0.6 µs for 1024, where
    ``np.isfinite(a).all()`` takes 1.8 and 2.7 µs (measured 2026-12-22). A check inside
    :func:`env_step` instead cost its loop about 2 % (the same day), this one less than
    the single environment saves by not converting its action twice.
    """
    flat = actions.reshape(-1)
    total = 0.0
    for i in range(flat.size):
        total += flat[i] * 0.0
    return total == 0.0


@njit(forceinline=True, error_model="numpy")
def _command(mode, a, x, p, u):
    # U [N, N, N, N·m] for the action a (4,) in [-1, 1] at the (true) paper state x
    mg = p[P_M] * p[P_G]
    u[0] = mg * (1.0 + a[0])
    if mode == MODE_U:
        u_rp = 0.25 * mg
        u[1] = a[1] * u_rp
        u[2] = a[2] * u_rp
        u[3] = a[3] * u_rp * p[P_L]
    else:
        # U2 = Ixx/l · φ̈_cmd, U3 = Iyy/l · θ̈_cmd, U4 = Izz · ψ̈_cmd (paper model, docs/model.md §1)
        tilt = p[P_TILT]
        phi_acc = _KP * (a[1] * tilt - x[0]) - _KD * x[1]
        th_acc = _KP * (a[2] * tilt - x[2]) - _KD * x[3]
        psi_acc = _KD * (_YAW_RATE * a[3] - x[5])
        u[1] = phi_acc * p[P_IXX] / p[P_L]
        u[2] = th_acc * p[P_IYY] / p[P_L]
        u[3] = psi_acc * p[P_IZZ]


@njit(forceinline=True, error_model="numpy")
def _true_state(plant, b, x):
    if plant is PAPER:
        for i in range(NX):
            x[i] = b[i]
    else:
        state_to_paper_lane(b, 0, 1, 0, x)


@njit(forceinline=True, error_model="numpy")
def _observe(x, r, noise_std, rng, spare, obs, xm):
    # the measured state's observation (xm: scratch), clipped to the observation bounds
    for i in range(NX):
        xm[i] = x[i]
        if noise_std[i] != 0.0:
            xm[i] += noise_std[i] * rng_normal(rng, spare)
    for j in range(3):
        obs[j] = r[R_P + j] - xm[_POS[j]]
        obs[3 + j] = r[R_V + j] - xm[_VEL[j]]
        obs[12 + j] = xm[_POS[j]]
        obs[15 + j] = xm[_VEL[j]]
    obs[6] = xm[0]
    obs[7] = xm[2]
    obs[8] = (r[R_PSI] - xm[4] + math.pi) % (2.0 * math.pi) - math.pi
    obs[9] = xm[1]
    obs[10] = xm[3]
    obs[11] = xm[5]
    for j in range(NOBS):
        v = obs[j]
        obs[j] = OBS_BOUND if v > OBS_BOUND else (-OBS_BOUND if v < -OBS_BOUND else v)


@njit(nogil=True, error_model="numpy")
def env_observe(plant, s, k, dt, traj, tdata, ref_table, n_sub, noise_std, rng, spare, obs):
    """Write the observation of worlds ``s`` (N, NS) at steps ``k`` (N,) into ``obs`` (N, 18)."""
    x = np.empty(NX)
    xm = np.empty(NX)
    r = np.empty(NREF)
    b = np.empty(NS)
    for w in range(s.shape[0]):
        for i in range(NS):
            b[i] = s[w, i]
        _true_state(plant, b, x)
        ref_eval(traj, tdata, ref_table, k[w] // n_sub, k[w] * dt, r)
        _observe(x, r, noise_std, rng[w], spare[w], obs[w], xm)


@njit(nogil=True, error_model="numpy")
def env_step(plant, physical, mode, p_plant, eff, s, trig, actions, k, first, dist_scale, dprog,
             dtable, traj, tdata, ref_table, dt, n_sub, n_steps, rotor_reaction, noise_std,
             rng, spare, opts, w0, w1, live, obs, reward, terminated, truncated, err, flags):
    """Advance worlds ``w0 .. w1 − 1`` one environment step each (see the module doc).

    Parameters
    ----------
    plant : None or int
        :data:`quadbench._core.interface.PAPER` or ``PLANT_FULL``
        (:func:`quadbench._core.interface.plant_marker`;
        compiled per plant).
    physical : bool
        Physical actuators (rotor-speed limits).
    mode : int
        ``MODE_U`` (normalised U) or ``MODE_ATTITUDE`` (thrust, roll, pitch, yaw rate).
    p_plant, eff : ndarray
        Plant parameters (NP,) and rotor effectiveness (4,), shared.
    s : ndarray (N, NS)
        World states (paper plant: first 12 slots), advanced in place.
    trig : ndarray (N, 6)
        Paper plant: the RK4's sines and cosines of each world's angles, carried from step
        to step (:data:`quadbench._core.integrate.ANCHOR`), advanced in place.
    actions : ndarray (N, 4)
        Actions in [−1, 1] (clipped here). The environments refuse NaN and infinite ones
        before the call (:func:`actions_finite`); one that got here would make its world's
        state non-finite, a collapse (reward −100).
    k : ndarray (N,) int64
        Physics step of each world, advanced by ``n_sub``.
    first : ndarray (N,) bool
        First step of an episode (full plant: rotors start at their commands); cleared.
    dist_scale : ndarray (N, NDIST)
        Disturbance column multipliers per world.
    dprog, dtable : ndarray
        Disturbance program and table (:func:`quadbench.disturbances.dist_eval`).
    traj, tdata, ref_table : ndarray
        Reference program (:func:`quadbench.trajectories.ref_eval`); a table has one row
        per environment step.
    dt : float
        Physics step [s]; ``n_sub`` of them per environment step; ``n_steps`` per episode.
    rotor_reaction : bool
        Full plant: the yaw reaction of accelerating rotors.
    noise_std : ndarray (12,)
        Measurement noise standard deviations (paper state order).
    rng, spare : ndarray (N, 4) int64, (N, 1)
        Per-world noise generators (:func:`env_seed`).
    opts : ndarray (NOPT,)
        Collapse radius [m], grace time [s] and collapse angle [rad] slots are read.
    w0, w1 : int
        The worlds to step (threads split them).
    live : ndarray (N,) bool
        Worlds to step; the others (those about to be reset) are left as they are.
    obs, reward, terminated, truncated, err, flags : ndarray (N, …)
        Outputs: observation (float32), reward, collapse, end of episode without collapse,
        position error [m] and actuator flags of the step. The reward is finite: where the
        state, or the square of its position error, is not, the world has collapsed and its
        reward is the collapse penalty alone (−100).
    """
    ns = NX if plant is PAPER else NS
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(ns, 1)
    own = np.zeros(NB + NTRIG + 16 + 2 * NX + NREF)
    b = unmanaged(own)
    o = NB + NTRIG
    w2 = b[o:o + 4]
    ua = b[o + 4:o + 8]
    u = b[o + 8:o + 12]
    a = b[o + 12:o + 16]
    x = b[o + 16:o + 16 + NX]
    r = b[o + 16 + NX:o + 16 + NX + NREF]
    xm = b[o + 16 + NX + NREF:o + 16 + 2 * NX + NREF]
    for i in range(NP):
        b[P + i] = p_plant[i]
    for i in range(4):
        b[EF + i] = eff[i]
    kt = p_plant[P_KT]
    for w in range(w0, w1):
        if not live[w]:
            continue
        for i in range(ns):
            b[S + i] = s[w, i]
        if plant is PAPER:
            for i in range(6):
                b[NB + i] = trig[w, i]
        for i in range(9):
            b[DS + i] = dist_scale[w, i]
        for i in range(4):
            v = actions[w, i]
            a[i] = 1.0 if v > 1.0 else (-1.0 if v < -1.0 else v)
        f = 0
        for j in range(n_sub):
            if j == 0 or mode == MODE_ATTITUDE:
                _true_state(plant, b, x)
                _command(mode, a, x, p_plant, u)
                f |= actuate_lane(plain(plant), 1, 0, b, u, p_plant, physical, eff, w2, ua,
                                   first[w] and j == 0)
            half_step_forces(b, plain(ns), 1, k[w] + j, dprog, dtable, dt, kt, True)
            if plant is PAPER:
                rk4_paper(1, b, dt, (k[w] + j) % ANCHOR == 0)
            else:
                rk4_full(1, b, rotor_reaction, dt)
        first[w] = False
        k[w] += n_sub
        for i in range(ns):
            s[w, i] = b[S + i]
        if plant is PAPER:
            for i in range(6):
                trig[w, i] = b[NB + i]
        _true_state(plant, b, x)
        t = k[w] * dt
        ref_eval(traj, tdata, ref_table, k[w] // n_sub, t, r)
        ex = r[R_P] - x[X_X]
        ey = r[R_P + 1] - x[X_Y]
        ez = r[R_P + 2] - x[X_Z]
        e = math.sqrt(ex * ex + ey * ey + ez * ez)
        finite = True
        for i in range(ns):
            if not math.isfinite(b[S + i]):
                finite = False
        for i in range(NX):
            if not math.isfinite(x[i]):
                finite = False
        epsi = (r[R_PSI] - x[4] + math.pi) % (2.0 * math.pi) - math.pi
        rew = -(e * e + 0.1 * epsi * epsi
                + 1e-3 * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3]))
        # a NaN or infinite state (or an error whose square overflows) has no tracking
        # reward: it is a collapse, scored by the penalty alone, never NaN
        sane = finite and math.isfinite(rew)
        collapsed = (not sane or max(abs(x[0]), abs(x[2])) >= opts[O_COLLAPSE_TILT]
                     or (t >= opts[O_COLLAPSE_GRACE] and e > opts[O_COLLAPSE_RADIUS]))
        if not sane:
            rew = -COLLAPSE_PENALTY
        elif collapsed:
            rew -= COLLAPSE_PENALTY
        if not finite:
            for j in range(NOBS):
                obs[w, j] = 0.0
        else:
            _observe(x, r, noise_std, rng[w], spare[w], obs[w], xm)
        reward[w] = rew
        terminated[w] = collapsed
        truncated[w] = k[w] >= n_steps and not collapsed
        err[w] = e
        flags[w] = f
    own[0] = own[0]


def reset_state(plant: int, x0: np.ndarray, s: np.ndarray) -> None:
    """Write the world state ``s`` (NS,) for the paper-order initial state ``x0`` (12,)."""
    s[:] = 0.0
    if plant == PLANT_FULL:
        paper_to_state_lane(x0, s, 0, 1, 0)
    else:
        s[:NX] = x0
