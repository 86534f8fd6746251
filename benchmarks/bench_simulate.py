"""End-to-end cost of ``qb.simulate`` against the kernel's own time for the same run.

Run: ``python benchmarks/bench_simulate.py [--check]``.

Target (issue 17): the whole ``qb.simulate(...)`` call, default logging, within 1.15x of
the compiled engine call that it makes, for ``bsc`` on the paper plant and ``se3`` on the
full plant (``paper-nominal``, 20 s at 1 kHz). Best of ``REPEATS`` for each; the two are
timed interleaved so that a noisy machine affects both alike.
"""

import json
import sys
import time

import quadbench as qb
from quadbench.sim import engine_call, prepare

REPEATS = 15
CASES = (("bsc", "paper"), ("se3", "full"))


def measure(controller: str, plant: str) -> dict[str, float | str]:
    """Best-of wall times [s] of the kernel call and of the whole ``simulate`` call."""
    setup = prepare(controller, "paper-nominal", plant=plant)
    run, args = engine_call(setup, 1)
    run(*args)  # compile or load from the cache
    qb.simulate(controller, "paper-nominal", plant=plant)
    kernel = whole = float("inf")
    for _ in range(REPEATS):
        run, args = engine_call(setup, 1)  # fresh output arrays, as simulate allocates
        t0 = time.perf_counter()
        run(*args)
        kernel = min(kernel, time.perf_counter() - t0)
        t0 = time.perf_counter()
        qb.simulate(controller, "paper-nominal", plant=plant)
        whole = min(whole, time.perf_counter() - t0)
    return {"controller": controller, "plant": plant, "steps": setup.n_steps,
            "kernel_ns_per_step": kernel / setup.n_steps * 1e9,
            "simulate_ns_per_step": whole / setup.n_steps * 1e9, "ratio": whole / kernel}


def main() -> None:
    results = [measure(c, p) for c, p in CASES]
    for r in results:
        print(json.dumps(r))
    if "--check" in sys.argv:
        sys.exit(0 if all(float(r["ratio"]) <= 1.15 for r in results) else 1)


if __name__ == "__main__":
    main()
