"""Execute prepared runs: :func:`simulate`, :func:`run_setup` and :func:`run_batch`."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import integer
from .._core.engine import PLANT_FULL, ST_COLLAPSED, ST_DIVERGED, ST_LAW_ERROR
from ..errors import InvalidParameterError
from ..layout import NAUX, NDIST, NS, NU, NX
from ..metrics import (
    NMET,
    finalize,
)
from ..results import ExitStatus, SimResult
from ..scenarios import Scenario
from . import resources
from .setup import SHRINK_HINT, RunSetup, log_rows, log_width, prepare

__all__ = ["engine_call", "law_failure", "run_batch", "run_setup", "simulate"]

_EXIT = {ST_COLLAPSED: ExitStatus.COLLAPSED, ST_DIVERGED: ExitStatus.DIVERGED}


def law_failure(setup: RunSetup, stop: int) -> InvalidParameterError:
    """Return the error for a law that raised at step ``stop`` (one line)."""
    from ..control.registry import PluginError

    return PluginError(f"plugin {setup.spec.origin}: controller {setup.controller!r} raised an "
                       f"exception at t = {stop * setup.dt:.6g} s (run it with "
                       "NUMBA_DISABLE_JIT=1 to see the Python traceback)")


def engine_call(setup: RunSetup, log_every: int = 1) -> tuple[Any, tuple[Any, ...]]:
    """Return the compiled single-run engine and its arguments for ``setup``.

    Calling ``run(*args)`` runs the simulation and fills the output arrays inside
    ``args`` (see :func:`run_setup`, which reads them back); ``log_every`` control steps
    between log rows (0: none).
    """
    from .._core.kernels import engine, law_address

    n_log = log_rows(setup.n_steps, setup.ctrl_every, log_every)
    full = setup.plant == PLANT_FULL
    args = (law_address(setup.spec), 0, 1, 1, 0, 1, setup.physical, setup.p_plant, setup.eff,
            setup.gains[None, :], setup.p_ctrl[None, :], setup.x0[None, :],
            setup.dist_scale[None, :], setup.noise_std[None, :],
            np.array([setup.seed_key], dtype=np.int64), setup.traj, setup.tdata,
            setup.ref_table, setup.dprog, setup.dtable, setup.dt, setup.n_steps,
            setup.ctrl_every, setup.opts, np.zeros((1, NMET)), np.zeros(1, dtype=np.int64),
            np.zeros(1, dtype=np.int64), max(log_every, 0), np.empty(n_log),
            np.empty((n_log, NX)), np.empty((n_log if full else 0, NS)), np.empty((n_log, NU)),
            np.empty((n_log, NAUX)))
    return engine(setup.plant, 1), args


def run_setup(setup: RunSetup, log_every: int = 1) -> SimResult:
    """Execute a prepared run, logging every ``log_every``-th control step (0: no log)."""
    log_every = integer("log_every", log_every, low=0)
    resources.require_memory("the run's log", {"log": resources.table_bytes(
        log_rows(setup.n_steps, setup.ctrl_every, log_every),
        log_width(setup.plant == PLANT_FULL))}, SHRINK_HINT)
    run, args = engine_call(setup, log_every)
    run(*args)
    acc, status, stop = args[24:27]
    log_t, log_x, log_s, log_u, log_aux = args[28:33]
    st, sp = int(status[0]), int(stop[0])
    if st == ST_LAW_ERROR:
        raise law_failure(setup, sp)
    n_ctrl_done = sp // setup.ctrl_every + (1 if sp % setup.ctrl_every else 0)
    n_done = 0 if log_every <= 0 else min(log_t.size, (n_ctrl_done + log_every - 1) // log_every)
    exit_status = _EXIT.get(st, ExitStatus.OK)
    t = log_t[:n_done]
    x = log_x[:n_done]
    return SimResult(
        controller=setup.controller, scenario=setup.scenario, t=t, x=x, u=log_u[:n_done],
        _ref=lambda: setup.reference(t), aux=log_aux[:n_done],
        s=log_s[:n_done] if setup.plant == PLANT_FULL else x,
        metrics=finalize(acc[0], setup.onset, exit_status.failed), status=exit_status,
        collapse_time=None if exit_status is ExitStatus.OK else float(sp * setup.dt),
        config=setup.config,
    )


def run_batch(setup: RunSetup, gains: np.ndarray, p_ctrl: np.ndarray, x0: np.ndarray,
              dist_scale: np.ndarray, noise_std: np.ndarray, seed_keys: np.ndarray,
              threads: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run ``n`` variations of a prepared run in compiled lane groups; no logs.

    Every run shares the controller, plant, time grid, reference and disturbances of
    ``setup``; the arrays give each run its own gains, controller model, initial state,
    disturbance scales, noise and generator key. Each row equals the single run
    (:func:`run_setup`) with the same values bit for bit.

    Parameters
    ----------
    setup : RunSetup
        The template (its per-run fields are not used).
    gains, p_ctrl, x0, dist_scale, noise_std : ndarray (n, ·)
        Gains arrays (padded to one width), controller models (NP), initial paper-order
        states (12), disturbance column multipliers (NDIST), noise standard deviations (12).
    seed_keys : ndarray (n,) int64
        Generator keys (:func:`quadbench._jit.rng.seed_key`).
    threads : int or None
        Worker threads (the compiled loop releases the GIL); default: one per core.

    Returns
    -------
    acc : ndarray (n, NMET)
        Metric accumulators (:func:`quadbench.metrics.finalize`).
    status, stop : ndarray (n,) int64
        Engine status (``ST_*``) and the step at which each run ended.
    """
    import os
    from concurrent.futures import ThreadPoolExecutor

    from .._core.kernels import LANES, engine, lanes_address, law_address

    n = int(np.shape(x0)[0]) if np.ndim(x0) == 2 else -1
    # the compiled loop reads these without bounds checks: refuse wrong shapes here
    for name, arr, width in (("gains", gains, setup.gains.size),
                             ("p_ctrl", p_ctrl, setup.p_ctrl.size), ("x0", x0, NX),
                             ("dist_scale", dist_scale, NDIST), ("noise_std", noise_std, NX)):
        shape = np.shape(arr)
        if len(shape) != 2 or shape[0] != n or shape[1] < width \
                or (name != "gains" and shape[1] != width):
            raise InvalidParameterError(f"run_batch: {name} must have shape (n, {width}), "
                                        f"got {shape}")
    if np.shape(seed_keys) != (n,):
        raise InvalidParameterError(f"run_batch: seed_keys must have shape ({n},), "
                                    f"got {np.shape(seed_keys)}")
    acc = np.zeros((n, NMET))
    status = np.zeros(n, dtype=np.int64)
    stop = np.zeros(n, dtype=np.int64)
    if n == 0:
        return acc, status, stop
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (gains, p_ctrl, x0, dist_scale,
                                                              noise_std)]
    keys = np.ascontiguousarray(seed_keys, dtype=np.int64)
    run = engine(setup.plant, LANES)
    law = law_address(setup.spec)
    lanes_law = lanes_address(setup.spec)
    none = (np.zeros(0), np.zeros((0, NX)), np.zeros((0, NS)), np.zeros((0, NU)),
            np.zeros((0, NAUX)))
    groups = (n + LANES - 1) // LANES
    workers = max(1, min(threads or os.cpu_count() or 1, groups))

    def part(g0: int, g1: int) -> None:
        run(law, lanes_law, n, LANES, g0, g1, setup.physical, setup.p_plant, setup.eff, *arrays,
            keys, setup.traj, setup.tdata, setup.ref_table, setup.dprog, setup.dtable, setup.dt,
            setup.n_steps, setup.ctrl_every, setup.opts, acc, status, stop, 0, *none)

    if workers == 1:
        part(0, groups)
    else:
        # interleaved group ranges balance runs that end early (collapses) across threads
        edges = np.linspace(0, groups, workers + 1).round().astype(int)
        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(part, edges[:-1], edges[1:]))
    if np.any(status == ST_LAW_ERROR):
        raise law_failure(setup, int(stop[np.argmax(status == ST_LAW_ERROR)]))
    return acc, status, stop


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
        docs/model.md §3), ``ctrl_params`` (the controller's model, default the plant's), ``x0``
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
    log_every = integer("log_every", overrides.pop("log_every", 1), low=0)
    setup = prepare(controller, scenario, log_every=log_every, **overrides)
    return run_setup(setup, log_every)
