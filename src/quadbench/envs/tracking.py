"""Trajectory tracking as Gymnasium environments, stepping the compiled plant.

:class:`TrackingEnv` is one world; :class:`TrackingVectorEnv` steps ``num_envs`` worlds in
one compiled call per step (a ``gymnasium.vector.VectorEnv``, autoreset on the next step
like Gymnasium's own vector environments). Both run the same compiled step
(:mod:`quadbench.envs.kernel`), so the vector environment equals ``num_envs`` single ones
seeded ``seed, seed + 1, ...``, step for step.

Observation (float32, 18): position error ``p_ref − p`` [m] and velocity error
``v_ref − v`` [m/s] (world frame), roll, pitch and yaw error ``wrap(ψ_ref − ψ)`` [rad], body
Euler rates ``φ̇, θ̇, ψ̇`` [rad/s], position and velocity [m, m/s]; measured, i.e. with the
scenario's sensor noise.

Action (float32, 4, in [−1, 1]): exactly shape ``(4,)`` for :class:`TrackingEnv` and
``(num_envs, 4)`` for :class:`TrackingVectorEnv` (an array or a nested list; nothing is
reshaped), of real numbers (integers or floats; not bools, complex numbers, strings or
objects). Finite values outside [−1, 1] are clipped to it. A NaN or an infinity is refused
(:class:`~quadbench.errors.InvalidParameterError`, naming the world) and nothing is
stepped, so a diverged policy stops at once instead of training on its output:

- ``action_mode="u"``: normalised U. ``U1 = m g (1 + a0)`` [N], ``U2, U3 = a·u_rp`` [N],
  ``U4 = a·u_rp·l`` [N·m] (``u_rp = m g / 4``).
- ``action_mode="attitude"``: thrust ``U1 = m g (1 + a0)``, roll and pitch targets
  ``a·max_tilt`` [rad] and a yaw-rate target ``2 a3`` [rad/s], tracked by a PD attitude loop
  (ωn 10 rad/s, critically damped) that runs at every physics step on the true attitude.

Reward: ``−(‖e_p‖² + 0.1 e_ψ² + 0.001 ‖a‖²)`` per step, and −100 on collapse (tilt past the
collapse angle, or the position error above the collapse radius after the grace time, or a
non-finite state), which also terminates the episode. The reward is never NaN: a state
that is no longer finite has no tracking terms, and its reward is −100 alone. The episode
is truncated at the scenario's end.

Every error a caller can cause (a bad constructor argument, seed, reset option or action;
``step`` before ``reset``, after the episode's end or after ``close``) raises a one-line
:class:`~quadbench.errors.QuadbenchError` (a ``ValueError``). NumPy numbers are accepted
wherever Python numbers are; bools are not numbers. The environments do not render
(``render_mode`` is None; :meth:`~TrackingEnv.render` returns None).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, NoReturn

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from .._checks import integer, nonneg, positive
from .._core.interface import ENV_STEP, EnvObserveArgs, EnvStepArgs, position
from .._jit.rng import check_seed
from ..errors import InvalidParameterError, quote
from ..layout import NDIST, NS, X_X, X_Y, X_Z
from ..metrics import O_ROTOR_REACTION
from ..sim import prepare
from ..store import resources
from .kernel import (
    MODE_ATTITUDE,
    MODE_U,
    NOBS,
    OBS_BOUND,
    actions_finite,
    env_seed,
    reset_state,
)

__all__ = ["ACTION_MODES", "MAX_INITIAL_OFFSET", "MAX_NUM_ENVS", "TrackingEnv",
           "TrackingVectorEnv"]

ACTION_MODES = {"u": MODE_U, "attitude": MODE_ATTITUDE}
_POS = [X_X, X_Y, X_Z]  # position slots of the paper state
# the step kernel's arguments that change from step to step
_AT_ACTIONS, _AT_W0, _AT_W1, _AT_LIVE = (position(ENV_STEP, n) for n in ("actions", "w0", "w1",
                                                                            "live"))
_OPTIONS = ("scenario", "disturbance_scale")

MAX_INITIAL_OFFSET = 100.0
"""Largest ``initial_offset`` [m]: 50 times the 2 m collapse radius, far beyond any start
an episode can recover from (and far below the floats that overflow the draw)."""

MAX_NUM_ENVS = 65_536
"""Most worlds of one :class:`TrackingVectorEnv`. Making and resetting the worlds costs
about 55-80 µs and 2.1 KiB each in Python (measured 2026-12-22 on 2 shared cores: 10⁴
worlds 0.5 s and 21 MiB, 5·10⁴ worlds 2.7 s and 103 MiB, 65,536 worlds 5.4 s and 135 MiB);
10⁵ worlds already took 14 s on a loaded machine, and 10⁶ would take over a minute and 2 GiB."""

# the memory estimate of one world: its arrays (state, RNG and outputs, with the copies a
# step returns) and its two noise generators (the old and the new one while reset seeds)
_WORLD_ARRAY_BYTES = 8 * (NS + 6 + NDIST + 4 + 4 + 16) + 4 * NOBS * 2 + 16
_WORLD_GENERATOR_BYTES = 2 * 1024


def _check_env_args(scenario: Any, action_mode: Any, control_period: Any,
                    disturbance_scale: Any, duration: Any, initial_offset: Any,
                    render_mode: Any) -> tuple[float, float, float]:
    # the constructor arguments both environments share (plant and actuators are checked by
    # prepare, which names them); returns control_period, disturbance_scale, initial_offset
    if not isinstance(scenario, str):
        raise InvalidParameterError(f"scenario must be a scenario name (a str), got "
                                    f"{quote(scenario)}")
    if not isinstance(action_mode, str) or action_mode not in ACTION_MODES:
        raise InvalidParameterError(f"action_mode must be one of {', '.join(ACTION_MODES)}, "
                                    f"got {quote(action_mode)}")
    period = positive("control_period [s]", control_period)
    scale = nonneg("disturbance_scale", disturbance_scale)
    if duration is not None:
        positive("duration [s]", duration)
    offset = nonneg("initial_offset [m]", initial_offset)
    if offset > MAX_INITIAL_OFFSET:
        raise InvalidParameterError(f"initial_offset must be in [0, {MAX_INITIAL_OFFSET:g}] m, "
                                    f"got {quote(initial_offset)}")
    if render_mode is not None:
        raise InvalidParameterError(f"render_mode must be None (the environment does not "
                                    f"render), got {quote(render_mode)}")
    return period, scale, offset


def _as_actions(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``value`` as an array of ``shape`` of real numbers, or raise in one line."""
    try:
        arr = np.asarray(value)
    except Exception:  # ragged nesting, or an object whose __array__ fails (any error)
        _refuse_actions(name, value, None, shape)
    if arr.shape != shape or arr.dtype.kind not in "fiu":
        _refuse_actions(name, value, arr, shape)
    return arr


