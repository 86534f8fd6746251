"""The compiled simulation loop: fixed-step RK4, zero-order-hold control, streaming metrics.

One loop body, :func:`run_impl`, simulates a *group* of ``L`` runs ("lanes") that share a
controller, a plant, a time grid, a reference and a disturbance program, and differ in
initial state, gains, the controller's model, disturbance scale, noise and seed. The
plant state of the group is stored structure-of-arrays (slot ``i`` of lane ``l`` at
``b[offset + i·L + l]``), and so are the commands, errors and metric accumulators of the
control section. The RK4 stages, the paper plant's mixer and the streaming metrics are
each one straight-line loop over the lanes, which LLVM's loop vectoriser turns into SIMD
code: they read and write through :func:`quadbench._jit.nrt.ld` / ``st`` (no index
wraparound), read shared parameters once before the loop, and use selects, not branches
(a rare per-lane case, such as a stage angle that moved too far for the series, is
redone after the loop). The checks, the measurement and the control law run lane by
lane. With ``L = 1`` the same body is the single-run engine, and because every lane
performs exactly the operations a single run performs, a batch row equals the single run
bit for bit.

:mod:`quadbench._core.kernels` compiles ``run_impl`` once per plant and lane count into a small
generated entry module (cached on disk, keyed by the source of the kernels). The
controller law is not compiled into it: it is called through its address (see
:mod:`quadbench._core.lawcall`), so each controller compiles on its own.

Everything here is scalar code over flat float64 arrays; with ``NUMBA_DISABLE_JIT=1`` the
same code runs as plain Python and gives the same numbers. Inputs that depend on time only
are evaluated in the loop: the reference at each control instant (``ref_eval``, or a row of
a table for a user's own trajectory), disturbances at each RK4 half step (``dist_eval``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally, njit

from .._jit.kmath import sqrt
from .._jit.nrt import ld, st, unmanaged
from .._jit.plain import plain
from .._jit.rng import rng_init, rng_normal
from ..control.allocation import wrap_angle, wrap_angle_ok
from ..control.contract import NMEM, NWORK
from ..dynamics.mixer import FLAG_NONPHYSICAL, FLAG_SATURATED
from ..dynamics.rigid_body import (
    paper_to_state_lane,
    state_to_paper_lane,
)
from ..layout import (
    NAUX,
    NDIST,
    NREF,
    NS,
    NU,
    NX,
    R_P,
    R_PSI,
    R_V,
    U_RES,
    X_PHI,
    X_PSI,
    X_THETA,
    X_X,
    X_Y,
    X_Z,
)
from ..metrics import (
    M_ANGLE_MAX,
    M_EFFORT,
    M_EFFORT_HOVER,
    M_IAE,
    M_ITAE,
    M_LAST_OUT,
    M_MAX,
    M_N,
    M_NONPHYS,
    M_PEAK_ONSET,
    M_POS_MAX,
    M_POS_MAX_SETTLED,
    M_SAT,
    M_SSE,
    M_SSE_ALONG,
    M_SSE_CROSS,
    M_SSE_H,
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
    O_COPY_REF,
    O_ONSET,
    O_ROTOR_REACTION,
    O_SSE_START,
    O_WEIGHT,
    PATH_FRAME_MIN_SPEED,
)
from ..params import NP, P_INV_KF, P_INV_KM, P_KF, P_KM, P_KT, P_WMAX, P_WMIN
from ..trajectories import ref_eval
from .integrate import (
    ANCHOR,
    NTRIG,
    actuate_lane,
    blocks,
    half_step_forces,
    rk4_full,
    rk4_paper,
)
from .interface import PAPER
from .lanepass import lane_block_size, lane_rows
from .lawcall import call_lanes, call_law

__all__ = ["ST_COLLAPSED", "ST_DIVERGED", "ST_LAW_ERROR", "ST_OK", "halt", "run_impl"]

E_X, E_Y, E_Z, E_PSI, E_NORM, E_TILT = range(6)
"""Rows of the control block's error block: position and yaw errors [m, rad], ‖e_pos‖ [m],
max(|φ|, |θ|) [rad]."""
NE = 6

ST_OK = 0
ST_COLLAPSED = 1
ST_DIVERGED = 2
ST_LAW_ERROR = 3







@njit(forceinline=True, error_model="numpy")
def _finite_lane(b, so, ns, L, l):
    # One test on the sum: a NaN or infinity anywhere makes the sum non-finite.
    total = 0.0
    for i in range(ns):
        total += ld(b, so + i * L + l)
    return math.isfinite(total)




















@njit(forceinline=True, error_model="numpy")
def _control_rows(L):
    # rows of the control block after the lane buffer and the RK4's trig rows (each L
    # wide): position and yaw errors ex, ey, ez, eψ, ‖e_pos‖, max(|φ|, |θ|), GO (1.0: the
    # lane was controlled this instant), saturated and non-physical flags (1.0 or 0.0),
    # the previous command (4 rows), the command (4 rows), the metric accumulators (NMET
    # rows), then the laws' output vectors (L × NU, run-major: each law writes a vector;
    # copied into the command rows, as a pass over lanes that reads with a stride does not
    # vectorise), a flag row (1.0: the measurement pass did the lane's checks, see
    # _measure_lanes). Returns the offsets from the start of the block and its length.
    E = 0
    GO = E + NE * L
    SAT = GO + L
    NPH = SAT + L
    UP = NPH + L
    UC = UP + NU * L
    MET = UC + NU * L
    OUT = MET + NMET * L
    FL = OUT + NU * L
    return E, GO, SAT, NPH, UP, UC, MET, OUT, FL, FL + L


@njit(forceinline=True, error_model="numpy")
def _mix_paper_lanes(L, b, U, C, p, physical, eff):
    # the mixer of every lane controlled at this instant (paper plant), one straight-line
    # pass (SIMD): the same arithmetic as dynamics.mixer.actuate and omega_residual, with
    # selects for the clips and the flags; other lanes keep their held inputs
    E, GO, SAT, NPH, UP, UC, MET, OUT, FL, NC = _control_rows(L)
    E, GO, SAT, NPH, UP, UC, MET = E + C, GO + C, SAT + C, NPH + C, UP + C, UC + C, MET + C
    kf = p[P_KF]
    km = p[P_KM]
    ikf = p[P_INV_KF]
    ikm = p[P_INV_KM]
    lo = p[P_WMIN] * p[P_WMIN]
    hi = p[P_WMAX] * p[P_WMAX]
    e0, e1, e2, e3 = eff[0], eff[1], eff[2], eff[3]
    healthy = e0 == 1.0 and e1 == 1.0 and e2 == 1.0 and e3 == 1.0
    for l in range(L):
        go = ld(b, GO + l) != 0.0
        u1 = ld(b, UC + l)
        u2 = ld(b, UC + L + l)
        u3 = ld(b, UC + 2 * L + l)
        u4 = ld(b, UC + 3 * L + l)
        a = u1 * (0.25 * ikf)
        bb = u2 * (0.5 * ikf)
        c = u3 * (0.5 * ikf)
        d = u4 * (0.25 * ikm)
        w0 = a + c - d
        w1 = a - bb + d
        w2 = a - c - d
        w3 = a + bb + d
        # both settings computed, one selected: no branch in the loop
        sat = physical & ((w0 < lo) | (w0 > hi) | (w1 < lo) | (w1 > hi) | (w2 < lo)
                          | (w2 > hi) | (w3 < lo) | (w3 > hi))
        nph = (not physical) & ((u1 < 0.0) | (w0 < 0.0) | (w1 < 0.0) | (w2 < 0.0)
                                | (w3 < 0.0))
        w0 = w0 if not physical else (lo if w0 < lo else (hi if w0 > hi else w0))
        w1 = w1 if not physical else (lo if w1 < lo else (hi if w1 > hi else w1))
        w2 = w2 if not physical else (lo if w2 < lo else (hi if w2 > hi else w2))
        w3 = w3 if not physical else (lo if w3 < lo else (hi if w3 > hi else w3))
        f0 = e0 * w0
        f1 = e1 * w1
        f2 = e2 * w2
        f3 = e3 * w3
        keep = healthy & (not sat)  # U passes unchanged: no round-off from the round trip
        o1 = u1 if keep else kf * (f0 + f1 + f2 + f3)
        o2 = u2 if keep else kf * (f3 - f1)
        o3 = u3 if keep else kf * (f0 - f2)
        o4 = u4 if keep else km * (-f0 + f1 - f2 + f3)
        om = (math.sqrt(max(w0, 0.0)) - math.sqrt(max(w1, 0.0))
              + math.sqrt(max(w2, 0.0)) - math.sqrt(max(w3, 0.0)))
        st(b, U + l, o1 if go else ld(b, U + l))
        st(b, U + L + l, o2 if go else ld(b, U + L + l))
        st(b, U + 2 * L + l, o3 if go else ld(b, U + 2 * L + l))
        st(b, U + 3 * L + l, o4 if go else ld(b, U + 3 * L + l))
        st(b, U + U_RES * L + l, om if go else ld(b, U + U_RES * L + l))
        st(b, SAT + l, 1.0 if sat else 0.0)
        st(b, NPH + l, 1.0 if nph else 0.0)


@njit(forceinline=True, error_model="numpy")
def _add(b, i, v, go):
    # accumulator i += v on a controlled lane
    old = ld(b, i)
    st(b, i, old + v if go else old)


@njit(forceinline=True, error_model="numpy")
def _raise(b, i, v, go):
    # accumulator i = max(i, v) on a controlled lane (a NaN never replaces it)
    old = ld(b, i)
    st(b, i, v if go & (v > old) else old)


@njit(forceinline=True, error_model="numpy")
def _path_frame(r):
    # the unit tangent (t̂x, t̂y) of the reference's horizontal velocity (world frame), the
    # x axis where it hovers (docs/model.md §8.1: sse_along, sse_cross); once per control
    # instant, shared by the lanes
    vx = r[R_V]
    vy = r[R_V + 1]
    vh = sqrt(vx * vx + vy * vy)
    if vh < PATH_FRAME_MIN_SPEED:
        return 1.0, 0.0
    return vx / vh, vy / vh


@njit(forceinline=True, error_model="numpy")
def _metrics_lanes(L, b, C, t, c, opts, tx, ty):
    # streaming metrics of one control step of every controlled lane, one straight-line
    # pass (SIMD): plain sums here, the factors Tc (integrals) are applied once in
    # metrics.finalize. (tx, ty): the reference's path frame (_path_frame)
    E, GO, SAT, NPH, UP, UC, MET, OUT, FL, NC = _control_rows(L)
    E, GO, SAT, NPH, UP, UC, MET = E + C, GO + C, SAT + C, NPH + C, UP + C, UC + C, MET + C
    late = t >= opts[O_SSE_START]
    after = t >= opts[O_ONSET]
    settled = t >= opts[O_COLLAPSE_GRACE]
    band = opts[O_BAND]
    weight = opts[O_WEIGHT]
    for l in range(L):
        go = ld(b, GO + l) != 0.0
        _add(b, MET + M_N * L + l, 1.0, go)
        for j in range(4):
            e = ld(b, E + j * L + l)
            ae = abs(e)
            _add(b, MET + (M_SUMSQ + j) * L + l, e * e, go)
            _add(b, MET + (M_IAE + j) * L + l, ae, go)
            _add(b, MET + (M_ITAE + j) * L + l, t * ae, go)
            _raise(b, MET + (M_MAX + j) * L + l, ae, go)
            u = ld(b, UC + j * L + l)
            _add(b, MET + (M_EFFORT + j) * L + l, u * u, go)
            up = ld(b, UP + j * L + l)
            _add(b, MET + (M_TV + j) * L + l, abs(u - up), go & (c > 0))
            st(b, UP + j * L + l, u if go else up)
        en = ld(b, E + E_NORM * L + l)
        _raise(b, MET + M_POS_MAX * L + l, en, go)
        _raise(b, MET + M_POS_MAX_SETTLED * L + l, en, go & settled)
        _raise(b, MET + M_PEAK_ONSET * L + l, en, go & after)
        dw = ld(b, UC + l) - weight  # U1 − m g (plant)
        _add(b, MET + M_EFFORT_HOVER * L + l, dw * dw, go)
        old = ld(b, MET + M_LAST_OUT * L + l)
        st(b, MET + M_LAST_OUT * L + l, t if go & after & (en > band) else old)
        _raise(b, MET + M_ANGLE_MAX * L + l, ld(b, E + E_TILT * L + l), go)
        _add(b, MET + M_SAT * L + l, 1.0, go & (ld(b, SAT + l) != 0.0))
        _add(b, MET + M_NONPHYS * L + l, 1.0, go & (ld(b, NPH + l) != 0.0))
        _add(b, MET + M_U1_NEG * L + l, 1.0, go & (ld(b, UC + l) < 0.0))
    if late:
        # the steady-state window (the final 10 %): t is the same for every lane, so this
        # branch leaves the lanes' straight-line pass whole and the sums are only paid there
        for l in range(L):
            go = ld(b, GO + l) != 0.0
            _add(b, MET + M_SSE_N * L + l, 1.0, go)
            for j in range(4):
                _add(b, MET + (M_SSE + j) * L + l, abs(ld(b, E + j * L + l)), go)
            # the horizontal error: its norm, and along t̂ and its left normal ẑ × t̂
            ex = ld(b, E + E_X * L + l)
            ey = ld(b, E + E_Y * L + l)
            _add(b, MET + M_SSE_H * L + l, sqrt(ex * ex + ey * ey), go)
            _add(b, MET + M_SSE_ALONG * L + l, ex * tx + ey * ty, go)
            _add(b, MET + M_SSE_CROSS * L + l, ey * tx - ex * ty, go)


@njit(forceinline=True, error_model="numpy")
def _measure_lanes(L, b, C, LXM, r, t, k, n_steps, opts):
    # the paper plant's checks and measurement of every lane in one straight-line pass
    # (SIMD): position errors and their norm, the collapse and divergence tests, the
    # measured state (the state itself) into the XM rows. The flag row says where that
    # was all: a finite, standing state with a yaw error that needs no wrap, not the last
    # step. Other lanes (and noisy ones) are done by _measure_lane.
    E, GO, SAT, NPH, UP, UC, MET, OUT, FL, NC = _control_rows(L)
    E, FL = E + C, FL + C
    late = t >= opts[O_COLLAPSE_GRACE]
    tilt = opts[O_COLLAPSE_TILT]
    radius = opts[O_COLLAPSE_RADIUS]
    last = k == n_steps
    for l in range(L):
        total = 0.0  # the order of _finite_lane
        for i in range(NX):
            v = ld(b, i * L + l)
            total += v
            st(b, LXM + i * L + l, v)
        phi = ld(b, X_PHI * L + l)
        theta = ld(b, X_THETA * L + l)
        ex = r[R_P] - ld(b, X_X * L + l)
        ey = r[R_P + 1] - ld(b, X_Y * L + l)
        ez = r[R_P + 2] - ld(b, X_Z * L + l)
        en = sqrt(ex * ex + ey * ey + ez * ez)
        e_psi, wrapped = wrap_angle_ok(r[R_PSI] - ld(b, X_PSI * L + l))
        finite = (total - total) == 0.0  # false for ±inf and NaN
        stands = (abs(phi) < tilt) & (abs(theta) < tilt) & ((not late) | (en <= radius))
        st(b, E + E_X * L + l, ex)
        st(b, E + E_Y * L + l, ey)
        st(b, E + E_Z * L + l, ez)
        st(b, E + E_PSI * L + l, e_psi)
        st(b, E + E_NORM * L + l, en)
        st(b, E + E_TILT * L + l, max(abs(phi), abs(theta)))
        st(b, FL + l, 1.0 if finite & stands & wrapped & (not last) else 0.0)


@njit(forceinline=True, error_model="numpy")
def _measure_lane(plant, L, l, b, C, LXM, r, t, k, n_steps, opts, xt, xm, noisy, rng, spare,
                  noise_std, run, to_rows):
    # the checks and measurement of lane l (run ``run``) on their own (the full plant's
    # lanes, and those _measure_lanes left); row l of ``xt`` receives the paper-order
    # state, row l of ``xm`` the measurement, and the XM rows too if ``to_rows`` (a lane
    # pass reads them) and, in a batch, the error rows (a single run stores them after the
    # law, see _store_errors). Returns the lane's end (ST_OK: it goes on).
    ns = NX if plant is PAPER else NS
    xl = xt[l]
    if plant is not PAPER:
        state_to_paper_lane(b, 0, L, l, xl)
    else:
        for i in range(NX):
            st(xl, i, ld(b, i * L + l))
    ex = r[R_P] - xl[X_X]
    ey = r[R_P + 1] - xl[X_Y]
    ez = r[R_P + 2] - xl[X_Z]
    en = math.sqrt(ex * ex + ey * ey + ez * ez)
    end = ST_OK
    z = plain(0)  # plain arguments: _finite_lane compiles once for both calls
    if not _finite_lane(b, z, plain(ns), plain(L), l) or (plant is not PAPER and not _finite_lane(
            xl, z, plain(NX), plain(1), z)):
        end = ST_DIVERGED
    elif (abs(xl[X_PHI]) >= opts[O_COLLAPSE_TILT] or abs(xl[X_THETA]) >= opts[O_COLLAPSE_TILT]
          or (t >= opts[O_COLLAPSE_GRACE] and en > opts[O_COLLAPSE_RADIUS])):
        end = ST_COLLAPSED
    if end != ST_OK or k == n_steps:
        return end
    xml = xm[l]
    for i in range(NX):
        xml[i] = xl[i]
    if noisy[l] != 0:
        sp = spare[l]
        for i in range(NX):
            if noise_std[run, i] != 0.0:
                xml[i] += noise_std[run, i] * rng_normal(rng[l], sp)
    if to_rows:
        for i in range(NX):
            st(b, LXM + i * L + l, xml[i])
    if L > 1:
        _store_errors(L, l, b, C, r, xl)
    return ST_OK


@njit(forceinline=True, error_model="numpy")
def _store_errors(L, l, b, C, r, xl):
    # the error rows of lane l from its paper-order state ``xl``, as _measure_lanes has
    # them. A single run stores them after the law call: stored before it, they cost
    # single runs about 10 ns a step (measured; batches do not notice)
    E, GO, SAT, NPH, UP, UC, MET, OUT, FL, NC = _control_rows(L)
    E = E + C
    ex = r[R_P] - xl[X_X]
    ey = r[R_P + 1] - xl[X_Y]
    ez = r[R_P + 2] - xl[X_Z]
    st(b, E + E_X * L + l, ex)
    st(b, E + E_Y * L + l, ey)
    st(b, E + E_Z * L + l, ez)
    st(b, E + E_PSI * L + l, wrap_angle(r[R_PSI] - xl[X_PSI]))
    st(b, E + E_NORM * L + l, math.sqrt(ex * ex + ey * ey + ez * ez))
    st(b, E + E_TILT * L + l, max(abs(xl[X_PHI]), abs(xl[X_THETA])))


@njit(forceinline=True, error_model="numpy")
def _control_lanes(plant, L, law, lanes_law, base, n_runs, k, t, n_steps, c, tc, physical, b, C,
                   LB, ng, lane, ints, per_run, p_plant, eff, r, opts, status, stop, logs, li,
                   log_every):
    # one control instant of every active lane: the checks and measurement (paper plant:
    # in one pass over the lanes, then lane by lane those it left; full plant: lane by
    # lane); the law (the lane pass for all lanes at once where the controller has one,
    # then lane by lane the law where it did not hold, or lane by lane the law); the mixer
    # (paper plant: in one pass over the lanes) and the metrics (one pass); the log of the
    # first lane. ``C``: offset of the control block in ``b``; ``LB``: of the lane block
    # (see quadbench._core.lanepass), whose XM rows hold the measurements. Returns (lanes that
    # ended, log rows written).
    xt, xm, ucmd, uact, w2, aux, work, mem, spare, r_law = lane
    rng, act, noisy = ints
    gains, p_ctrl, x0, dist_scale, noise_std, seeds = per_run
    log_t, log_x, log_s, log_u, log_aux = logs
    E, GO, SAT, NPH, UP, UC, MET, OUT, FL, NC = _control_rows(L)
    GO, SAT, NPH, UC, FL = GO + C, SAT + C, NPH + C, UC + C, FL + C
    LXM, LR, LU, LAUX, LWK, LOK, LMEM, LSAVE, LPM, LG = lane_rows(L)
    LXM, LR, LU, LAUX, LOK, LMEM = LXM + LB, LR + LB, LU + LB, LAUX + LB, LOK + LB, LMEM + LB
    # a single run has no lanes to share a pass: it takes the lane-by-lane path. Its
    # engine passes lanes_law None, so Numba leaves the batch-only code out of its compile
    # (it prunes a branch on ``is None``, not one on the literal L)
    copy_ref = opts[O_COPY_REF] != 0.0
    # before any law runs: a single run's law may write into r (see below); only the
    # steady-state window uses it
    tx, ty = 1.0, 0.0
    if t >= opts[O_SSE_START]:
        tx, ty = _path_frame(r)
    together = False
    lanes_on = False
    if lanes_law is not None:
        together = plant is PAPER and L > 1
        lanes_on = L > 1 and lanes_law != 0
        if together:
            _measure_lanes(L, b, C, LXM, r, t, k, n_steps, opts)
    ended = 0
    go_lanes = 0
    for l in range(L):
        b[GO + l] = 0.0
        if act[l] == 0:
            continue
        if not together or b[FL + l] == 0.0 or noisy[l] != 0:
            end = _measure_lane(plant, L, l, b, C, LXM, r, t, k, n_steps, opts, xt, xm, noisy,
                                rng, spare, noise_std, base + l, lanes_on)
            if end != ST_OK or k == n_steps:
                run = base + l
                status[run] = end
                stop[run] = k
                act[l] = 0
                ended += 1
                continue
        st(b, GO + l, 1.0)  # cleared again if the law fails
        go_lanes += 1
    # the lane pass: from the second instant (the first starts the laws' filters)
    passed = False
    if lanes_law is not None and lanes_on and c > 0 and go_lanes > 0:
        passed = True
        for i in range(NREF):
            b[LR + i] = r[i]
        call_lanes(lanes_law, t, b, LB, ng, tc)
    for l in range(L):
        if b[GO + l] == 0.0:
            continue
        run = base + l
        ul = ucmd[l]
        if not passed or b[LOK + l] == 0.0:
            if lanes_on:
                # the law where the lane form did not hold, from the lane's memory as it
                # was before the pass (the pass restored it)
                for i in range(NMEM):
                    mem[l, i] = b[LMEM + i * L + l]
            xml = xm[l]
            if together and b[FL + l] != 0.0 and noisy[l] == 0:
                # measured by _measure_lanes, into the XM rows only
                for i in range(NX):
                    xml[i] = b[LXM + i * L + l]
            # what a law writes into the reference row must not reach the errors, the
            # metrics or the other lanes: a single run stores its errors before the law
            # (ref_eval rewrites every slot of r at the next instant), a batch hands every
            # lane a fresh copy
            r_in = r
            if L == 1:
                _store_errors(L, l, b, C, r, xt[l])
            elif copy_ref:  # a plugin's law (the built-in ones are checked not to write r)
                for i in range(NREF):
                    r_law[i] = r[i]
                r_in = r_law
            if call_law(law, t, xml, r_in, gains[run], p_ctrl[run], mem[l], tc, ul, aux[l],
                        work[l]) != 0:
                status[run] = ST_LAW_ERROR
                stop[run] = k
                act[l] = 0
                ended += 1
                b[GO + l] = 0.0
                continue
            if lanes_on:
                for i in range(NMEM):
                    b[LMEM + i * L + l] = mem[l, i]
                for i in range(NAUX):
                    b[LAUX + i * L + l] = aux[l, i]
        else:
            for i in range(NU):
                ul[i] = b[LU + i * L + l]
            if l == 0:
                for i in range(NAUX):
                    aux[0, i] = b[LAUX + i * L]
        for i in range(NU):
            st(b, UC + i * L + l, ld(ul, i))
        if plant is not PAPER:
            flags = actuate_lane(plant, L, l, b, ul, p_plant, physical, eff, w2[l], uact[l],
                                  k == 0)
            b[SAT + l] = 1.0 if flags & FLAG_SATURATED else 0.0
            b[NPH + l] = 1.0 if flags & FLAG_NONPHYSICAL else 0.0
        if l == 0 and log_every > 0 and c % log_every == 0 and li < log_t.shape[0]:
            log_t[li] = t
            if plant is not PAPER:
                for i in range(NX):
                    log_x[li, i] = xt[0, i]
                for i in range(NS):
                    log_s[li, i] = b[i * L]
            else:
                for i in range(NX):
                    log_x[li, i] = b[i * L]
            for i in range(NU):
                log_u[li, i] = ul[i]
            for i in range(NAUX):
                log_aux[li, i] = aux[0, i]
            li += 1
    if plant is PAPER:
        S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(NX, L)
        _mix_paper_lanes(L, b, U, C, p_plant, physical, eff)
    _metrics_lanes(L, b, C, t, c, opts, tx, ty)
    return ended, li


def halt(opts: np.ndarray) -> None:
    """Stop the runs reading ``opts`` (an engine's own copy) at their next control instant.

    Called from another thread (an interrupt, :mod:`quadbench._core.interrupt`): the
    collapse angle becomes −1, so every lane's tilt check fails at its next control
    instant and the runs end, as collapsed, through the loop's one exit. A flag of its own
    would be a second exit of the hot loop, which cost 1.5–3 % of a paper-plant single
    run (measured 2026-12-22); the runs are abandoned, so their status does not matter.
    """
    opts[O_COLLAPSE_TILT] = -1.0


@njit(inline="always", error_model="numpy")
def _carve2(buf, o, rows, cols):
    # a (rows, cols) view of the next slots of a flat scratch buffer, and the next offset
    # (inlined by Numba: called with a different constant ``cols`` at every site)
    return buf[o:o + rows * cols].reshape((rows, cols)), o + rows * cols


@njit(error_model="numpy")
def run_impl(plant, L, grp, law, lanes_law, n_runs, physical, p_plant, eff, per_run, reference,
             disturbance, dt, n_steps, ctrl_every, opts, outputs, log_every, logs):
    """Simulate lane group ``grp``: runs ``grp·L .. grp·L + L − 1`` (those below ``n_runs``).

    Compiled per plant and lane count (literal arguments: the offsets of the lane
    blocks are then constants). The other arguments are those of an engine entry,
    declared once in :data:`quadbench._core.interface.ENTRY` (arrays of one kind travel in
    tuples: ``per_run``, ``reference``, ``disturbance``, ``outputs``, ``logs``). Never
    raises on divergence: a run ends with a status.

    Parameters
    ----------
    plant : None or int
        :data:`PAPER` (12-state model, docs/model.md §1) or ``PLANT_FULL`` (docs/model.md §2),
        see :func:`plant_marker`.
    L : int
        Lanes per group.
    law : int
        Address of the controller's compiled law (:mod:`quadbench._core.lawcall`).
    lanes_law : int or None
        Address of its lane pass for ``L`` lanes (:mod:`quadbench._core.lanepass`), or 0: the
        law is then called lane by lane. None in the single-run engines (``L = 1``): the
        batch-only code is then left out of their compile.
    grp, n_runs : int
        Group index and total number of runs in the per-run arrays.
    physical : bool
        Physical actuators (rotor-speed clipping) instead of ideal ones.
    p_plant, eff : ndarray (NP,), (4,)
        Plant parameters and rotor effectiveness (1 = healthy), shared.
    per_run : tuple
        ``gains, p_ctrl, x0, dist_scale, noise_std`` (n_runs, ·): gains array, the
        controller's model (NP), initial paper-order state (12), disturbance column
        multipliers (NDIST), measurement-noise standard deviations (12); and ``seeds``
        (n_runs,) int64, the noise generator keys (:func:`quadbench._jit.rng.rng_init`).
    reference : tuple
        ``traj, tdata, ref_table``: reference program, its data and (for a table program)
        rows at the control instants (:func:`quadbench.trajectories.ref_eval`).
    disturbance : tuple
        ``dprog, dtable``: program rows and the table of the other disturbances at the half
        steps (:func:`quadbench.disturbances.dist_eval`).
    dt : float
        Integration step [s]; the control period is ``ctrl_every · dt``.
    n_steps : int
        Number of integration steps.
    opts : ndarray (NOPT,)
        Collapse radius [m], grace time [s], onset [s], recovery band [m], rotor-reaction
        flag, start of the steady-state window [s], collapse angle [rad], copy-reference
        flag, the plant's weight m g [N] (``metrics.O_*``). Read at every
        control instant: an interrupt stops the runs by setting the collapse angle to −1
        from another thread (:func:`halt`), so they end through the loop's one exit.
    outputs : tuple
        ``acc`` (n_runs, NMET) metric accumulators, ``status`` and ``stop`` (n_runs,)
        int64: ``ST_*`` and the step at which each run ended. Overwritten.
    log_every : int
        Log every ``log_every``-th control step of the group's first run into ``logs``
        (``log_t, log_x, log_s, log_u, log_aux``; ``log_s`` only for the full plant) while
        rows remain; 0 for no log.
    """
    literally(L)
    # unmanaged views of every array (see ``_nrt``): no atomic reference counts in the
    # loop; the caller holds the arrays, so views of them are safe
    gains, p_ctrl, x0, dist_scale, noise_std, seeds = per_run
    per_run = (unmanaged(gains), unmanaged(p_ctrl), unmanaged(x0), unmanaged(dist_scale),
               unmanaged(noise_std), unmanaged(seeds))
    gains, p_ctrl, x0, dist_scale, noise_std, seeds = per_run
    traj, tdata, ref_table = reference
    traj, tdata, ref_table = unmanaged(traj), unmanaged(tdata), unmanaged(ref_table)
    dprog, dtable = disturbance
    dprog, dtable = unmanaged(dprog), unmanaged(dtable)
    acc, status, stop = outputs
    acc, status, stop = unmanaged(acc), unmanaged(status), unmanaged(stop)
    log_t, log_x, log_s, log_u, log_aux = logs
    logs = (unmanaged(log_t), unmanaged(log_x), unmanaged(log_s), unmanaged(log_u),
            unmanaged(log_aux))
    p_plant = unmanaged(p_plant)
    eff = unmanaged(eff)
    opts = unmanaged(opts)
    ns = NX if plant is PAPER else NS
    base = grp * L
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(ns, L)
    # the lane buffer, the RK4's sines and cosines, then the control block (commands,
    # errors and metric accumulators of every lane, see _control_rows)
    C = NB + NTRIG * L
    E, GO, SAT, NPH, UP, UC, MET, OUT, FL, NC = _control_rows(L)
    LB = C + NC  # the lane block: the measurements, and a lane pass's rows
    ng = gains.shape[1]
    own = np.zeros(LB + (lane_block_size(L, ng) if lanes_law is not None else 0))
    b = unmanaged(own)
    ucmd, o = _carve2(b, C + OUT, L, NU)
    MET = C + MET
    # per-lane arrays of the control section
    own_a = np.zeros(L * (2 * NX + 2 * NU + NAUX + NWORK + NMEM + 1) + 2 * NREF)
    ba = unmanaged(own_a)
    xt, o = _carve2(ba, 0, L, NX)
    xm, o = _carve2(ba, o, L, NX)
    uact, o = _carve2(ba, o, L, NU)
    w2, o = _carve2(ba, o, L, 4)
    aux, o = _carve2(ba, o, L, NAUX)
    work, o = _carve2(ba, o, L, NWORK)
    mem, o = _carve2(ba, o, L, NMEM)
    spare, o = _carve2(ba, o, L, 1)  # the normal generator's cached second variate
    r = ba[o:o + NREF]
    r_law = ba[o + NREF:o + 2 * NREF]  # the law's copy of r (see _control_lanes)
    own_i = np.zeros(6 * L, dtype=np.int64)
    bi = unmanaged(own_i)
    rng = bi[0:4 * L].reshape((L, 4))
    act = bi[4 * L:5 * L]
    noisy = bi[5 * L:6 * L]
    for i in range(NP):
        b[P + i] = p_plant[i]
    for i in range(4):
        b[EF + i] = eff[i]
    kt = p_plant[P_KT]
    n_active = 0
    for l in range(L):
        run = base + l
        if run >= n_runs:  # padding of the last group: integrated, never controlled
            continue
        act[l] = 1
        n_active += 1
        b[MET + M_LAST_OUT * L + l] = -1.0
        b[MET + M_POS_MAX_SETTLED * L + l] = -1.0  # no instant after the grace time yet
        status[run] = ST_OK
        stop[run] = n_steps
        rng_init(seeds[run], rng[l])
        for i in range(NX):
            if noise_std[run, i] != 0.0:
                noisy[l] = 1
        for i in range(NDIST):
            b[DS + i * L + l] = dist_scale[run, i]
        if lanes_law is not None and L > 1 and lanes_law != 0:
            LXM, LR, LU, LAUX, LWK, LOK, LMEM, LSAVE, LPM, LG = lane_rows(L)
            for i in range(ng):
                b[LB + LG + i * L + l] = gains[run, i]
            for i in range(NP):
                b[LB + LPM + i * L + l] = p_ctrl[run, i]
        if plant is PAPER:
            for i in range(NX):
                b[S + i * L + l] = x0[run, i]
        else:
            paper_to_state_lane(x0[run], b, S, L, l)
    rotor_reaction = opts[O_ROTOR_REACTION] != 0.0
    tc = dt * ctrl_every
    countdown = 0  # steps until the next control instant (avoids an integer modulo)
    # plain, not literal, zeros: a helper that receives one is then compiled once, and not
    # also for the literal 0 that type inference sees first (quadbench._jit.plain)
    li = plain(0)
    c = plain(0)  # control steps evaluated
    ci = plain(0)  # control instants (table rows of a sampled reference)
    lane = (xt, xm, ucmd, uact, w2, aux, work, mem, spare, r_law)
    ints = (rng, act, noisy)
    # a plain (not literal) copy for the helpers compiled once for every width
    lanes = plain(L)
    for k in range(n_steps + 1):
        if countdown == 0 or k == n_steps:
            countdown = ctrl_every
            ref_eval(traj, tdata, ref_table, ci, k * dt, r)
            ci += 1
            # a literal width: the control block's offsets are constants, which
            # the mixer and metrics passes need to become SIMD code
            ended, li = _control_lanes(plant, L, law, lanes_law, base, n_runs, k, k * dt,
                                       n_steps, c, tc, physical, b, C, LB, ng, lane, ints,
                                       per_run, p_plant, eff, r, opts, status, stop, logs, li,
                                       log_every)
            c += 1
            n_active -= ended
            if n_active == 0:
                break
        countdown -= 1
        half_step_forces(b, plain(ns), lanes, k, dprog, dtable, dt, kt, False)
        if plant is PAPER:
            rk4_paper(L, b, dt, k % ANCHOR == 0)
        else:
            rk4_full(L, b, rotor_reaction, dt)
    for l in range(L):
        run = base + l
        if run >= n_runs:
            continue
        b[MET + M_T_END * L + l] = stop[run] * dt
        b[MET + M_TC * L + l] = tc
        for i in range(NMET):
            acc[run, i] = b[MET + i * L + l]
    # the owners are used here, after every use of their views, so they outlive them
    own[0] = own[0]
    own_a[0] = own_a[0]
    own_i[0] = own_i[0]
