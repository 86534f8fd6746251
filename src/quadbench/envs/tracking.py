"""Trajectory tracking as a Gymnasium environment, stepping the compiled plant.

Observation (float32, 18): position error ``p_ref − p`` [m] and velocity error
``v_ref − v`` [m/s] (world frame), roll, pitch and yaw error ``wrap(ψ_ref − ψ)`` [rad],
body rates ``φ̇, θ̇, ψ̇`` [rad/s], position and velocity [m, m/s]; measured, i.e. with the
scenario's sensor noise.

Action (float32, 4, in [−1, 1]):

- ``action_mode="u"``: normalised U. ``U1 = m g (1 + a0)`` [N], ``U2, U3 = a·u_rp`` [N],
  ``U4 = a·u_yaw`` [N·m] (``u_rp = m g / 4``, ``u_yaw = u_rp · l``).
- ``action_mode="attitude"``: thrust ``U1 = m g (1 + a0)``, roll and pitch targets
  ``a·max_tilt`` [rad] and a yaw-rate target ``2 a3`` [rad/s], tracked by a PD attitude loop
  (ωn 10 rad/s, critically damped) evaluated every step.

Reward: ``−(‖e_p‖² + 0.1 e_ψ² + 0.001 ‖a‖²)`` per step, and −100 on collapse (tilt past the
collapse angle, or the position error above the collapse radius after the grace time),
which also terminates the episode. The episode is truncated at the scenario's end.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from ..errors import InvalidParameterError
from ..layout import NX, R_P, R_PSI, R_V, X_DPHI, X_DPSI, X_DTHETA, X_PHI, X_PSI, X_THETA
from ..metrics import O_COLLAPSE_GRACE, O_COLLAPSE_RADIUS, O_COLLAPSE_TILT
from ..params import P_G, P_IXX, P_IYY, P_IZZ, P_L, P_M, P_TILT
from ..simulate import prepare
from ..stepper import PlantStepper

__all__ = ["TrackingEnv"]

ACTION_MODES = ("u", "attitude")
_POS = (8, 10, 6)  # x, y, z slots of the paper state
_VEL = (9, 11, 7)
_OBS_BOUND = 1e6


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
        if action_mode not in ACTION_MODES:
            raise InvalidParameterError(f"action_mode must be one of {', '.join(ACTION_MODES)}, "
                                        f"got {action_mode!r}")
        if not (math.isfinite(initial_offset) and initial_offset >= 0):
            raise InvalidParameterError(f"initial_offset must be >= 0 m, got {initial_offset!r}")
        self.action_mode = action_mode
        self.control_period = control_period
        self.initial_offset = initial_offset
        self._kw: dict[str, Any] = {"disturbance_scale": disturbance_scale}
        for k, v in (("plant", plant), ("actuators", actuators), ("duration", duration)):
            if v is not None:
                self._kw[k] = v
        self._build(scenario, disturbance_scale)
        # finite bounds (clipped to): a collapse ends the episode long before them
        self.observation_space = gym.spaces.Box(-_OBS_BOUND, _OBS_BOUND, shape=(18,),
                                                dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)

    def _build(self, scenario: str, scale: float) -> None:
        from ..scenarios import scenario as get_scenario

        dt = self._kw.get("dt", get_scenario(scenario).dt)
        ratio = self.control_period / dt
        if not (math.isfinite(ratio) and ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
            raise InvalidParameterError(f"control_period {self.control_period!r} s must be a "
                                        f"whole multiple of dt = {dt!r} s")
        self._kw["disturbance_scale"] = scale
        self.scenario = scenario
        self._setup = prepare("open-loop", scenario, ctrl_every=int(round(ratio)), **self._kw)
        self._stepper = PlantStepper(self._setup)
        p = self._setup.p_plant
        self._mg = p[P_M] * p[P_G]
        self._u_rp = 0.25 * self._mg
        self._u_yaw = self._u_rp * p[P_L]
        self._p = p
        self._noise = self._setup.noise_std

    def _measure(self, x: np.ndarray) -> np.ndarray:
        if np.any(self._noise):
            return x + self._noise * self.np_random.standard_normal(NX)
        return x

    def _obs(self, xm: np.ndarray) -> np.ndarray:
        r = self._stepper.reference
        pos = xm[list(_POS)]
        vel = xm[list(_VEL)]
        epsi = (r[R_PSI] - xm[X_PSI] + math.pi) % (2 * math.pi) - math.pi
        return np.concatenate([r[R_P:R_P + 3] - pos, r[R_V:R_V + 3] - vel,
                               [xm[X_PHI], xm[X_THETA], epsi, xm[X_DPHI], xm[X_DTHETA],
                                xm[X_DPSI]], pos, vel]).clip(-_OBS_BOUND, _OBS_BOUND).astype(
                                    np.float32)

    def _command(self, a: np.ndarray, xm: np.ndarray) -> np.ndarray:
        u1 = self._mg * (1.0 + float(a[0]))
        if self.action_mode == "u":
            return np.array([u1, a[1] * self._u_rp, a[2] * self._u_rp, a[3] * self._u_yaw])
        wn, zeta = 10.0, 1.0
        kp, kd = wn * wn, 2 * zeta * wn
        tilt = self._p[P_TILT]
        p = self._p
        # U2 = Ixx/l · φ̈_cmd, U3 = Iyy/l · θ̈_cmd, U4 = Izz · ψ̈_cmd (paper model, SPEC §1)
        phi_acc = kp * (a[1] * tilt - xm[X_PHI]) - kd * xm[X_DPHI]
        th_acc = kp * (a[2] * tilt - xm[X_THETA]) - kd * xm[X_DTHETA]
        psi_acc = kd * (2.0 * a[3] - xm[X_DPSI])
        return np.array([u1, phi_acc * p[P_IXX] / p[P_L], th_acc * p[P_IYY] / p[P_L],
                         psi_acc * p[P_IZZ]])

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options`` may set ``scenario`` and ``disturbance_scale``."""
        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = set(opts) - {"scenario", "disturbance_scale"}
        if unknown:
            raise InvalidParameterError(f"unknown reset option {sorted(unknown)[0]!r}; valid: "
                                        "scenario, disturbance_scale")
        scn = opts.get("scenario", self.scenario)
        scale = opts.get("disturbance_scale", self._kw["disturbance_scale"])
        if scn != self.scenario or scale != self._kw["disturbance_scale"]:
            self._build(scn, scale)
        x0 = self._setup.x0.copy()
        x0[list(_POS)] += self.np_random.uniform(-self.initial_offset, self.initial_offset, 3)
        x = self._stepper.reset(x0)
        return self._obs(self._measure(x)), {"t": 0.0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the action for one control period."""
        a = np.clip(np.asarray(action, dtype=float).reshape(4), -1.0, 1.0)
        xm = self._measure(self._stepper.state)
        flags = self._stepper.step(self._command(a, xm))
        x = self._stepper.state
        r = self._stepper.reference
        e = r[R_P:R_P + 3] - x[list(_POS)]
        epsi = (r[R_PSI] - x[X_PSI] + math.pi) % (2 * math.pi) - math.pi
        opts = self._setup.opts
        err = float(np.linalg.norm(e))
        collapsed = (not self._stepper.finite() or not np.all(np.isfinite(x))
                     or max(abs(x[X_PHI]), abs(x[X_THETA])) >= opts[O_COLLAPSE_TILT]
                     or (self._stepper.t >= opts[O_COLLAPSE_GRACE]
                         and err > opts[O_COLLAPSE_RADIUS]))
        reward = -(err * err + 0.1 * epsi * epsi + 1e-3 * float(a @ a))
        if collapsed:
            reward -= 100.0
            obs = np.zeros(18, dtype=np.float32) if not np.all(np.isfinite(x)) else \
                self._obs(x)
        else:
            obs = self._obs(self._measure(x))
        truncated = self._stepper.done and not collapsed
        info = {"t": self._stepper.t, "position_error": err, "actuator_flags": flags}
        return obs, float(reward), bool(collapsed), bool(truncated), info
