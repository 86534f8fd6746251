"""Engine benchmark: ns per run-step for one run, a parallel batch, and plain Python.

The plain-Python figure runs the very same kernels with every compiled function replaced
by its Python source (:func:`dejit`), in this process, so the ratio compares like with
like.
"""

from __future__ import annotations

import os
import time
import types
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba.core.registry import CPUDispatcher

from .run import RunSetup, engine_call, prepare, run_batch

__all__ = ["BenchResult", "dejit", "python_engine_call", "run_benchmark"]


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


def python_engine_call(setup: RunSetup, n_steps: int) -> tuple[Any, tuple[Any, ...]]:
    """Run the single-run engine call of :func:`engine_call` as plain Python, ``n_steps``."""
    from dataclasses import replace

    from .._core import lawcall
    from .._core.engine import run_impl
    from .._core.interface import EngineArgs, impl_args, plant_marker

    short = replace(setup, n_steps=n_steps)
    _, args = engine_call(short, 0)
    py_run = dejit(run_impl)
    key = -1  # the plain-Python twin of the law, called through the same mechanism
    lawcall.PY_LAWS[key] = dejit(setup.spec.law)

    def run(*a: Any) -> None:
        args = EngineArgs(*a)._replace(law=key)
        py_run(plant_marker(setup.plant), 1, 0, *impl_args(args, None))

    return run, args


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
    run, args = engine_call(setup, 0)
    run(*args)  # compile or load from cache
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(*args)
        best = min(best, time.perf_counter() - t0)
    single_ns = best / setup.n_steps * 1e9

    py_run, py_args = python_engine_call(setup, python_steps)
    t0 = time.perf_counter()
    py_run(*py_args)
    python_ns = (time.perf_counter() - t0) / python_steps * 1e9

    bsetup = prepare(controller, scenario, duration=batch_duration)
    n = batch_runs
    rng = np.random.default_rng(12345)
    x0 = np.tile(bsetup.x0, (n, 1))
    x0[:, [6, 8, 10]] += rng.uniform(-0.5, 0.5, size=(n, 3))
    per_run = (np.tile(bsetup.gains, (n, 1)), np.tile(bsetup.p_ctrl, (n, 1)), x0,
               np.tile(bsetup.dist_scale, (n, 1)), np.tile(bsetup.noise_std, (n, 1)),
               np.arange(n, dtype=np.int64))
    run_batch(bsetup, *[a[:2] for a in per_run])  # type: ignore[arg-type]  # compile or load
    elapsed = float("inf")
    for _ in range(3):  # best of three: this VM's timings vary by up to 50 %
        t0 = time.perf_counter()
        _, _, stop = run_batch(bsetup, *per_run)
        elapsed = min(elapsed, time.perf_counter() - t0)
    total_steps = float(np.sum(stop))
    batch_ns = elapsed / total_steps * 1e9
    return BenchResult(
        controller=controller, scenario=scenario, single_ns=single_ns, python_ns=python_ns,
        speedup_vs_python=python_ns / single_ns, batch_runs=n, batch_ns_per_run_step=batch_ns,
        batch_run_steps_per_s=total_steps / elapsed, threads=os.cpu_count() or 1,
    )
