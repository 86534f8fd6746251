"""Controller plugins (issue 16): a law written outside the package is a first-class controller."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import quadbench as qb
from conftest import batch_of
from quadbench.control.plugins import load_plugin_file
from quadbench.control.registry import CONTROLLERS, PluginError

ROOT = Path(__file__).resolve().parents[1]
MY_PD = ROOT / "examples" / "plugin_controller" / "single_file" / "my_pd.py"
PACKAGE = ROOT / "examples" / "plugin_controller" / "package"


def _cli(*args, env=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "quadbench", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, **(env or {})))


def _problems(stderr):
    # stderr without the compilation notices (a fresh kernel cache prints them first)
    return [ln for ln in stderr.strip().splitlines()
            if not ln.startswith(("quadbench: compiling ", "quadbench: compiled in "))]


@pytest.fixture(scope="module")
def my_pd():
    load_plugin_file(MY_PD)
    return CONTROLLERS["my-pd"]


@pytest.mark.parametrize("kw", [
    {"plant": "paper", "actuators": "ideal"},
    {"plant": "full", "actuators": "physical"},
])
@pytest.mark.parametrize("scn", ["paper-nominal", "paper-ramp"])
def test_plugin_pd_equals_builtin_pd_bit_for_bit(my_pd, scn, kw):
    extra = {"disturbance_scale": 0.05} if scn == "paper-ramp" else {}
    a = qb.simulate("my-pd", scn, duration=15.0, **kw, **extra)
    b = qb.simulate("pd", scn, duration=15.0, **kw, **extra)
    assert a.status == b.status
    assert a.metrics == b.metrics  # every metric, exactly
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u, b.u)


def test_plugin_in_a_batch_equals_its_single_runs(my_pd):
    from quadbench._core.kernels import lanes_address
    from quadbench.sim import prepare, run_setup

    assert lanes_address(my_pd) != 0  # it brings a lane form: its batches take a lane pass

    setups = [prepare("my-pd", "paper-ramp", duration=12.0, disturbance_scale=s)
              for s in (0.0, 0.05, 0.09, 0.3)]
    acc, status, stop = batch_of(setups)
    assert status[-1] != 0  # the largest scale collapses: batches stop lanes one by one
    for i, s in enumerate(setups):
        single = run_setup(s, log_every=0)
        assert single.metrics == qb.metrics.finalize(acc[i], s.onset, status[i] != 0)


def test_plugin_gains_and_tuning_ranges_come_from_its_dataclass(my_pd):
    g = my_pd.default_gains()
    assert g.search_space()["kp_xy"] == (0.5, 60.0)
    res = qb.simulate("my-pd", "hover", duration=2.0, gains={"kp_xy": 9.0})
    assert res.config["gains"]["kp_xy"] == 9.0
    with pytest.raises(qb.QuadbenchError, match="MyPDGains.kp_xy"):
        qb.simulate("my-pd", "hover", duration=2.0, gains={"kp_xy": -1.0})


def test_plugin_runs_in_run_sweep_tune_and_paper_from_the_cli(tmp_path):
    out = _cli("run", "--plugin", MY_PD, "-c", "my-pd", "-s", "paper-nominal", "--duration", 3,
               "--json")
    assert out.returncode == 0, out.stderr
    ref = _cli("run", "-c", "pd", "-s", "paper-nominal", "--duration", 3, "--json")
    assert json.loads(out.stdout)["metrics"] == json.loads(ref.stdout)["metrics"]

    listing = _cli("list", env={"QUADBENCH_PLUGINS": str(MY_PD)})
    assert listing.returncode == 0 and "my-pd" in listing.stdout

    sweep = _cli("sweep", "--plugin", MY_PD, "--controllers", "my-pd,pd", "--scales", "0,0.05",
                 "--duration", 3, "--out", tmp_path / "sweep")
    assert sweep.returncode == 0, sweep.stderr
    import pandas as pd

    rows = pd.concat([pd.read_parquet(f) for f in sorted((tmp_path / "sweep").glob("*.parquet"))])
    mine = rows[rows.controller == "my-pd"].sort_values("disturbance_scale")
    base = rows[rows.controller == "pd"].sort_values("disturbance_scale")
    assert len(mine) == 2 and list(mine.rmse_pos) == list(base.rmse_pos)

    tune = _cli("tune", "--plugin", MY_PD, "-c", "my-pd", "--trials", 3, "--duration", 3,
                "--scenarios", "hover", "--out", tmp_path / "tuned")
    assert tune.returncode == 0, tune.stderr
    assert "[gains.my-pd]" in (tmp_path / "tuned" / "gains.toml").read_text()

    paper = _cli("paper", "--plugin", MY_PD, "--controllers", "my-pd,pd", "--quick", "--out",
                 tmp_path / "report")
    assert paper.returncode == 0, paper.stderr
    metrics = json.loads((tmp_path / "report" / "metrics.json").read_text())
    ran = {r["controller"] for r in metrics["runs"]}
    assert {"my-pd", "pd", "smc", "bsc-paper"} <= ran  # the paper's trio is always there
    assert "my-pd" in (tmp_path / "report" / "report.html").read_text()


def _write(tmp_path, name, body):
    f = tmp_path / name
    f.write_text(textwrap.dedent(body))
    return f


_HEADER = """
    from dataclasses import dataclass
    from numba import njit
    import quadbench as qb
    from quadbench.control.gains import Gains, gain

    @dataclass(frozen=True)
    class G(Gains):
        k: float = gain(1.0, "1/s")
