"""A plugin law against the equivalent built-in: ns per step, single run and batch.

Run: ``python benchmarks/bench_plugin.py [--check]``.

Target (issue 16): the single-file example plugin ``my-pd`` (the ``pd`` law re-implemented
outside the package) within 10 % of the built-in ``pd``, single run and batch, on the paper
plant. Best of several repeats, the two timed interleaved.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from quadbench.control.plugins import load_plugin_file
from quadbench.sim import engine_call, prepare, run_batch

PLUGIN = Path(__file__).resolve().parents[1] / "examples" / "plugin_controller" / "single_file"


def _single(controller: str) -> tuple:
    setup = prepare(controller, "paper-ramp", disturbance_scale=0.05)
    run, args = engine_call(setup, 0)
    run(*args)
    return setup, run, args


def _batch_args(controller: str, n: int) -> tuple:
    s = prepare(controller, "paper-ramp", duration=10.0)
    scales = np.linspace(0.0, 0.07, n)
    per_run = (np.tile(s.gains, (n, 1)), np.tile(s.p_ctrl, (n, 1)), np.tile(s.x0, (n, 1)),
               np.outer(scales, np.ones_like(s.dist_scale)), np.tile(s.noise_std, (n, 1)),
               np.arange(n, dtype=np.int64))
    run_batch(s, *(a[:8] for a in per_run))
    return s, per_run


def main(repeats: int = 9, batch_runs: int = 400) -> None:
    load_plugin_file(PLUGIN / "my_pd.py")
    single = {c: _single(c) for c in ("pd", "my-pd")}
    batch = {c: _batch_args(c, batch_runs) for c in ("pd", "my-pd")}
    best = {k: float("inf") for k in ("pd", "my-pd", "pd-batch", "my-pd-batch")}
    for _ in range(repeats):
        for c, (setup, run, args) in single.items():
            t0 = time.perf_counter()
            run(*args)
            best[c] = min(best[c], (time.perf_counter() - t0) / setup.n_steps)
        for c, (s, per_run) in batch.items():
            t0 = time.perf_counter()
            _, _, stop = run_batch(s, *per_run)
            best[c + "-batch"] = min(best[c + "-batch"],
                                     (time.perf_counter() - t0) / float(np.sum(stop)))
    out = {k: v * 1e9 for k, v in best.items()}
    out["single_ratio"] = best["my-pd"] / best["pd"]
    out["batch_ratio"] = best["my-pd-batch"] / best["pd-batch"]
    print(json.dumps({"ns_per_step": out}))
    if "--check" in sys.argv:
        sys.exit(0 if max(out["single_ratio"], out["batch_ratio"]) <= 1.10 else 1)


if __name__ == "__main__":
    main()
