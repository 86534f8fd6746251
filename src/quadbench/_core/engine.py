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
from numba import literally, njit, types

from .._jit.kmath import NEAR, sin_cos, sincos_series, sqrt
from .._jit.nrt import ld, st, unmanaged
from .._jit.plain import plain
from .._jit.rng import rng_init, rng_normal
from ..control.allocation import wrap_angle, wrap_angle_ok
from ..control.contract import NMEM, NWORK
from ..disturbances import dist_eval
from ..dynamics.mixer import FLAG_NONPHYSICAL, FLAG_SATURATED, actuate
from ..dynamics.paper import paper_rhs_lane, paper_rhs_params
from ..dynamics.rigid_body import (
    full_rhs_lane,
    full_rhs_params,
    paper_to_state_lane,
    state_to_paper_lane,
)
from ..layout import NAUX, NDIST, NREF, NS, NU, NX, R_P, R_PSI
from ..metrics import (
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
from ..params import NP, P_INV_KF, P_INV_KM, P_KF, P_KM, P_KT, P_TAUM, P_WMAX, P_WMIN
from ..trajectories import ref_eval
from .lanepass import lane_block_size, lane_rows
from .lawcall import call_lanes, call_law

__all__ = ["ANCHOR", "ENTRY_SIGNATURE", "NTRIG", "PAPER", "PLANT_FULL", "PLANT_PAPER",
           "ST_COLLAPSED", "ST_DIVERGED", "ST_LAW_ERROR", "ST_OK", "plant_marker", "run_impl",
           "step_lanes"]

PLANT_PAPER = 0
PLANT_FULL = 1

PAPER = None
"""The paper plant as compiled code receives it (``plant``); the full plant is ``PLANT_FULL``.

Compiled code branches on ``plant is PAPER``, and Numba prunes such a branch at compile
time (it prunes a branch on ``is None``, not one on a constant int): an engine then
compiles its own plant's code only, about 2 s less per engine (measured 2026-12-20).
"""


def plant_marker(plant: int) -> int | None:
    """Return the ``plant`` argument of compiled code for ``PLANT_PAPER`` or ``PLANT_FULL``."""
    return PAPER if plant == PLANT_PAPER else PLANT_FULL

ST_OK = 0
ST_COLLAPSED = 1
ST_DIVERGED = 2
ST_LAW_ERROR = 3

_F64 = types.float64
_A1 = types.float64[::1]
_A2 = types.float64[:, ::1]
ENTRY_SIGNATURE = types.void(
    types.int64, types.int64,  # law, lane pass (0: none)
    types.int64, types.int64, types.int64, types.int64,  # runs, lanes, groups
    types.boolean,
    _A1, _A1,  # plant parameters, rotor effectiveness (shared)
    _A2, _A2, _A2, _A2, _A2, types.int64[::1],  # per run: gains, model, x0, scale, noise, seed
    _A1, _A1, _A2, _A2, _A2,  # reference program, data, table; disturbance program, table
    _F64, types.int64, types.int64, _A1,  # dt, n_steps, ctrl_every, opts
    _A2, types.int64[::1], types.int64[::1],  # outputs: metrics, status, stop step
    types.int64, _A1, _A2, _A2, _A2, _A2)  # logging (first run only)
"""Signature of every generated engine entry (see :func:`run_impl` for the arguments)."""


@njit(inline="always", error_model="numpy")
def _offsets(ns, L):
    # the structure-of-arrays buffer of a lane group: state, RK4 stage state and slopes,
    # inputs U1..U4 and the residual rotor speed (paper plant), rotor speed commands (full
    # plant), forces of the three half steps, the lanes' disturbance scales, the shared
    # disturbance rows of the half steps, plant parameters and rotor effectiveness. One
    # base pointer with constant offsets lets the compiler prove the blocks disjoint.
    # Inlined by Numba (it is called with several constant ``ns``); S plain, as a literal 0
    # would compile every helper it reaches once more (quadbench._jit.plain)
    S = plain(0)
    T = S + ns * L
    K1 = T + ns * L
    K2 = K1 + ns * L
    K3 = K2 + ns * L
    K4 = K3 + ns * L
    U = K4 + ns * L
    W = U + 5 * L
    F0 = W + 4 * L
    F1 = F0 + 6 * L
    F2 = F1 + 6 * L
    DS = F2 + 6 * L
    DB = DS + NDIST * L
    P = DB + 3 * NDIST
    EF = P + NP
    return S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, EF + 4


NTRIG = 7
"""Rows per lane after a lane buffer that the paper plant's RK4 uses (sines and cosines)."""


@njit(forceinline=True, error_model="numpy")
def _finite_lane(b, so, ns, L, l):
    # One test on the sum: a NaN or infinity anywhere makes the sum non-finite.
    total = 0.0
    for i in range(ns):
        total += ld(b, so + i * L + l)
    return math.isfinite(total)


@njit(forceinline=True, error_model="numpy")
def _disturbances(b, ns, L, k, dprog, dtable, dt, kt, first_only):
    # forces of the step's three half steps: the shared rows (the first is the previous
    # step's last, the same half-step row), then each lane's scale; wind acts through drag:
    # −kt (v − v_wind) = −kt v + kt v_wind. ``first_only``: recompute all three rows.
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = _offsets(ns, L)
    half = 0.5 * dt
    row = 2 * k
    if k == 0 or first_only:
        dist_eval(dprog, dtable, row, row * half, b, DB)
    else:
        for i in range(NDIST):
            b[DB + i] = b[DB + 2 * NDIST + i]
    dist_eval(dprog, dtable, row + 1, (row + 1) * half, b, DB + NDIST)
    dist_eval(dprog, dtable, row + 2, (row + 2) * half, b, DB + 2 * NDIST)
    # ld/st: plain loads and stores, so that the lane loops become SIMD code
    for h in range(3):
        fo = F0 + 6 * L * h
        do = DB + NDIST * h
        for i in range(3):
            f = ld(b, do + i)
            w = ld(b, do + 6 + i)
            for l in range(L):
                st(b, fo + i * L + l, ld(b, DS + i * L + l) * f
                   + kt * ld(b, DS + (6 + i) * L + l) * w)
        for i in range(3, 6):
            f = ld(b, do + i)
            for l in range(L):
                st(b, fo + i * L + l, ld(b, DS + i * L + l) * f)


ANCHOR = 64
"""Every ``ANCHOR``-th step (by the run's step index) the paper plant's RK4 takes the sines
and cosines of the step's start from the C library; in between it carries them over from
the previous step by angle addition over the step the state took (:func:`_advance_trig`):
a fraction of the cost of three library calls, and within a few ulp of the library's
values (6 ulp at most measured over 15,000 steps of a tumbling plant; a test checks)."""


@njit(forceinline=True, error_model="numpy")
def _lane_near(d0, d1, d2):
    # the rule for the series, per lane: every angle moved at most NEAR (NaN: no)
    return (abs(d0) <= NEAR) & (abs(d1) <= NEAR) & (abs(d2) <= NEAR)


@njit(forceinline=True, error_model="numpy")
def _paper_stage(b, L, src, dst, U, fo, P, TR, first):
    # one right-hand side per lane. The first stage's sines and cosines are the TR block
    # (the step's start); a later stage's come from them by angle addition
    # (sincos_series), in one loop over the lanes that is straight-line arithmetic (SIMD).
    # A lane where an angle moved more than NEAR from the step's start (or is not finite)
    # is computed again with the library's values, after that loop.
    prm = paper_rhs_params(b, P)
    OK = TR + 6 * L  # per lane: 1.0 where the series holds
    if first:
        for l in range(L):
            paper_rhs_lane(b, src, dst, U, fo, prm, l, L, ld(b, TR + l), ld(b, TR + L + l),
                           ld(b, TR + 2 * L + l), ld(b, TR + 3 * L + l), ld(b, TR + 4 * L + l),
                           ld(b, TR + 5 * L + l))
        return
    if L == 1:
        # a single run: the same rule without the second pass (no SIMD to gain here)
        d0 = b[src] - b[0]
        d1 = b[src + 2] - b[2]
        d2 = b[src + 4] - b[4]
        if _lane_near(d0, d1, d2):
            sphi, cphi = sincos_series(b[TR], b[TR + 1], d0)
            sth, cth = sincos_series(b[TR + 2], b[TR + 3], d1)
            spsi, cpsi = sincos_series(b[TR + 4], b[TR + 5], d2)
        else:
            sphi, cphi = sin_cos(b[src])
            sth, cth = sin_cos(b[src + 2])
            spsi, cpsi = sin_cos(b[src + 4])
        paper_rhs_lane(b, src, dst, U, fo, prm, plain(0), L, sphi, cphi, sth, cth, spsi, cpsi)
        return
    for l in range(L):
        d0 = ld(b, src + l) - ld(b, l)
        d1 = ld(b, src + 2 * L + l) - ld(b, 2 * L + l)
        d2 = ld(b, src + 4 * L + l) - ld(b, 4 * L + l)
        sphi, cphi = sincos_series(ld(b, TR + l), ld(b, TR + L + l), d0)
        sth, cth = sincos_series(ld(b, TR + 2 * L + l), ld(b, TR + 3 * L + l), d1)
        spsi, cpsi = sincos_series(ld(b, TR + 4 * L + l), ld(b, TR + 5 * L + l), d2)
        st(b, OK + l, 1.0 if _lane_near(d0, d1, d2) else 0.0)
        paper_rhs_lane(b, src, dst, U, fo, prm, l, L, sphi, cphi, sth, cth, spsi, cpsi)
    for l in range(L):
        if b[OK + l] == 0.0:
            sphi, cphi = sin_cos(b[src + l])
            sth, cth = sin_cos(b[src + 2 * L + l])
            spsi, cpsi = sin_cos(b[src + 4 * L + l])
            paper_rhs_lane(b, src, dst, U, fo, prm, l, L, sphi, cphi, sth, cth, spsi, cpsi)


@njit(forceinline=True, error_model="numpy")
def _library_trig(b, L, TR, l):
    # lane l of the TR block from the library: sines and cosines of the state's angles
    for a in range(3):
        sa, ca = sin_cos(b[2 * a * L + l])
        b[TR + (2 * a) * L + l] = sa
        b[TR + (2 * a + 1) * L + l] = ca


@njit(forceinline=True, error_model="numpy")
def _advance_trig(b, L, TR, D):
    # the TR block of the next step from this one's by angle addition over the step's
    # increments of the angles (rows 0, 2, 4 of the D block); lanes whose angles moved more
    # than NEAR take the library's values (the rule of _paper_stage)
    OK = TR + 6 * L
    for l in range(L):
        d0 = ld(b, D + l)
        d1 = ld(b, D + 2 * L + l)
        d2 = ld(b, D + 4 * L + l)
        sphi, cphi = sincos_series(ld(b, TR + l), ld(b, TR + L + l), d0)
        sth, cth = sincos_series(ld(b, TR + 2 * L + l), ld(b, TR + 3 * L + l), d1)
        spsi, cpsi = sincos_series(ld(b, TR + 4 * L + l), ld(b, TR + 5 * L + l), d2)
        st(b, TR + l, sphi)
        st(b, TR + L + l, cphi)
        st(b, TR + 2 * L + l, sth)
        st(b, TR + 3 * L + l, cth)
        st(b, TR + 4 * L + l, spsi)
        st(b, TR + 5 * L + l, cpsi)
        st(b, OK + l, 1.0 if _lane_near(d0, d1, d2) else 0.0)
    for l in range(L):
        if b[OK + l] == 0.0:
            _library_trig(b, L, TR, l)


@njit(forceinline=True, error_model="numpy")
def _rk4_paper(L, b, dt, anchor):
    # one RK4 step of every lane of the paper plant (U, Ωr and forces held); the state
    # block starts at 0. The TR block holds the sines and cosines of the step's start:
    # from the library when ``anchor``, else as the previous step left them.
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = _offsets(NX, L)
    TR = NB  # sines and cosines of the step's start (6 rows), then a flag row
    h = 0.5 * dt
    n = NX * L
    if anchor:
        for l in range(L):
            _library_trig(b, L, TR, l)
    _paper_stage(b, L, S, K1, U, F0, P, TR, plain(True))
    for j in range(n):
        st(b, T + j, ld(b, S + j) + h * ld(b, K1 + j))
    _paper_stage(b, L, T, K2, U, F1, P, TR, plain(False))
    for j in range(n):
        st(b, T + j, ld(b, S + j) + h * ld(b, K2 + j))
    _paper_stage(b, L, T, K3, U, F1, P, TR, plain(False))
    for j in range(n):
        st(b, T + j, ld(b, S + j) + dt * ld(b, K3 + j))
    _paper_stage(b, L, T, K4, U, F2, P, TR, plain(False))
    dt6 = dt / 6.0
    for j in range(n):
        old = ld(b, S + j)
        new = old + dt6 * (ld(b, K1 + j) + 2.0 * ld(b, K2 + j) + 2.0 * ld(b, K3 + j)
                           + ld(b, K4 + j))
        st(b, S + j, new)
        # the step the state really took (exact for a small step: Sterbenz), kept in K1
        # (no longer needed): the next step's sines and cosines start from it
        st(b, K1 + j, new - old)
    _advance_trig(b, L, TR, K1)


@njit(forceinline=True, error_model="numpy")
def _rk4_full(L, b, rotor_reaction, dt):
    # as _rk4_paper for the full plant (rotor commands and forces held), then the
    # quaternions are renormalised
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = _offsets(NS, L)
    h = 0.5 * dt
    n = NS * L
    prm = full_rhs_params(b, P, EF)
    for l in range(L):
        full_rhs_lane(b, S, K1, W, F0, prm, l, L, rotor_reaction)
    for j in range(n):
        st(b, T + j, ld(b, S + j) + h * ld(b, K1 + j))
    for l in range(L):
        full_rhs_lane(b, T, K2, W, F1, prm, l, L, rotor_reaction)
    for j in range(n):
        st(b, T + j, ld(b, S + j) + h * ld(b, K2 + j))
    for l in range(L):
        full_rhs_lane(b, T, K3, W, F1, prm, l, L, rotor_reaction)
    for j in range(n):
        st(b, T + j, ld(b, S + j) + dt * ld(b, K3 + j))
    for l in range(L):
        full_rhs_lane(b, T, K4, W, F2, prm, l, L, rotor_reaction)
    dt6 = dt / 6.0
    for j in range(n):
        st(b, S + j, ld(b, S + j) + dt6 * (ld(b, K1 + j) + 2.0 * ld(b, K2 + j)
                                           + 2.0 * ld(b, K3 + j) + ld(b, K4 + j)))
    for l in range(L):
        qw = ld(b, S + 6 * L + l)
        qx = ld(b, S + 7 * L + l)
        qy = ld(b, S + 8 * L + l)
        qz = ld(b, S + 9 * L + l)
        qn = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        d = qn if qn > 0.0 else 1.0
        st(b, S + 6 * L + l, qw / d)
        st(b, S + 7 * L + l, qx / d)
        st(b, S + 8 * L + l, qy / d)
        st(b, S + 9 * L + l, qz / d)


@njit(forceinline=True, error_model="numpy")
def _actuate_lane(plant, L, l, b, ul, p_plant, physical, eff, wl, ua, first):
    # the mixer, then the held inputs of lane l: U and Ωr (paper) or rotor commands (full)
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = _offsets(
        NX if plant is PAPER else NS, L)
    flags = actuate(ul, p_plant, physical, eff, wl, ua)
    if plant is PAPER:
        for i in range(4):
            b[U + i * L + l] = ua[i]
        b[U + 4 * L + l] = (math.sqrt(max(wl[0], 0.0)) - math.sqrt(max(wl[1], 0.0))
                            + math.sqrt(max(wl[2], 0.0)) - math.sqrt(max(wl[3], 0.0)))
    else:
        for i in range(4):
            wc = math.copysign(math.sqrt(abs(wl[i])), wl[i])
            b[W + i * L + l] = wc
            if first or p_plant[P_TAUM] == 0.0:
                # start on the commanded speeds; tau_m = 0 means algebraic motors
                b[S + (13 + i) * L + l] = wc
    return flags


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
    GO = E + 6 * L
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
        st(b, U + 4 * L + l, om if go else ld(b, U + 4 * L + l))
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
def _metrics_lanes(L, b, C, t, c, opts):
    # streaming metrics of one control step of every controlled lane, one straight-line
    # pass (SIMD): plain sums here, the factors Tc (integrals) are applied once in
    # metrics.finalize
    E, GO, SAT, NPH, UP, UC, MET, OUT, FL, NC = _control_rows(L)
    E, GO, SAT, NPH, UP, UC, MET = E + C, GO + C, SAT + C, NPH + C, UP + C, UC + C, MET + C
    late = t >= opts[O_SSE_START]
    after = t >= opts[O_ONSET]
    band = opts[O_BAND]
    for l in range(L):
        go = ld(b, GO + l) != 0.0
        _add(b, MET + M_N * L + l, 1.0, go)
        _add(b, MET + M_SSE_N * L + l, 1.0, go & late)
        for j in range(4):
            e = ld(b, E + j * L + l)
            ae = abs(e)
            _add(b, MET + (M_SUMSQ + j) * L + l, e * e, go)
            _add(b, MET + (M_IAE + j) * L + l, ae, go)
            _add(b, MET + (M_ITAE + j) * L + l, t * ae, go)
            _raise(b, MET + (M_MAX + j) * L + l, ae, go)
            _add(b, MET + (M_SSE + j) * L + l, ae, go & late)
            u = ld(b, UC + j * L + l)
            _add(b, MET + (M_EFFORT + j) * L + l, u * u, go)
            up = ld(b, UP + j * L + l)
            _add(b, MET + (M_TV + j) * L + l, abs(u - up), go & (c > 0))
            st(b, UP + j * L + l, u if go else up)
        en = ld(b, E + 4 * L + l)
        _raise(b, MET + M_POS_MAX * L + l, en, go)
        _raise(b, MET + M_PEAK_ONSET * L + l, en, go & after)
        old = ld(b, MET + M_LAST_OUT * L + l)
        st(b, MET + M_LAST_OUT * L + l, t if go & after & (en > band) else old)
        _raise(b, MET + M_ANGLE_MAX * L + l, ld(b, E + 5 * L + l), go)
        _add(b, MET + M_SAT * L + l, 1.0, go & (ld(b, SAT + l) != 0.0))
        _add(b, MET + M_NONPHYS * L + l, 1.0, go & (ld(b, NPH + l) != 0.0))
        _add(b, MET + M_U1_NEG * L + l, 1.0, go & (ld(b, UC + l) < 0.0))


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
        phi = ld(b, l)
        theta = ld(b, 2 * L + l)
        ex = r[R_P] - ld(b, 8 * L + l)
        ey = r[R_P + 1] - ld(b, 10 * L + l)
        ez = r[R_P + 2] - ld(b, 6 * L + l)
        en = sqrt(ex * ex + ey * ey + ez * ez)
        e_psi, wrapped = wrap_angle_ok(r[R_PSI] - ld(b, 4 * L + l))
        finite = (total - total) == 0.0  # false for ±inf and NaN
        stands = (abs(phi) < tilt) & (abs(theta) < tilt) & ((not late) | (en <= radius))
        st(b, E + l, ex)
        st(b, E + L + l, ey)
        st(b, E + 2 * L + l, ez)
        st(b, E + 3 * L + l, e_psi)
        st(b, E + 4 * L + l, en)
        st(b, E + 5 * L + l, max(abs(phi), abs(theta)))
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
    ex = r[R_P] - xl[8]
    ey = r[R_P + 1] - xl[10]
    ez = r[R_P + 2] - xl[6]
    en = math.sqrt(ex * ex + ey * ey + ez * ez)
    end = ST_OK
    z = plain(0)  # plain arguments: _finite_lane compiles once for both calls
    if not _finite_lane(b, z, plain(ns), plain(L), l) or (plant is not PAPER and not _finite_lane(
            xl, z, plain(NX), plain(1), z)):
        end = ST_DIVERGED
    elif (abs(xl[0]) >= opts[O_COLLAPSE_TILT] or abs(xl[2]) >= opts[O_COLLAPSE_TILT]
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
    E = _control_rows(L)[0] + C
    ex = r[R_P] - xl[8]
    ey = r[R_P + 1] - xl[10]
    ez = r[R_P + 2] - xl[6]
    st(b, E + l, ex)
    st(b, E + L + l, ey)
    st(b, E + 2 * L + l, ez)
    st(b, E + 3 * L + l, wrap_angle(r[R_PSI] - xl[4]))
    st(b, E + 4 * L + l, math.sqrt(ex * ex + ey * ey + ez * ez))
    st(b, E + 5 * L + l, max(abs(xl[0]), abs(xl[2])))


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
    xt, xm, ucmd, uact, w2, aux, work, mem, spare = lane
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
            if call_law(law, t, xml, r, gains[run], p_ctrl[run], mem[l], tc, ul, aux[l],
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
        if L == 1:
            _store_errors(L, l, b, C, r, xt[l])
        if plant is not PAPER:
            flags = _actuate_lane(plant, L, l, b, ul, p_plant, physical, eff, w2[l], uact[l],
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
        S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = _offsets(NX, L)
        _mix_paper_lanes(L, b, U, C, p_plant, physical, eff)
    _metrics_lanes(L, b, C, t, c, opts)
    return ended, li


@njit(inline="always", error_model="numpy")
def _carve2(buf, o, rows, cols):
    # a (rows, cols) view of the next slots of a flat scratch buffer, and the next offset
    # (inlined by Numba: called with a different constant ``cols`` at every site)
    return buf[o:o + rows * cols].reshape((rows, cols)), o + rows * cols


@njit(error_model="numpy")
def run_impl(plant, L, law, lanes_law, grp, n_runs, physical, p_plant, eff, per_run, reference,
             disturbance, dt, n_steps, ctrl_every, opts, outputs, log_every, logs):
    """Simulate lane group ``grp``: runs ``grp·L .. grp·L + L − 1`` (those below ``n_runs``).

    Compiled per plant and lane count (literal arguments: the offsets of the lane
    blocks are then constants).
    Arrays travel in tuples (``per_run``, ``reference``, ``disturbance``, ``outputs``,
    ``logs``, in the order below). Never raises on divergence: a run ends with a status.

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
        flag, start of the steady-state window [s], collapse angle [rad].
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
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = _offsets(ns, L)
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
    own_a = np.zeros(L * (2 * NX + 2 * NU + NAUX + NWORK + NMEM + 1) + NREF)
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
    lane = (xt, xm, ucmd, uact, w2, aux, work, mem, spare)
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
        _disturbances(b, plain(ns), lanes, k, dprog, dtable, dt, kt, False)
        if plant is PAPER:
            _rk4_paper(L, b, dt, k % ANCHOR == 0)
        else:
            _rk4_full(L, b, rotor_reaction, dt)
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


@njit(nogil=True, error_model="numpy")
def _step_lanes(plant, L, physical, p_plant, eff, s, trig, u_cmd, dprog, dtable, row0,
                dist_scale, dt, n_sub, rotor_reaction, first, flags):
    """Advance ``N`` plants ``n_sub`` RK4 steps with their commands held (no controller).

    The counterpart of :func:`run_impl` for Python-side controllers (the Gymnasium
    environments, user policies): the same mixer, right-hand sides, RK4 and disturbance
    program, for plants that share parameters and the disturbance, in groups of ``L``
    lanes (a literal: 1, or :data:`quadbench._core.kernels.LANES`).

    Parameters
    ----------
    s : ndarray (N, NS)
        Plant states (paper plant: first 12 slots), advanced in place.
    trig : ndarray (N, 6)
        Paper plant: sin and cos of φ, θ, ψ of each state as the RK4 carries them from
        step to step (see :data:`ANCHOR`; at a step whose index ``row0 // 2 + j`` is a
        multiple of it they are computed afresh), advanced in place. Unused for the
        full plant.
    u_cmd : ndarray (N, 4)
        Commanded U [N, N, N, N·m] per plant.
    dprog, dtable : ndarray
        Disturbance program and table (half-step row ``row0`` starts the first step).
    dist_scale : ndarray (N, NDIST)
        Per-plant disturbance column multipliers.
    first : bool
        First call of the runs: rotor speeds of the full plant start at the commanded ones.
    flags : ndarray (N,) int64
        Output: actuator flags (``FLAG_*`` of :mod:`quadbench.dynamics.mixer`).
    """
    literally(L)
    ns = NX if plant is PAPER else NS
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = _offsets(ns, L)
    own = np.zeros(NB + NTRIG * L + 8)
    b = unmanaged(own)
    w2 = b[NB + NTRIG * L:NB + NTRIG * L + 4]
    ua = b[NB + NTRIG * L + 4:NB + NTRIG * L + 8]
    for i in range(NP):
        b[P + i] = p_plant[i]
    for i in range(4):
        b[EF + i] = eff[i]
    kt = p_plant[P_KT]
    n = s.shape[0]
    for g0 in range(0, n, L):
        for l in range(L):
            w = min(g0 + l, n - 1)  # padding lanes repeat the last plant
            for i in range(ns):
                b[S + i * L + l] = s[w, i]
            for i in range(NDIST):
                b[DS + i * L + l] = dist_scale[w, i]
            if plant is PAPER:
                for i in range(6):
                    b[NB + i * L + l] = trig[w, i]
            f = _actuate_lane(plain(plant), plain(L), l, b, u_cmd[w], p_plant, physical, eff, w2,
                              ua, first)
            if g0 + l < n:
                flags[w] = f
        for j in range(n_sub):
            # the table rows of step j start at half step row0 + 2 j
            _disturbances(b, plain(ns), plain(L), (row0 // 2) + j, dprog, dtable, dt, kt, True)
            if plant is PAPER:
                _rk4_paper(L, b, dt, (row0 // 2 + j) % ANCHOR == 0)
            else:
                _rk4_full(L, b, rotor_reaction, dt)
        for l in range(L):
            if g0 + l < n:
                for i in range(ns):
                    s[g0 + l, i] = b[S + i * L + l]
                if plant is PAPER:
                    for i in range(6):
                        trig[g0 + l, i] = b[NB + i * L + l]
    own[0] = own[0]


def step_lanes(plant, physical, p_plant, eff, s, trig, u_cmd, dprog, dtable, row0, dist_scale,
               dt, n_sub, rotor_reaction, first, flags):  # noqa: D417
    """Advance ``N`` plants ``n_sub`` RK4 steps with their commands held (no controller).

    The counterpart of :func:`run_impl` for Python-side controllers (user policies, see
    :mod:`quadbench.sim.stepper`): the same mixer, right-hand sides, RK4 and disturbance
    program, one plant after the other.

    Parameters
    ----------
    plant : int
        ``PLANT_PAPER`` or ``PLANT_FULL``.
    s : ndarray (N, NS)
        Plant states (paper plant: first 12 slots), advanced in place.
    trig : ndarray (N, 6)
        The RK4's sines and cosines of each state (paper plant; see :func:`_step_lanes`),
        advanced in place: keep it with ``s`` from call to call (any values at step 0).
    u_cmd : ndarray (N, 4)
        Commanded U [N, N, N, N·m] per plant.
    dprog, dtable : ndarray
        Disturbance program and table (half-step row ``row0`` starts the first step).
    dist_scale : ndarray (N, NDIST)
        Per-plant disturbance column multipliers.
    first : bool
        First call of the runs: rotor speeds of the full plant start at the commanded ones.
    flags : ndarray (N,) int64
        Output: actuator flags (``FLAG_*`` of :mod:`quadbench.dynamics.mixer`).
    """
    from .kernels import wrapped

    # a compiled entry per plant: a literal argument passed from Python would re-dispatch
    # on every call
    wrapped("step", plant, 1)(physical, p_plant, eff, s, trig, u_cmd, dprog, dtable, row0,
                              dist_scale, dt, n_sub, rotor_reaction, first, flags)
