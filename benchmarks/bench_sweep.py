"""Batch throughput through the public sweep path, Parquet output included.

Run: ``python benchmarks/bench_sweep.py [--check]``.

Target (issue 17): >= 2e7 run-steps/s on 2 cores for ``bsc`` on the paper plant,
``paper-ramp``, 1000 runs x 20 s at 1 kHz (2e7 run-steps), timed around
:func:`quadbench.experiments.sweep.run_sweep` into a fresh folder (expansion, batching,
metrics, Parquet writing). The kernels are compiled (or loaded) by a small sweep first.
The full plant figure (``se3``, 200 runs) is quoted alongside.
"""

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq

from quadbench.experiments.sweep import parse_sweep, run_sweep


def sweep_rate(controller: str, plant: str, runs: int, repeats: int = 3) -> dict[str, float]:
    """Best-of run-steps/s of a sweep of ``runs`` runs (different ramp scales)."""
    def doc(n: int) -> dict:
        # below every breaking point: no run stops early, so runs x 20000 steps is exact
        scales = [round(0.07 * i / n, 6) for i in range(n)]
        return {"name": "bench", "controllers": [controller], "scenarios": ["paper-ramp"],
                "duration": 20.0, "plant": plant, "seeds": 1, "chunk_size": 1000,
                "grid": {"disturbance_scale": scales}}

    tmp = Path(tempfile.mkdtemp(prefix="qb-bench-sweep-"))
    try:
        run_sweep(parse_sweep(doc(16)), tmp / "warm")  # compile or load the kernels
        best = float("inf")
        for k in range(repeats):
            out = tmp / f"run{k}"
            t0 = time.perf_counter()
            run_sweep(parse_sweep(doc(runs)), out)
            best = min(best, time.perf_counter() - t0)
        rows = sum(pq.read_metadata(f).num_rows for f in out.glob("*.parquet"))
        assert rows == runs, rows
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    steps = runs * 20000
    return {"controller": controller, "plant": plant, "runs": runs, "seconds": best,
            "run_steps_per_s": steps / best}


def main() -> None:
    paper = sweep_rate("bsc", "paper", 1000)
    full = sweep_rate("se3", "full", 200)
    print(json.dumps(paper))
    print(json.dumps(full))
    if "--check" in sys.argv:
        sys.exit(0 if paper["run_steps_per_s"] >= 2e7 else 1)


if __name__ == "__main__":
    main()
