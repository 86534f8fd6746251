"""Build runs from registry names: :func:`prepare`, :func:`check_run` and :class:`RunSetup`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np

from .._checks import boolean, integer, nonneg, positive, vector
from .._core.interface import PLANT_FULL, PLANT_PAPER
from .._jit.rng import check_seed, seed_key
from ..control.gains import Gains
from ..control.registry import ControllerSpec, controller_spec
from ..disturbances import Disturbance, programs, sample_all
from ..errors import InvalidParameterError, quote
from ..layout import NAUX, NDIST, NREF, NS, NU, NX, R_P, R_PSI, X_PSI, X_X, X_Y, X_Z
from ..metrics import (
    NOPT,
    O_BAND,
    O_COLLAPSE_GRACE,
    O_COLLAPSE_RADIUS,
    O_COLLAPSE_TILT,
    O_ONSET,
    O_ROTOR_REACTION,
    O_SSE_START,
    O_WEIGHT,
)
from ..params import QuadParams
from ..scenarios import Scenario
from ..scenarios import scenario as get_scenario
from ..store import resources
from ..trajectories import NTRAJ, Trajectory

__all__ = ["ACTUATORS", "IDEAL_TILT", "MAX_STEPS", "PLANTS", "SHRINK_HINT", "RunSetup",
           "check_run", "log_rows", "log_width", "prepare", "run_memory", "tables_needed"]

PLANTS = ("paper", "full")
ACTUATORS = ("ideal", "physical")
IDEAL_TILT = math.radians(80.0)
"""Tilt cone of the ideal (paper) setting [rad]: 80° on the real tilt acos(cos φ cos θ),
applied like the vehicle's max_tilt in the physical setting. The paper states no limit, and
an Euler-angle allocation cannot pass 90° (docs/model.md §4)."""
MAX_STEPS = 50_000_000
"""Most RK4 steps of one run (duration / dt)."""

_OVERRIDES = (
    "actuators", "collapse_grace", "collapse_radius", "collapse_tilt", "ctrl_every", "ctrl_params",
    "disturbance_scale", "disturbances", "dt", "duration", "gains", "log_every", "noise_std",
    "params", "plant", "recovery_band", "rotor_effectiveness", "rotor_reaction", "seed",
    "trajectory", "x0",
)


@dataclass(frozen=True)
class RunSetup:
    """A run reduced to the flat arrays the engine takes (see :func:`engine.run_impl`).

    ``traj``/``tdata``/``ref_table`` are the reference program (a table only for a
    trajectory without one), ``dprog``/``dtable`` the disturbance program and the table of
    the disturbances without one. ``seed`` is the user's seed and ``seed_key`` the noise
    generator's kernel key derived from it (:func:`quadbench._jit.rng.seed_key`).
    """

    controller: str
    scenario: str
    spec: ControllerSpec
    plant: int
    physical: bool
    p_plant: np.ndarray
    eff: np.ndarray
    gains: np.ndarray
    p_ctrl: np.ndarray
    x0: np.ndarray
    trajectory: Trajectory
    disturbances: tuple[Disturbance, ...]
    traj: np.ndarray
    tdata: np.ndarray
    ref_table: np.ndarray
    dprog: np.ndarray
    dtable: np.ndarray
    dist_scale: np.ndarray
    noise_std: np.ndarray
    seed: int
    seed_key: int
    dt: float
    n_steps: int
    ctrl_every: int
    opts: np.ndarray
    onset: float | None
    config: dict[str, Any]

    @property
    def n_control(self) -> int:
        """Control instants of the run: every ``ctrl_every`` steps, and the end."""
        return self.n_steps // self.ctrl_every + 1 + (1 if self.n_steps % self.ctrl_every
                                                      else 0)

    def reference(self, t: np.ndarray) -> np.ndarray:
        """Return the reference rows (len(t), NREF) at times ``t`` [s], as the engine sees them."""
        return self.trajectory.sample(t)

    def disturbance(self, t: np.ndarray) -> np.ndarray:
        """Disturbance rows (len(t), NDIST) at times ``t`` [s], at disturbance scale 1."""
        return sample_all(self.disturbances, np.asarray(t, dtype=float))

    def grid(self, every: int = 1) -> np.ndarray:
        """Return the times [s] of every ``every``-th integration step, ``k·dt``."""
        return np.arange(0, self.n_steps + 1, every) * self.dt


def _choice(name: str, value: Any, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise InvalidParameterError(f"{name} must be one of {', '.join(choices)}, "
                                    f"got {quote(value)}")
    return value


def _gains(spec: ControllerSpec, value: Gains | Mapping[str, float] | None) -> Gains:
    if value is None:
        return spec.default_gains()
    if isinstance(value, Gains):
        if type(value) is not spec.gains_type:  # exact: a subclass has other fields
            raise InvalidParameterError(
                f"gains for {spec.name!r} must be {spec.gains_type.__name__}, "
                f"got {type(value).__name__}"
            )
        return value
    if isinstance(value, Mapping):
        bad = [k for k in value if not isinstance(k, str)]
        if bad:
            raise InvalidParameterError(f"gains: keys must be gain names, got {quote(bad[0])}")
        return spec.default_gains().with_values(**value)
    raise InvalidParameterError(f"gains must be a Gains object or a mapping, got {quote(value)}")


def tables_needed(trajectory: Trajectory, disturbances: Sequence[Disturbance]
                  ) -> tuple[bool, bool]:
    """Whether a run samples a reference table and a disturbance table.

    Built-in trajectories and deterministic disturbances are programs the engine evaluates
    itself; only a user's trajectory class and stochastic or user disturbances are sampled
    into tables (see :func:`prepare`).
    """
    return (trajectory.program() is None,
            any(d.program() is None for d in disturbances))


def log_rows(n_steps: int, ctrl_every: int, log_every: int) -> int:
    """Return the rows of a run's log: every ``log_every``-th control step (0: none)."""
    n_ctrl = n_steps // max(ctrl_every, 1) + 1
    return 0 if log_every <= 0 else (n_ctrl + log_every - 1) // log_every


