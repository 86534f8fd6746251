"""A custom reference from waypoints (minimum-snap polynomial) tracked by two controllers.

Run: ``python examples/custom_trajectory.py``
"""

from __future__ import annotations

from dataclasses import replace

import quadbench as qb
from quadbench.scenarios import scenario
from quadbench.trajectories import Waypoints


def main(duration: float = 16.0) -> dict[str, float]:
    """Fly a square at changing heights; print and return each controller's RMSE [m]."""
    square = Waypoints(points=((0, 0, 1), (3, 0, 2), (3, 3, 3), (0, 3, 2), (0, 0, 1)),
                       times=(0.0, 4.0, 8.0, 12.0, 16.0))
    scn = replace(scenario("hover"), name="square", description="waypoint square",
                  trajectory=square, duration=duration)
    out = {}
    for name in ("se3", "bsc", "pd"):
        res = qb.simulate(name, scn)
        out[name] = res.metrics["rmse_pos"]
        print(f"{name:4s} {res.status:9s} rmse_pos = {res.metrics['rmse_pos']:.4f} m")
    return out


if __name__ == "__main__":
    main()
