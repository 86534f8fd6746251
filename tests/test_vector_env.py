"""The vectorised Gymnasium environment equals Gymnasium's own vectorisation of the single one."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import quadbench.envs  # noqa: F401  (registers the id)
from quadbench.envs import ENV_ID, TrackingEnv, TrackingVectorEnv


def _kw(mode):
    # short episodes and a noisy scenario, so resets (collapses and truncations) and
    # sensor noise both occur within the run
    return {"scenario": "helix-noise", "action_mode": mode, "duration": 1.5,
            "initial_offset": 0.2}


@pytest.mark.parametrize("mode", ["u", "attitude"])
def test_vector_env_equals_sync_vector_env_step_for_step(mode):
    n = 4
    vec = TrackingVectorEnv(num_envs=n, **_kw(mode))
    ref = SyncVectorEnv([lambda: TrackingEnv(**_kw(mode)) for _ in range(n)],
                        autoreset_mode=AutoresetMode.NEXT_STEP)
    o1, _ = vec.reset(seed=11)
    o2, _ = ref.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    ends = 0
    for step in range(1000):
        # mostly gentle actions, now and then a violent one that makes a world collapse
        a = rng.uniform(-0.05, 0.05, (n, 4)).astype(np.float32)
        if step % 97 == 0:
            a[step % n] = rng.choice([-1.0, 1.0], 4)
        r1 = vec.step(a)
        r2 = ref.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= 10  # episodes ended (and were reset) along the way


def test_make_vec_builds_the_compiled_vector_env_and_its_spaces_hold():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # e.g. missing autoreset metadata
        envs = gym.make_vec(ENV_ID, num_envs=8, vectorization_mode="vector_entry_point",
                            scenario="paper-ramp", disturbance_scale=0.05)
    assert isinstance(envs.unwrapped, TrackingVectorEnv)
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=0)
    assert envs.observation_space.contains(obs)
    assert envs.single_observation_space.shape == (18,)
    assert envs.action_space.shape == (8, 4)
    envs.action_space.seed(0)
    for _ in range(50):
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
        assert obs.dtype == np.float32 and rew.shape == (8,) and term.dtype == np.bool_
        assert envs.observation_space.contains(obs)


def test_vector_env_refuses_bad_arguments():
    with pytest.raises(ValueError, match="num_envs"):
        TrackingVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="action_mode"):
        TrackingVectorEnv(num_envs=2, action_mode="torque")
    env = TrackingVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="2 seeds"):
        env.reset(seed=[1, 2, 3])