def log_width(full: bool) -> int:
    """Return the float64 values a logged row takes (the full plant logs its state too)."""
    # t, x, s (full plant only), u, aux, and the reference rows the result samples
    return 1 + NX + (NS if full else 0) + NU + NAUX + NREF


def run_memory(n_steps: int, ctrl_every: int = 1, log_every: int = 0, *,
               ref_table: bool = True, dist_table: bool = True, full: bool = True
               ) -> dict[str, int]:
    """Itemised memory estimate of one run [bytes]: the tables :func:`prepare` samples.

    The reference rows at the control instants (``ref_table``: a trajectory without a
    program) and the disturbance rows at every half step (``dist_table``: disturbances
    without a program), with their time grids, and the log :func:`run_setup` keeps
    (``log_every`` 0: none; ``full``: the full plant's state is logged too). The defaults
    are the largest case. This is the one place that states what a run allocates; change
    it with ``prepare``.
    """
    n_ctrl = n_steps // max(ctrl_every, 1) + 2
    tables = {"reference table": resources.table_bytes(n_ctrl, NREF + 2) if ref_table else 0,
              "disturbance table": (resources.table_bytes(2 * n_steps + 1, NDIST + 1)
                                    if dist_table else 0)}
    return resources.run_memory(tables, log_rows(n_steps, ctrl_every, log_every),
                                log_width(full))


SHRINK_HINT = ("shrink it: a shorter duration, a larger dt, or log_every=N to log every N-th "
           "control step (0: none)")


def _scenario(scenario: Any) -> Scenario:
    if isinstance(scenario, str):
        return get_scenario(scenario)
    if isinstance(scenario, Scenario):
        return scenario
    raise InvalidParameterError(f"scenario must be a scenario name or a Scenario, "
                                f"got {quote(scenario)}")


