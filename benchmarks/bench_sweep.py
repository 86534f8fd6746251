"""Batch throughput for sweeps: the paper plant with `bsc`, batch vs one run at a time.

Run: ``python benchmarks/bench_sweep.py``. Issue 5 target: >= 1e7 run-steps/s on 2 cores.
"""

import json
import time

import numpy as np

from quadbench.bench import run_benchmark
from quadbench.engine import run_one
from quadbench.metrics import NMET
from quadbench.simulate import prepare


def one_by_one(controller: str = "bsc", runs: int = 100, duration: float = 20.0) -> float:
    """Run-steps/s when the same runs go through run_one one at a time (compiled)."""
    s = prepare(controller, "paper-nominal", duration=duration)
    z = (np.zeros(0), np.zeros((0, 12)), np.zeros((0, 17)), np.zeros((0, 4)), np.zeros((0, 8)))
    args = (s.plant, s.physical, s.p_plant, s.eff, s.cid, s.gains, s.p_ctrl, s.x0, s.ref, s.dist,
            s.dist_scale, s.noise_std, s.seed, s.dt, s.n_steps, s.ctrl_every, s.opts)
    run_one(*args, np.zeros(NMET), 0, *z)
    t0 = time.perf_counter()
    for _ in range(runs):
        run_one(*args, np.zeros(NMET), 0, *z)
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
