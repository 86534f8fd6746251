"""Rotor reaction torque: body plus rotors balance the external torque (docs/model.md §2).

The full plant's angular momentum about the centre of mass, in the world frame, is
``H_W = R (I ω + Jr Ωr e3)`` (body, plus the rotors' spin ``Ωr = Ω1 − Ω2 + Ω3 − Ω4``).
Motor torques are internal, so ``dH_W/dt`` must equal the external torque in the world
frame: the rotors' aerodynamic moments, the rotational drag and the disturbance torque.
The test integrates that torque alongside the state and compares it with H_W computed
from the state: both are written here from the physics, not taken from the plant code.
"""

import math

import numpy as np
import pytest

import quadbench as qb
from quadbench.metrics import O_ROTOR_REACTION
from quadbench.sim import prepare


def _rotation(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _momentum(s, p):
    omega = s[10:13]
    spin = p.jr * (s[13] - s[14] + s[15] - s[16])
    h_body = np.array([p.Ixx * omega[0], p.Iyy * omega[1], p.Izz * omega[2] + spin])
    return _rotation(s[6:10]) @ h_body


def _external_torque_world(s, p, tau_d):
    w = s[13:17]
    f = p.kf * w * np.abs(w)  # rotor thrusts
    aero = np.array([p.l * (f[3] - f[1]), p.l * (f[0] - f[2]),
                     p.km / p.kf * (-f[0] + f[1] - f[2] + f[3])])
    return _rotation(s[6:10]) @ (aero - p.kr * s[10:13] + tau_d)


def _manoeuvre(rotor_reaction, dt=2e-4, t_end=0.6):
    """Yaw, roll and pitch steps of the rotor commands, tumbling start; returns the worst
    mismatch |H_W(t) − H_W(0) − ∫ τ_ext dt| and the largest |H_W(t) − H_W(0)|."""
    p = qb.QuadParams.paper().with_physical_drag()
    hover = p.hover_omega
    s = np.zeros(17)
    s[6:10] = [math.cos(0.2), math.sin(0.2) * 0.6, math.sin(0.2) * 0.8, 0.0]
    s[10:13] = [1.5, -2.0, 3.0]
    s[13:17] = hover
    tau_d = np.array([2e-4, -1e-4, 3e-4])
    pattern = [(1.0, 1.2, 1.0, 1.2), (1.3, 1.0, 0.7, 1.0), (1.0, 0.6, 1.0, 1.4),
               (0.8, 1.1, 0.9, 1.2), (1.0, 1.0, 1.0, 1.0)]

    def rhs(y, cmd):
        ds = qb.full_dynamics(y[:17], cmd, p, torque=tau_d, rotor_reaction=rotor_reaction)
        return np.concatenate([ds, _external_torque_world(y[:17], p, tau_d)])

    y = np.concatenate([s, np.zeros(3)])
    h0 = _momentum(s, p)
    worst = change = 0.0
    n = int(round(t_end / dt))
    for k in range(n):
        cmd = hover * np.array(pattern[(k * len(pattern)) // n])
        k1 = rhs(y, cmd)
        k2 = rhs(y + 0.5 * dt * k1, cmd)
        k3 = rhs(y + 0.5 * dt * k2, cmd)
        k4 = rhs(y + dt * k3, cmd)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        dh = _momentum(y[:17], p) - h0
        worst = max(worst, float(np.max(np.abs(dh - y[17:]))))
        change = max(change, float(np.max(np.abs(dh))))
    return worst, change


def test_angular_momentum_balances_external_torque_with_rotor_reaction():
    worst, change = _manoeuvre(rotor_reaction=True)
    assert change > 1e-4  # the manoeuvre really changes the momentum
    assert worst <= 1e-8


def test_without_rotor_reaction_the_balance_fails():
    # the check is sensitive: dropping −Jr dΩr/dt breaks it by orders of magnitude
    worst, _ = _manoeuvre(rotor_reaction=False)
    assert worst > 1e-5


@pytest.mark.parametrize(("plant", "expected"), [("full", 1.0), ("paper", 0.0)])
def test_rotor_reaction_is_on_in_the_full_plant_by_default(plant, expected):
    assert prepare("pd", "paper-nominal", plant=plant).opts[O_ROTOR_REACTION] == expected
    off = prepare("pd", "paper-nominal", plant=plant, rotor_reaction=False)
    assert off.opts[O_ROTOR_REACTION] == 0.0