def _prepare(controller: Any, scenario: Any, overrides: dict[str, Any], sample: bool
             ) -> RunSetup | None:
    unknown = sorted(set(overrides) - set(_OVERRIDES))
    if unknown:
        raise InvalidParameterError(
            f"unknown option {quote(unknown[0])}; valid options: {', '.join(_OVERRIDES)}"
        )
    if not isinstance(controller, str):
        raise InvalidParameterError(f"controller must be a controller name, "
                                    f"got {quote(controller)}")
    spec = controller_spec(controller)
    scn = _scenario(scenario)
    ov = dict(overrides)
    plant = _choice("plant", ov.get("plant", scn.plant), PLANTS)
    actuators = _choice("actuators", ov.get("actuators", scn.actuators), ACTUATORS)
    dt = positive("dt", ov.get("dt", scn.dt))
    duration = positive("duration", ov.get("duration", scn.duration))
    # no run has more steps than MAX_STEPS, so neither count needs to be larger
    ctrl_every = integer("ctrl_every (control period = ctrl_every * dt)",
                         ov.get("ctrl_every", scn.ctrl_every), low=1, high=MAX_STEPS)
    log_every = integer("log_every", ov.get("log_every", 0), low=0, high=MAX_STEPS)
    ratio = duration / dt  # may overflow to inf (duration 1e308, dt 1e-308)
    if not math.isfinite(ratio) or ratio > MAX_STEPS + 0.5:
        raise InvalidParameterError(f"duration/dt = {duration!r}/{dt!r} is more than "
                                    f"{MAX_STEPS:.0e} steps; use a shorter duration or a "
                                    "larger dt")
    n_steps = int(round(ratio))
    if n_steps < 1:
        raise InvalidParameterError(f"duration {duration!r} s is shorter than one step dt={dt!r}")
    if ctrl_every > n_steps:
        raise InvalidParameterError(f"the control period ctrl_every * dt = {ctrl_every} * "
                                    f"{dt!r} s is longer than the run ({n_steps * dt!r} s)")
    params: QuadParams = ov.get("params", scn.params)
    if not isinstance(params, QuadParams):
        raise InvalidParameterError(f"params must be a QuadParams, got {quote(params)}")
    if plant == "full" and "params" not in ov and params.kt == 0.0 and params.kr == 0.0:
        params = params.with_physical_drag()  # the truth plant has drag (docs/model.md §3)
    ctrl_params: QuadParams = ov.get(
        "ctrl_params", replace(params, m=params.m * scn.model_mass_factor))
    if not isinstance(ctrl_params, QuadParams):
        raise InvalidParameterError(f"ctrl_params must be a QuadParams, got {quote(ctrl_params)}")
    if actuators == "ideal":
        ctrl_params = replace(ctrl_params, max_tilt=IDEAL_TILT)
    gains = _gains(spec, ov.get("gains"))
    traj: Trajectory = ov.get("trajectory", scn.trajectory)
    if not isinstance(traj, Trajectory):
        raise InvalidParameterError(f"trajectory must be a Trajectory, got {quote(traj)}")
    raw_dists = ov.get("disturbances", scn.disturbances)
    if isinstance(raw_dists, Disturbance) or not isinstance(raw_dists, Sequence):
        raise InvalidParameterError(f"disturbances must be a sequence of Disturbance objects, "
                                    f"got {quote(raw_dists)}")
    dists: tuple[Disturbance, ...] = tuple(raw_dists)
    for d in dists:
        if not isinstance(d, Disturbance):
            raise InvalidParameterError(f"disturbances must be Disturbance objects, "
                                        f"got {quote(d)}")
    scale = nonneg("disturbance_scale", ov.get("disturbance_scale", 1.0))
    user_seed = check_seed(ov.get("seed", scn.seed))
    noise = vector("noise_std", ov.get("noise_std", scn.noise_std), NX)
    if np.any(noise < 0):
        raise InvalidParameterError(f"noise_std must be >= 0, got {quote(noise.tolist())}")
    eff = vector("rotor_effectiveness",
                 ov.get("rotor_effectiveness", scn.rotor_effectiveness), 4)
    if np.any(eff < 0) or np.any(eff > 1):
        raise InvalidParameterError(f"rotor_effectiveness must be in [0, 1], "
                                    f"got {quote(eff.tolist())}")
    x0_given = vector("x0", ov["x0"], NX) if "x0" in ov else None
    collapse_radius = positive("collapse_radius", ov.get("collapse_radius", 2.0))
    grace = nonneg("collapse_grace [s]", ov.get("collapse_grace", 5.0))
    band = positive("recovery_band", ov.get("recovery_band", 0.05))
    # the truth plant includes the yaw reaction of accelerating rotors (docs/model.md §2)
    reaction = boolean("rotor_reaction", ov.get("rotor_reaction", plant == "full"))
    tilt = positive("collapse_tilt", ov.get("collapse_tilt", 90.0))
    # the tables below are the large allocations: refuse before making them
    ref_tab, dist_tab = tables_needed(traj, dists)
    resources.require_memory("this run", run_memory(
        n_steps, ctrl_every, log_every, ref_table=ref_tab, dist_table=dist_tab,
        full=plant == "full"), SHRINK_HINT)
    if not sample:
        return None

    prog = traj.program()
    if prog is None:  # a user's trajectory: sampled once, at the control instants
        inst = np.minimum(np.arange(n_steps // ctrl_every + 2) * ctrl_every, n_steps)
        if n_steps % ctrl_every == 0:
            inst = inst[:-1]
        ref_table = np.ascontiguousarray(traj.sample(inst * dt), dtype=float)
        if ref_table.shape != (inst.size, NREF) or not np.all(np.isfinite(ref_table)):
            raise InvalidParameterError(
                f"trajectory {type(traj).__name__}.sample must return finite rows of shape "
                f"({inst.size}, {NREF}), got {ref_table.shape}")
        traj_arr, tdata = np.zeros(NTRAJ), np.zeros(1)
        r0 = ref_table[0]
    else:
        traj_arr, tdata = prog
        ref_table = np.zeros((0, NREF))
        r0 = traj.sample(np.zeros(1))[0]
    if x0_given is not None:
        x0 = x0_given
    else:  # at rest and level on the reference start point (docs/model.md §8)
        x0 = np.zeros(NX)
        x0[X_X], x0[X_Y], x0[X_Z] = r0[R_P], r0[R_P + 1], r0[R_P + 2]
        x0[X_PSI] = r0[R_PSI]
    dprog, dtable = programs(dists, 2 * n_steps + 1, dt)
    dist_scale = np.ones(NDIST)
    dist_scale[0:6] = scale
    onsets = [d.onset for d in dists if d.onset is not None]
    onset = min(onsets) if onsets else None
    opts = np.zeros(NOPT)
    opts[O_COLLAPSE_RADIUS] = collapse_radius
    opts[O_COLLAPSE_GRACE] = grace
    opts[O_ONSET] = onset if onset is not None else 1e300
    opts[O_BAND] = band
    opts[O_ROTOR_REACTION] = 1.0 if reaction else 0.0
    opts[O_SSE_START] = 0.9 * n_steps * dt
    opts[O_COLLAPSE_TILT] = math.radians(tilt)
    opts[O_WEIGHT] = params.m * params.g  # the plant's, not the controller's (effort_u1_hover)
    config = {
        "controller": spec.name, "scenario": scn.name, "scenario_version": scn.version,
        "plant": plant, "actuators": actuators, "dt": dt, "duration": n_steps * dt,
        "ctrl_every": ctrl_every, "disturbance_scale": scale, "seed": user_seed,
        "rotor_reaction": reaction,
        "gains": gains.as_dict(), "params": params.__dict__.copy(),
        "ctrl_params": ctrl_params.__dict__.copy(),
    }
    return RunSetup(
        controller=spec.name, scenario=scn.name, spec=spec,
        plant=PLANT_PAPER if plant == "paper" else PLANT_FULL,
        physical=actuators == "physical", p_plant=params.to_array(), eff=eff,
        gains=np.ascontiguousarray(spec.prepare(gains, ctrl_params), dtype=float),
        p_ctrl=ctrl_params.to_array(), x0=x0, trajectory=traj, disturbances=dists,
        traj=traj_arr, tdata=tdata,
        ref_table=ref_table, dprog=dprog, dtable=dtable, dist_scale=dist_scale,
        noise_std=noise, seed=user_seed, seed_key=seed_key(user_seed), dt=dt,
        n_steps=n_steps, ctrl_every=ctrl_every, opts=opts, onset=onset, config=config,
    )


def prepare(controller: str, scenario: str | Scenario, **overrides: Any) -> RunSetup:
    """Resolve names and overrides into a :class:`RunSetup`; validate everything first.

    See :func:`simulate` for the arguments (``log_every`` only enters the memory
    estimate: a run that cannot fit is refused before its tables are allocated).
    """
    return cast(RunSetup, _prepare(controller, scenario, overrides, sample=True))


def check_run(controller: str, scenario: str | Scenario, **overrides: Any) -> None:
    """Validate a run as :func:`prepare` does, and its memory estimate, allocating nothing.

    Raises
    ------
    QuadbenchError
        For any bad name or value (naming it), or a run that cannot fit in memory.
    """
    _prepare(controller, scenario, overrides, sample=False)

