"""What a cold start compiles: an engine compiles its own plant's code only, each helper once.

Numba compiles a helper once per argument *type*, and a constant argument has a type of its
own (a literal): a helper called with ``0`` and with a variable compiles twice, each time
through the whole pipeline. It prunes a branch on ``is None`` at compile time, not one on a
constant int, so the plant is ``None`` (the paper plant) in compiled code. These tests
compile one engine in a fresh cache and count what Numba compiled.
"""

import json
import os
import subprocess
import sys

import pytest

_SCRIPT = """
import importlib, json, sys
import numba
from quadbench._core.kernels import engine
engine(int(sys.argv[1]), 1)
mods = ["quadbench._core.engine", "quadbench._core.integrate", "quadbench._jit.kmath",
        "quadbench.trajectories",
        "quadbench.disturbances", "quadbench.metrics", "quadbench._jit.rng",
        "quadbench.dynamics.paper", "quadbench.dynamics.rigid_body", "quadbench.dynamics.mixer",
        "quadbench.control.allocation"]
out = {}
for m in mods:
    mod = importlib.import_module(m)
    for name, obj in vars(mod).items():
        if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.__module__ == m:
            out[m.rsplit(".", 1)[1] + "." + name] = len(obj.signatures)
print(json.dumps(out))
"""

# functions only one plant needs (the other plant's engine must not compile them)
_PAPER_ONLY = ("integrate.rk4_paper", "integrate._paper_stage", "engine._mix_paper_lanes",
               "integrate._advance_trig", "paper.paper_rhs_lane")
_FULL_ONLY = ("integrate.rk4_full", "rigid_body.full_rhs_lane",
              "rigid_body.state_to_paper_lane", "integrate.actuate_lane", "mixer.actuate")


@pytest.mark.parametrize("plant", [0, 1], ids=["paper", "full"])
def test_a_single_run_engine_compiles_its_plant_and_each_helper_once(plant, tmp_path):
    env = dict(os.environ, QUADBENCH_CACHE_DIR=str(tmp_path), NUMBA_DISABLE_JIT="0")
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, str(plant)], env=env,
                          capture_output=True, text=True, check=True, timeout=900)
    counts = json.loads(proc.stdout)
    mine, other = (_PAPER_ONLY, _FULL_ONLY) if plant == 0 else (_FULL_ONLY, _PAPER_ONLY)
    assert all(counts[f] == 1 for f in mine), {f: counts[f] for f in mine}
    assert all(counts[f] == 0 for f in other), {f: counts[f] for f in other}
    assert counts["engine.run_impl"] == 1
    twice = {f: n for f, n in counts.items() if n > 1}
    assert not twice  # e.g. a helper reached by a literal 0 and by a variable
