"""Hover-linearised LQR with reference feedforward (`lqr`), docs/model.md §5.

Model about hover in the yaw-aligned frame, inputs normalised to accelerations
``v = [z̈, φ̈, θ̈, ψ̈]`` (``U1 = m(g + v0)/(cφcθ)``, ``U2 = v1/b1``, ...)::

    ẍ' = g θ,  ÿ' = −g φ,  z̈ = v0,  φ̈ = v1,  θ̈ = v2,  ψ̈ = v3

``K = R⁻¹BᵀP`` with P from ``scipy.linalg.solve_continuous_are``. The reference state
comes from differential flatness linearised about hover (``θr = ẍ'd/g``, ``φr = −ÿ'd/g``,
rates from jerk, feedforward ``v_ff`` from snap), and ``v = v_ff − K (x − x_ref)``.

Tilt cone. LQR has no allocation of its own: its position errors reach the attitude only
through the roll and pitch rows of K. Those rows are split into an attitude part (the
angle and its rate) and the rest, which defines the attitude set-point the law is driving
towards::

    v1 = v1_ff − K_φφ (φ − φ*) − K_φφ̇ (φ̇ − φ̇r),  φ* = φr − (Σ_{j ∉ φ, φ̇} K_1j δx_j)/K_φφ

(and θ* likewise from the pitch row). Written this way the law is unchanged; the cone of
every other controller is then applied to (φ*, θ*) with
:func:`~quadbench.control.allocation.cone_angles` (real tilt ``acos(cφ* cθ*) ≤ max_tilt``,
the set-point's thrust direction tilted back onto the cone with its heading kept) before
the attitude part acts on it. Inside the cone this is exactly the linear LQR; outside it
the vehicle leans at most ``max_tilt`` instead of as far as the position error asks
(which let LQR lean past 40° and "hold" forces beyond the feasibility bound). Thrust
``g + v0`` is floored at ``ACC_Z_FLOOR`` as in the shared allocation: it pushes up only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import njit

from .._jit.kmath import fast_sincos
from ..layout import (
    A_PHID,
    A_PSID,
    A_THETAD,
    NU,
    NX,
    R_A,
    R_DDPSI,
    R_DPSI,
    R_J,
    R_P,
    R_PSI,
    R_S,
    R_V,
    U_PITCH,
    U_ROLL,
    U_THRUST,
    U_YAW,
    X_DPHI,
    X_DPSI,
    X_DTHETA,
    X_DX,
    X_DY,
    X_DZ,
    X_PHI,
    X_PSI,
    X_THETA,
    X_X,
    X_Y,
    X_Z,
)
from ..params import (
    P_COS_TILT,
    P_G,
    P_INV_B1,
    P_INV_B2,
    P_INV_B3,
    P_M,
    P_SIN_TILT,
    QuadParams,
)
from .allocation import ACC_Z_FLOOR, cone_angles_cs, wrap_angle
from .gains import Gains, gain

__all__ = ["K_PHI", "K_PSI", "K_THETA", "K_Z", "LQRGains", "W_DX", "lqr_design", "lqr_compute",
           "lqr_prepare"]

K_Z, K_PHI, K_THETA, K_PSI = 0, NX, 2 * NX, 3 * NX
"""Offsets of the rows of K (inputs z̈, φ̈, θ̈, ψ̈) in the kernel's gains array.

The law's ``g`` is K row-major (:func:`lqr_prepare`), not the fields of :class:`LQRGains`;
the entry of state slot ``X_*`` in row ``K_*`` is ``g[K_* + X_*]``.
"""

W_DX = 16
"""First slot of δx (``NX`` slots, state order) in the law's scratch array: ``w[W_DX + X_*]``."""


@dataclass(frozen=True)
class LQRGains(Gains):
    """Diagonal weights of Q (per state, paper order) and R (per normalised input).

    Defaults place the closed-loop poles near −99 (rates), −9.6 (attitude), −10 (yaw),
    −2.7 ± 1.7j (horizontal position) and −2.7 ± 1.6j (altitude): attitude well above
    position bandwidth.
    """

    q_att: float = gain(100.0, "1/rad²", tune=(1.0, 10000.0))
    q_rate: float = gain(1.0, "s²/rad²", strict=False, tune=(0.01, 100.0))
    q_yaw: float = gain(1e4, "1/rad²", tune=(100.0, 1e+06))
    q_yaw_rate: float = gain(200.0, "s²/rad²", strict=False, tune=(1.0, 10000.0))
    q_z: float = gain(100.0, "1/m²", tune=(1.0, 10000.0))
    q_vz: float = gain(10.0, "s²/m²", strict=False, tune=(0.1, 1000.0))
    q_xy: float = gain(100.0, "1/m²", tune=(1.0, 10000.0))
    q_vxy: float = gain(10.0, "s²/m²", strict=False, tune=(0.1, 1000.0))
    r_z: float = gain(1.0, "s⁴/m²")
    r_att: float = gain(1e-4, "s⁴/rad²")
    r_yaw: float = gain(1.0, "s⁴/rad²")


