"""Shared allocation: commanded acceleration → thrust and attitude references (docs/model.md §4).

The tilt limit is a cone on the real tilt, the angle between body z and world z
(``cos tilt = cφ cθ``, PX4's meaning of a tilt limit), never a clip of φd and θd one by
one (that lets the real tilt reach ``acos(cos²α)``, 54° for α = 40°). When the commanded
thrust direction ``(ax, ay, az + g)`` lies outside the cone its horizontal part is shrunk,
keeping its heading, until it lies on the cone; thrust and angles are computed from the
result (docs/model.md §4). The physical setting uses the vehicle's ``max_tilt`` (40° for the
``paper`` preset), the ideal setting 80°.
"""

from __future__ import annotations

import math

from numba import njit

from .._jit.kmath import fast_atan, fast_atan2, fast_atan2_flag, fast_sincos, fast_sincos_flag, sqrt
from ..params import P_G, P_M, P_SIN_TILT, P_TAN_TILT

__all__ = ["ACC_Z_FLOOR", "AL_PHI", "AL_THETA", "AL_THRUST", "allocate", "allocate_paper",
           "cone_angles", "cone_angles_cs", "cone_horizontal", "wrap_angle", "wrap_angle_flag",
           "wrap_angle_ok"]

ACC_Z_FLOOR = 0.5
"""Floor on az + g [m/s²]: thrust can only push up, and the atan2 form needs a sign."""

AL_THRUST, AL_PHI, AL_THETA = 0, 1, 2
"""Slots of the output ``out`` (3,) of :func:`allocate` and :func:`allocate_paper`:
U1 [N], φd [rad], θd [rad]."""


@njit(cache=True, forceinline=True, error_model="numpy")
def wrap_angle(a):
    """Wrap an angle difference to [−π, π) [rad]."""
    if -math.pi <= a < math.pi:  # the usual case, without a float modulo
        return a
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, forceinline=True, error_model="numpy")
def wrap_angle_ok(a):
    """Return ``(a, ok)``: ``a`` is its own wrap to [−π, π) where ``ok`` (no float modulo).

    For lane passes (see :func:`quadbench._jit.kmath.fast_sincos_ok`); a lane where ``ok`` is
    false is redone with :func:`wrap_angle`.
    """
    return a, (a >= -math.pi) & (a < math.pi)


@njit(cache=True, forceinline=True, error_model="numpy")
def wrap_angle_flag(a, lane=None):
    """Return ``(wrap, ok)``, as a lane form or as the law needs it.

    :func:`wrap_angle_ok` where ``lane`` is True, else :func:`wrap_angle` with ``ok``
    True; ``lane`` as for :func:`quadbench._jit.kmath.fast_sincos_flag` (None in a law).
    """
    if lane is not None and lane:
        return wrap_angle_ok(a)
    return wrap_angle(a), True


@njit(cache=True, forceinline=True, error_model="numpy")
def _clip(v, lim):
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


@njit(cache=True, forceinline=True, error_model="numpy")
def cone_horizontal(ax, ay, bz, tan_tilt):
    """Shrink the horizontal part of ``(ax, ay, bz)`` onto the tilt cone, keeping its heading.

    Parameters
    ----------
    ax, ay : float
        Horizontal part of the commanded thrust direction (acceleration, world frame).
    bz : float
        Its vertical part, ``az + g`` floored (> 0).
    tan_tilt : float
        tan α of the cone half-angle α ∈ (0, π/2) (``P_TAN_TILT``) [-].

    Returns
    -------
    (float, float)
        ``(ax, ay)`` unchanged if ``‖(ax, ay)‖ ≤ bz tan α``, else scaled by
        ``bz tan α/‖(ax, ay)‖``: the direction then makes exactly the angle α with world z.
    """
    lim = bz * tan_tilt
    h2 = ax * ax + ay * ay
    if h2 > lim * lim:
        k = lim / sqrt(h2)
        return ax * k, ay * k
    return ax, ay


@njit(cache=True, forceinline=True, error_model="numpy")
def cone_angles_cs(phi, theta, ct, st):
    """Bring a roll/pitch target inside the tilt cone ``acos(cos φ cos θ) ≤ α``.

    For laws that produce attitude angles rather than an acceleration (the small-angle
    allocation of ``pd-hover``, the attitude set-point implied by LQR's gain matrix). The
    target's thrust direction in the yaw frame, ``(cφ sθ, −sφ, cφ cθ)``, is tilted back
    onto the cone keeping its heading, and the angles are recomputed from it:
    ``φ = −asin(d_y)``, ``θ = atan2(d_x, d_z)``. Inside the cone the angles are returned
    unchanged. Angles past ±90° (possible for a linear law far from hover) are first scaled
    down together to ±90°, where the heading of the direction is still that of the target.

    Parameters
    ----------
    phi, theta : float
        Roll and pitch target [rad].
    ct, st : float
        cos α and sin α of the cone half-angle α ∈ (0, π/2) (``P_COS_TILT``,
        ``P_SIN_TILT``) [-].

    Returns
    -------
    (float, float)
        Roll and pitch [rad] with ``acos(cos φ cos θ) ≤ α``.
    """
    big = max(abs(phi), abs(theta))
    half_pi = 0.5 * math.pi
    if big > half_pi:
        phi *= half_pi / big
        theta *= half_pi / big
    sphi, cphi = fast_sincos(phi)
    sth, cth = fast_sincos(theta)
    if cphi * cth >= ct:
        return phi, theta
    hx = cphi * sth
    hy = -sphi
    hn = math.sqrt(hx * hx + hy * hy)
    dy = st * hy / hn
    return -math.asin(dy), fast_atan2(st * hx / hn, ct)


