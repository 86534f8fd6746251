"""Named, versioned scenarios (SPEC §8) shared by the CLI, the report and the tests."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .disturbances import Disturbance, PaperRamp
from .errors import UnknownNameError
from .params import QuadParams
from .trajectories import Helix, Hover, Trajectory

__all__ = ["SCENARIOS", "Scenario", "scenario", "scenarios"]


@dataclass(frozen=True)
class Scenario:
    """Everything that defines a run except the controller.

    Attributes
    ----------
    name, version : str, int
        Registry name and version (bumped whenever the numbers it produces change).
    description : str
        One line for listings and reports.
    trajectory : Trajectory
        Reference.
    duration : float
        Simulated time [s].
    dt : float
        RK4 step [s].
    ctrl_every : int
        Control period in steps (zero-order hold between).
    disturbances : tuple of Disturbance
        Time-dependent disturbances (summed).
    plant : str
        ``"paper"`` (SPEC §1) or ``"full"`` (SPEC §2).
    actuators : str
        ``"ideal"`` (U passes unchanged; tilt limit 80°) or ``"physical"`` (rotor-speed
        limits; the vehicle's tilt limit).
    params : QuadParams
        Vehicle.
    seed : int
        Seed of the run's random generator (noise).
    noise_std : tuple of 12 floats
        Measurement-noise standard deviation per paper-order state.
    """

    name: str
    version: int
    description: str
    trajectory: Trajectory
    duration: float
    dt: float = 1e-3
    ctrl_every: int = 1
    disturbances: tuple[Disturbance, ...] = ()
    plant: str = "paper"
    actuators: str = "ideal"
    params: QuadParams = field(default_factory=QuadParams.paper)
    seed: int = 0
    noise_std: tuple[float, ...] = (0.0,) * 12


_PAPER_T = 20.0 * math.pi  # one turn of the helix (ω = 0.1 rad/s)

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("paper-nominal", 1, "paper helix, no disturbance (SPEC §8)", Helix(), _PAPER_T),
        Scenario("paper-ramp", 1, "paper helix + 9 N/s ramp on x, y, z from t = 10 s capped at "
                 "9 N, times the disturbance scale (SPEC §7-8)", Helix(), _PAPER_T,
                 disturbances=(PaperRamp(),)),
        Scenario("hover", 1, "hold (0, 0, 1) m for 10 s", Hover(z=1.0), 10.0),
    )
}


def scenario(name: str) -> Scenario:
    """Return the registered scenario ``name``."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise UnknownNameError("scenario", name, sorted(SCENARIOS)) from None


def scenarios() -> list[str]:
    """Return the registered scenario names."""
    return list(SCENARIOS)
