"""The plant side of the compiled loop: a lane group's buffer, forces, mixer and RK4.

A lane group's plant state is stored structure-of-arrays in one flat buffer (:func:`blocks`
names its blocks); :func:`half_step_forces` writes the disturbance forces of a step's half
steps, :func:`actuate_lane` applies the mixer, and :func:`rk4_paper` / :func:`rk4_full`
take one RK4 step of every lane. The engine's loop body (:mod:`quadbench._core.engine`)
calls them between control instants; :func:`step_lanes_impl` calls them with commands held,
for controllers that run in Python (the Gymnasium kernels use them too). Everything is
inlined into its caller.
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally, njit

from .._jit.kmath import NEAR, sin_cos, sincos_series
from .._jit.nrt import ld, st, unmanaged
from .._jit.plain import plain
from ..disturbances import dist_eval
from ..dynamics.mixer import actuate
from ..dynamics.paper import paper_rhs_lane, paper_rhs_params
from ..dynamics.rigid_body import full_rhs_lane, full_rhs_params
from ..layout import (
    D_WIND,
    NDIST,
    NROT,
    NS,
    NX,
    ROT1,
    ROT2,
    ROT3,
    ROT4,
    S_Q,
    S_ROT,
    U_RES,
    X_PHI,
    X_PSI,
    X_THETA,
)
from ..params import NP, P_KT, P_TAUM
from .interface import PAPER

__all__ = ["ANCHOR", "NF", "NTRIG", "actuate_lane", "blocks", "half_step_forces",
           "rk4_full", "rk4_paper", "step_lanes_impl"]


@njit(inline="always", error_model="numpy")
def blocks(ns, L):
    """Return the offsets of a lane group's buffer blocks (see the comment below)."""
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
    W = U + (U_RES + 1) * L
    F0 = W + NROT * L
    F1 = F0 + NF * L
    F2 = F1 + NF * L
    DS = F2 + NF * L
    DB = DS + NDIST * L
    P = DB + 3 * NDIST
    EF = P + NP
    return S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, EF + 4


NF = D_WIND
"""Rows of a half step's force block: the force (world) and the torque (body)."""

TR_SPHI, TR_CPHI, TR_STH, TR_CTH, TR_SPSI, TR_CPSI, TR_OK = range(7)
NTRIG = 7
"""Rows per lane after a lane buffer that the paper plant's RK4 uses: the sines and cosines
of φ, θ, ψ at the step's start (``TR_*``) and a flag row (``TR_OK``: the series held)."""


