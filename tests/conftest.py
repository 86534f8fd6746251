import numpy as np
import pytest

import quadbench as qb
from quadbench.control.openloop import OpenLoopInput
from quadbench.trajectories import Hover


@pytest.fixture
def paper() -> qb.QuadParams:
    return qb.QuadParams.paper()


def open_loop(u, *, plant="paper", x0=None, duration=1.0, dt=1e-3, params=None, **kw):
    """Open-loop run with constant U, collapse checks disabled."""
    p = params or qb.QuadParams.paper()
    opts = dict(
        gains=OpenLoopInput(*map(float, u)), plant=plant, duration=duration, dt=dt,
        params=p, trajectory=Hover(), collapse_radius=1e12, collapse_tilt=1e6,
    )
    if x0 is not None:
        opts["x0"] = np.asarray(x0, dtype=float)
    opts.update(kw)
    return qb.simulate("open-loop", "hover", **opts)


def batch_of(setups, x0=None, **kw):
    """``run_batch`` of prepared runs (one per row; ``x0``: their initial states, if edited)."""
    from quadbench.sim import run_batch

    return run_batch(
        setups[0], np.stack([s.gains for s in setups]), np.stack([s.p_ctrl for s in setups]),
        np.stack([s.x0 for s in setups]) if x0 is None else x0,
        np.stack([s.dist_scale for s in setups]), np.stack([s.noise_std for s in setups]),
        np.array([s.seed_key for s in setups]), **kw)


def with_and_without_jit(script):
    """Run ``script`` (Python printing one JSON document) compiled and with NUMBA_DISABLE_JIT=1.

    Returns ``{"0": compiled, "1": plain Python}``, the two documents it printed.
    """
    import json
    import os
    import subprocess
    import sys

    out = {}
    for jit in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                              text=True, check=True, timeout=600)
        out[jit] = json.loads(proc.stdout)
    return out
