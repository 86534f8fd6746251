"""Gymnasium environments (``pip install "quadbench[gym]"``).

Importing this package registers ``quadbench/Tracking-v0``::

    import gymnasium as gym
    import quadbench.envs  # noqa: F401  (registers the id)

    env = gym.make("quadbench/Tracking-v0", scenario="paper-ramp", disturbance_scale=0.05)
    envs = gym.make_vec("quadbench/Tracking-v0", num_envs=1024,
                        vectorization_mode="vector_entry_point")  # one compiled call a step
"""

from __future__ import annotations

from .tracking import TrackingEnv, TrackingVectorEnv

__all__ = ["ENV_ID", "TrackingEnv", "TrackingVectorEnv"]

ENV_ID = "quadbench/Tracking-v0"


def _register() -> None:
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="quadbench.envs.tracking:TrackingEnv",
                     vector_entry_point="quadbench.envs.tracking:TrackingVectorEnv")


_register()
