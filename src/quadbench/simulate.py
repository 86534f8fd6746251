"""Build runs from registry names and execute them: :func:`simulate` and :func:`prepare`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np

from . import resources
from ._checks import boolean, integer, nonneg, positive, vector
from .control.gains import Gains
from .control.registry import ControllerSpec, controller_spec
from .disturbances import Disturbance, sample_all
from .engine import PLANT_FULL, PLANT_PAPER, ST_COLLAPSED, ST_DIVERGED, run_one
from .errors import InvalidParameterError, quote
from .layout import NAUX, NDIST, NREF, NS, NU, NX, R_P, R_PSI, X_PSI, X_X, X_Y, X_Z
from .metrics import (
    NMET,
    NOPT,
    O_BAND,
    O_COLLAPSE_GRACE,
    O_COLLAPSE_RADIUS,
    O_COLLAPSE_TILT,
    O_ONSET,
    O_ROTOR_REACTION,
    O_SSE_START,
    finalize,
)
from .params import QuadParams
from .results import ExitStatus, SimResult
from .rng import check_seed, seed_key
from .scenarios import Scenario
from .scenarios import scenario as get_scenario
from .trajectories import Trajectory

__all__ = ["ACTUATORS", "IDEAL_TILT", "MAX_STEPS", "PLANTS", "RunSetup", "check_run",
           "prepare", "run_memory", "simulate"]

PLANTS = ("paper", "full")
ACTUATORS = ("ideal", "physical")
IDEAL_TILT = math.radians(80.0)
"""Tilt limit of the ideal (paper) setting: the paper states none (SPEC §8)."""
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
    """A run reduced to the flat arrays the engine takes (see :func:`engine.run_one`).

    ``seed`` is the kernel key of the user's seed (:func:`quadbench.rng.seed_key`); the
    user's seed itself is ``config["seed"]``.
    """

    controller: str
    scenario: str
    plant: int
    physical: bool
    p_plant: np.ndarray
    eff: np.ndarray
    cid: int
    gains: np.ndarray
    p_ctrl: np.ndarray
    x0: np.ndarray
    ref: np.ndarray
    dist: np.ndarray
    dist_scale: np.ndarray
    noise_std: np.ndarray
    seed: int
    dt: float
    n_steps: int
    ctrl_every: int
    opts: np.ndarray
    onset: float | None
    config: dict[str, Any]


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


def run_memory(n_steps: int, ctrl_every: int = 1, log_every: int = 0) -> dict[str, int]:
    """Itemised memory estimate of one run [bytes]: the tables :func:`prepare` samples.

    The reference rows at every step and the disturbance rows at every half step (with
    their time grids), and the log :func:`run_setup` keeps (``log_every`` 0: none). This is
    the one place that states what a run allocates; change it with ``prepare``.
    """
    tables = {"reference table": resources.table_bytes(n_steps + 1, NREF + 1),
              "disturbance table": resources.table_bytes(2 * n_steps + 1, NDIST + 1)}
    n_ctrl = n_steps // max(ctrl_every, 1) + 1
    log_rows = 0 if log_every <= 0 else (n_ctrl + log_every - 1) // log_every
    # t, x, s, u, aux, the reference rows copied for the result, and their step indices
    width = 1 + NX + NS + NU + NAUX + NREF + 1
    return resources.run_memory(tables, log_rows, width)


_SHRINK = ("shrink it: a shorter duration, a larger dt, or log_every=N to log every N-th "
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
    ctrl_every = integer("ctrl_every (control period = ctrl_every * dt)",
                         ov.get("ctrl_every", scn.ctrl_every), low=1)
    log_every = integer("log_every", ov.get("log_every", 0), low=0)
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
        params = params.with_physical_drag()  # the truth plant has drag (SPEC §3)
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
    reaction = boolean("rotor_reaction", ov.get("rotor_reaction", False))
    tilt = positive("collapse_tilt", ov.get("collapse_tilt", 90.0))
    # the tables below are the large allocations: refuse before making them
    resources.require_memory("this run", run_memory(n_steps, ctrl_every, log_every), _SHRINK)
    if not sample:
        return None

    t_grid = np.arange(n_steps + 1) * dt
    ref = traj.sample(t_grid)
    if x0_given is not None:
        x0 = x0_given
    else:  # at rest and level on the reference start point (SPEC §8)
        x0 = np.zeros(NX)
        x0[X_X], x0[X_Y], x0[X_Z] = ref[0, R_P], ref[0, R_P + 1], ref[0, R_P + 2]
        x0[X_PSI] = ref[0, R_PSI]
    dist = sample_all(dists, np.arange(2 * n_steps + 1) * (0.5 * dt))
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
    config = {
        "controller": spec.name, "scenario": scn.name, "scenario_version": scn.version,
        "plant": plant, "actuators": actuators, "dt": dt, "duration": n_steps * dt,
        "ctrl_every": ctrl_every, "disturbance_scale": scale, "seed": user_seed,
        "gains": gains.as_dict(), "params": params.__dict__.copy(),
        "ctrl_params": ctrl_params.__dict__.copy(),
    }
    return RunSetup(
        controller=spec.name, scenario=scn.name,
        plant=PLANT_PAPER if plant == "paper" else PLANT_FULL,
        physical=actuators == "physical", p_plant=params.to_array(), eff=eff, cid=spec.cid,
        gains=spec.prepare(gains, ctrl_params), p_ctrl=ctrl_params.to_array(), x0=x0, ref=ref,
        dist=dist, dist_scale=dist_scale, noise_std=noise, seed=seed_key(user_seed), dt=dt,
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


def run_setup(setup: RunSetup, log_every: int = 1) -> SimResult:
    """Execute a prepared run, logging every ``log_every``-th control step (0: no log)."""
    log_every = integer("log_every", log_every, low=0)
    n_ctrl = setup.n_steps // setup.ctrl_every + 1
    n_log = 0 if log_every <= 0 else (n_ctrl + log_every - 1) // log_every
    resources.require_memory("the run's log", {"log": resources.table_bytes(
        n_log, 1 + NX + NS + NU + NAUX + NREF + 1)}, _SHRINK)
    log_t = np.zeros(n_log)
    log_x = np.zeros((n_log, NX))
    log_s = np.zeros((n_log, NS))
    log_u = np.zeros((n_log, NU))
    log_aux = np.zeros((n_log, NAUX))
    acc = np.zeros(NMET)
    status, stop = run_one(
        setup.plant, setup.physical, setup.p_plant, setup.eff, setup.cid, setup.gains,
        setup.p_ctrl, setup.x0, setup.ref, setup.dist, setup.dist_scale, setup.noise_std,
        setup.seed, setup.dt, setup.n_steps, setup.ctrl_every, setup.opts, acc,
        max(log_every, 0), log_t, log_x, log_s, log_u, log_aux,
    )
    n_ctrl_done = int(stop // setup.ctrl_every) + (1 if stop % setup.ctrl_every else 0)
    n_done = 0 if log_every <= 0 else min(n_log, (n_ctrl_done + log_every - 1) // log_every)
    steps = np.rint(log_t[:n_done] / setup.dt).astype(int)
    exit_status = {ST_COLLAPSED: ExitStatus.COLLAPSED, ST_DIVERGED: ExitStatus.DIVERGED}.get(
        int(status), ExitStatus.OK)
    return SimResult(
        controller=setup.controller, scenario=setup.scenario, t=log_t[:n_done],
        x=log_x[:n_done], u=log_u[:n_done], ref=setup.ref[steps], aux=log_aux[:n_done],
        s=log_s[:n_done], metrics=finalize(acc, setup.onset), status=exit_status,
        collapse_time=None if exit_status is ExitStatus.OK else float(stop * setup.dt),
        config=setup.config,
    )


def simulate(controller: str, scenario: str | Scenario, **overrides: Any) -> SimResult:
    """Simulate ``controller`` on ``scenario``.

    Parameters
    ----------
    controller : str
        A name from :func:`quadbench.controllers`.
    scenario : str or Scenario
        A name from :func:`quadbench.scenarios` or a :class:`Scenario`.
    **overrides
        Any of: ``duration`` [s], ``dt`` [s], ``ctrl_every`` (control period in steps),
        ``disturbance_scale``, ``actuators`` (``ideal|physical``), ``plant``
        (``paper|full``), ``seed``, ``gains`` (Gains or mapping of gain names),
        ``params`` (plant QuadParams; without it the full plant gets the physical drag of
        SPEC §3), ``ctrl_params`` (the controller's model, default the plant's), ``x0``
        (12,), ``trajectory``, ``disturbances``, ``noise_std`` (12,),
        ``rotor_effectiveness`` (4,), ``rotor_reaction``, ``collapse_radius`` [m],
        ``collapse_tilt`` (|φ| or |θ| that counts as collapse, default 90) [deg],
        ``collapse_grace`` [s], ``recovery_band`` [m], ``log_every`` (control steps
        between log rows, 0 for none).

    Returns
    -------
    SimResult
        Logged signals, metrics, status. A collapse is a status, never an exception; bad
        names or values raise a :class:`quadbench.QuadbenchError` (a ``ValueError``).
    """
    log_every = integer("log_every", overrides.pop("log_every", 1), low=0)
    setup = prepare(controller, scenario, log_every=log_every, **overrides)
    return run_setup(setup, log_every)