"""


@pytest.mark.parametrize(("body", "message"), [
    ("""
    def law(t, x, r, g, pm, mem, dtc, u, aux, work):
        u[0] = 1.0
    qb.register_controller("p-plain", law, G)
    """, "is not compiled; decorate it with @numba.njit"),
    ("""
    @njit
    def law(t, x, r, g):
        u[0] = 1.0
    qb.register_controller("p-args", law, G)
    """, r"the law takes \(t, x, r, g\) but must take \(t, x, r, g, pm, mem"),
    ("""
    @njit
    def law(t, x, r, g, pm, mem, dtc, u, aux, work):
        u[0] = "thrust"
    qb.register_controller("p-broken", law, G)
    """, "the law does not compile"),
    ("""
    @njit
    def law(t, x, r, g, pm, mem, dtc, u, aux, work):
        u[0] = 1.0
    qb.register_controller("bsc", law, G)
    """, "'bsc' is a built-in controller; choose another name"),
])
def test_plugin_failures_are_one_line_naming_the_file(tmp_path, body, message):
    f = _write(tmp_path, "bad.py", _HEADER + body)
    out = _cli("run", "--plugin", f, "-c", "bsc", "-s", "hover", "--duration", 1)
    assert out.returncode == 2, out.stderr
    lines = _problems(out.stderr)
    assert len(lines) == 1 and "Traceback" not in out.stderr
    assert str(f) in lines[0]
    assert __import__("re").search(message, lines[0]), lines[0]


def test_a_law_that_raises_stops_with_one_line_and_leaves_other_caches_alone(tmp_path):
    cache = tmp_path / "cache"
    env = {"QUADBENCH_CACHE_DIR": str(cache)}
    assert _cli("run", "-c", "pd-hover", "-s", "hover", "--duration", 1, env=env).returncode == 0
    before = {p: p.stat().st_mtime_ns for p in cache.rglob("*") if p.is_file()}
    f = _write(tmp_path, "raises.py", _HEADER + """
    @njit
    def law(t, x, r, g, pm, mem, dtc, u, aux, work):
        u[0] = pm[0] * 9.81
        if t > 0.5:
            raise ValueError("lost track")
    qb.register_controller("p-raises", law, G)
    """)
    out = _cli("run", "--plugin", f, "-c", "p-raises", "-s", "hover", "--duration", 1, env=env)
    assert out.returncode == 2
    assert len(_problems(out.stderr)) == 1 and "Traceback" not in out.stderr
    assert str(f) in out.stderr and "raised an exception at t = 0.50" in out.stderr
    after = {p: p.stat().st_mtime_ns for p in cache.rglob("*") if p.is_file()}
    assert all(after.get(p) == m for p, m in before.items())  # nothing else touched
    assert _cli("run", "-c", "pd-hover", "-s", "hover", "--duration", 1, env=env).returncode == 0


def test_editing_a_plugin_recompiles_it_only(tmp_path):
    cache = tmp_path / "cache"
    env = {"QUADBENCH_CACHE_DIR": str(cache)}
    src = _HEADER + """
    @njit
    def law(t, x, r, g, pm, mem, dtc, u, aux, work):
        u[0] = pm[0] * 9.81 * FACTOR
    qb.register_controller("p-edit", law, G)
    """
    f = tmp_path / "edit.py"
    results = []
    for factor in ("1.0", "1.5"):
        f.write_text(textwrap.dedent(src).replace("FACTOR", factor))
        out = _cli("run", "--plugin", f, "-c", "p-edit", "-s", "hover", "--duration", 1,
                   "--json", env=env)
        assert out.returncode == 0, out.stderr
        results.append(json.loads(out.stdout)["metrics"]["rmse_z"])
    assert results[0] < results[1]  # the edit took effect (more thrust: it climbs away)
    laws = sorted(p.name for p in (cache / "kernels").glob("law_p_edit_*.py"))
    assert len(laws) == 2  # one kernel per version of the source; the first is kept


def test_installed_package_is_found_through_its_entry_point(tmp_path):
    target = tmp_path / "site"
    pip = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                          "--no-build-isolation", "--target", str(target), str(PACKAGE)],
                         capture_output=True, text=True, timeout=600)
    assert pip.returncode == 0, pip.stderr
    env = {"PYTHONPATH": os.pathsep.join([str(target), os.environ.get("PYTHONPATH", "")])}
    listing = _cli("list", env=env)
    assert listing.returncode == 0 and "pd-ff" in listing.stdout, listing.stderr
    out = _cli("run", "-c", "pd-ff", "-s", "paper-nominal", "--duration", 20, "--json", env=env)
    assert out.returncode == 0, out.stderr
    ff = json.loads(out.stdout)["metrics"]["rmse_pos"]
    pd = json.loads(_cli("run", "-c", "pd", "-s", "paper-nominal", "--duration", 20,
                         "--json").stdout)["metrics"]["rmse_pos"]
    # the acceleration feedforward removes the outer loop's share of the PD's lag on the
    # helix (measured 0.031 m against 0.044 m); the attitude loop's lag remains
    assert ff < 0.8 * pd


def test_register_controller_refuses_bad_input():
    from quadbench.control.pd import PDGains, pd_compute

    with pytest.raises(PluginError, match="already registered|built-in"):
        qb.register_controller("pd", pd_compute, PDGains)
    with pytest.raises(PluginError, match="Gains dataclass"):
        qb.register_controller("p-gains", pd_compute, dict)
    with pytest.raises(PluginError, match="short word"):
        qb.register_controller("two words", pd_compute, PDGains)


def test_plugin_package_installed_in_this_environment_is_found():
    # .ci/run pip-installs examples/plugin_controller/package into the test environment and
    # sets QUADBENCH_EXPECT_PLUGIN_PACKAGE=1: there the entry point must be found
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        distribution("qb-example-plugin")
    except PackageNotFoundError:
        if os.environ.get("QUADBENCH_EXPECT_PLUGIN_PACKAGE"):
            pytest.fail("qb-example-plugin is not installed although .ci/run installs it")
        pytest.skip("qb-example-plugin not installed here (.ci/run installs it)")
    listing = _cli("list")
    assert listing.returncode == 0 and "pd-ff" in listing.stdout, listing.stderr
    out = _cli("run", "-c", "pd-ff", "-s", "hover", "--duration", 1, "--json")
    assert out.returncode == 0, out.stderr


def test_a_plugin_with_a_lane_form_runs_its_batches_as_a_lane_pass():
    # the bsc law and its lane form registered as a plugin: its batch goes through the
    # plugin's own lane-pass kernel and still equals its single runs bit for bit (a yaw
    # error past ±π in one lane sends that lane to the law now and then)
    from quadbench._core.kernels import lanes_address
    from quadbench.control.bsc import BSC_LANE_MEM, BSCGains, bsc_compute, bsc_lane
    from quadbench.sim import prepare, run_setup

    name = "bsc-lanes-plugin"
    if name not in CONTROLLERS:
        qb.register_controller(name, bsc_compute, BSCGains, lane_law=bsc_lane,
                               lane_mem=BSC_LANE_MEM)
    assert lanes_address(CONTROLLERS[name]) not in (0, lanes_address(CONTROLLERS["bsc"]))
    setups = [prepare(name, "paper-ramp", duration=6.0, disturbance_scale=s)
              for s in (0.0, 0.05, 0.09, 0.2, 0.1)]
    x0 = np.stack([s.x0 for s in setups])
    x0[2, 4] = 3.5
    acc, status, stop = batch_of(setups, x0)
    for i, s in enumerate(setups):
        single = run_setup(prepare(name, "paper-ramp", duration=6.0, x0=x0[i],
                                   disturbance_scale=s.config["disturbance_scale"]),
                           log_every=0)
        assert single.metrics == qb.metrics.finalize(acc[i], s.onset, status[i] != 0), i


def test_register_controller_refuses_a_bad_lane_form():
    import numba

    from quadbench.control.bsc import BSCGains, bsc_compute, bsc_lane

    @numba.njit
    def returns_nothing(t, x, r, g, pm, mem, dtc, u, aux, work):
        u[0] = 1.0

    with pytest.raises(PluginError, match="lane form does not compile"):
        qb.register_controller("lane-bad-1", bsc_compute, BSCGains, lane_law=returns_nothing)
    with pytest.raises(PluginError, match="lane_mem 65 must be an integer in 0..64"):
        qb.register_controller("lane-bad-2", bsc_compute, BSCGains, lane_law=bsc_lane,
                               lane_mem=65)
    with pytest.raises(PluginError, match="not compiled"):
        qb.register_controller("lane-bad-3", bsc_compute, BSCGains,
                               lane_law=bsc_lane.py_func)
    with pytest.raises(PluginError, match="the law's arguments"):
        qb.register_controller("lane-bad-4", bsc_compute, BSCGains,
                               lane_law=numba.njit(lambda t, x: True))
    assert not any(n.startswith("lane-bad") for n in CONTROLLERS)
