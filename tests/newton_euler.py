"""Reference physics written out by hand for the tests (Newton–Euler, vector form).

Nothing here imports quadbench's kernels: rotations come from
``scipy.spatial.transform.Rotation``, rotor forces and moments from the rotor geometry
(docs/model.md §1: rotor 1 at −x_b, 2 at −y_b, 3 at +x_b, 4 at +y_b; rotors 1 and 3 spin
counter-clockwise seen from +z_b), rigid-body rates from Euler's equations with the rotors'
angular momentum. Parameters are read by field name from a ``QuadParams``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

E3 = np.array([0.0, 0.0, 1.0])
SPIN = np.array([1.0, -1.0, 1.0, -1.0])
"""Rotor spin directions: +1 means the rotor's angular velocity points along +z_b."""


def rotor_positions(l: float) -> np.ndarray:
    """Rotor hub positions in the body frame [m], rows 1..4."""
    return np.array([[-l, 0.0, 0.0], [0.0, -l, 0.0], [l, 0.0, 0.0], [0.0, l, 0.0]])


def rot_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body→world rotation R = Rz(ψ) Ry(θ) Rx(φ) (intrinsic Z-Y-X)."""
    return Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()


def rotor_wrench(thrusts: np.ndarray, p) -> tuple[float, np.ndarray]:
    """Total thrust [N] and body moment [N·m] of rotor thrusts ``kf Ω|Ω|`` [N] (4,).

    Each rotor pushes along +z_b at its hub; its aerodynamic drag torque ``km/kf`` times its
    thrust opposes its spin and reaches the body through the motor.
    """
    pos = rotor_positions(p.l)
    moment = np.zeros(3)
    for i in range(4):
        moment += np.cross(pos[i], thrusts[i] * E3)
        moment += -SPIN[i] * (p.km / p.kf) * thrusts[i] * E3
    return float(np.sum(thrusts)), moment


def geometry_matrix(p) -> np.ndarray:
    """The 4×4 map from squared rotor speeds to U = [U1, U2, U3, U4] built from geometry.

    U1 is the total thrust, U2 and U3 the roll and pitch moments divided by the arm, U4 the
    yaw moment.
    """
    a = np.zeros((4, 4))
    for i in range(4):
        w2 = np.zeros(4)
        w2[i] = 1.0
        thrust, moment = rotor_wrench(p.kf * w2, p)
        a[:, i] = [thrust, moment[0] / p.l, moment[1] / p.l, moment[2]]
    return a


def inertia(p) -> np.ndarray:
    """Inertia tensor [kg·m²] (principal axes along the body axes)."""
    return np.diag([p.Ixx, p.Iyy, p.Izz])


def paper_rhs_ref(x, u, p, force=(0.0, 0.0, 0.0), omega_r=0.0, torque=(0.0, 0.0, 0.0)):
    """Right-hand side of the small-angle model (docs/model.md §1), from Newton–Euler.

    The paper model takes the Euler-angle rates for the body rates ω; with that
    simplification Euler's equations ``I ω̇ = τ − ω × Iω − ω × h`` (h = Jr Ωr e3) give the
    angular rows, Newton's law with the Z-Y-X thrust direction ``R e3`` the others.
    """
    x = np.asarray(x, dtype=float)
    rates = x[[1, 3, 5]]
    i_b = inertia(p)
    h = p.jr * omega_r * E3
    tau = np.array([p.l * u[1], p.l * u[2], u[3]]) - p.kr * rates + np.asarray(torque)
    wdot = np.linalg.solve(i_b, tau - np.cross(rates, i_b @ rates) - np.cross(rates, h))
    r = rot_zyx(x[0], x[2], x[4])
    v = x[[9, 11, 7]]
    acc = (r @ E3 * u[0] - p.kt * v + np.asarray(force)) / p.m - p.g * E3
    out = np.empty(12)
    out[[0, 2, 4]] = rates
    out[[1, 3, 5]] = wdot
    out[[6, 8, 10]] = x[[7, 9, 11]]
    out[7], out[9], out[11] = acc[2], acc[0], acc[1]
    return out


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (w, x, y, z)."""
    aw, av = a[0], a[1:]
    bw, bv = b[0], b[1:]
    return np.concatenate([[aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)])


def rotation_of(q_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion stored (w, x, y, z)."""
    q = np.asarray(q_wxyz, dtype=float)
    return Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()


def full_rhs_ref(s, omega_cmd, p, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0),
                 rotor_reaction=False):
    """Right-hand side of the full rigid body with motors (docs/model.md §2), from Newton–Euler.

    State: p_W, v_W, q (w, x, y, z) body→world, ω_B, rotor speeds Ω (17,).
    """
    s = np.asarray(s, dtype=float)
    v, q, w, om = s[3:6], s[6:10], s[10:13], s[13:17]
    r = rotation_of(q)
    thrusts = p.kf * om * np.abs(om)
    thrust, moment = rotor_wrench(thrusts, p)
    out = np.zeros(17)
    out[0:3] = v
    out[3:6] = (r @ E3 * thrust - p.kt * v + np.asarray(force)) / p.m - p.g * E3
    out[6:10] = 0.5 * quat_mul(q, np.concatenate([[0.0], w]))
    if p.tau_m > 0:
        out[13:17] = (np.asarray(omega_cmd) - om) / p.tau_m
    i_b = inertia(p)
    h = p.jr * (SPIN @ om) * E3
    tau = moment - p.kr * w + np.asarray(torque)
    if rotor_reaction:  # the motors' torque that accelerates the rotors reacts on the body
        tau = tau - p.jr * (SPIN @ out[13:17]) * E3
    out[10:13] = np.linalg.solve(i_b, tau - np.cross(w, i_b @ w) - np.cross(w, h))
    return out


def total_angular_momentum_world(s, p) -> np.ndarray:
    """Angular momentum of body plus rotors about the centre of mass, world frame."""
    s = np.asarray(s, dtype=float)
    r = rotation_of(s[6:10])
    l_b = inertia(p) @ s[10:13] + p.jr * (SPIN @ s[13:17]) * E3
    return r @ l_b
