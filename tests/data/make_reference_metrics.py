"""Write tests/data/reference_metrics_pre_issue17.json: metrics of simulate() at commit 9b8b5d1.

Run once, before the engine rebuild of issue 17, from the repository root. Kept so the
numbers can be traced; the test suite only reads the JSON.
"""
import json, math, subprocess
import numpy as np
import quadbench as qb
from quadbench.trajectories import Trajectory
from quadbench.disturbances import ConstantForce, DrydenWind, Impulse, PaperRamp, Sinusoid
from quadbench.scenarios import scenario
from dataclasses import dataclass, replace

@dataclass(frozen=True)
class Spiral(Trajectory):
    """A user-written trajectory (numpy only): a rising, tightening spiral."""
    def _position_derivatives(self, t):
        out = np.zeros((5, t.size, 3))
        r = 2.0 * np.exp(-0.05 * t)
        w = 0.4
        # position and derivatives by finite formulas of r(t) e^{i w t}
        for n in range(5):
            # d^n/dt^n of 2 exp(-a t) exp(i w t) = 2 (-a + i w)^n exp((-a + i w) t)
            z = (-0.05 + 1j * w) ** n * 2.0 * np.exp((-0.05 + 1j * w) * t)
            out[n, :, 0] = z.real
            out[n, :, 1] = z.imag
        out[0, :, 2] = 1.0 + 0.1 * t
        out[1, :, 2] = 0.1
        return out

hover = scenario("hover")
cases = {
    "custom_trajectory_bsc": dict(controller="bsc", scenario="hover", trajectory=Spiral(), duration=15.0),
    "custom_trajectory_pd_full": dict(controller="pd", scenario="hover", trajectory=Spiral(), duration=15.0, plant="full", actuators="physical", rotor_reaction=False),
    "paper_ramp_dobsc": dict(controller="dobsc", scenario="paper-ramp", disturbance_scale=0.05, duration=20.0),
    "paper_ramp_bsc_full": dict(controller="bsc", scenario="paper-ramp", disturbance_scale=0.03, duration=20.0, plant="full", actuators="physical", rotor_reaction=False),
    "constant_force_torque_bsc": dict(controller="bsc", scenario="hover", duration=10.0, disturbances=(ConstantForce(force=(0.2, -0.1, 0.05), torque=(1e-4, -2e-4, 5e-5), t0=2.0),)),
    "impulse_pd": dict(controller="pd", scenario="hover", duration=10.0, disturbances=(Impulse(force=(1.0, 0.5, 0.0), t0=3.0, width=0.05),)),
    "sinusoid_pid": dict(controller="pid", scenario="hover", duration=10.0, disturbances=(Sinusoid(force=(0.1, 0.05, 0.02), torque=(5e-5, 0, 0), freq=0.7, t0=1.0),)),
    "dryden_se3_full": dict(controller="se3", scenario="lemniscate-dryden", duration=15.0, plant="full", actuators="physical", rotor_reaction=False),
    "dryden_bsc_paper": dict(controller="bsc", scenario="lemniscate-dryden", duration=15.0),
}
out = {"commit": subprocess.check_output(["git", "rev-parse", "HEAD"], text=True).strip(), "cases": {}}
for name, kw in cases.items():
    kw = dict(kw)
    c = kw.pop("controller"); s = kw.pop("scenario")
    res = qb.simulate(c, s, log_every=0, **kw)
    m = {k: v for k, v in res.metrics.items() if math.isfinite(v) and k != "recovery_time"}
    out["cases"][name] = {"status": str(res.status), "metrics": m}
    print(name, res.status, m["rmse_pos"], m["max_roll_pitch_deg"], m.get("sat_fraction"))
json.dump(out, open("tests/data/reference_metrics_pre_issue17.json", "w"), indent=1)
