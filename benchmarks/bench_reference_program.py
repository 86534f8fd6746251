"""What the in-kernel reference and disturbance programs cost: an ablation, same work otherwise.

Run: ``python benchmarks/bench_reference_program.py [--rounds N]``.

Since a77ac5b the engine evaluates the built-in trajectories and deterministic disturbances
itself (``ref_eval`` at each control instant, ``dist_eval`` at each half step) instead of
reading arrays sampled on the time grid, as the engine before it did. A trajectory or a
disturbance subclass that overrides ``sample()`` has no program: the engine then reads a
table sampled once, exactly the older engine's work, with the same numbers. This script
times the compiled single-run engine (``engine_call``, no log) on ``paper-ramp`` at scale
0.05 (no collapse) with the reference and the ramp each as a program and as a table, in
turns, and prints the best ns/step of each and the differences: the cost of each program.
"""

import argparse
import json
import time

import numpy as np

from quadbench.disturbances import PaperRamp
from quadbench.sim import engine_call, prepare
from quadbench.trajectories import Helix


class TableHelix(Helix):
    """The paper helix without a program: the engine reads a sampled table."""

    def sample(self, t):
        return Helix(self.psi, self.radius, self.omega, self.climb).sample(t)


class TableRamp(PaperRamp):
    """The paper ramp without a program: sampled at the half steps."""

    def sample(self, t):
        return PaperRamp(self.rate, self.limit, self.t0).sample(t)


CASES = (("bsc", "paper"), ("pd-hover", "paper"), ("se3", "full"))
VARIANTS = {"ref program, ramp program": (Helix(), PaperRamp()),
            "ref table, ramp program": (TableHelix(), PaperRamp()),
            "ref program, ramp table": (Helix(), TableRamp()),
            "ref table, ramp table": (TableHelix(), TableRamp())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    out = {}
    for ctrl, plant in CASES:
        calls = {}
        acc = {}
        for name, (traj, dist) in VARIANTS.items():
            s = prepare(ctrl, "paper-ramp", plant=plant, disturbance_scale=0.05,
                        trajectory=traj, disturbances=(dist,))
            run, a = engine_call(s, 0)
            run(*a)  # compile or load
            acc[name] = a.acc.copy()
            calls[name] = (run, a, s.n_steps)
        same = all(np.array_equal(acc[n], acc["ref program, ramp program"]) for n in acc)
        best = {n: float("inf") for n in calls}
        for _ in range(args.rounds):
            for name, (run, a, n) in calls.items():
                t0 = time.perf_counter()
                run(*a)
                best[name] = min(best[name], (time.perf_counter() - t0) / n * 1e9)
        out[f"{ctrl}/{plant}"] = {
            **{n: round(v, 1) for n, v in best.items()},
            "reference program cost [ns/step]": round(
                best["ref program, ramp program"] - best["ref table, ramp program"], 1),
            "ramp program cost [ns/step]": round(
                best["ref program, ramp program"] - best["ref program, ramp table"], 1),
            "same metrics": same,
        }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
