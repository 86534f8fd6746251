"""Issue 28, items 3-5: interrupts stop compiled work; a plugin cannot corrupt results or go stale.

Hostile plugins are written from one template: a small PD cascade with one line of
mischief (an out-of-bounds write, a write into an input, an endless loop, a helper in
another file). Each must be refused before it runs, or be unable to change anything but
its own outputs.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import quadbench as qb
from conftest import batch_of
from quadbench._core.lawcheck import LawCheckError
from quadbench.cli.main import INTERRUPTED, TERMINATED
from quadbench.control.plugins import load_plugin_file
from quadbench.control.registry import CONTROLLERS, unregister

TEMPLATE = '''
from dataclasses import dataclass
from numba import njit
import quadbench as qb
from quadbench.control.cascade import MODE_EXACT, outer_to_attitude, publish_targets
from quadbench.control.gains import Gains, gain
from quadbench.layout import (R_P, R_V, X_DPHI, X_DTHETA, X_DX, X_DY, X_DZ, X_PHI,
                              X_THETA, X_X, X_Y, X_Z)
from quadbench.params import P_INV_B1, P_INV_B2
{imports}


@dataclass(frozen=True)
class HGains(Gains):
    kp: float = gain(4.0, "1/s2")


@njit(error_model="numpy")
def law(t, x, r, g, pm, mem, dtc, u, aux, work):
    ax = g[0] * (r[R_P] - x[X_X]) + 4.0 * (r[R_V] - x[X_DX])
    ay = g[0] * (r[R_P + 1] - x[X_Y]) + 4.0 * (r[R_V + 1] - x[X_DY])
    az = g[0] * (r[R_P + 2] - x[X_Z]) + 4.0 * (r[R_V + 2] - x[X_DZ])
    outer_to_attitude(ax, ay, az, x, r, pm, mem, dtc, 50.0, MODE_EXACT, work, None)
    u[0] = work[0]
    u[1] = (400.0 * (work[1] - x[X_PHI]) + 40.0 * (work[2] - x[X_DPHI])) * pm[P_INV_B1]
    u[2] = (400.0 * (work[4] - x[X_THETA]) + 40.0 * (work[5] - x[X_DTHETA])) * pm[P_INV_B2]
    u[3] = 0.0
    publish_targets(aux, work, r)
{mischief}


qb.register_controller("{name}", law, HGains, summary="hostile: {name}")
'''


def _plugin(folder: Path, name: str, mischief: str = "", imports: str = "") -> Path:
    path = folder / f"{name.replace('-', '_')}.py"
    path.write_text(TEMPLATE.format(name=name, mischief=textwrap.indent(mischief, "    "),
                                    imports=imports))
    return path


def _cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "quadbench", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.fixture
def loaded(tmp_path):
    names = []

    def load(name, mischief="", imports=""):
        load_plugin_file(_plugin(tmp_path, name, mischief, imports))
        names.append(name)
        return CONTROLLERS[name]

    yield load
    unregister(names)


# -- item 4: out-of-bounds writes and writes into inputs are refused before any run -------

@pytest.mark.parametrize(("name", "mischief", "says"), [
    ("oob-u10", "u[10] = 1.0", "index 10 is out of bounds"),
    ("oob-far", "u[100000] = 1.0", "index 100000 is out of bounds"),
    ("oob-neg", "aux[-40] = 1.0", "index -40 is out of bounds"),
    ("write-r", "r[R_P] = x[X_X]", "writes its input r[0]"),
    ("write-g", "g[0] = g[0] + 1.0", "writes its input g[0]"),
    ("write-x", "x[X_X] = 0.0", "writes its input x[8]"),
])
def test_a_law_outside_its_arrays_or_writing_an_input_is_refused(loaded, name, mischief, says):
    loaded(name, mischief)
    with pytest.raises(LawCheckError, match=re.escape(says)) as err:
        qb.simulate(name, "hover", duration=0.2)
    assert "\n" not in str(err.value) and name in str(err.value)


def test_a_compiled_helper_writing_past_an_array_is_caught_by_the_guards(loaded, tmp_path):
    # the helper is compiled code even when the law runs as Python: only the guard values
    # around the compiled call's arrays can see it
    (tmp_path / "hh_poke.py").write_text(
        "from numba import njit\n@njit\ndef poke(u):\n    u[6] = 2.0\n")
    sys.path.insert(0, str(tmp_path))
    try:
        loaded("helper-oob", "poke(u)", "from hh_poke import poke")
        with pytest.raises(LawCheckError, match=r"writes u\[6\] \(3 past the end"):
            qb.simulate("helper-oob", "hover", duration=0.2)
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("hh_poke", None)


def test_a_law_that_writes_r_later_cannot_fake_its_errors_or_reach_other_runs(loaded):
    # passes the check (it starts after the check's inputs) and then, after computing its
    # command, sets the reference to the measured position (the errors would read 0): with
    # the engine's copy it changes nothing at all, and the runs of a batch equal the single
    # runs
    loaded("late-r", "if t > 0.5:\n    for i in range(3):\n        r[R_P + i] = x[X_X + 2 * i]")
    loaded("honest")
    honest = qb.simulate("honest", "paper-nominal", duration=3.0)
    faker = qb.simulate("late-r", "paper-nominal", duration=3.0)
    assert faker.metrics == honest.metrics
    assert honest.metrics["rmse_x"] > 0.05
    from quadbench.sim import prepare
    setups = [prepare("late-r", "paper-nominal", duration=3.0, seed=s) for s in range(9)]
    acc, status, stop = batch_of(setups)
    single = qb.simulate("late-r", "paper-nominal", duration=3.0)
    from quadbench.metrics import finalize
    for row in range(9):
        m = finalize(acc[row], setups[row].onset, False)
        assert m["rmse_x"] == single.metrics["rmse_x"]


def test_a_law_that_writes_its_gains_changes_only_its_own_run(loaded):
    from quadbench.sim import prepare, run_setup

    loaded("late-g", "if t > 0.5:\n    g[0] = 40.0")
    setup = prepare("late-g", "paper-nominal", duration=2.0)
    before = setup.gains.copy()
    a = run_setup(setup)
    b = run_setup(setup)
    np.testing.assert_array_equal(setup.gains, before)
    assert a.metrics == b.metrics


# -- item 3: the halt flag and interrupts ----------------------------------------------------

def test_a_halted_engine_ends_its_runs_at_the_next_control_instant():
    from quadbench._core.engine import ST_COLLAPSED, halt
    from quadbench.sim import engine_call, prepare

    setup = prepare("pd", "paper-nominal", duration=5.0)
    run, args = engine_call(setup, 0)
    halt(args.opts)  # what an interrupt does from the main thread
    run(*args)
    assert args.status[0] == ST_COLLAPSED and args.stop[0] == 0
    # the engine's copy of the options, not the setup's: the next run is whole
    assert qb.simulate("pd", "paper-nominal", duration=5.0).status == qb.ExitStatus.OK
    run2, args2 = engine_call(setup, 0)
    run2(*args2)
    assert args2.stop[0] == setup.n_steps


def test_an_interrupt_stops_a_long_batch_at_once_and_keeps_no_partial_result():
    from quadbench.sim import prepare

    batch_of([prepare("bsc", "hover", duration=0.1)] * 8)  # compiled before the clock runs
    setup = prepare("bsc", "hover", duration=200.0)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    try:
        timer.start()
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            # 400 runs of 2e5 steps: 5-10 s of work on two threads
            batch_of([setup] * 400, threads=2)
        elapsed = time.monotonic() - t0
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert elapsed < 4.0  # stopped at the interrupt, not at the end (a hang check)


def _signal_after_start(proc, sig, wait):
    time.sleep(wait)
    t0 = time.monotonic()
    proc.send_signal(sig)
    _out, err = proc.communicate(timeout=60)
    return time.monotonic() - t0, err


@pytest.mark.parametrize(("sig", "code", "line"), [(signal.SIGINT, 130, INTERRUPTED),
                                                   (signal.SIGTERM, 143, TERMINATED)])
def test_a_long_single_run_stops_on_ctrl_c_and_sigterm(sig, code, line):
    warm = _cli("run", "-c", "bsc", "-s", "hover", "--duration", "1")
    warm.communicate(timeout=600)  # kernels compiled: the signal lands in the run
    proc = _cli("run", "-c", "bsc", "-s", "hover", "--duration", "40000")  # ~15 s of work
    latency, err = _signal_after_start(proc, sig, 4.0)
    assert proc.returncode == code
    assert err.strip().splitlines()[-1] == line
    assert latency < 10.0  # a hang, not a timing target (measured: 0.2-0.3 s)


def test_an_endless_loop_in_a_plugin_law_does_not_survive_ctrl_c(tmp_path):
    path = _plugin(tmp_path, "endless", "k = 0.0\nwhile t >= 0.5:\n    k += 1.0\nu[3] = k")
    warm = _cli("run", "--plugin", path, "-c", "endless", "-s", "hover", "--duration", "0.4")
    warm.communicate(timeout=600)
    assert warm.returncode == 0
    proc = _cli("run", "--plugin", path, "-c", "endless", "-s", "hover", "--duration", "2")
    latency, err = _signal_after_start(proc, signal.SIGINT, 6.0)
    assert proc.returncode == 130 and err.strip().splitlines()[-1] == INTERRUPTED
    assert latency < 10.0  # measured: 0.6-1.5 s


def test_a_law_that_never_returns_on_the_check_inputs_is_refused(tmp_path):
    path = _plugin(tmp_path, "endless-now", "k = 0.0\nwhile t >= 0.0:\n    k += 1.0\nu[3] = k")
    code = ("import sys, quadbench as qb\n"
            "from quadbench._core import lawcheck\n"
            "from quadbench.control.plugins import load_plugin_file\n"
            "lawcheck.TIMEOUT = 2.0\n"
            f"load_plugin_file({str(path)!r})\n"
            "try:\n"
            "    qb.simulate('endless-now', 'hover', duration=0.2)\n"
            "except lawcheck.LawCheckError as exc:\n"
            "    print(exc)\n"
            "    sys.exit(0)\n"
            "sys.exit(1)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "did not return within 2 s" in proc.stdout


# -- item 5: the code that decides a result is in the keys ------------------------------------

def _rmse_yaw(path: Path, name: str, cwd: Path) -> float:
    proc = subprocess.run([sys.executable, "-m", "quadbench", "run", "--plugin", str(path),
                           "-c", name, "-s", "hover", "--duration", "1", "--json"],
                          capture_output=True, text=True, timeout=600, cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)["metrics"]["rmse_psi"]


def test_editing_a_helper_file_of_a_plugin_recompiles_its_law(tmp_path):
    helper = tmp_path / "yaw_helper.py"
    helper.write_text("from numba import njit\n@njit(cache=True)\ndef yaw():\n"
                      "    return 0.0\n")
    path = _plugin(tmp_path, "stale", "u[3] = yaw()", "from yaw_helper import yaw")
    assert _rmse_yaw(path, "stale", tmp_path) == 0.0
    helper.write_text("from numba import njit\n@njit(cache=True)\ndef yaw():\n"
                      "    return 0.01\n")
    assert _rmse_yaw(path, "stale", tmp_path) > 0.1


def test_user_sources_follow_a_plugins_own_imports_not_installed_ones(tmp_path):
    from quadbench._core.cachekey import user_sources

    (tmp_path / "pkg_a").mkdir()
    (tmp_path / "pkg_a" / "__init__.py").write_text("from .deep import VALUE\n")
    (tmp_path / "pkg_a" / "deep.py").write_text("VALUE = 1\n")
    main = tmp_path / "main_plugin.py"
    main.write_text("import numpy\nimport quadbench\nfrom pkg_a import VALUE\n")
    sys.path.insert(0, str(tmp_path))
    try:
        import pkg_a  # noqa: F401 - the plugin's imports have run when the key is made

        names = [n for n, _ in user_sources(main)]
    finally:
        sys.path.remove(str(tmp_path))
        for m in ("pkg_a", "pkg_a.deep"):
            sys.modules.pop(m, None)
    assert names == ["pkg_a", "pkg_a.deep"]


def test_the_code_key_of_a_plugin_changes_with_its_helper(tmp_path):
    # in a new process (a process keys the code it imported, as it was then)
    helper = tmp_path / "hk_helper.py"
    path = _plugin(tmp_path, "keyed", "u[3] = yaw()", "from hk_helper import yaw")
    code = ("import sys\nfrom quadbench.control.plugins import load_plugin_file\n"
            "from quadbench.control.registry import CONTROLLERS\n"
            "from quadbench._core.kernels import code_key\n"
            f"load_plugin_file({str(path)!r})\n"
            "print(code_key(CONTROLLERS['keyed']), code_key(CONTROLLERS['pd']))\n")

    def keys() -> list[str]:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=300, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        return proc.stdout.split()

    helper.write_text("from numba import njit\n@njit\ndef yaw():\n    return 0.0\n")
    k1 = keys()
    helper.write_text("from numba import njit\n@njit\ndef yaw():\n    return 1.0\n")
    k2 = keys()
    assert k1[0] != k2[0] and k1[1] == k2[1]  # the plugin's key moved, the built-in's not


# -- run --check: the chosen run with every index checked ------------------------------------

def test_run_check_passes_a_sound_plugin_and_names_a_late_out_of_bounds_write(tmp_path):
    sound = _plugin(tmp_path, "sound")
    late = _plugin(tmp_path, "late-oob", "if t > 0.5:\n    u[10] = 1.0")
    ok = subprocess.run([sys.executable, "-m", "quadbench", "run", "--plugin", str(sound),
                         "-c", "sound", "-s", "paper-nominal", "--check"],
                        capture_output=True, text=True, timeout=900)
    assert ok.returncode == 0, ok.stderr
    lines = ok.stdout.strip().splitlines()
    assert len(lines) == 3 and all(ln.startswith("ok: ") for ln in lines)
    assert "compiled run equals the plain-Python run" in lines[-1]
    # the check before first use sees only t < 0.03 s: the write at t > 0.5 s passes it, and
    # the checked run finds it
    bad = subprocess.run([sys.executable, "-m", "quadbench", "run", "--plugin", str(late),
                          "-c", "late-oob", "-s", "paper-nominal", "--check"],
                         capture_output=True, text=True, timeout=900)
    assert bad.returncode == 2
    err = [ln for ln in bad.stderr.strip().splitlines() if not ln.startswith(
        ("quadbench: compiling", "quadbench: compiled"))]
    assert len(err) == 1 and "index 10 is out of bounds" in err[0], bad.stderr


def test_a_sweep_resumed_after_an_edit_of_its_plugin_is_a_different_sweep(tmp_path):
    path = _plugin(tmp_path, "edited")
    out = tmp_path / "sw"
    argv = [sys.executable, "-m", "quadbench", "sweep", "--plugin", str(path), "--controllers",
            "edited", "--scenarios", "hover", "--seeds", "2", "--duration", "0.5", "--out",
            str(out)]
    first = subprocess.run(argv, capture_output=True, text=True, timeout=900)
    assert first.returncode == 0, first.stderr
    path.write_text(path.read_text().replace("4.0 * (r[R_V] - x[X_DX])",
                                             "5.0 * (r[R_V] - x[X_DX])"))
    again = subprocess.run(argv, capture_output=True, text=True, timeout=900)
    assert again.returncode == 2 and "holds a different sweep" in again.stderr


def test_the_check_itself_cannot_corrupt_memory_through_a_helper(tmp_path):
    # the Python pass calls the compiled helper too: with exact-size arrays its write past
    # u went onto the heap, and about one process in two then aborted or segfaulted
    (tmp_path / "hh_poke2.py").write_text(
        "from numba import njit\n@njit\ndef poke(u):\n    u[6] = 2.0\n")
    path = _plugin(tmp_path, "helper-oob2", "poke(u)", "from hh_poke2 import poke")
    for _ in range(4):
        proc = subprocess.run([sys.executable, "-m", "quadbench", "run", "--plugin", str(path),
                               "-c", "helper-oob2", "-s", "hover", "--duration", "0.5"],
                              capture_output=True, text=True, timeout=300, cwd=tmp_path)
        assert proc.returncode == 2, (proc.returncode, proc.stderr[-300:])
        assert "a compiled helper it calls writes u[6]" in proc.stderr


def test_the_built_in_laws_pass_the_plugin_check():
    # batches hand a built-in law the shared reference row (no copy): that is safe only
    # because no built-in law writes outside its arrays or into its inputs
    from quadbench._core import lawcheck
    from quadbench._core.kernels import LANES, lanes_address, law_address

    checked = 0
    for spec in CONTROLLERS.values():
        if not spec.builtin:
            continue
        lawcheck.check_law(spec, law_address(spec))
        if spec.lane_law is not None:
            lawcheck.check_lanes(spec, lanes_address(spec), LANES)
        checked += 1
    assert checked >= 10


def test_a_prepare_hook_whose_length_depends_on_the_model_is_one_error_in_a_sweep(tmp_path):
    from quadbench.control.registry import PluginError
    from quadbench.experiments.sweep import SweepSpec, chunk_runs, run_chunk

    path = _plugin(tmp_path, "shifty")
    text = path.read_text().replace(
        'summary="hostile: shifty")',
        'summary="hostile: shifty", prepare=lambda g, m: __import__("numpy").full('
        '2 if m.m < 0.1 else 3, 4.0))')
    path.write_text(text)
    load_plugin_file(path)
    try:
        spec = SweepSpec(name="shifty", controllers=("shifty",), scenarios=("hover",),
                         duration=0.2, grid=(("mass_error", (0.0, -0.9)),))
        with pytest.raises(PluginError, match="same length for every model"):
            run_chunk(spec, chunk_runs(spec, 0))
    finally:
        unregister(["shifty"])
