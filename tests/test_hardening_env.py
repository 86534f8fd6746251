"""The Gymnasium environments refuse what a caller gets wrong, each in one line.

An adversarial user's report: NaN actions, wrong shapes, absurd offsets, NumPy scalars and
bools, NumPy seeds, huge ``num_envs``, and the other public methods (options, render,
close, step before reset). Every refusal is a :class:`~quadbench.errors.QuadbenchError`
(a ``ValueError``) with a one-line message naming the argument.
"""

import gymnasium as gym
import numpy as np
import pytest

import quadbench.envs  # noqa: F401  (registers the id)
from quadbench.envs import ENV_ID, TrackingEnv, TrackingVectorEnv
from quadbench.envs.kernel import COLLAPSE_PENALTY
from quadbench.envs.tracking import MAX_INITIAL_OFFSET, MAX_NUM_ENVS
from quadbench.errors import QuadbenchError, ResourceError
from quadbench.store import resources

N = 4


def _refused(call, *words):
    """Run ``call``; it must raise a QuadbenchError of one line holding ``words``."""
    with pytest.raises(QuadbenchError) as info:
        call()
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < 400, msg
    for word in words:
        assert word in msg, msg
    return msg


def _env(**kw):
    kw.setdefault("scenario", "hover")
    kw.setdefault("initial_offset", 0.2)
    env = TrackingEnv(**kw)
    env.reset(seed=3)
    return env


def _venv(**kw):
    kw.setdefault("scenario", "hover")
    kw.setdefault("initial_offset", 0.2)
    env = TrackingVectorEnv(num_envs=N, **kw)
    env.reset(seed=3)
    return env


def _same(a, b):
    for x, y in zip(a[:4], b[:4], strict=True):
        np.testing.assert_array_equal(x, y)


# -- 1. non-finite actions are refused (and leave the episode as it was); reward never NaN --


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_1_non_finite_action_is_refused_and_changes_nothing(bad):
    env, ref = _env(), _env()
    a = np.array([0.02, -0.01, 0.03, 0.0], dtype=np.float32)
    _same(env.step(a), ref.step(a))
    for slot in range(4):
        b = a.copy()
        b[slot] = bad
        _refused(lambda b=b: env.step(b), "action", "finite")
    # the refused calls stepped nothing: both continue alike; out of range is clipped
    _same(env.step(a), ref.step(a))
    _same(env.step(np.array([5.0, -7.0, 3.0, -1e300])), ref.step(np.array([1.0, -1, 1, -1])))


def test_1_vector_non_finite_action_is_refused_naming_the_world_and_steps_none():
    env, ref = _venv(), _venv()
    a = np.full((N, 4), 0.01, dtype=np.float32)
    _same(env.step(a), ref.step(a))
    b = a.copy()
    b[2, 1] = np.nan
    b[3, 0] = np.inf
    _refused(lambda: env.step(b), "actions", "finite", "world 2, 3")
    # finite values whose sum overflows are fine (clipped), not mistaken for infinities
    c = np.full((N, 4), 1e308)
    _same(env.step(c), ref.step(np.ones((N, 4))))
    _same(env.step(a), ref.step(a))


def test_1_reward_is_the_penalty_alone_when_the_state_is_not_finite():
    env = _env()
    env._w.s[0, :] = np.nan  # a state gone non-finite (the kernel's guard, reached directly)
    obs, r, term, trunc, info = env.step(np.zeros(4))
    assert r == -COLLAPSE_PENALTY == -100.0 and term and not trunc
    assert not np.any(obs)
    # a gust 1e300 times the scenario's: the position error overflows when it starts (5 s)
    env = _env(scenario="hover-gust", disturbance_scale=1e300)
    rewards = []
    for _ in range(1000):
        obs, r, term, trunc, info = env.step(np.zeros(4))
        rewards.append(r)
        if term or trunc:
            break
    assert np.all(np.isfinite(rewards)) and term and rewards[-1] == -100.0


# -- 2. exactly the documented shape, of a real dtype -----------------------------------------


@pytest.mark.parametrize("action", [
    np.zeros(3), np.zeros(5), np.zeros((4, 1)), np.zeros((1, 4)), np.float64(0.0), 0.0,
    np.zeros(4, dtype=complex), np.array(["0"] * 4), ["0", "0", "0", "0"],
    np.zeros(4, dtype=object), np.zeros(4, dtype=bool), [0.0, [0.0], 0.0, 0.0], None,
])
def test_2_action_of_another_shape_or_dtype_is_refused(action):
    env = _env()
    _refused(lambda: env.step(action), "action", "(4,)")


