"""Gymnasium environment speed: env-steps per second with random actions.

Run: ``python benchmarks/bench_env.py [--check]``.

Targets (issue 17): the single ``quadbench/Tracking-v0`` >= 50,000 steps/s and the vector
environment (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) >= 5e5
env-steps/s with N = 1024, both at the default 100 Hz env rate over 1 kHz physics,
autoreset included.
"""

import json
import sys
import time

import gymnasium as gym
import numpy as np

import quadbench.envs  # noqa: F401  (registers quadbench/Tracking-v0)

KW = {"scenario": "paper-ramp", "disturbance_scale": 0.05}


def single_rate(mode: str, steps: int = 20000) -> float:
    """Random-action steps per second (resets included) of one environment.

    The actions are drawn beforehand (64 of them, cycled), as in :func:`vector_rate`: the
    figure is the environment's, not that of the policy's random number generator
    (``action_space.sample()`` alone costs about 10 µs).
    """
    env = gym.make("quadbench/Tracking-v0", action_mode=mode, **KW)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(64)]
    for k in range(200):  # warm up (compiled step loaded from the cache)
        env.step(actions[k % 64])
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for k in range(steps):
            _, _, term, trunc, _ = env.step(actions[k % 64])
            if term or trunc:
                env.reset()
        best = min(best, time.perf_counter() - t0)
    return steps / best


def vector_rate(mode: str, n: int = 1024, steps: int = 300) -> float:
    """Env-steps per second of ``n`` worlds stepped together (autoreset inside)."""
    envs = gym.make_vec("quadbench/Tracking-v0", num_envs=n,
                        vectorization_mode="vector_entry_point", action_mode=mode, **KW)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    actions = [rng.uniform(low, high, size=(n, low.size)).astype(envs.single_action_space.dtype)
               for _ in range(8)]
    for k in range(20):
        envs.step(actions[k % 8])
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for k in range(steps):
            envs.step(actions[k % 8])
        best = min(best, time.perf_counter() - t0)
    envs.close()
    return n * steps / best


def main() -> None:
    out = {f"single_{m}": round(single_rate(m)) for m in ("u", "attitude")}
    out.update({f"vector1024_{m}": round(vector_rate(m)) for m in ("u", "attitude")})
    print(json.dumps(out))
    if "--check" in sys.argv:
        ok = (min(out["single_u"], out["single_attitude"]) >= 50000
              and min(out["vector1024_u"], out["vector1024_attitude"]) >= 5e5)
        sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
