"""Build runs from registry names and execute them: :func:`simulate` and :func:`prepare`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .control.gains import Gains
from .control.registry import ControllerSpec, controller_spec
from .disturbances import Disturbance, sample_all
from .engine import PLANT_FULL, PLANT_PAPER, ST_COLLAPSED, ST_DIVERGED, run_one
from .errors import InvalidParameterError
from .layout import NAUX, NDIST, NS, NU, NX, R_P, R_PSI, X_PSI, X_X, X_Y, X_Z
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
from .scenarios import Scenario
from .scenarios import scenario as get_scenario
from .trajectories import Trajectory

__all__ = ["IDEAL_TILT", "PLANTS", "ACTUATORS", "RunSetup", "prepare", "simulate"]

PLANTS = ("paper", "full")
ACTUATORS = ("ideal", "physical")
IDEAL_TILT = math.radians(80.0)
"""Tilt cone of the ideal (paper) setting [rad]: 80° on the real tilt acos(cos φ cos θ),
applied like the vehicle's max_tilt in the physical setting. The paper states no limit, and
an Euler-angle allocation cannot pass 90° (docs/model.md §4)."""

_OVERRIDES = (
    "actuators", "collapse_grace", "collapse_radius", "collapse_tilt", "ctrl_every", "ctrl_params",
    "disturbance_scale", "disturbances", "dt", "duration", "gains", "log_every", "noise_std",
    "params", "plant", "recovery_band", "rotor_effectiveness", "rotor_reaction", "seed",
    "trajectory", "x0",
)


@dataclass(frozen=True)
class RunSetup:
    """A run reduced to the flat arrays the engine takes (see :func:`engine.run_one`)."""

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


def _positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise InvalidParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _choice(name: str, value: Any, choices: Sequence[str]) -> str:
    if value not in choices:
        raise InvalidParameterError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return str(value)


def _vec(name: str, value: Any, n: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be {n} numbers, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be {n} finite numbers, got {value!r}")
    return arr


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
        return spec.default_gains().with_values(**value)
    raise InvalidParameterError(f"gains must be a Gains object or a mapping, got {value!r}")


def prepare(controller: str, scenario: str | Scenario, **overrides: Any) -> RunSetup:
    """Resolve names and overrides into a :class:`RunSetup`; validate everything first.

    See :func:`simulate` for the arguments.
    """
    unknown = sorted(set(overrides) - set(_OVERRIDES))
    if unknown:
        raise InvalidParameterError(
            f"unknown option {unknown[0]!r}; valid options: {', '.join(_OVERRIDES)}"
        )
    spec = controller_spec(controller)
    scn = get_scenario(scenario) if isinstance(scenario, str) else scenario
    ov = dict(overrides)
    plant = _choice("plant", ov.get("plant", scn.plant), PLANTS)
    actuators = _choice("actuators", ov.get("actuators", scn.actuators), ACTUATORS)
    dt = _positive("dt", ov.get("dt", scn.dt))
    duration = _positive("duration", ov.get("duration", scn.duration))
    ctrl_every = ov.get("ctrl_every", scn.ctrl_every)
    if (isinstance(ctrl_every, bool) or not isinstance(ctrl_every, int | np.integer)
            or ctrl_every < 1):
        raise InvalidParameterError(
            f"ctrl_every must be an integer >= 1 (control period = ctrl_every * dt), "
            f"got {ctrl_every!r}"
        )
    n_steps = int(round(duration / dt))
    if n_steps < 1:
        raise InvalidParameterError(f"duration {duration!r} s is shorter than one step dt={dt!r}")
    if n_steps > 50_000_000:
        raise InvalidParameterError(f"duration/dt = {n_steps} steps is too many (max 5e7)")
    params: QuadParams = ov.get("params", scn.params)
    if not isinstance(params, QuadParams):
        raise InvalidParameterError(f"params must be a QuadParams, got {params!r}")
    if plant == "full" and "params" not in ov and params.kt == 0.0 and params.kr == 0.0:
        params = params.with_physical_drag()  # the truth plant has drag (SPEC §3)
    ctrl_params: QuadParams = ov.get(
        "ctrl_params", replace(params, m=params.m * scn.model_mass_factor))
    if not isinstance(ctrl_params, QuadParams):
        raise InvalidParameterError(f"ctrl_params must be a QuadParams, got {ctrl_params!r}")
    if actuators == "ideal":
        ctrl_params = replace(ctrl_params, max_tilt=IDEAL_TILT)
    gains = _gains(spec, ov.get("gains"))
    traj: Trajectory = ov.get("trajectory", scn.trajectory)
    if not isinstance(traj, Trajectory):
        raise InvalidParameterError(f"trajectory must be a Trajectory, got {traj!r}")
    dists: tuple[Disturbance, ...] = tuple(ov.get("disturbances", scn.disturbances))
    for d in dists:
        if not isinstance(d, Disturbance):
            raise InvalidParameterError(f"disturbances must be Disturbance objects, got {d!r}")
    scale = ov.get("disturbance_scale", 1.0)
    try:
        scale = float(scale)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"disturbance_scale must be a number, got {scale!r}") from None
    if not math.isfinite(scale) or scale < 0.0:
        raise InvalidParameterError(f"disturbance_scale must be finite and >= 0, got {scale!r}")
    seed = ov.get("seed", scn.seed)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
    noise = _vec("noise_std", ov.get("noise_std", scn.noise_std), NX)
    if np.any(noise < 0):
        raise InvalidParameterError(f"noise_std must be >= 0, got {noise.tolist()}")
    eff = _vec("rotor_effectiveness", ov.get("rotor_effectiveness", scn.rotor_effectiveness), 4)
    if np.any(eff < 0) or np.any(eff > 1):
        raise InvalidParameterError(f"rotor_effectiveness must be in [0, 1], got {eff.tolist()}")

    t_grid = np.arange(n_steps + 1) * dt
    ref = traj.sample(t_grid)
    if "x0" in ov:
        x0 = _vec("x0", ov["x0"], NX)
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
    opts[O_COLLAPSE_RADIUS] = _positive("collapse_radius", ov.get("collapse_radius", 2.0))
    grace = ov.get("collapse_grace", 5.0)
    if isinstance(grace, bool) or not isinstance(grace, int | float) or not math.isfinite(
            grace) or grace < 0:
        raise InvalidParameterError(f"collapse_grace must be a finite number >= 0 [s], "
                                    f"got {grace!r}")
    opts[O_COLLAPSE_GRACE] = grace
    opts[O_ONSET] = onset if onset is not None else 1e300
    opts[O_BAND] = _positive("recovery_band", ov.get("recovery_band", 0.05))
    # the truth plant includes the yaw reaction of accelerating rotors (docs/model.md §2)
    opts[O_ROTOR_REACTION] = 1.0 if ov.get("rotor_reaction", plant == "full") else 0.0
    opts[O_SSE_START] = 0.9 * n_steps * dt
    opts[O_COLLAPSE_TILT] = math.radians(_positive("collapse_tilt", ov.get("collapse_tilt", 90.0)))
    config = {
        "controller": spec.name, "scenario": scn.name, "scenario_version": scn.version,
        "plant": plant, "actuators": actuators, "dt": dt, "duration": n_steps * dt,
        "ctrl_every": int(ctrl_every), "disturbance_scale": scale, "seed": int(seed),
        "rotor_reaction": bool(opts[O_ROTOR_REACTION]),
        "gains": gains.as_dict(), "params": params.__dict__.copy(),
        "ctrl_params": ctrl_params.__dict__.copy(),
    }
    return RunSetup(
        controller=spec.name, scenario=scn.name,
        plant=PLANT_PAPER if plant == "paper" else PLANT_FULL,
        physical=actuators == "physical", p_plant=params.to_array(), eff=eff, cid=spec.cid,
        gains=spec.prepare(gains, ctrl_params), p_ctrl=ctrl_params.to_array(), x0=x0, ref=ref,
        dist=dist, dist_scale=dist_scale, noise_std=noise, seed=int(seed), dt=dt,
        n_steps=n_steps, ctrl_every=int(ctrl_every), opts=opts, onset=onset, config=config,
    )


def run_setup(setup: RunSetup, log_every: int = 1) -> SimResult:
    """Execute a prepared run, logging every ``log_every``-th control step (0: no log)."""
    n_ctrl = setup.n_steps // setup.ctrl_every + 1
    n_log = 0 if log_every <= 0 else (n_ctrl + log_every - 1) // log_every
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
        s=log_s[:n_done], metrics=finalize(acc, setup.onset, exit_status.failed),
        status=exit_status,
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
        ``rotor_effectiveness`` (4,), ``rotor_reaction`` (yaw reaction −Jr dΩr/dt of
        accelerating rotors; default on for the full plant), ``collapse_radius`` [m],
        ``collapse_tilt`` (|φ| or |θ| that counts as collapse, default 90) [deg],
        ``collapse_grace`` [s], ``recovery_band`` [m], ``log_every`` (control steps
        between log rows, 0 for none).

    Returns
    -------
    SimResult
        Logged signals, metrics, status. A collapse is a status, never an exception; bad
        names or values raise a :class:`quadbench.QuadbenchError` (a ``ValueError``).
    """
    log_every = overrides.pop("log_every", 1)
    if isinstance(log_every, bool) or not isinstance(log_every, int | np.integer) or log_every < 0:
        raise InvalidParameterError(f"log_every must be an integer >= 0, got {log_every!r}")
    setup = prepare(controller, scenario, **overrides)
    return run_setup(setup, int(log_every))
