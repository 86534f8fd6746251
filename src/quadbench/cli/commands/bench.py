"""``quadbench bench``: the engine's speed (:func:`quadbench.sim.bench.run_benchmark`)."""

from __future__ import annotations

import argparse
import json

from ...errors import QuadbenchError

__all__ = ["command"]


MAX_BENCH_RUNS = 1_000_000
"""Most runs of ``quadbench bench --runs``."""
_BENCH_RUN_BYTES = 8 * 400
"""Bytes per batch run in ``bench`` (two parameter arrays, gains, state, metrics), rounded up."""


def command(ns: argparse.Namespace) -> int:
    """Measure and print the engine's speed; return the exit status."""
    from ...sim.bench import run_benchmark
    from ...store import resources

    if ns.runs > MAX_BENCH_RUNS:
        raise QuadbenchError(f"--runs {ns.runs} is more than {MAX_BENCH_RUNS:,} (the batch "
                             "would run for hours); use fewer runs")
    # the batch's per-run input and output arrays (parameters, gains, states, metrics)
    resources.require_memory(f"bench --runs {ns.runs}",
                             {"batch arrays": ns.runs * _BENCH_RUN_BYTES},
                             "use fewer --runs")
    if ns.json:
        from ...control.plugins import stdout_to_stderr

        with stdout_to_stderr():  # stdout carries the JSON only (a plugin's prints: stderr)
            r = run_benchmark(batch_runs=ns.runs)
        print(json.dumps(r.as_dict()))
        return 0
    r = run_benchmark(batch_runs=ns.runs)
    print(f"{r.controller} on {r.scenario} (paper plant):")
    print(f"  single run     {r.single_ns:9.1f} ns/step")
    print(f"  plain Python   {r.python_ns:9.1f} ns/step  (compiled is {r.speedup_vs_python:.0f}x"
          " faster)")
    print(f"  batch of {r.batch_runs}: {r.batch_ns_per_run_step:9.1f} ns/run-step = "
          f"{r.batch_run_steps_per_s:.3g} run-steps/s on {r.threads} threads")
    return 0
