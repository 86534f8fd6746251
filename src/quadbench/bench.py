"""Engine benchmark: ns per run-step for one run, a parallel batch, and plain Python.

The plain-Python figure runs the very same kernels with every compiled function replaced
by its Python source (:func:`dejit`), in this process, so the ratio compares like with
like.
"""

from __future__ import annotations

import time
import types
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba.core.registry import CPUDispatcher

from .engine import run_batch, run_one
from .layout import NAUX, NS, NU, NX
from .metrics import NMET
from .simulate import RunSetup, prepare

__all__ = ["BenchResult", "dejit", "run_benchmark", "single_run_args"]


def dejit(dispatcher: Any) -> types.FunctionType:
    """Return a pure-Python twin of a compiled function and of everything it calls."""
    memo: dict[int, types.FunctionType] = {}

    def convert(f: Any) -> types.FunctionType:
        if id(f) in memo:
            return memo[id(f)]
        py = f.py_func
        glb = dict(py.__globals__)
        twin = types.FunctionType(py.__code__, glb, py.__name__, py.__defaults__, py.__closure__)
        memo[id(f)] = twin
        for name, value in list(glb.items()):
            if isinstance(value, CPUDispatcher):
                glb[name] = convert(value)
        return twin

    return convert(dispatcher)


def single_run_args(s: RunSetup, n_steps: int, acc: np.ndarray) -> tuple[Any, ...]:
    """Arguments of ``engine.run_one`` for a prepared run, without logging."""
    return (s.plant, s.physical, s.p_plant, s.eff, s.cid, s.gains, s.p_ctrl, s.x0, s.ref, s.dist,
            s.dist_scale, s.noise_std, s.seed, s.dt, n_steps, s.ctrl_every, s.opts, acc, 0,
            np.zeros(0), np.zeros((0, NX)), np.zeros((0, NS)), np.zeros((0, NU)),
            np.zeros((0, NAUX)))


@dataclass(frozen=True)
class BenchResult:
    """Benchmark figures (ns per run-step unless stated)."""

    controller: str
    scenario: str
    single_ns: float
    python_ns: float
    speedup_vs_python: float
    batch_runs: int
    batch_ns_per_run_step: float
    batch_run_steps_per_s: float
    threads: int

    def as_dict(self) -> dict[str, Any]:
        """Return the figures as a plain dict (for ``--json``)."""
        return dict(self.__dict__)


def run_benchmark(controller: str = "pd-hover", scenario: str = "paper-nominal",
                  batch_runs: int = 1000, batch_duration: float = 10.0,
                  python_steps: int = 2000, repeats: int = 15) -> BenchResult:
    """Measure one run, a batch of ``batch_runs`` runs and the plain-Python loop.

    Parameters
    ----------
    controller, scenario : str
        What to run (paper plant, ideal actuators).
    batch_runs : int
        Runs in the batch (initial positions offset by up to ±0.5 m, seeded).
    batch_duration : float
        Simulated time of each batch run [s].
    python_steps : int
        Steps of the plain-Python measurement (it is slow).
    repeats : int
        Best-of repeats for the compiled single run (the batch takes the best of three).
    """
    setup = prepare(controller, scenario)
    acc = np.zeros(NMET)
    args = single_run_args(setup, setup.n_steps, acc)
    run_one(*args)  # compile or load from cache
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_one(*args)
        best = min(best, time.perf_counter() - t0)
    single_ns = best / setup.n_steps * 1e9

    py_run = dejit(run_one)
    t0 = time.perf_counter()
    py_run(*single_run_args(setup, python_steps, np.zeros(NMET)))
    python_ns = (time.perf_counter() - t0) / python_steps * 1e9

    bsetup = prepare(controller, scenario, duration=batch_duration)
    n = batch_runs
    rng = np.random.default_rng(12345)
    x0 = np.tile(bsetup.x0, (n, 1))
    x0[:, [6, 8, 10]] += rng.uniform(-0.5, 0.5, size=(n, 3))
    acc_b = np.zeros((n, NMET))
    status = np.zeros(n, dtype=np.int64)
    stop = np.zeros(n, dtype=np.int64)
    bargs = (np.full(n, bsetup.plant), np.full(n, bsetup.physical), np.tile(bsetup.p_plant, (n, 1)),
             np.tile(bsetup.eff, (n, 1)), np.full(n, bsetup.cid), np.tile(bsetup.gains, (n, 1)),
             np.tile(bsetup.p_ctrl, (n, 1)), x0, bsetup.ref, bsetup.dist,
             np.tile(bsetup.dist_scale, (n, 1)), np.tile(bsetup.noise_std, (n, 1)),
             np.arange(n), bsetup.dt, bsetup.n_steps, bsetup.ctrl_every, bsetup.opts, acc_b,
             status, stop)
    small = tuple(a[:2] if isinstance(a, np.ndarray) and a.ndim >= 1 and a.shape[0] == n else a
                  for a in bargs)
    run_batch(*small)  # compile or load from cache
    elapsed = float("inf")
    for _ in range(3):  # best of three: this VM's timings vary by up to 50 %
        t0 = time.perf_counter()
        run_batch(*bargs)
        elapsed = min(elapsed, time.perf_counter() - t0)
    total_steps = float(np.sum(stop))
    batch_ns = elapsed / total_steps * 1e9
    import numba

    return BenchResult(
        controller=controller, scenario=scenario, single_ns=single_ns, python_ns=python_ns,
        speedup_vs_python=python_ns / single_ns, batch_runs=n, batch_ns_per_run_step=batch_ns,
        batch_run_steps_per_s=total_steps / elapsed,
        threads=int(numba.get_num_threads()),
    )