@njit(forceinline=True, error_model="numpy")
def half_step_forces(b, ns, L, k, dprog, dtable, dt, kt, first_only):
    """Write the forces of a step's three half steps into the F blocks of every lane."""
    # forces of the step's three half steps: the shared rows (the first is the previous
    # step's last, the same half-step row), then each lane's scale; wind acts through drag:
    # −kt (v − v_wind) = −kt v + kt v_wind. ``first_only``: recompute all three rows.
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(ns, L)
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
        fo = F0 + NF * L * h
        do = DB + NDIST * h
        for i in range(3):
            f = ld(b, do + i)
            w = ld(b, do + D_WIND + i)
            for l in range(L):
                st(b, fo + i * L + l, ld(b, DS + i * L + l) * f
                   + kt * ld(b, DS + (D_WIND + i) * L + l) * w)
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
    OK = TR + TR_OK * L  # per lane: 1.0 where the series holds
    if first:
        for l in range(L):
            paper_rhs_lane(b, src, dst, U, fo, prm, l, L, ld(b, TR + TR_SPHI * L + l),
                           ld(b, TR + TR_CPHI * L + l), ld(b, TR + TR_STH * L + l),
                           ld(b, TR + TR_CTH * L + l), ld(b, TR + TR_SPSI * L + l),
                           ld(b, TR + TR_CPSI * L + l))
        return
    if L == 1:
        # a single run: the same rule without the second pass (no SIMD to gain here)
        d0 = b[src + X_PHI] - b[X_PHI]
        d1 = b[src + X_THETA] - b[X_THETA]
        d2 = b[src + X_PSI] - b[X_PSI]
        if _lane_near(d0, d1, d2):
            sphi, cphi = sincos_series(b[TR + TR_SPHI], b[TR + TR_CPHI], d0)
            sth, cth = sincos_series(b[TR + TR_STH], b[TR + TR_CTH], d1)
            spsi, cpsi = sincos_series(b[TR + TR_SPSI], b[TR + TR_CPSI], d2)
        else:
            sphi, cphi = sin_cos(b[src + X_PHI])
            sth, cth = sin_cos(b[src + X_THETA])
            spsi, cpsi = sin_cos(b[src + X_PSI])
        paper_rhs_lane(b, src, dst, U, fo, prm, plain(0), L, sphi, cphi, sth, cth, spsi, cpsi)
        return
    for l in range(L):
        d0 = ld(b, src + X_PHI * L + l) - ld(b, X_PHI * L + l)
        d1 = ld(b, src + X_THETA * L + l) - ld(b, X_THETA * L + l)
        d2 = ld(b, src + X_PSI * L + l) - ld(b, X_PSI * L + l)
        sphi, cphi = sincos_series(ld(b, TR + TR_SPHI * L + l), ld(b, TR + TR_CPHI * L + l), d0)
        sth, cth = sincos_series(ld(b, TR + TR_STH * L + l), ld(b, TR + TR_CTH * L + l), d1)
        spsi, cpsi = sincos_series(ld(b, TR + TR_SPSI * L + l), ld(b, TR + TR_CPSI * L + l), d2)
        st(b, OK + l, 1.0 if _lane_near(d0, d1, d2) else 0.0)
        paper_rhs_lane(b, src, dst, U, fo, prm, l, L, sphi, cphi, sth, cth, spsi, cpsi)
    for l in range(L):
        if b[OK + l] == 0.0:
            sphi, cphi = sin_cos(b[src + X_PHI * L + l])
            sth, cth = sin_cos(b[src + X_THETA * L + l])
            spsi, cpsi = sin_cos(b[src + X_PSI * L + l])
            paper_rhs_lane(b, src, dst, U, fo, prm, l, L, sphi, cphi, sth, cth, spsi, cpsi)


@njit(forceinline=True, error_model="numpy")
def _library_trig(b, L, TR, l):
    # lane l of the TR block from the library: sines and cosines of the state's angles
    sa, ca = sin_cos(b[X_PHI * L + l])
    b[TR + TR_SPHI * L + l] = sa
    b[TR + TR_CPHI * L + l] = ca
    sa, ca = sin_cos(b[X_THETA * L + l])
    b[TR + TR_STH * L + l] = sa
    b[TR + TR_CTH * L + l] = ca
    sa, ca = sin_cos(b[X_PSI * L + l])
    b[TR + TR_SPSI * L + l] = sa
    b[TR + TR_CPSI * L + l] = ca


@njit(forceinline=True, error_model="numpy")
def _advance_trig(b, L, TR, D):
    # the TR block of the next step from this one's by angle addition over the step's
    # increments of the angles (rows 0, 2, 4 of the D block); lanes whose angles moved more
    # than NEAR take the library's values (the rule of _paper_stage)
    OK = TR + TR_OK * L
    for l in range(L):
        d0 = ld(b, D + X_PHI * L + l)
        d1 = ld(b, D + X_THETA * L + l)
        d2 = ld(b, D + X_PSI * L + l)
        sphi, cphi = sincos_series(ld(b, TR + TR_SPHI * L + l), ld(b, TR + TR_CPHI * L + l), d0)
        sth, cth = sincos_series(ld(b, TR + TR_STH * L + l), ld(b, TR + TR_CTH * L + l), d1)
        spsi, cpsi = sincos_series(ld(b, TR + TR_SPSI * L + l), ld(b, TR + TR_CPSI * L + l), d2)
        st(b, TR + TR_SPHI * L + l, sphi)
        st(b, TR + TR_CPHI * L + l, cphi)
        st(b, TR + TR_STH * L + l, sth)
        st(b, TR + TR_CTH * L + l, cth)
        st(b, TR + TR_SPSI * L + l, spsi)
        st(b, TR + TR_CPSI * L + l, cpsi)
        st(b, OK + l, 1.0 if _lane_near(d0, d1, d2) else 0.0)
    for l in range(L):
        if b[OK + l] == 0.0:
            _library_trig(b, L, TR, l)


