"""Gymnasium environment speed: steps per second with random actions (issue 8).

Run: ``python benchmarks/bench_env.py``
"""

import json
import time

import gymnasium as gym

import quadbench.envs  # noqa: F401  (registers quadbench/Tracking-v0)


def steps_per_second(mode: str, scenario: str = "paper-ramp", steps: int = 20000) -> float:
    """Random-action steps per second (resets included) of one environment."""
    env = gym.make("quadbench/Tracking-v0", scenario=scenario, action_mode=mode,
                   disturbance_scale=0.05)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(200):  # warm up (compiled step loaded from the cache)
        env.step(env.action_space.sample())
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def main() -> None:
    print(json.dumps({mode: round(steps_per_second(mode)) for mode in ("u", "attitude")}))


if __name__ == "__main__":
    main()
