"""Write tests/data/reference_metrics_pre_issue17.json: metrics of simulate() at commit 9b8b5d1.

Run once, before the engine rebuild of issue 17, from the repository root. Kept so the
numbers can be traced; the test suite only reads the JSON (``tests/test_engine_regression.py``
defines the same cases).
"""

import json
import math
import subprocess
from dataclasses import dataclass

import numpy as np

import quadbench as qb
from quadbench.disturbances import ConstantForce, Impulse, Sinusoid
from quadbench.trajectories import Trajectory


@dataclass(frozen=True)
class Spiral(Trajectory):
    """A user-written trajectory (NumPy only): a rising, tightening spiral."""

    def _position_derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((5, t.size, 3))
        lam = -0.05 + 0.4j
        for n in range(5):  # d^n/dt^n of 2 e^{lam t}: x = real part, y = imaginary part
            z = lam**n * 2.0 * np.exp(lam * t)
            out[n, :, 0] = z.real
            out[n, :, 1] = z.imag
        out[0, :, 2] = 1.0 + 0.1 * t
        out[1, :, 2] = 0.1
        return out


FULL = {"plant": "full", "actuators": "physical", "rotor_reaction": False}
CASES = {
    "custom_trajectory_bsc": ("bsc", "hover", {"trajectory": Spiral(), "duration": 15.0}),
    "custom_trajectory_pd_full": ("pd", "hover", {"trajectory": Spiral(), "duration": 15.0,
                                                  **FULL}),
    "paper_ramp_dobsc": ("dobsc", "paper-ramp", {"disturbance_scale": 0.05, "duration": 20.0}),
    "paper_ramp_bsc_full": ("bsc", "paper-ramp", {"disturbance_scale": 0.03, "duration": 20.0,
                                                  **FULL}),
    "constant_force_torque_bsc": ("bsc", "hover", {"duration": 10.0, "disturbances": (
        ConstantForce(force=(0.2, -0.1, 0.05), torque=(1e-4, -2e-4, 5e-5), t0=2.0),)}),
    "impulse_pd": ("pd", "hover", {"duration": 10.0, "disturbances": (
        Impulse(force=(1.0, 0.5, 0.0), t0=3.0, width=0.05),)}),
    "sinusoid_pid": ("pid", "hover", {"duration": 10.0, "disturbances": (
        Sinusoid(force=(0.1, 0.05, 0.02), torque=(5e-5, 0, 0), freq=0.7, t0=1.0),)}),
    "dryden_se3_full": ("se3", "lemniscate-dryden", {"duration": 15.0, **FULL}),
    "dryden_bsc_paper": ("bsc", "lemniscate-dryden", {"duration": 15.0}),
}


def write_reference(cases: dict, path: str, **common: object) -> None:
    """Simulate every case ``(controller, scenario, overrides)`` and write its status and
    finite metrics, with the commit, to ``path``; ``common`` overrides come first."""
    commit = subprocess.check_output(["git", "rev-parse", "HEAD"], text=True).strip()
    out: dict = {"commit": commit, "cases": {}}
    for name, (controller, scn, kw) in cases.items():
        res = qb.simulate(controller, scn, log_every=0, **{**common, **kw})
        metrics = {k: v for k, v in res.metrics.items()
                   if math.isfinite(v) and k != "recovery_time"}
        out["cases"][name] = {"status": str(res.status), "metrics": metrics}
    with open(path, "w") as f:
        json.dump(out, f, indent=1)


def main() -> None:
    write_reference(CASES, "tests/data/reference_metrics_pre_issue17.json")


if __name__ == "__main__":
    main()
