"""Execute prepared runs: :func:`simulate`, :func:`run_setup` and :func:`run_batch`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import integer
from .._core.engine import ST_COLLAPSED, ST_DIVERGED, ST_LAW_ERROR, halt
from .._core.interface import PLANT_FULL, EngineArgs
from .._core.interrupt import run_interruptibly
from ..errors import InvalidParameterError
from ..layout import NAUX, NDIST, NS, NU, NX
from ..metrics import (
    NMET,
    O_COPY_REF,
    finalize,
)
from ..results import ExitStatus, SimResult
from ..scenarios import Scenario
from ..store import resources
from .setup import SHRINK_HINT, RunSetup, log_rows, log_width, prepare

__all__ = ["engine_args", "engine_call", "law_failure", "run_batch", "run_outcome", "run_setup",
           "simulate"]

_EXIT = {ST_COLLAPSED: ExitStatus.COLLAPSED, ST_DIVERGED: ExitStatus.DIVERGED}

THREADED_WORK = 200_000
"""Run-steps from which a single run goes to a worker thread, so that Ctrl-C stops it at
once (:mod:`quadbench._core.interrupt`); shorter built-in runs end within ~0.1 s anyway and
skip the thread's start. A plugin's law always runs in one (it may never return)."""


def run_outcome(acc: np.ndarray, status: int, stop: int, dt: float,
                onset: float | None) -> tuple[ExitStatus, dict[str, float], float | None]:
    """Return the exit status, metrics and end time [s] of one run from the engine's outputs.

    The one place a run's outcome is decided, for single runs and batch rows alike. A run
    the engine ended OK whose metrics overflowed (its errors or inputs grew past ~1e154, so
    the squared sums are infinite, though the state stayed finite) ran away: it is
    ``diverged``, ending at the end of the run, with its metrics as for a failed run.
    ``end`` is None for an OK run.
    """
    exit_status = _EXIT.get(int(status), ExitStatus.OK)
    metrics = finalize(acc, onset, exit_status.failed)
    end = None if exit_status is ExitStatus.OK else float(stop * dt)
    if exit_status is ExitStatus.OK and any(math.isinf(v) for v in metrics.values()):
        exit_status = ExitStatus.DIVERGED
        metrics = finalize(acc, onset, True)
        end = float(metrics["t_end"])
    return exit_status, metrics, end


def law_failure(setup: RunSetup, stop: int) -> InvalidParameterError:
    """Return the error for a law that raised at step ``stop`` (one line)."""
    from ..control.registry import PluginError

    return PluginError(f"plugin {setup.spec.origin}: controller {setup.controller!r} raised an "
                       f"exception at t = {stop * setup.dt:.6g} s (run it with "
                       "NUMBA_DISABLE_JIT=1 to see the Python traceback)")


def _engine_opts(setup: RunSetup) -> np.ndarray:
    # the entry's own copy of the run options (an interrupt writes it: engine.halt); a
    # plugin's law reads its own copy of the reference row in batches, so that what it
    # writes there cannot reach the other lanes (the built-in laws are checked not to)
    opts = setup.opts.copy()
    opts[O_COPY_REF] = 0.0 if setup.spec.builtin else 1.0
    return opts


def engine_args(setup: RunSetup, *, law: int, lanes_law: int, lanes: int, gains: np.ndarray,
                p_ctrl: np.ndarray, x0: np.ndarray, dist_scale: np.ndarray,
                noise_std: np.ndarray, seeds: np.ndarray, log_every: int = 0,
                n_log: int = 0) -> EngineArgs:
    """Return the arguments of an engine entry for the runs of ``setup`` (the one place built).

    The per-run arrays (``n`` rows) give each run its gains, controller model, initial
    state, disturbance scales, noise and generator key; the shared ones come from
    ``setup``; the outputs (metric accumulators, status, stop step) and the log of the
    first run (``n_log`` rows, every ``log_every``-th control step) are allocated here.
    The entry runs lane groups ``g0 .. g1 − 1`` (all of them, as returned). The gains and
    the controller model are copies: a law that writes into them changes only its own run.
    """
    n = seeds.shape[0]
    full = setup.plant == PLANT_FULL
    return EngineArgs(
        law=law, lanes_law=lanes_law, n_runs=n, lanes=lanes, g0=0, g1=(n + lanes - 1) // lanes,
        physical=setup.physical, p_plant=setup.p_plant, eff=setup.eff,
        gains=np.array(gains, dtype=float, order="C"),
        p_ctrl=np.array(p_ctrl, dtype=float, order="C"), x0=x0, dist_scale=dist_scale,
        noise_std=noise_std,
        seeds=seeds, traj=setup.traj, tdata=setup.tdata, ref_table=setup.ref_table,
        dprog=setup.dprog, dtable=setup.dtable, dt=setup.dt, n_steps=setup.n_steps,
        ctrl_every=setup.ctrl_every, opts=_engine_opts(setup),
        acc=np.zeros((n, NMET)),
        status=np.zeros(n, dtype=np.int64), stop=np.zeros(n, dtype=np.int64),
        log_every=max(log_every, 0), log_t=np.empty(n_log), log_x=np.empty((n_log, NX)),
        log_s=np.empty((n_log if full else 0, NS)), log_u=np.empty((n_log, NU)),
        log_aux=np.empty((n_log, NAUX)))


def engine_call(setup: RunSetup, log_every: int = 1) -> tuple[Any, EngineArgs]:
    """Return the compiled single-run engine and its arguments for ``setup``.

    Calling ``run(*args)`` runs the simulation and fills the output arrays of ``args``
    (``args.acc``, ``args.log_t``, …; see :func:`run_setup`, which reads them back);
    ``log_every`` control steps between log rows (0: none).
    """
    from .._core.kernels import engine, law_address

    args = engine_args(
        setup, law=law_address(setup.spec), lanes_law=0, lanes=1,
        gains=setup.gains[None, :], p_ctrl=setup.p_ctrl[None, :], x0=setup.x0[None, :],
        dist_scale=setup.dist_scale[None, :], noise_std=setup.noise_std[None, :],
        seeds=np.array([setup.seed_key], dtype=np.int64), log_every=log_every,
        n_log=log_rows(setup.n_steps, setup.ctrl_every, log_every))
    return engine(setup.plant, 1), args


def run_setup(setup: RunSetup, log_every: int = 1) -> SimResult:
    """Execute a prepared run, logging every ``log_every``-th control step (0: no log)."""
    log_every = integer("log_every", log_every, low=0)
    resources.require_memory("the run's log", {"log": resources.table_bytes(
        log_rows(setup.n_steps, setup.ctrl_every, log_every),
        log_width(setup.plant == PLANT_FULL))}, SHRINK_HINT)
    run, args = engine_call(setup, log_every)
    run_interruptibly([lambda: run(*args)], lambda: halt(args.opts),
                      threads=not setup.spec.builtin or setup.n_steps >= THREADED_WORK)
    st, sp = int(args.status[0]), int(args.stop[0])
    log_t = args.log_t
    if st == ST_LAW_ERROR:
        raise law_failure(setup, sp)
    n_ctrl_done = sp // setup.ctrl_every + (1 if sp % setup.ctrl_every else 0)
    n_done = 0 if log_every <= 0 else min(log_t.size, (n_ctrl_done + log_every - 1) // log_every)
    exit_status, metrics, end = run_outcome(args.acc[0], st, sp, setup.dt, setup.onset)
    t = log_t[:n_done]
    x = args.log_x[:n_done]
    return SimResult(
        controller=setup.controller, scenario=setup.scenario, t=t, x=x, u=args.log_u[:n_done],
        _ref=lambda: setup.reference(t), aux=args.log_aux[:n_done],
        s=args.log_s[:n_done] if setup.plant == PLANT_FULL else x,
        metrics=metrics, status=exit_status, collapse_time=end,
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
    if n == 0:
        return np.zeros((0, NMET)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    g, pm, x, ds, ns = (np.ascontiguousarray(a, dtype=float) for a in (gains, p_ctrl, x0,
                                                                         dist_scale, noise_std))
    run = engine(setup.plant, LANES)
    args = engine_args(setup, law=law_address(setup.spec), lanes_law=lanes_address(setup.spec),
                       lanes=LANES, gains=g, p_ctrl=pm, x0=x, dist_scale=ds, noise_std=ns,
                       seeds=np.ascontiguousarray(seed_keys, dtype=np.int64))
    groups = args.g1
    workers = max(1, min(threads or os.cpu_count() or 1, groups))

    def part(g0: int, g1: int) -> Any:
        return lambda: run(*args._replace(g0=g0, g1=g1))

    # contiguous group ranges, one per thread; the main thread waits, so Ctrl-C stops the
    # batch within a control period (quadbench._core.interrupt)
    edges = np.linspace(0, groups, workers + 1).round().astype(int)
    run_interruptibly([part(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)],
                      lambda: halt(args.opts))
    acc, status, stop = args.acc, args.status, args.stop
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