@njit(cache=True, forceinline=True, error_model="numpy")
def cone_angles(phi, theta, tilt):
    """:func:`cone_angles_cs` for a cone half-angle ``tilt`` [rad] in (0, π/2)."""
    return cone_angles_cs(phi, theta, math.cos(tilt), math.sin(tilt))


@njit(cache=True, forceinline=True, error_model="numpy")
def allocate(ax, ay, az, psi, pm, out, lane=None):
    """Allocate exactly, asin-free, with the tilt cone (docs/model.md §4): ``out = [U1, φd, θd]``.

    Parameters
    ----------
    ax, ay, az : float
        Commanded acceleration in the world frame [m/s²] (gravity not included).
    psi : float
        Measured yaw [rad].
    pm : ndarray (NP,)
        Controller model parameters (mass, g, tilt limit).
    out : ndarray (3,)
        Output: U1 [N], φd [rad], θd [rad].
    lane : None or bool
        True in a lane pass: no library call; returns False where the fast sine or atan2
        does not hold (the lane is then redone by the law). None (the default) in a law
        (see :func:`quadbench._jit.kmath.fast_sincos_flag`).

    Returns
    -------
    bool
        True (always, unless ``lane``).

    Notes
    -----
    With ``bz = max(az + g, ACC_Z_FLOOR)`` the thrust direction ``a = (ax, ay, bz)`` is
    first brought inside the cone (:func:`cone_horizontal`); then, with
    ``n = ax cψ + ay sψ`` and ``e = ax sψ − ay cψ``,
    ``θd = atan2(n, bz)``, ``φd = atan(cθd e/bz) = atan(e/‖(n, bz)‖)`` and
    ``U1 = m ‖a‖``. The body z axis of (φd, θd, ψ) is exactly ``a/‖a‖``, so the real tilt
    of the target is ``acos(bz/‖a‖) ≤ max_tilt``; when the cone bites the vertical
    acceleration is kept (altitude first) and the horizontal one is reduced.
    """
    bz = az + pm[P_G]
    if bz < ACC_Z_FLOOR:
        bz = ACC_Z_FLOOR
    ax, ay = cone_horizontal(ax, ay, bz, pm[P_TAN_TILT])
    spsi, cpsi, ok = fast_sincos_flag(psi, lane)
    n = ax * cpsi + ay * spsi
    e = ax * spsi - ay * cpsi
    d = sqrt(n * n + bz * bz)
    out[AL_THRUST] = pm[P_M] * sqrt(d * d + e * e)
    out[AL_PHI] = fast_atan(e / d)
    out[AL_THETA], ok2 = fast_atan2_flag(n, bz, lane)
    return ok & ok2


@njit(cache=True, forceinline=True, error_model="numpy")
def allocate_paper(ax, ay, az, phi, theta, psi, pm, out):
    """Allocate as the paper does (docs/model.md §4), with the tilt cone; ``out = [U1, φd, θd]``.

    ``U1 = m (az + g)/(cφ cθ)`` with the measured angles, ``Ux = m ax/U1``,
    ``Uy = m ay/U1``, ``φd = asin(Ux sψ − Uy cψ)``, ``θd = asin((Ux cψ + Uy sψ)/cφd)``.
    ``(Ux, Uy)`` is the horizontal part of the unit thrust direction the law asks for
    (``cos tilt = cφd cθd = √(1 − Ux² − Uy²)``), so the cone is ``‖(Ux, Uy)‖ ≤ sin α``:
    a longer vector is shrunk keeping its heading. Both asin arguments then lie in
    [−sin α, sin α] and the target's real tilt is at most α.
    """
    g = pm[P_G]
    m = pm[P_M]
    bz = az + g
    if bz < ACC_Z_FLOOR:
        bz = ACC_Z_FLOOR
    u1 = m * bz / (fast_sincos(phi)[1] * fast_sincos(theta)[1])
    ux = m * ax / u1
    uy = m * ay / u1
    lim = pm[P_SIN_TILT]
    h2 = ux * ux + uy * uy
    if h2 > lim * lim:
        k = lim / math.sqrt(h2)
        ux *= k
        uy *= k
    spsi, cpsi = fast_sincos(psi)
    sphi = ux * spsi - uy * cpsi
    phi_d = math.asin(sphi)
    # |ux cψ + uy sψ| ≤ √(sin²α − sφd²) ≤ cφd: no clip needed beyond round-off
    theta_d = math.asin(_clip((ux * cpsi + uy * spsi) / math.sqrt(1.0 - sphi * sphi), 1.0))
    out[AL_THRUST] = u1
    out[AL_PHI] = phi_d
    out[AL_THETA] = theta_d
