"""Batch throughput for sweeps: the paper plant with `bsc`, batch vs one run at a time.

Run: ``python benchmarks/bench_sweep.py``. Issue 5 target: >= 1e7 run-steps/s on 2 cores.
"""

import json
import time

import numpy as np

from quadbench.bench import run_benchmark, single_run_args
from quadbench.engine import run_one
from quadbench.metrics import NMET
from quadbench.simulate import prepare


def one_by_one(controller: str = "bsc", runs: int = 100, duration: float = 20.0) -> float:
    """Run-steps/s when the same runs go through run_one one at a time (compiled)."""
    s = prepare(controller, "paper-nominal", duration=duration)
    run_one(*single_run_args(s, s.n_steps, np.zeros(NMET)))
    t0 = time.perf_counter()
    for _ in range(runs):
        run_one(*single_run_args(s, s.n_steps, np.zeros(NMET)))
    return runs * s.n_steps / (time.perf_counter() - t0)


def main() -> None:
    r = run_benchmark(controller="bsc", batch_runs=1000, batch_duration=20.0)
    serial = one_by_one()
    print(json.dumps({"controller": "bsc", "batch_run_steps_per_s": r.batch_run_steps_per_s,
                      "one_by_one_run_steps_per_s": serial,
                      "batch_over_one_by_one": r.batch_run_steps_per_s / serial,
                      "single_ns": r.single_ns, "threads": r.threads}))


if __name__ == "__main__":
    main()
