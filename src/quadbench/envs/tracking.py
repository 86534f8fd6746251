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

Action (float32, 4, in [−1, 1]):

- ``action_mode="u"``: normalised U. ``U1 = m g (1 + a0)`` [N], ``U2, U3 = a·u_rp`` [N],
  ``U4 = a·u_rp·l`` [N·m] (``u_rp = m g / 4``).
- ``action_mode="attitude"``: thrust ``U1 = m g (1 + a0)``, roll and pitch targets
  ``a·max_tilt`` [rad] and a yaw-rate target ``2 a3`` [rad/s], tracked by a PD attitude loop
  (ωn 10 rad/s, critically damped) that runs at every physics step on the true attitude.

Reward: ``−(‖e_p‖² + 0.1 e_ψ² + 0.001 ‖a‖²)`` per step, and −100 on collapse (tilt past the
collapse angle, or the position error above the collapse radius after the grace time, or a
non-finite state), which also terminates the episode. The episode is truncated at the
scenario's end.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from .._core.interface import ENV_STEP, EnvObserveArgs, EnvStepArgs, position
from ..errors import InvalidParameterError
from ..layout import NS, X_X, X_Y, X_Z
from ..metrics import O_ROTOR_REACTION
from ..sim import prepare
from .kernel import MODE_ATTITUDE, MODE_U, NOBS, OBS_BOUND, env_seed, reset_state

__all__ = ["ACTION_MODES", "TrackingEnv", "TrackingVectorEnv"]

ACTION_MODES = {"u": MODE_U, "attitude": MODE_ATTITUDE}
_POS = [X_X, X_Y, X_Z]  # position slots of the paper state
# the step kernel's arguments that change from step to step
_AT_ACTIONS, _AT_W0, _AT_W1, _AT_LIVE = (position(ENV_STEP, n) for n in ("actions", "w0", "w1",
                                                                            "live"))
_OPTIONS = ("scenario", "disturbance_scale")


