"""Named, versioned scenarios (docs/model.md §8) shared by the CLI, the report and the tests."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ._checks import integer, safe_name, text
from .disturbances import ConstantForce, Disturbance, DrydenWind, PaperRamp
from .errors import UnknownNameError
from .params import QuadParams
from .trajectories import Helix, Hover, Lemniscate, Trajectory

__all__ = ["SCENARIOS", "Scenario", "scenario", "scenarios"]


@dataclass(frozen=True)
class Scenario:
    """Everything that defines a run except the controller.

    Attributes
    ----------
    name, version : str, int
        Registry name (:data:`quadbench._checks.NAME_RULE`: lowercase letters, digits,
        ``-`` and ``_``) and version (>= 0, bumped whenever the numbers it produces change).
    description : str
        One line of printable text (at most 200 characters) for listings and reports.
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
        ``"paper"`` (docs/model.md §1) or ``"full"`` (docs/model.md §2).
    actuators : str
        ``"ideal"`` (U passes unchanged; tilt limit 80°) or ``"physical"`` (rotor-speed
        limits; the vehicle's tilt limit).
    params : QuadParams
        Vehicle.
    seed : int
        Seed of the run's random generator (noise).
    noise_std : tuple of 12 floats
        Measurement-noise standard deviation per paper-order state.
    model_mass_factor : float
        The controller's model believes the mass is ``factor × m`` (parameter mismatch).
    rotor_effectiveness : tuple of 4 floats
        Thrust and torque factor of each rotor (1 healthy; motor loss of effectiveness).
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
    model_mass_factor: float = 1.0
    rotor_effectiveness: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        # the text fields are printed and written into files (tables, TOML, CSV headers);
        # the numbers are checked by quadbench.sim.prepare, which names its overrides
        safe_name("Scenario.name", self.name)
        integer("Scenario.version", self.version, low=0)
        text("Scenario.description", self.description)


_PAPER_T = 20.0 * math.pi  # one turn of the helix (ω = 0.1 rad/s)

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("paper-nominal", 1, "paper helix, no disturbance (docs/model.md §8)", Helix(),
                 _PAPER_T),
        Scenario("paper-ramp", 1, "paper helix + 9 N/s ramp on x, y, z from t = 10 s capped at "
                 "9 N, times the disturbance scale (docs/model.md §7-8)", Helix(), _PAPER_T,
                 disturbances=(PaperRamp(),)),
        Scenario("hover", 1, "hold (0, 0, 1) m for 10 s", Hover(z=1.0), 10.0),
        Scenario("hover-gust", 1, "hold (0, 0, 1) m; 0.3 N side gust (x, y) from t = 5 s",
                 Hover(z=1.0), 20.0, disturbances=(ConstantForce(force=(0.3, 0.3, 0.0),
                                                                 t0=5.0),)),
        Scenario("lemniscate-dryden", 1, "figure eight in Dryden turbulence (σ 1 m/s, mean "
                 "2 m/s), physical drag", Lemniscate(), 30.0,
                 disturbances=(DrydenWind(mean=(2.0, 0.0, 0.0), seed=1),),
                 params=QuadParams.paper().with_physical_drag()),
        Scenario("helix-noise", 1, "paper helix with seeded sensor noise (1 cm, 0.3°, "
                 "0.02 m/s, 1°/s)", Helix(), _PAPER_T,
                 noise_std=(0.005, 0.02, 0.005, 0.02, 0.005, 0.02, 0.01, 0.02, 0.01, 0.02,
                            0.01, 0.02)),
        Scenario("hover-motor-loss", 1, "hold (0, 0, 1) m with rotor 1 at 70 % effectiveness, "
                 "physical actuators", Hover(z=1.0), 20.0, actuators="physical",
                 rotor_effectiveness=(0.7, 1.0, 1.0, 1.0)),
        Scenario("helix-mass-mismatch", 1, "paper helix; controllers believe the mass is 20 % "
                 "lower than it is", Helix(), _PAPER_T, model_mass_factor=0.8),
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