def test_2_vector_actions_must_be_num_envs_by_4():
    env = _venv()
    for actions in (np.zeros(4 * N), np.zeros((N, 4, 1)), np.zeros((N, 3)), np.zeros((1, 4)),
                    np.zeros((N, 4), dtype=complex), np.zeros((N, 4), dtype=bool)):
        msg = _refused(lambda a=actions: env.step(a), "actions", f"({N}, 4)")
        assert str(actions.dtype) in msg and str(actions.shape) in msg


def test_2_lists_and_integer_arrays_of_the_right_shape_are_actions():
    env, ref = _env(), _env()
    _same(env.step([0.1, 0, -0.1, 0]), ref.step(np.array([0.1, 0.0, -0.1, 0.0])))
    _same(env.step((0, 0, 0, 0)), ref.step(np.zeros(4, dtype=np.int64)))
    venv, vref = _venv(), _venv()
    _same(venv.step([[0.0] * 4] * N), vref.step(np.zeros((N, 4), dtype=np.int32)))


# -- 3. initial_offset: finite and within the stated bound, checked at construction -----------


@pytest.mark.parametrize("offset", [1e308, np.inf, np.nan, -0.1, MAX_INITIAL_OFFSET * 1.01])
def test_3_absurd_initial_offset_is_refused_at_construction(offset):
    _refused(lambda: TrackingEnv(initial_offset=offset), "initial_offset")
    _refused(lambda: TrackingVectorEnv(num_envs=2, initial_offset=offset), "initial_offset")


def test_3_the_largest_offset_resets():
    env = TrackingEnv(initial_offset=MAX_INITIAL_OFFSET)
    obs, _ = env.reset(seed=0)
    assert 0 < np.max(np.abs(obs[:3])) <= MAX_INITIAL_OFFSET


# -- 4. NumPy scalars are numbers, bools are not: every constructor argument ------------------


def test_4_numpy_scalars_are_accepted_wherever_python_numbers_are():
    env = TrackingEnv(scenario=np.str_("hover"), control_period=np.float64(0.02),
                      disturbance_scale=np.float32(0.5), duration=np.float32(1.0),
                      initial_offset=np.float32(0.1))
    assert type(env.control_period) is float and type(env.initial_offset) is float
    env.reset(seed=0)
    env.step(np.zeros(4))
    venv = TrackingVectorEnv(num_envs=np.int64(3), initial_offset=np.int64(0),
                             control_period=np.float32(0.01))
    assert venv.num_envs == 3 and type(venv.num_envs) is int
    venv.reset(seed=0)
    venv.step(np.zeros((3, 4)))


@pytest.mark.parametrize("name", ["control_period", "disturbance_scale", "duration",
                                  "initial_offset"])
@pytest.mark.parametrize("value", [True, np.True_, "0.1", [0.1], None])
def test_4_bools_strings_and_lists_are_not_numbers(name, value):
    if value is None and name == "duration":
        return  # duration=None is the scenario's
    _refused(lambda: TrackingEnv(**{name: value}), name)
    _refused(lambda: TrackingVectorEnv(num_envs=2, **{name: value}), name)


@pytest.mark.parametrize(("name", "value"), [
    ("scenario", 1), ("scenario", ["hover"]), ("scenario", "no-such"), ("action_mode", []),
    ("action_mode", "torque"), ("plant", 1), ("plant", "rigid"), ("actuators", True),
    ("control_period", 0.0), ("control_period", 0.0105), ("control_period", 1e300),
    ("disturbance_scale", -1.0), ("duration", -1.0), ("duration", 1e300),
    ("render_mode", "human"), ("render_mode", "rgb_array"),
])
def test_4_every_other_bad_constructor_argument_is_one_line(name, value):
    _refused(lambda: TrackingEnv(**{name: value}), name.split("_")[0])
    _refused(lambda: TrackingVectorEnv(num_envs=2, **{name: value}), name.split("_")[0])


@pytest.mark.parametrize("value", [True, 2.0, "2", 0, -1])
def test_4_num_envs_must_be_a_positive_integer(value):
    _refused(lambda: TrackingVectorEnv(num_envs=value), "num_envs")


def test_4_gym_make_with_a_render_mode_is_refused_in_one_line():
    with pytest.warns(UserWarning, match="render_mode"):  # Gymnasium's own warning first
        _refused(lambda: gym.make(ENV_ID, render_mode="human"), "render_mode")


# -- 5. seeds: NumPy integers are seeds; others are refused -----------------------------------