def lqr_design(gains: LQRGains, params: QuadParams) -> dict[str, np.ndarray]:
    """Return ``A, B, Q, R, P, K`` of the hover linearisation (paper state order)."""
    a = np.zeros((NX, NX))
    for i in (X_PHI, X_THETA, X_PSI, X_Z, X_X, X_Y):
        a[i, i + 1] = 1.0
    a[X_DX, X_THETA] = params.g   # ẍ' = g θ
    a[X_DY, X_PHI] = -params.g  # ÿ' = −g φ
    b = np.zeros((NX, NU))  # the normalised input v_i drives U_i (module doc)
    b[X_DZ, U_THRUST] = b[X_DPHI, U_ROLL] = b[X_DTHETA, U_PITCH] = b[X_DPSI, U_YAW] = 1.0
    q = np.diag([gains.q_att, gains.q_rate, gains.q_att, gains.q_rate, gains.q_yaw,
                 gains.q_yaw_rate, gains.q_z, gains.q_vz, gains.q_xy, gains.q_vxy, gains.q_xy,
                 gains.q_vxy])
    r = np.diag([gains.r_z, gains.r_att, gains.r_att, gains.r_yaw])
    p = scipy.linalg.solve_continuous_are(a, b, q, r)
    k = np.linalg.solve(r, b.T @ p)
    return {"A": a, "B": b, "Q": q, "R": r, "P": p, "K": k}


def lqr_prepare(gains: Gains, params: QuadParams) -> np.ndarray:
    """Kernel array: the 4×12 gain matrix K, row-major (48,); rows at ``K_Z`` .. ``K_PSI``."""
    if not isinstance(gains, LQRGains):
        raise TypeError(f"lqr needs LQRGains, got {type(gains).__name__}")
    return lqr_design(gains, params)["K"].reshape(-1).copy()


@njit(cache=True, forceinline=True, error_model="numpy")
def lqr_compute(t, xm, r, g, pm, mem, dtc, u, aux, w):
    """LQR law; ``g`` is K (4×12) row-major; scratch ``w[W_DX:W_DX + NX]`` holds δx."""
    grav = pm[P_G]
    psi = xm[X_PSI]
    s, c = fast_sincos(psi)
    dx = xm[X_X] - r[R_P]
    dy = xm[X_Y] - r[R_P + 1]
    dvx = xm[X_DX] - r[R_V]
    dvy = xm[X_DY] - r[R_V + 1]
    ax = c * r[R_A] + s * r[R_A + 1]
    ay = -s * r[R_A] + c * r[R_A + 1]
    jx = c * r[R_J] + s * r[R_J + 1]
    jy = -s * r[R_J] + c * r[R_J + 1]
    sx = c * r[R_S] + s * r[R_S + 1]
    sy = -s * r[R_S] + c * r[R_S + 1]
    theta_r = ax / grav
    phi_r = -ay / grav
    d = W_DX
    # δx in state order (horizontal slots in the yaw-aligned frame): w[d + X_*]
    w[d + X_PHI] = xm[X_PHI] - phi_r
    w[d + X_DPHI] = xm[X_DPHI] + jy / grav
    w[d + X_THETA] = xm[X_THETA] - theta_r
    w[d + X_DTHETA] = xm[X_DTHETA] - jx / grav
    w[d + X_PSI] = wrap_angle(psi - r[R_PSI])
    w[d + X_DPSI] = xm[X_DPSI] - r[R_DPSI]
    w[d + X_Z] = xm[X_Z] - r[R_P + 2]
    w[d + X_DZ] = xm[X_DZ] - r[R_V + 2]
    w[d + X_X] = c * dx + s * dy
    w[d + X_DX] = c * dvx + s * dvy
    w[d + X_Y] = -s * dx + c * dy
    w[d + X_DY] = -s * dvx + c * dvy
    v0 = r[R_A + 2]
    v3 = r[R_DDPSI]
    o1 = 0.0  # roll row without its angle and rate columns
    o2 = 0.0  # pitch row likewise
    for j in range(NX):
        e = w[d + j]
        v0 -= g[K_Z + j] * e
        v3 -= g[K_PSI + j] * e
        if j > X_DPHI:
            o1 += g[K_PHI + j] * e
        if j < X_THETA or j > X_DTHETA:
            o2 += g[K_THETA + j] * e
    k_phi = g[K_PHI + X_PHI]
    k_th = g[K_THETA + X_THETA]
    phi_c = phi_r - o1 / k_phi if k_phi > 0.0 else phi_r
    theta_c = theta_r - o2 / k_th if k_th > 0.0 else theta_r
    phi_c, theta_c = cone_angles_cs(phi_c, theta_c, pm[P_COS_TILT], pm[P_SIN_TILT])
    v1 = -sy / grav - k_phi * (xm[X_PHI] - phi_c) - g[K_PHI + X_DPHI] * w[d + X_DPHI]
    v2 = sx / grav - k_th * (xm[X_THETA] - theta_c) - g[K_THETA + X_DTHETA] * w[d + X_DTHETA]
    if k_phi <= 0.0:
        v1 -= o1
    if k_th <= 0.0:
        v2 -= o2
    bz = grav + v0
    if bz < ACC_Z_FLOOR:
        bz = ACC_Z_FLOOR
    u[U_THRUST] = pm[P_M] * bz / (math.cos(xm[X_PHI]) * math.cos(xm[X_THETA]))
    u[U_ROLL] = v1 * pm[P_INV_B1]
    u[U_PITCH] = v2 * pm[P_INV_B2]
    u[U_YAW] = v3 * pm[P_INV_B3]
    aux[A_PHID] = phi_c
    aux[A_THETAD] = theta_c
    aux[A_PSID] = r[R_PSI]