class _Worlds:
    """The arrays of ``n`` worlds of one scenario and the compiled calls that step them."""

    def __init__(self, n: int, scenario: str, action_mode: str, control_period: float,
                 kw: dict[str, Any], initial_offset: float) -> None:
        from .._core.kernels import wrapped
        from ..scenarios import scenario as get_scenario

        if action_mode not in ACTION_MODES:
            raise InvalidParameterError(
                f"action_mode must be one of {', '.join(ACTION_MODES)}, got {action_mode!r}")
        if not (isinstance(initial_offset, int | float) and math.isfinite(initial_offset)
                and initial_offset >= 0):
            raise InvalidParameterError(f"initial_offset must be >= 0 m, got {initial_offset!r}")
        if not isinstance(control_period, int | float) or not math.isfinite(control_period):
            raise InvalidParameterError(f"control_period must be a number [s], got "
                                        f"{control_period!r}")
        dt = kw.get("dt", get_scenario(scenario).dt)
        ratio = control_period / dt
        if not (ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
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


def _options(options: dict[str, Any] | None, scenario: str, scale: float) -> tuple[str, float]:
    opts = dict(options or {})
    unknown = set(opts) - set(_OPTIONS)
    if unknown:
        raise InvalidParameterError(f"unknown reset option {sorted(unknown)[0]!r}; valid: "
                                    f"{', '.join(_OPTIONS)}")
    return opts.get("scenario", scenario), opts.get("disturbance_scale", scale)


class TrackingEnv(gym.Env[np.ndarray, np.ndarray]):
    """Track a scenario's reference with the compiled quadrotor plant (see module doc).

    Parameters
    ----------
    scenario : str
        Registered scenario (trajectory, disturbances, noise, vehicle).
    action_mode : str
        ``"u"`` or ``"attitude"``.
    control_period : float
        Seconds per environment step (a whole number of the scenario's dt).
    disturbance_scale : float
        Multiplier of the scenario's disturbance force.
    plant, actuators : str or None
        Override the scenario's setting.
    duration : float or None
        Episode length [s] (default: the scenario's).
    initial_offset : float
        Half-width of the uniform random initial position offset [m] at reset.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, scenario: str = "hover", action_mode: str = "u",
                 control_period: float = 0.01, disturbance_scale: float = 1.0,
                 plant: str | None = None, actuators: str | None = None,
                 duration: float | None = None, initial_offset: float = 0.1) -> None:
        self.action_mode = action_mode
        self.control_period = control_period
        self.initial_offset = initial_offset
        self._kw: dict[str, Any] = {}
        for k, v in (("plant", plant), ("actuators", actuators), ("duration", duration)):
            if v is not None:
                self._kw[k] = v
        self._scale = disturbance_scale
        self._build(scenario, disturbance_scale)
        self.observation_space, self.action_space = _spaces()
        self._a = np.zeros((1, 4))

    def _build(self, scenario: str, scale: float) -> None:
        old: _Worlds | None = getattr(self, "_w", None)
        if old is not None:
            old.close()
        self._w = _Worlds(1, scenario, self.action_mode, self.control_period,
                          {**self._kw, "disturbance_scale": scale}, self.initial_offset)
        self.scenario = scenario
        self._scale = scale

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options`` may set ``scenario`` and ``disturbance_scale``."""
        super().reset(seed=seed)
        scn, scale = _options(options, self.scenario, self._scale)
        if scn != self.scenario or scale != self._scale:
            self._build(scn, scale)
        self._w.reset(0, self.np_random)
        return self._w.obs[0].copy(), {"t": 0.0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the action for one control period."""
        w = self._w
        if w.k[0] >= w.setup.n_steps:
            raise InvalidParameterError("the episode is over; call reset()")
        self._a[0] = np.asarray(action, dtype=float).reshape(4)
        w.step(self._a)
        info = {"t": float(w.k[0] * w.setup.dt), "position_error": float(w.err[0]),
                "actuator_flags": int(w.flags[0])}
        return (w.obs[0].copy(), float(w.reward[0]), bool(w.terminated[0]),
                bool(w.truncated[0]), info)


class TrackingVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` tracking worlds stepped in one compiled call (see module doc).

    Same parameters as :class:`TrackingEnv`, plus ``num_envs``. After a world terminates
    or is truncated, the next :meth:`step` resets it instead of stepping it (reward 0,
    flags False), as ``gymnasium.vector.SyncVectorEnv`` does (``AutoresetMode.NEXT_STEP``).
    World ``i`` draws its initial offsets and noise from a generator seeded ``seed + i``.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, scenario: str = "hover", action_mode: str = "u",
                 control_period: float = 0.01, disturbance_scale: float = 1.0,
                 plant: str | None = None, actuators: str | None = None,
                 duration: float | None = None, initial_offset: float = 0.1) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or \
                not 1 <= num_envs <= 1_000_000:
            raise InvalidParameterError(f"num_envs must be an integer in [1, 1e6], got "
                                        f"{num_envs!r}")
        self.num_envs = int(num_envs)
        self.action_mode = action_mode
        self.control_period = control_period
        self.initial_offset = initial_offset
        self._kw: dict[str, Any] = {}
        for k, v in (("plant", plant), ("actuators", actuators), ("duration", duration)):
            if v is not None:
                self._kw[k] = v
        self._scale = disturbance_scale
        self.scenario = scenario
        self._build(scenario, disturbance_scale)
        self.single_observation_space, self.single_action_space = _spaces()
        self.observation_space, self.action_space = _spaces(self.num_envs)
        self._gens: list[np.random.Generator] = [np.random.default_rng() for _ in
                                                 range(self.num_envs)]
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._a = np.zeros((self.num_envs, 4))

    def _build(self, scenario: str, scale: float) -> None:
        old: _Worlds | None = getattr(self, "_w", None)
        if old is not None:
            old.close()
        self._w = _Worlds(self.num_envs, scenario, self.action_mode, self.control_period,
                          {**self._kw, "disturbance_scale": scale}, self.initial_offset)
        self.scenario = scenario
        self._scale = scale

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every world; ``seed`` (an int or one per world) seeds world i with seed + i."""
        from gymnasium.utils import seeding

        scn, scale = _options(options, self.scenario, self._scale)
        if scn != self.scenario or scale != self._scale:
            self._build(scn, scale)
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) \
                else list(seed)
            if len(seeds) != self.num_envs:
                raise InvalidParameterError(f"seed must be an int or {self.num_envs} seeds, "
                                            f"got {len(seeds)}")
            self._gens = [seeding.np_random(s)[0] for s in seeds]
        for i in range(self.num_envs):
            self._w.reset(i, self._gens[i])
        self._autoreset[:] = False
        return self._w.obs.copy(), {}

    def close_extras(self, **kwargs: Any) -> None:
        """Stop the step threads."""
        self._w.close()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        """Step every world with its action (worlds that ended last step are reset)."""
        w = self._w
        self._a[:] = np.asarray(actions, dtype=float).reshape(self.num_envs, 4)
        done = np.flatnonzero(self._autoreset)
        if done.size == 0:
            w.step(self._a)
        else:
            # step the others in one call, then reset the ended ones
            w.step(self._a, ~self._autoreset)
            for i in done:
                w.reset(int(i), self._gens[i])
            w.reward[done] = 0.0
            w.terminated[done] = False
            w.truncated[done] = False
        self._autoreset = w.terminated | w.truncated
        return (w.obs.copy(), w.reward.copy(), w.terminated.copy(), w.truncated.copy(),
                {"t": w.t.astype(float), "position_error": w.err.copy()})
