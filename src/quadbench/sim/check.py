"""``run --check``: a controller's law run with every index checked, on a run and a batch.

Compiled code does not check indices. Before a plugin's law first runs, quadbench checks it
on a short sequence of inputs (:mod:`quadbench._core.lawcheck`); :func:`check_controller`
goes further, on the run the user chose: it executes that run, shortened, and a batch of
:data:`BATCH` copies of it (through the lane form, if the controller has one) as plain
Python in a child process (``NUMBA_DISABLE_JIT=1``), where NumPy checks every index of the
law, of every helper it calls and of the engine around it. The compiled run of the same
setup is then compared with the plain one: a law whose compiled code differs from its
Python source (a stale cache, undefined behaviour) shows up as different metrics.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from typing import Any

from ..control.registry import PluginError
from ..errors import quote
from .run import run_setup
from .setup import prepare

__all__ = ["BATCH", "CHECK_DURATION", "check_controller"]

BATCH = 8
"""Runs of the checked batch (one lane group)."""

CHECK_DURATION = 1.0
"""Simulated time of the checked run unless the user asks for less [s]."""

_CHILD = r"""
import json, sys
import numpy as np
from quadbench.control.plugins import load_plugins
from quadbench.errors import QuadbenchError
from quadbench._core import lawcall
from quadbench.sim import prepare, run_batch, run_setup

files, controller, scenario, overrides = json.loads(sys.argv[1])
load_plugins(files)
out = {}
try:
    setup = prepare(controller, scenario, **overrides)
    res = run_setup(setup, 0)
    out["metrics"] = res.metrics
    n = BATCH
    rows = lambda a: np.repeat(a[None, :], n, axis=0)
    run_batch(setup, rows(setup.gains), rows(setup.p_ctrl), rows(setup.x0),
              rows(setup.dist_scale), rows(setup.noise_std),
              np.full(n, setup.seed_key, dtype=np.int64), threads=1)
except QuadbenchError as exc:
    detail = lawcall.PY_ERRORS[-1] if lawcall.PY_ERRORS else None
    out["error"] = str(exc) if detail is None else (
        f"{exc}: {type(detail).__name__}: {detail}")
except IndexError as exc:
    out["error"] = f"its lane form indexes outside the lane block: {exc}"
print(json.dumps(out, default=float))
""".replace("BATCH", str(BATCH))


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b or abs(a - b) <= 1e-9 * max(
        1.0, abs(a), abs(b))


def check_controller(controller: str, scenario: str, **overrides: Any) -> list[str]:
    """Run ``controller`` on ``scenario`` with every index checked; return what passed.

    Parameters
    ----------
    controller, scenario : str
        Registry names (plugins loaded in this process are loaded in the child too).
    **overrides
        As for :func:`quadbench.simulate` (JSON-representable values: numbers, strings,
        gains as a mapping); ``duration`` is cut to :data:`CHECK_DURATION`.

    Returns
    -------
    list of str
        One line per check passed.

    Raises
    ------
    PluginError
        In one line: the law (or its lane form) indexes outside its arrays, raises, or its
        compiled run differs from its plain-Python run.
    """
    from ..control.plugins import loaded_plugin_files

    overrides = dict(overrides)
    overrides["duration"] = min(float(overrides.get("duration") or CHECK_DURATION),
                                CHECK_DURATION)
    setup = prepare(controller, scenario, **overrides)  # bad names and values: here
    compiled = run_setup(setup, 0)  # the check before first use runs here
    lines = [f"{controller}: its law (and lane form) stays inside its arrays and leaves its "
             "inputs alone on the check's inputs"]
    payload = json.dumps([list(loaded_plugin_files()), controller, scenario, overrides],
                         default=_plain)
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run([sys.executable, "-c", _CHILD, payload], capture_output=True,
                          text=True, env=env, timeout=3600)
    try:
        out = json.loads(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        tail = proc.stderr.strip().splitlines()[-1:] or ["no output"]
        raise PluginError(f"controller {quote(controller)}: the checked run failed: "
                          f"{tail[0][:300]}") from None
    if "error" in out:
        raise PluginError(f"controller {quote(controller)}: with every index checked, "
                          f"{out['error']}")
    lines.append(f"{controller} on {scenario}: {setup.n_steps} steps and a batch of {BATCH} "
                 "with every index checked (plain Python)")
    differ = [k for k, v in compiled.metrics.items() if not _same(v, out["metrics"][k])]
    if differ:
        raise PluginError(f"controller {quote(controller)}: its compiled run differs from its "
                          f"plain-Python run in {', '.join(differ[:4])} (compiled "
                          f"{compiled.metrics[differ[0]]:.6g}, Python "
                          f"{out['metrics'][differ[0]]:.6g})")
    lines.append(f"{controller}: the compiled run equals the plain-Python run "
                 f"({len(compiled.metrics)} metrics)")
    return lines


def _plain(value: Any) -> Any:
    # gains objects travel as their mapping; anything else as a float
    if hasattr(value, "as_dict"):
        return value.as_dict()
    return float(value)