def _refuse_actions(name: str, value: Any, arr: np.ndarray | None,
                    shape: tuple[int, ...]) -> NoReturn:
    # nothing is reshaped or cast: a (4, 1) or a flat (4 N,) array is a mistake to report
    got = (f"{type(value).__name__} {quote(value, 80)}" if arr is None
           else f"shape {arr.shape} and dtype {arr.dtype}")
    raise InvalidParameterError(f"{name} must have shape {shape} and a real dtype (integer or "
                                f"float, as action_space), got {got}")


class _Worlds:
    """The arrays of ``n`` worlds of one scenario and the compiled calls that step them."""

    def __init__(self, n: int, scenario: str, action_mode: str, control_period: float,
                 kw: dict[str, Any], initial_offset: float) -> None:
        from .._core.kernels import wrapped
        from ..scenarios import scenario as get_scenario

        # the arguments are checked by the environments (_check_env_args, _options)
        scn = get_scenario(scenario)
        dt = kw.get("dt", scn.dt)
        duration = float(kw.get("duration", scn.duration))
        if control_period > duration:  # also keeps the ratio below a huge integer
            raise InvalidParameterError(f"control_period {control_period!r} s is longer than "
                                        f"the episode ({duration!r} s)")
        ratio = control_period / dt
        # to 1 ppm (at most 0.001 dt): a float32 period such as np.float32(0.01) is 10 steps
        if not (ratio >= 1 and abs(ratio - round(ratio)) <= min(1e-6 * ratio, 1e-3)):
            raise InvalidParameterError(f"control_period {control_period!r} s must be a "
                                        f"whole multiple of dt = {dt!r} s")
        self.scenario = scenario
        self.mode = ACTION_MODES[action_mode]
        self.offset = float(initial_offset)
        self.setup = st = prepare("open-loop", scenario, ctrl_every=int(round(ratio)), **kw)
        self.n = n
        self.s = np.zeros((n, NS))
        self.trig = np.zeros((n, 6))  # the RK4's sines and cosines (paper plant)
        self.k = np.zeros(n, dtype=np.int64)
        self.first = np.ones(n, dtype=np.bool_)
        self.scale = np.tile(st.dist_scale, (n, 1))
        self.rng = np.zeros((n, 4), dtype=np.int64)
        self.spare = np.zeros((n, 1))
        self.obs = np.zeros((n, NOBS), dtype=np.float32)
        self.reward = np.zeros(n)
        self.terminated = np.zeros(n, dtype=np.bool_)
        self.truncated = np.zeros(n, dtype=np.bool_)
        self.err = np.zeros(n)
        self.flags = np.zeros(n, dtype=np.int64)
        self._step = wrapped("env_step", st.plant)
        self._observe = wrapped("env_observe", st.plant)
        self._reaction = bool(st.opts[O_ROTOR_REACTION] != 0.0)
        self._threads = min(2, os.cpu_count() or 1) if n >= 64 else 1
        self._pool: ThreadPoolExecutor | None = None  # started on the first threaded step
        self.live = np.ones(n, dtype=np.bool_)
        # the step kernel's arguments by name (interface.ENV_STEP); step() fills in the
        # actions, the world range and the live mask
        self._argv = list(EnvStepArgs(
            physical=st.physical, mode=self.mode, p_plant=st.p_plant, eff=st.eff, s=self.s,
            trig=self.trig, actions=None, k=self.k, first=self.first, dist_scale=self.scale,
            dprog=st.dprog, dtable=st.dtable, traj=st.traj, tdata=st.tdata,
            ref_table=st.ref_table, dt=st.dt, n_sub=st.ctrl_every, n_steps=st.n_steps,
            rotor_reaction=self._reaction, noise_std=st.noise_std, rng=self.rng,
            spare=self.spare, opts=st.opts, w0=0, w1=n, live=self.live, obs=self.obs,
            reward=self.reward, terminated=self.terminated, truncated=self.truncated,
            err=self.err, flags=self.flags))

    def reset(self, w: int, generator: np.random.Generator) -> None:
        """Start world ``w`` again: initial offset and noise key from ``generator``."""
        x0 = self.setup.x0.copy()
        x0[_POS] += generator.uniform(-self.offset, self.offset, 3)
        reset_state(self.setup.plant, x0, self.s[w])
        self.k[w] = 0
        self.first[w] = True
        key = np.array([generator.integers(0, 2**63 - 1, dtype=np.int64)])
        env_seed(key, self.rng[w:w + 1])
        st = self.setup
        self._observe(*EnvObserveArgs(
            s=self.s[w:w + 1], k=self.k[w:w + 1], dt=st.dt, traj=st.traj, tdata=st.tdata,
            ref_table=st.ref_table, n_sub=st.ctrl_every, noise_std=st.noise_std,
            rng=self.rng[w:w + 1], spare=self.spare[w:w + 1], obs=self.obs[w:w + 1]))

    def step(self, actions: np.ndarray, live: np.ndarray | None = None) -> None:
        """Step the worlds with ``actions`` (n, 4) (only those ``live``); results in the arrays."""
        w0, w1 = 0, self.n
        if live is None:
            live = self.live

        def part(a: int, b: int) -> None:
            argv = self._argv.copy()  # the arrays that persist, set once in __init__
            argv[_AT_ACTIONS] = actions
            argv[_AT_W0] = a
            argv[_AT_W1] = b
            argv[_AT_LIVE] = live
            self._step(*argv)

        if self._threads > 1 and w1 - w0 >= 64:
            mid = (w0 + w1) // 2
            if self._pool is None:
                self._pool = ThreadPoolExecutor(2, thread_name_prefix="quadbench-env")
            list(self._pool.map(part, (w0, mid), (mid, w1)))
        else:
            part(w0, w1)

    def close(self) -> None:
        """Stop the step threads (if any were started)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    @property
    def t(self) -> np.ndarray:
        """Time of every world [s]."""
        return self.k * self.setup.dt


def _spaces(n: int | None = None) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    shape_o = (NOBS,) if n is None else (n, NOBS)
    shape_a = (4,) if n is None else (n, 4)
    # finite bounds (clipped to): a collapse ends the episode long before them
    return (gym.spaces.Box(-OBS_BOUND, OBS_BOUND, shape=shape_o, dtype=np.float32),
            gym.spaces.Box(-1.0, 1.0, shape=shape_a, dtype=np.float32))


def _options(options: Any, scenario: str, scale: float) -> tuple[str, float]:
    if options is None:
        return scenario, scale
    if not isinstance(options, Mapping):
        raise InvalidParameterError(f"options must be a dict (keys {', '.join(_OPTIONS)}) or "
                                    f"None, got {quote(options, 80)}")
    unknown = [k for k in options if k not in _OPTIONS]
    if unknown:
        raise InvalidParameterError(f"unknown reset option {quote(unknown[0], 80)}; valid: "
                                    f"{', '.join(_OPTIONS)}")
    scn = options.get("scenario", scenario)
    if not isinstance(scn, str):
        raise InvalidParameterError(f"reset option scenario must be a scenario name (a str), "
                                    f"got {quote(scn)}")
    if "disturbance_scale" in options:
        scale = nonneg("reset option disturbance_scale", options["disturbance_scale"])
    return scn, scale


def _bad_actions(name: str, actions: np.ndarray, worlds: bool) -> InvalidParameterError:
    # the worlds whose action holds a NaN or an infinity (the error path only)
    rows = np.atleast_2d(actions)
    bad = np.flatnonzero(~np.isfinite(rows).all(axis=1))
    listed = ", ".join(str(i) for i in bad[:8]) + (", ..." if bad.size > 8 else "")
    where = f" (world {listed})" if worlds else ""
    return InvalidParameterError(
        f"{name} must be finite (NaN and infinities are refused; values outside [-1, 1] are "
        f"clipped){where}, got {quote(rows[bad[0]].tolist())}")


class TrackingEnv(gym.Env[np.ndarray, np.ndarray]):
    """Track a scenario's reference with the compiled quadrotor plant (see module doc).

    Parameters
    ----------
    scenario : str
        Registered scenario (trajectory, disturbances, noise, vehicle).
    action_mode : str
        ``"u"`` or ``"attitude"``.
    control_period : float
        Seconds per environment step (> 0, a whole number of the scenario's dt to within
        1 ppm, at most the episode's duration).
    disturbance_scale : float
        Multiplier of the scenario's disturbance force (>= 0).
    plant, actuators : str or None
        Override the scenario's setting (``"paper"``/``"full"``, ``"ideal"``/``"physical"``).
    duration : float or None
        Episode length [s] (> 0; default: the scenario's).
    initial_offset : float
        Half-width of the uniform random initial position offset [m] at reset, in
        [0, :data:`MAX_INITIAL_OFFSET`] (100 m).
    render_mode : None
        Gymnasium's rendering argument; only None (the environment does not render).

    Notes
    -----
    :meth:`step` takes an action of shape exactly ``(4,)``; a NaN or infinite one is
    refused and leaves the episode as it was (see the module doc). ``reset(seed=...)``
    takes an integer in [0, 2**64) (a NumPy integer too). :meth:`step` before the first
    :meth:`reset`, after the episode was truncated, or after :meth:`close` raises.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, scenario: str = "hover", action_mode: str = "u",
                 control_period: float = 0.01, disturbance_scale: float = 1.0,
                 plant: str | None = None, actuators: str | None = None,
                 duration: float | None = None, initial_offset: float = 0.1,
                 render_mode: str | None = None) -> None:
        period, scale, offset = _check_env_args(scenario, action_mode, control_period,
                                                disturbance_scale, duration, initial_offset,
                                                render_mode)
        self.action_mode = action_mode
        self.control_period = period
        self.initial_offset = offset
        self._kw: dict[str, Any] = {}
        for k, v in (("plant", plant), ("actuators", actuators), ("duration", duration)):
            if v is not None:
                self._kw[k] = v
        self._scale = scale
        self._build(scenario, scale)
        self.observation_space, self.action_space = _spaces()
        self._a = np.zeros((1, 4))
        self._closed = False
        self._block("call reset() before step()")

    def _build(self, scenario: str, scale: float) -> None:
        # the new worlds first: a bad option leaves the old ones as they were
        new = _Worlds(1, scenario, self.action_mode, self.control_period,
                      {**self._kw, "disturbance_scale": scale}, self.initial_offset)
        old: _Worlds | None = getattr(self, "_w", None)
        if old is not None:
            old.close()
        self._w = new
        self.scenario = scenario
        self._scale = scale

    def _block(self, why: str) -> None:
        # step() refuses while the step counter is at the episode's end (the one check it
        # makes anyway); ``why`` says what to do
        self._why = why
        self._w.k[0] = self._w.setup.n_steps

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options`` may set ``scenario`` and ``disturbance_scale``.

        ``seed`` is None or an integer in [0, 2**64) (Python or NumPy).
        """
        if self._closed:
            raise InvalidParameterError("the environment is closed; make a new one")
        if seed is not None:
            seed = check_seed(seed)  # NumPy integers too (Gymnasium takes Python ints only)
        scn, scale = _options(options, self.scenario, self._scale)
        if scn != self.scenario or scale != self._scale:
            self._build(scn, scale)
        super().reset(seed=seed)  # after everything that can refuse: a refusal changes nothing
        self._w.reset(0, self.np_random)
        self._why = "the episode is over (truncated at its end); call reset()"
        return self._w.obs[0].copy(), {"t": 0.0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the action (shape (4,), finite; clipped to [-1, 1]) for one control period."""
        w = self._w
        if w.k[0] >= w.setup.n_steps:
            raise InvalidParameterError(self._why)
        if type(action) is not np.ndarray or action.shape != (4,) or \
                action.dtype.kind not in "fiu":
            action = _as_actions("action", action, (4,))
        self._a[0] = action
        if not actions_finite(self._a):  # before the step: a refusal changes nothing
            raise _bad_actions("action", self._a, worlds=False)
        w.step(self._a)
        info = {"t": float(w.k[0] * w.setup.dt), "position_error": float(w.err[0]),
                "actuator_flags": int(w.flags[0])}
        return (w.obs[0].copy(), float(w.reward[0]), bool(w.terminated[0]),
                bool(w.truncated[0]), info)

    def render(self) -> None:
        """Return None: the environment does not render (``render_mode`` is None)."""
        return None

    def close(self) -> None:
        """Release the environment; later calls of :meth:`step` and :meth:`reset` raise."""
        if not self._closed:
            self._w.close()
            self._closed = True
            self._block("the environment is closed; make a new one")


class TrackingVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` tracking worlds stepped in one compiled call (see module doc).

    Same parameters as :class:`TrackingEnv`, plus ``num_envs``, an integer in
    [1, :data:`MAX_NUM_ENVS`] (65,536: making and resetting the worlds costs about 55-80 µs
    and 2 KiB each, so the cap is some 4-5 s and 135 MiB); the worlds' memory is checked
    against this machine's before they are made
    (:func:`quadbench.store.resources.require_memory`). After a world terminates
    or is truncated, the next :meth:`step` resets it instead of stepping it (reward 0,
    flags False), as ``gymnasium.vector.SyncVectorEnv`` does (``AutoresetMode.NEXT_STEP``).
    World ``i`` draws its initial offsets and noise from a generator seeded ``seed + i``.

    :meth:`step` takes actions of shape exactly ``(num_envs, 4)``; if any world's action
    holds a NaN or an infinity, the call is refused, naming those worlds, and no world is
    stepped. ``reset(seed=...)`` takes an integer in [0, 2**64) or a list of ``num_envs``
    of them (None allowed), Python or NumPy integers.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, scenario: str = "hover", action_mode: str = "u",
                 control_period: float = 0.01, disturbance_scale: float = 1.0,
                 plant: str | None = None, actuators: str | None = None,
                 duration: float | None = None, initial_offset: float = 0.1,
                 render_mode: str | None = None) -> None:
        n = integer("num_envs", num_envs)
        if not 1 <= n <= MAX_NUM_ENVS:
            raise InvalidParameterError(
                f"num_envs must be an integer in [1, {MAX_NUM_ENVS}] (about 55-80 µs and 2 KiB a "
                f"world to make and reset), got {quote(num_envs)}")
        period, scale, offset = _check_env_args(scenario, action_mode, control_period,
                                                disturbance_scale, duration, initial_offset,
                                                render_mode)
        resources.require_memory(
            f"a vector environment of {n} worlds",
            {"world arrays": n * _WORLD_ARRAY_BYTES,
             "noise generators": n * _WORLD_GENERATOR_BYTES}, "use fewer worlds (num_envs)")
        self.num_envs = n
        self.action_mode = action_mode
        self.control_period = period
        self.initial_offset = offset
        self._kw: dict[str, Any] = {}
        for k, v in (("plant", plant), ("actuators", actuators), ("duration", duration)):
            if v is not None:
                self._kw[k] = v
        self._scale = scale
        self.scenario = scenario
        self._build(scenario, scale)
        self.single_observation_space, self.single_action_space = _spaces()
        self.observation_space, self.action_space = _spaces(self.num_envs)
        self._gens: list[np.random.Generator] = [np.random.default_rng() for _ in
                                                 range(self.num_envs)]
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._a = np.zeros((self.num_envs, 4))
        self._shape = (self.num_envs, 4)
        self._ready = False  # reset() sets it, close() clears it
        self._why = "call reset() before step()"

    def _build(self, scenario: str, scale: float) -> None:
        # the new worlds first: a bad option leaves the old ones as they were
        new = _Worlds(self.num_envs, scenario, self.action_mode, self.control_period,
                      {**self._kw, "disturbance_scale": scale}, self.initial_offset)
        old: _Worlds | None = getattr(self, "_w", None)
        if old is not None:
            old.close()
        self._w = new
        self.scenario = scenario
        self._scale = scale

    def _seeds(self, seed: Any) -> list[int | None]:
        n = self.num_envs
        if isinstance(seed, int | np.integer):  # bools too: check_seed refuses them
            base = check_seed(seed)
            return [base + i for i in range(n)]
        if (isinstance(seed, Sequence) and not isinstance(seed, str | bytes)) or \
                (isinstance(seed, np.ndarray) and seed.ndim == 1):
            seeds = list(seed)
            if len(seeds) != n:
                raise InvalidParameterError(f"seed must be an int or {n} seeds, got "
                                            f"{len(seeds)}")
            return [None if s is None else check_seed(s, f"seed[{i}]")
                    for i, s in enumerate(seeds)]
        raise InvalidParameterError(f"seed must be None, an integer in [0, 2**64) or a list "
                                    f"of {n} of them, got {quote(seed, 80)}")

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every world; ``seed`` (an int or one per world) seeds world i with seed + i."""
        from gymnasium.utils import seeding

        if self.closed:
            raise InvalidParameterError("the environment is closed; make a new one")
        seeds = None if seed is None else self._seeds(seed)
        scn, scale = _options(options, self.scenario, self._scale)
        if scn != self.scenario or scale != self._scale:
            self._build(scn, scale)
        if seeds is not None:
            self._gens = [seeding.np_random(s)[0] for s in seeds]
        for i in range(self.num_envs):
            self._w.reset(i, self._gens[i])
        self._autoreset[:] = False
        self._ready = True
        return self._w.obs.copy(), {}

    def render(self) -> None:
        """Return None: the environment does not render (``render_mode`` is None)."""
        return None

    def close_extras(self, **kwargs: Any) -> None:
        """Stop the step threads; later calls of :meth:`step` and :meth:`reset` raise."""
        self._w.close()
        self._ready = False
        self._why = "the environment is closed; make a new one"

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        """Step every world with its action (worlds that ended last step are reset).

        ``actions`` has shape ``(num_envs, 4)``, finite values (clipped to [-1, 1]).
        """
        if not self._ready:
            raise InvalidParameterError(self._why)
        if type(actions) is not np.ndarray or actions.shape != self._shape or \
                actions.dtype.kind not in "fiu":
            actions = _as_actions("actions", actions, self._shape)
        a = self._a
        a[:] = actions
        if not actions_finite(a):  # before any world is stepped: the call changes nothing
            raise _bad_actions("actions", a, worlds=True)
        w = self._w
        done = np.flatnonzero(self._autoreset)
        if done.size == 0:
            w.step(a)
        else:
            # step the others in one call, then reset the ended ones
            w.step(a, ~self._autoreset)
            for i in done:
                w.reset(int(i), self._gens[i])
            w.reward[done] = 0.0
            w.terminated[done] = False
            w.truncated[done] = False
        self._autoreset = w.terminated | w.truncated
        return (w.obs.copy(), w.reward.copy(), w.terminated.copy(), w.truncated.copy(),
                {"t": w.t, "position_error": w.err.copy()})  # w.t: a new float64 array
