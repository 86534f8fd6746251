"""Engine speed: ns per run-step (single run, batch, plain Python).

Run: ``python benchmarks/bench_engine.py [--check]``.

Targets (issue 2): single run of the paper model with the minimal controller <= 300 ns/step,
>= 20x faster than the same kernels in plain Python, batch >= 5e6 run-steps/s on 2 cores.
The same measurement is `quadbench bench [--json]`.
"""

import json
import sys

from quadbench.sim.bench import run_benchmark


def main() -> None:
    results = [run_benchmark(controller=c) for c in ("pd-hover", "pd")]
    for r in results:
        print(json.dumps(r.as_dict()))
    if "--check" in sys.argv:
        r = results[0]
        ok = (r.single_ns <= 300 and r.speedup_vs_python >= 20
              and r.batch_run_steps_per_s >= 5e6)
        sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