def test_5_numpy_integer_seeds_equal_python_ones():
    a, b = TrackingEnv(scenario="helix-noise"), TrackingEnv(scenario="helix-noise")
    np.testing.assert_array_equal(a.reset(seed=np.int64(7))[0], b.reset(seed=7)[0])
    np.testing.assert_array_equal(a.reset(seed=np.uint32(8))[0], b.reset(seed=8)[0])
    va = TrackingVectorEnv(num_envs=N, scenario="helix-noise")
    vb = TrackingVectorEnv(num_envs=N, scenario="helix-noise")
    np.testing.assert_array_equal(va.reset(seed=np.int64(1))[0], vb.reset(seed=1)[0])
    seeds = np.arange(5, 5 + N)
    np.testing.assert_array_equal(va.reset(seed=seeds)[0], vb.reset(seed=5)[0])
    np.testing.assert_array_equal(va.reset(seed=[np.int64(s) for s in range(5, 5 + N)])[0],
                                  vb.reset(seed=list(range(5, 5 + N)))[0])


@pytest.mark.parametrize("seed", [-1, 1.5, np.float64(2.0), "a", True, np.True_, 2**64, [1],
                                  np.array(3), b"ab"])
def test_5_bad_seeds_are_refused(seed):
    _refused(lambda: TrackingEnv().reset(seed=seed), "seed")
    _refused(lambda: TrackingVectorEnv(num_envs=2).reset(seed=seed), "seed")


def test_5_bad_seed_lists_name_the_world():
    env = TrackingVectorEnv(num_envs=N)
    _refused(lambda: env.reset(seed=[1, 2, 3]), f"{N} seeds")
    _refused(lambda: env.reset(seed=[1, -2, None, 4]), "seed[1]")
    _refused(lambda: env.reset(seed=[1, 2, 3.0, 4]), "seed[2]")
    env.reset(seed=[1, None, np.int64(3), 4])  # None: that world keeps drawing fresh entropy


# -- 6. num_envs: a stated cap and the memory check -------------------------------------------


@pytest.mark.parametrize("n", [MAX_NUM_ENVS + 1, 10**6])
def test_6_num_envs_above_the_cap_is_refused_at_once(n):
    msg = _refused(lambda: TrackingVectorEnv(num_envs=n), "num_envs", str(MAX_NUM_ENVS))
    assert str(n) in msg


def test_6_num_envs_that_cannot_fit_in_memory_is_refused(monkeypatch):
    monkeypatch.setattr(resources, "available_memory", lambda: 1 << 20)  # 1 MiB left
    with pytest.raises(ResourceError) as info:
        TrackingVectorEnv(num_envs=1000)
    msg = str(info.value)
    assert "\n" not in msg and "1000 worlds" in msg and "num_envs" in msg
    TrackingVectorEnv(num_envs=2)  # small enough


# -- the other public methods: options, render, close, step before reset ----------------------


@pytest.mark.parametrize(("options", "word"), [
    ([1], "options"), ("abc", "options"), ({"wind": 1}, "wind"), ({1: 2}, "option 1"),
    ({"scenario": 1}, "scenario"), ({"scenario": "no-such"}, "no-such"),
    ({"disturbance_scale": "x"}, "disturbance_scale"),
    ({"disturbance_scale": -1.0}, "disturbance_scale"),
    ({"disturbance_scale": True}, "disturbance_scale")])
def test_bad_reset_options_are_refused_and_the_env_still_works(options, word):
    for env, a in ((_env(), np.zeros(4)), (_venv(), np.zeros((N, 4)))):
        _refused(lambda env=env: env.reset(options=options), word)
        assert env.scenario == "hover"
        env.step(a)  # the worlds of before are still there
        env.reset(options={"disturbance_scale": np.float32(2.0)})


def test_step_before_reset_after_close_and_render():
    env = TrackingEnv()
    _refused(lambda: env.step(np.zeros(4)), "reset()")
    assert env.render() is None
    env.reset(seed=0)
    env.step(np.zeros(4))
    env.close()
    env.close()  # twice is fine
    _refused(lambda: env.step(np.zeros(4)), "closed")
    _refused(lambda: env.reset(), "closed")
    venv = TrackingVectorEnv(num_envs=2)
    _refused(lambda: venv.step(np.zeros((2, 4))), "reset()")
    assert venv.render() is None
    venv.reset(seed=0)
    venv.step(np.zeros((2, 4)))
    venv.close()
    venv.close()
    _refused(lambda: venv.step(np.zeros((2, 4))), "closed")
    _refused(lambda: venv.reset(), "closed")


def test_step_after_the_episode_is_truncated_is_refused():
    env = _env(duration=0.05)
    for _ in range(5):
        *_, trunc, _ = env.step(np.zeros(4))
    assert trunc
    _refused(lambda: env.step(np.zeros(4)), "reset()")
    env.reset()
    env.step(np.zeros(4))
