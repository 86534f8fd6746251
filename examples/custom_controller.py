"""A controller written by a user, in plain Python, plugged into the compiled plant.

The policy gets the time, the measured paper-order state and the reference row, and
returns U = [U1, U2, U3, U4]. :func:`quadbench.sim.stepper.simulate_policy` scores it with the
same metrics and collapse rules as the built-in controllers.

Run: ``python examples/custom_controller.py``
"""

from __future__ import annotations

import math

import numpy as np

import quadbench as qb
from quadbench.layout import R_A, R_P, R_V
from quadbench.sim.stepper import simulate_policy


def make_policy(params: qb.QuadParams, kp: float = 4.0, kd: float = 3.0,
                kp_att: float = 200.0, kd_att: float = 28.0):
    """Return a near-hover PD cascade with acceleration feedforward (small-angle allocation)."""
    m, g, l = params.m, params.g, params.l  # noqa: E741

    def policy(t: float, x: np.ndarray, r: np.ndarray) -> list[float]:
        phi, dphi, theta, dtheta, psi, dpsi, z, dz, px, dx, py, dy = x
        ax = r[R_A] + kp * (r[R_P] - px) + kd * (r[R_V] - dx)
        ay = r[R_A + 1] + kp * (r[R_P + 1] - py) + kd * (r[R_V + 1] - dy)
        az = r[R_A + 2] + kp * (r[R_P + 2] - z) + kd * (r[R_V + 2] - dz)
        u1 = m * (g + az) / (math.cos(phi) * math.cos(theta))
        # small-angle inversion of ẍ = (θ cψ + φ sψ) g, ÿ = (θ sψ − φ cψ) g
        theta_d = (ax * math.cos(psi) + ay * math.sin(psi)) / g
        phi_d = (ax * math.sin(psi) - ay * math.cos(psi)) / g
        u2 = params.Ixx / l * (kp_att * (phi_d - phi) - kd_att * dphi)
        u3 = params.Iyy / l * (kp_att * (theta_d - theta) - kd_att * dtheta)
        u4 = params.Izz * (kp_att / 4 * (0.0 - psi) - kd_att / 2 * dpsi)
        return [u1, u2, u3, u4]

    return policy


def main(duration: float | None = 30.0) -> dict[str, float]:
    """Compare the user's controller with the built-in ``pd`` on the paper helix."""
    kw = {} if duration is None else {"duration": duration}
    mine = simulate_policy(make_policy(qb.QuadParams.paper()), "paper-nominal", name="mine",
                           **kw)
    builtin = qb.simulate("pd", "paper-nominal", **kw)
    for res in (mine, builtin):
        print(f"{res.controller:5s} {res.status:9s} rmse_pos = {res.metrics['rmse_pos']:.4f} m")
    return {"mine": mine.metrics["rmse_pos"], "pd": builtin.metrics["rmse_pos"]}


if __name__ == "__main__":
    main()