@njit(forceinline=True, error_model="numpy")
def rk4_paper(L, b, dt, anchor):
    """Take one RK4 step of every lane of the paper plant (inputs and forces held)."""
    # one RK4 step of every lane of the paper plant (U, Ωr and forces held); the state
    # block starts at 0. The TR block holds the sines and cosines of the step's start:
    # from the library when ``anchor``, else as the previous step left them.
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(NX, L)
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
def rk4_full(L, b, rotor_reaction, dt):
    """Take one RK4 step of every lane of the full plant, then renormalise the quaternions."""
    # as rk4_paper for the full plant (rotor commands and forces held), then the
    # quaternions are renormalised
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(NS, L)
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
        qw = ld(b, S + S_Q * L + l)
        qx = ld(b, S + (S_Q + 1) * L + l)
        qy = ld(b, S + (S_Q + 2) * L + l)
        qz = ld(b, S + (S_Q + 3) * L + l)
        qn = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        d = qn if qn > 0.0 else 1.0
        st(b, S + S_Q * L + l, qw / d)
        st(b, S + (S_Q + 1) * L + l, qx / d)
        st(b, S + (S_Q + 2) * L + l, qy / d)
        st(b, S + (S_Q + 3) * L + l, qz / d)


@njit(forceinline=True, error_model="numpy")
def actuate_lane(plant, L, l, b, ul, p_plant, physical, eff, wl, ua, first):
    """Run the mixer of lane ``l`` and hold its inputs; return the actuator flags."""
    # the mixer, then the held inputs of lane l: U and Ωr (paper) or rotor commands (full)
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(
        NX if plant is PAPER else NS, L)
    flags = actuate(ul, p_plant, physical, eff, wl, ua)
    if plant is PAPER:
        for i in range(4):
            b[U + i * L + l] = ua[i]
        b[U + U_RES * L + l] = (math.sqrt(max(wl[ROT1], 0.0)) - math.sqrt(max(wl[ROT2], 0.0))
                                + math.sqrt(max(wl[ROT3], 0.0))
                                - math.sqrt(max(wl[ROT4], 0.0)))
    else:
        for i in range(4):
            wc = math.copysign(math.sqrt(abs(wl[i])), wl[i])
            b[W + i * L + l] = wc
            if first or p_plant[P_TAUM] == 0.0:
                # start on the commanded speeds; tau_m = 0 means algebraic motors
                b[S + (S_ROT + i) * L + l] = wc
    return flags


@njit(nogil=True, error_model="numpy")
def step_lanes_impl(plant, L, physical, p_plant, eff, s, trig, u_cmd, dprog, dtable, row0,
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
    S, T, K1, K2, K3, K4, U, W, F0, F1, F2, DS, DB, P, EF, NB = blocks(ns, L)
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
            f = actuate_lane(plain(plant), plain(L), l, b, u_cmd[w], p_plant, physical, eff, w2,
                              ua, first)
            if g0 + l < n:
                flags[w] = f
        for j in range(n_sub):
            # the table rows of step j start at half step row0 + 2 j
            half_step_forces(b, plain(ns), plain(L), (row0 // 2) + j, dprog, dtable, dt, kt, True)
            if plant is PAPER:
                rk4_paper(L, b, dt, (row0 // 2 + j) % ANCHOR == 0)
            else:
                rk4_full(L, b, rotor_reaction, dt)
        for l in range(L):
            if g0 + l < n:
                for i in range(ns):
                    s[g0 + l, i] = b[S + i * L + l]
                if plant is PAPER:
                    for i in range(6):
                        trig[g0 + l, i] = b[NB + i * L + l]
    own[0] = own[0]
