"""The compiled simulation loop: fixed-step RK4, zero-order-hold control, streaming metrics.

Everything here is scalar code over flat float64 arrays so that Numba compiles it (and
caches it on disk); with ``NUMBA_DISABLE_JIT=1`` the same code runs as plain Python and
gives the same numbers. Inputs that depend on time only (reference, disturbance force,
torque and wind) arrive pre-sampled: the reference at every step ``k·dt``, disturbances
at every half step ``k·dt/2`` as the RK4 stages need.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._nrt import unmanaged
from .control.allocation import wrap_angle
from .control.cascade import NMEM
from .control.dispatch import NWORK, control_step
from .dynamics.mixer import FLAG_NONPHYSICAL, FLAG_SATURATED, actuate
from .dynamics.paper import paper_rhs
from .dynamics.rigid_body import full_rhs, paper_to_state, state_to_paper
from .layout import NAUX, NS, NU, NX, R_P, R_PSI
from .metrics import (
    M_ANGLE_MAX,
    M_EFFORT,
    M_IAE,
    M_ITAE,
    M_LAST_OUT,
    M_MAX,
    M_N,
    M_NONPHYS,
    M_PEAK_ONSET,
    M_POS_MAX,
    M_SAT,
    M_SSE,
    M_SSE_N,
    M_SUMSQ,
    M_T_END,
    M_TC,
    M_TV,
    M_U1_NEG,
    NMET,
    O_BAND,
    O_COLLAPSE_GRACE,
    O_COLLAPSE_RADIUS,
    O_COLLAPSE_TILT,
    O_ONSET,
    O_ROTOR_REACTION,
    O_SSE_START,
)
from .params import P_KT, P_TAUM
from .rng import rng_init, rng_normal

__all__ = ["PLANT_FULL", "PLANT_PAPER", "ST_COLLAPSED", "ST_DIVERGED", "ST_OK", "run_batch",
           "run_one", "step_plant"]

PLANT_PAPER = 0
PLANT_FULL = 1

ST_OK = 0
ST_COLLAPSED = 1
ST_DIVERGED = 2

# length of the engine's scratch buffer (see _run_impl)
_NBUF = NMET + 6 * NS + 2 * NX + 3 * NU + 8 + NAUX + NWORK + NMEM + 18 + 1

@njit(cache=True, inline="always", error_model="numpy")
def _rhs(plant, s, u_act, omega_r, w_cmd, f, p, eff, rotor_reaction, out):
    if plant == PLANT_PAPER:
        paper_rhs(s, u_act[0], u_act[1], u_act[2], u_act[3], omega_r, f[0], f[1], f[2], f[3],
                  f[4], f[5], p, out)
    else:
        full_rhs(s, w_cmd, f[0], f[1], f[2], f[3], f[4], f[5], p, eff, rotor_reaction, out)


@njit(cache=True, inline="always", error_model="numpy")
def _rk4(plant, s, stmp, k1, k2, k3, k4, u_act, omega_r, w_cmd, f0, f1, f2, p, eff,
         rotor_reaction, dt, ns):
    # one RK4 step of the first ``ns`` slots of ``s``; U, Ωr and rotor commands are held
    h = 0.5 * dt
    _rhs(plant, s, u_act, omega_r, w_cmd, f0, p, eff, rotor_reaction, k1)
    for i in range(ns):
        stmp[i] = s[i] + h * k1[i]
    _rhs(plant, stmp, u_act, omega_r, w_cmd, f1, p, eff, rotor_reaction, k2)
    for i in range(ns):
        stmp[i] = s[i] + h * k2[i]
    _rhs(plant, stmp, u_act, omega_r, w_cmd, f1, p, eff, rotor_reaction, k3)
    for i in range(ns):
        stmp[i] = s[i] + dt * k3[i]
    _rhs(plant, stmp, u_act, omega_r, w_cmd, f2, p, eff, rotor_reaction, k4)
    dt6 = dt / 6.0
    for i in range(ns):
        s[i] += dt6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    if plant == PLANT_FULL:
        qn = math.sqrt(s[6] * s[6] + s[7] * s[7] + s[8] * s[8] + s[9] * s[9])
        if qn > 0.0:
            for i in range(6, 10):
                s[i] /= qn


@njit(cache=True, inline="always", error_model="numpy")
def _load_dist(dist, row, scale, kt, f):
    # Force [N] (wind acts through drag: -kt (v - v_wind) = -kt v + kt v_wind) and torque.
    f[0] = scale[0] * dist[row, 0] + kt * scale[6] * dist[row, 6]
    f[1] = scale[1] * dist[row, 1] + kt * scale[7] * dist[row, 7]
    f[2] = scale[2] * dist[row, 2] + kt * scale[8] * dist[row, 8]
    f[3] = scale[3] * dist[row, 3]
    f[4] = scale[4] * dist[row, 4]
    f[5] = scale[5] * dist[row, 5]


@njit(cache=True, inline="always", error_model="numpy")
def _take(buf, o, n):
    # the next ``n`` slots of a scratch buffer, and the offset after them
    return buf[o:o + n], o + n


@njit(cache=True, inline="always", error_model="numpy")
def _finite(x, n):
    # One test on the sum: a NaN or infinity anywhere makes the sum non-finite.
    total = 0.0
    for i in range(n):
        total += x[i]
    return math.isfinite(total)


@njit(cache=True, inline="always", error_model="numpy")
def _run_impl(plant, physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist, dist_scale,
              noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
              log_every, log_t, log_x, log_s, log_u, log_aux):
    # The loop body, inlined into one compiled function per plant so that the branches on
    # ``plant`` fold away: with both plants live the paper path ran ~30 % slower.
    # Metrics accumulate in a local slice and are copied out at the end. All scratch
    # arrays are unmanaged views (see ``_nrt``: no atomic reference counts in the loop) of
    # one owned buffer; the arguments are held by the caller, so views of them are safe.
    own = np.zeros(_NBUF)
    buf = unmanaged(own)
    a, o = _take(buf, 0, NMET)
    s, o = _take(buf, o, NS)
    stmp, o = _take(buf, o, NS)
    k1, o = _take(buf, o, NS)
    k2, o = _take(buf, o, NS)
    k3, o = _take(buf, o, NS)
    k4, o = _take(buf, o, NS)
    xt_full, o = _take(buf, o, NX)
    xm, o = _take(buf, o, NX)
    u_cmd, o = _take(buf, o, NU)
    u_prev, o = _take(buf, o, NU)
    u_act, o = _take(buf, o, NU)
    w2, o = _take(buf, o, 4)
    w_cmd, o = _take(buf, o, 4)
    aux, o = _take(buf, o, NAUX)
    work, o = _take(buf, o, NWORK)
    mem, o = _take(buf, o, NMEM)
    f0, o = _take(buf, o, 6)
    f1, o = _take(buf, o, 6)
    f2, o = _take(buf, o, 6)
    spare, o = _take(buf, o, 1)
    a[M_LAST_OUT] = -1.0
    rng_own = np.zeros(4, dtype=np.int64)
    rng_state = unmanaged(rng_own)
    p_plant = unmanaged(p_plant)
    eff = unmanaged(eff)
    gains = unmanaged(gains)
    p_ctrl = unmanaged(p_ctrl)
    ref = unmanaged(ref)
    dist = unmanaged(dist)
    dist_scale = unmanaged(dist_scale)
    noise_std = unmanaged(noise_std)
    opts = unmanaged(opts)
    kt = p_plant[P_KT]
    rng_init(seed, rng_state)
    noisy = False
    for i in range(NX):
        if noise_std[i] != 0.0:
            noisy = True
    ns = NX
    # the true state in paper order: the plant state itself, or its Euler conversion
    xt = s if plant == PLANT_PAPER else xt_full
    if plant == PLANT_PAPER:
        for i in range(NX):
            s[i] = x0[i]
    else:
        ns = NS
        paper_to_state(x0, s)
    rotor_reaction = opts[O_ROTOR_REACTION] != 0.0
    radius = opts[O_COLLAPSE_RADIUS]
    max_tilt = opts[O_COLLAPSE_TILT]
    grace = opts[O_COLLAPSE_GRACE]
    onset = opts[O_ONSET]
    band = opts[O_BAND]
    sse_start = opts[O_SSE_START]
    tc = dt * ctrl_every
    countdown = 0  # steps until the next control instant (avoids an integer modulo)
    omega_r = 0.0
    status = ST_OK
    stop = n_steps
    li = 0
    c = 0
    n_log = log_t.shape[0]
    for k in range(n_steps + 1):
        t = k * dt
        if countdown == 0 or k == n_steps:
            countdown = ctrl_every
            if plant == PLANT_FULL:
                state_to_paper(s, xt)
            if not _finite(s, ns) or (plant == PLANT_FULL and not _finite(xt, NX)):
                status = ST_DIVERGED
                stop = k
                break
            r = ref[k]
            ex = r[R_P] - xt[8]
            ey = r[R_P + 1] - xt[10]
            ez = r[R_P + 2] - xt[6]
            en = math.sqrt(ex * ex + ey * ey + ez * ez)
            if abs(xt[0]) >= max_tilt or abs(xt[2]) >= max_tilt or (t >= grace and en > radius):
                status = ST_COLLAPSED
                stop = k
                break
            if k == n_steps:
                break
            for i in range(NX):
                xm[i] = xt[i]
            if noisy:
                for i in range(NX):
                    if noise_std[i] != 0.0:
                        xm[i] += noise_std[i] * rng_normal(rng_state, spare)
            control_step(cid, t, xm, r, gains, p_ctrl, mem, tc, u_cmd, aux, work)
            flags = actuate(u_cmd, p_plant, physical, eff, w2, u_act)
            omega_r = (math.sqrt(max(w2[0], 0.0)) - math.sqrt(max(w2[1], 0.0))
                       + math.sqrt(max(w2[2], 0.0)) - math.sqrt(max(w2[3], 0.0)))
            if plant == PLANT_FULL:
                for i in range(4):
                    w_cmd[i] = math.copysign(math.sqrt(abs(w2[i])), w2[i])
                if k == 0 or p_plant[P_TAUM] == 0.0:
                    # start on the commanded speeds; tau_m = 0 means algebraic motors
                    for i in range(4):
                        s[13 + i] = w_cmd[i]
            # streaming metrics over the control steps: plain sums here, the factors
            # Tc (integrals) are applied once in metrics.finalize
            epsi = wrap_angle(r[R_PSI] - xt[4])
            a[M_N] += 1.0
            late = t >= sse_start
            if late:
                a[M_SSE_N] += 1.0
            for j in range(4):
                if j == 0:
                    e = ex
                elif j == 1:
                    e = ey
                elif j == 2:
                    e = ez
                else:
                    e = epsi
                ae = abs(e)
                a[M_SUMSQ + j] += e * e
                a[M_IAE + j] += ae
                a[M_ITAE + j] += t * ae
                if ae > a[M_MAX + j]:
                    a[M_MAX + j] = ae
                if late:
                    a[M_SSE + j] += ae
                a[M_EFFORT + j] += u_cmd[j] * u_cmd[j]
                if c > 0:
                    a[M_TV + j] += abs(u_cmd[j] - u_prev[j])
                u_prev[j] = u_cmd[j]
            if en > a[M_POS_MAX]:
                a[M_POS_MAX] = en
            if t >= onset:
                if en > a[M_PEAK_ONSET]:
                    a[M_PEAK_ONSET] = en
                if en > band:
                    a[M_LAST_OUT] = t
            ang = max(abs(xt[0]), abs(xt[2]))
            if ang > a[M_ANGLE_MAX]:
                a[M_ANGLE_MAX] = ang
            if flags & FLAG_SATURATED:
                a[M_SAT] += 1.0
            if flags & FLAG_NONPHYSICAL:
                a[M_NONPHYS] += 1.0
            if u_cmd[0] < 0.0:
                a[M_U1_NEG] += 1.0
            if log_every > 0 and c % log_every == 0 and li < n_log:
                log_t[li] = t
                for i in range(NX):
                    log_x[li, i] = xt[i]
                for i in range(ns):
                    log_s[li, i] = s[i]
                for i in range(NU):
                    log_u[li, i] = u_cmd[i]
                for i in range(NAUX):
                    log_aux[li, i] = aux[i]
                li += 1
            c += 1
        countdown -= 1
        # RK4 over one step; U, Ωr and rotor commands are held (zero-order hold)
        # f0 is the previous step's f2 (the same half-step row) after the first step
        row = 2 * k
        if k == 0:
            _load_dist(dist, row, dist_scale, kt, f0)
        else:
            for i in range(6):
                f0[i] = f2[i]
        _load_dist(dist, row + 1, dist_scale, kt, f1)
        _load_dist(dist, row + 2, dist_scale, kt, f2)
        _rk4(plant, s, stmp, k1, k2, k3, k4, u_act, omega_r, w_cmd, f0, f1, f2, p_plant, eff,
             rotor_reaction, dt, ns)
    a[M_T_END] = stop * dt
    a[M_TC] = tc
    for i in range(NMET):
        acc[i] = a[i]
    # the owners are used here, after every use of their views, so they outlive them
    own[0] = own[0]
    rng_own[0] = rng_own[0]
    return status, stop



@njit(cache=True, nogil=True, error_model="numpy")
def _run_paper(physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist, dist_scale,
               noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
               log_every, log_t, log_x, log_s, log_u, log_aux):
    return _run_impl(PLANT_PAPER, physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist,
                     dist_scale, noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
                     log_every, log_t, log_x, log_s, log_u, log_aux)


@njit(cache=True, nogil=True, error_model="numpy")
def _run_full(physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist, dist_scale,
              noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
              log_every, log_t, log_x, log_s, log_u, log_aux):
    return _run_impl(PLANT_FULL, physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist,
                     dist_scale, noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
                     log_every, log_t, log_x, log_s, log_u, log_aux)


@njit(cache=True, nogil=True, error_model="numpy")
def run_one(plant, physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist, dist_scale,
            noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
            log_every, log_t, log_x, log_s, log_u, log_aux):
    """Simulate one run; return ``(status, stop_step)``. Never raises on divergence.

    Parameters
    ----------
    plant : int
        ``PLANT_PAPER`` (12-state model, SPEC §1) or ``PLANT_FULL`` (SPEC §2).
    physical : bool
        Physical actuators (rotor-speed clipping) instead of ideal ones.
    p_plant, p_ctrl : ndarray (NP,)
        Plant parameters and the controller's model of them.
    eff : ndarray (4,)
        Rotor effectiveness (1 = healthy).
    cid : int
        Controller id; ``gains`` its gains array.
    x0 : ndarray (12,)
        Initial paper-order state.
    ref : ndarray (>= n_steps + 1, NREF)
        Reference rows at ``k·dt``.
    dist : ndarray (2 n_steps + 1, NDIST)
        Disturbance rows at ``k·dt/2`` (force W [N], torque B [N·m], wind W [m/s]).
    dist_scale : ndarray (NDIST,)
        Per-column multiplier of ``dist``.
    noise_std : ndarray (12,)
        Standard deviation of white measurement noise per state, seeded by ``seed``.
    dt : float
        Integration step [s]; control period is ``ctrl_every · dt``.
    n_steps : int
        Number of integration steps.
    opts : ndarray (NOPT,)
        Collapse radius [m], grace time [s], onset [s], recovery band [m],
        rotor-reaction flag, start of the steady-state window [s], collapse angle [rad].
    acc : ndarray (NMET,)
        Metric accumulators, overwritten.
    log_every : int
        Log every ``log_every``-th control step into ``log_*`` while rows remain.
    """
    if plant == PLANT_PAPER:
        return _run_paper(physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist, dist_scale,
                          noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
                          log_every, log_t, log_x, log_s, log_u, log_aux)
    return _run_full(physical, p_plant, eff, cid, gains, p_ctrl, x0, ref, dist, dist_scale,
                     noise_std, seed, dt, n_steps, ctrl_every, opts, acc,
                     log_every, log_t, log_x, log_s, log_u, log_aux)

@njit(cache=True, nogil=True, error_model="numpy")
def step_plant(plant, physical, p_plant, eff, s, u_cmd, dist, row0, dist_scale, dt, n_sub,
               rotor_reaction, first, work):
    """Advance the plant ``n_sub`` RK4 steps with ``u_cmd`` held; return actuator flags.

    The single-step counterpart of :func:`run_one` for Python-side controllers (the
    Gymnasium environment, user callbacks): same mixer, same right-hand sides, same
    disturbance rows (``dist`` row ``row0`` is the first step's start).

    Parameters
    ----------
    s : ndarray (NS,)
        Plant state (paper: first 12 slots), advanced in place.
    u_cmd : ndarray (4,)
        Commanded U [N, N, N, N·m].
    first : bool
        First call of a run: rotor speeds of the full plant start at the commanded ones.
    work : ndarray (>= 5 NS + 30,)
        Scratch space.
    """
    stmp, o = _take(work, 0, NS)
    k1, o = _take(work, o, NS)
    k2, o = _take(work, o, NS)
    k3, o = _take(work, o, NS)
    k4, o = _take(work, o, NS)
    u_act, o = _take(work, o, 4)
    w2, o = _take(work, o, 4)
    w_cmd, o = _take(work, o, 4)
    f0, o = _take(work, o, 6)
    f1, o = _take(work, o, 6)
    f2, o = _take(work, o, 6)
    flags = actuate(u_cmd, p_plant, physical, eff, w2, u_act)
    omega_r = (math.sqrt(max(w2[0], 0.0)) - math.sqrt(max(w2[1], 0.0))
               + math.sqrt(max(w2[2], 0.0)) - math.sqrt(max(w2[3], 0.0)))
    ns = NX
    if plant == PLANT_FULL:
        ns = NS
        for i in range(4):
            w_cmd[i] = math.copysign(math.sqrt(abs(w2[i])), w2[i])
        if first or p_plant[P_TAUM] == 0.0:
            for i in range(4):
                s[13 + i] = w_cmd[i]
    kt = p_plant[P_KT]
    for j in range(n_sub):
        row = row0 + 2 * j
        _load_dist(dist, row, dist_scale, kt, f0)
        _load_dist(dist, row + 1, dist_scale, kt, f1)
        _load_dist(dist, row + 2, dist_scale, kt, f2)
        _rk4(plant, s, stmp, k1, k2, k3, k4, u_act, omega_r, w_cmd, f0, f1, f2, p_plant, eff,
             rotor_reaction, dt, ns)
    return flags


@njit(cache=True, parallel=True, error_model="numpy")
def run_batch(plants, physicals, p_plant, eff, cids, gains, p_ctrl, x0, ref, dist, dist_scale,
              noise_std, seeds, dt, n_steps, ctrl_every, opts, acc, status, stop):
    """Run ``N`` simulations in parallel (``prange``) sharing reference and disturbance.

    Per-run inputs are the leading dimension ``N`` of ``plants, physicals, p_plant, eff,
    cids, gains, p_ctrl, x0, dist_scale, noise_std, seeds``; outputs ``acc (N, NMET)``,
    ``status (N,)`` and ``stop (N,)``. No logs are kept.
    """
    n = cids.shape[0]
    for i in prange(n):
        lt = np.zeros(0)
        lx = np.zeros((0, NX))
        ls = np.zeros((0, NS))
        lu = np.zeros((0, NU))
        la = np.zeros((0, NAUX))
        st, sp = run_one(plants[i], physicals[i], p_plant[i], eff[i], cids[i], gains[i],
                         p_ctrl[i], x0[i], ref, dist, dist_scale[i], noise_std[i], seeds[i],
                         dt, n_steps, ctrl_every, opts, acc[i], 0, lt, lx, ls, lu, la)
        status[i] = st
        stop[i] = sp

