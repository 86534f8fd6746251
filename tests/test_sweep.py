"""Sweeps: statistics by hand, interrupted and resumed runs, Dask, bad sweep files."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quadbench.experiments.summary import load_rows, mean_ci, summarize, wilson
from quadbench.experiments.sweep import read_sweep_file, run_sweep


def test_wilson_and_t_intervals_by_hand():
    lo, hi = wilson(8, 10)  # p = 0.8, z = 1.96: centre 0.7168, half-width 0.2266
    assert (lo, hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert wilson(0, 10)[0] == 0.0 and wilson(0, 10)[1] == pytest.approx(0.2775, abs=1e-4)
    assert wilson(10, 10)[1] == pytest.approx(1.0)
    assert wilson(10, 10)[0] == pytest.approx(0.7225, abs=1e-4)
    m, a, b = mean_ci([1, 2, 3, 4, 5])  # t(0.975, 4) = 2.7764, s = 1.5811
    assert m == 3 and (a, b) == pytest.approx((3 - 1.9632, 3 + 1.9632), abs=1e-4)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


_SWEEP = """
name = "t"
controllers = ["bsc", "pd"]
scenarios = ["paper-ramp"]
seeds = {seeds}
duration = {duration}
chunk_size = {chunk}
[grid]
disturbance_scale = [0.0, 0.1, 0.2]
mass_error = [-0.2, 0.2]
initial_offset = [0.0, 0.3]
"""


def _sweep_cmd(f, out):
    return [sys.executable, "-m", "quadbench", "sweep", str(f), "--out", str(out)]


def test_kill_9_then_resume_gives_the_uninterrupted_dataset(tmp_path):
    f = _write(tmp_path / "s.toml", _SWEEP.format(seeds=20, duration=20.0, chunk=12))
    spec = read_sweep_file(f)
    assert spec.n_runs == 480
    out = tmp_path / "interrupted"
    proc = subprocess.Popen(_sweep_cmd(f, out), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and len(list(out.glob("chunk-*.parquet"))) < 3:
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = len(list(out.glob("chunk-*.parquet")))
    assert 3 <= n_before < 40  # really interrupted midway
    assert len(load_rows(out)) == 12 * n_before  # every chunk file on disk is complete
    subprocess.run(_sweep_cmd(f, out), check=True, capture_output=True, timeout=600)
    ref = tmp_path / "uninterrupted"
    run_sweep(spec, ref)
    a, b = load_rows(out), load_rows(ref)
    assert len(a) == spec.n_runs and a == b
    assert [r["run_id"] for r in a] == list(range(spec.n_runs))
    assert not list(out.glob(".*tmp"))


def test_dask_local_cluster_gives_the_same_rows(tmp_path):
    f = _write(tmp_path / "s.toml", _SWEEP.format(seeds=2, duration=5.0, chunk=8))
    spec = read_sweep_file(f)
    run_sweep(spec, tmp_path / "local")
    run_sweep(spec, tmp_path / "dask", dask_local=2)
    assert load_rows(tmp_path / "local") == load_rows(tmp_path / "dask")
    rows = load_rows(tmp_path / "local")
    s = summarize(rows)
    assert set(s) == {"bsc", "pd"}
    for c, v in s.items():  # the success rate is the share of rows that flew to the end
        mine = [r for r in rows if r["controller"] == c]
        assert v["success"] == sum(r["status"] == "ok" for r in mine) / len(mine)


@pytest.mark.parametrize(("text", "key"), [
    ('controllers = ["bsc"]\nscenarios = ["hover"]\nbogus = 1\n', "bogus"),
    ('controllers = ["bsc"]\nscenarios = ["hover"]\n[grid]\nmass = [0.1]\n', "grid.mass"),
    ('controllers = ["nope"]\nscenarios = ["hover"]\n', "nope"),
    ('controllers = ["bsc"]\nscenarios = ["hover"]\nseeds = 0\n', "seeds"),
    ('controllers = ["bsc"]\nscenarios = ["hover"]\n[grid]\ndisturbance_scale = ["x"]\n',
     "grid.disturbance_scale"),
    ('controllers = ["bsc"\n', "not valid TOML"),
])
def test_bad_sweep_file_exits_2_and_writes_nothing(tmp_path, text, key):
    f = _write(tmp_path / "bad.toml", text)
    out = tmp_path / "out"
    proc = subprocess.run(_sweep_cmd(f, out), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert key in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_summary_renders_in_headless_chromium(tmp_path):
    from test_report import _chromium

    exe = _chromium()
    f = _write(tmp_path / "s.toml", _SWEEP.format(seeds=2, duration=5.0, chunk=50))
    out = tmp_path / "out"
    subprocess.run(_sweep_cmd(f, out), check=True, capture_output=True, timeout=600)
    from quadbench.report.browser import Browser

    with Browser(exe) as b:  # issue 15: interactive heatmaps and box plots (Plotly)
        b.open(out / "_summary.html",
               wait_for="document.body.getAttribute('data-figures-done') === 'true'")
        rendered, total = b.eval("document.body.getAttribute('data-figures-rendered')").split("/")
        assert int(total) == 3 and rendered == total  # box plot + one heatmap per controller
        assert b.console_errors() == []
        assert b.requests() == [(out / "_summary.html").resolve().as_uri()]
        assert b.eval("document.getElementById('success') !== null")


def test_breaking_distribution_by_hand():
    from quadbench.experiments.summary import breaking_distribution

    def row(c, scale, status, seed):
        return {"controller": c, "disturbance_scale": scale, "status": status, "seed": seed,
                "scenario": "s"}

    rows = [row("a", 0.1, "ok", 0), row("a", 0.2, "collapsed", 0), row("a", 0.3, "collapsed", 0),
            row("a", 0.1, "ok", 1), row("a", 0.2, "ok", 1), row("a", 0.3, "ok", 1),
            row("b", 0.1, "diverged", 0)]
    d = breaking_distribution(rows)
    assert sorted(d["a"]) == [0.2, float("inf")] and d["b"] == [0.1]


def test_random_mode_wind_and_noise_axes(tmp_path):
    text = """
controllers = ["bsc"]
scenarios = ["lemniscate-dryden"]
mode = "random"
samples = 6
sample_seed = 3
duration = 3.0
[grid]
wind_scale = [0.0, 3.0]
noise_scale = [0.0, 2.0]
"""
    spec = read_sweep_file(_write(tmp_path / "r.toml", text))
    assert spec.n_runs == 6
    run_sweep(spec, tmp_path / "a")
    run_sweep(spec, tmp_path / "b")
    a, b = load_rows(tmp_path / "a"), load_rows(tmp_path / "b")
    assert a == b and len({r["wind_scale"] for r in a}) == 6
    assert all(0 <= r["wind_scale"] <= 3 and 0 <= r["noise_scale"] <= 2 for r in a)
    # the axes reach the engine: wind changes the run, sensor noise raises the input activity
    grid = """
controllers = ["bsc"]
scenarios = ["{scn}"]
duration = 3.0
[grid]
{key} = [0.0, 1.0]
"""
    for scn, key, metric in (("lemniscate-dryden", "wind_scale", "rmse_pos"),
                             ("helix-noise", "noise_scale", "tv_u2")):
        spec = read_sweep_file(_write(tmp_path / f"{key}.toml", grid.format(scn=scn, key=key)))
        off, on = load_rows(run_sweep(spec, tmp_path / key))
        assert off[key] == 0.0 and on[key] == 1.0
        assert on[metric] != off[metric]
        if key == "noise_scale":
            assert on[metric] > 100 * off[metric]


def test_sweep_from_flags_matches_the_same_file(tmp_path):
    argv = ["--controllers", "bsc,pd", "--scales", "0,0.1", "--mass-errors=-0.2,0.2",
            "--seeds", "2", "--duration", "3"]
    out = tmp_path / "flags"
    subprocess.run([sys.executable, "-m", "quadbench", "sweep", *argv, "--out", str(out)],
                   check=True, capture_output=True, timeout=600)
    f = _write(tmp_path / "same.toml", """
name = "cli"
controllers = ["bsc", "pd"]
scenarios = ["paper-ramp"]
seeds = 2
duration = 3.0
[grid]
disturbance_scale = [0.0, 0.1]
mass_error = [-0.2, 0.2]
""")
    ref = run_sweep(read_sweep_file(f), tmp_path / "file")
    assert load_rows(out) == load_rows(ref) and len(load_rows(out)) == 16


def test_model_error_rows_equal_single_runs_with_that_model(tmp_path):
    # each row's controller model (mass, inertia and kf errors) is the one a single run
    # with that model uses: the sweep makes each distinct model once and reuses it
    from dataclasses import replace

    import quadbench as qb
    from quadbench.scenarios import scenario

    spec = read_sweep_file(_write(tmp_path / "m.toml", """
controllers = ["bsc"]
scenarios = ["paper-ramp"]
duration = 2.0
[grid]
mass_error = [-0.2, 0.2]
inertia_error = [0.0, 0.3]
kf_error = [0.0, -0.1]
"""))
    rows = load_rows(run_sweep(spec, tmp_path / "out"))
    assert len(rows) == 8
    p = scenario("paper-ramp").params
    for r in rows:
        model = replace(p, m=p.m * (1 + r["mass_error"]), Ixx=p.Ixx * (1 + r["inertia_error"]),
                        Iyy=p.Iyy * (1 + r["inertia_error"]),
                        Izz=p.Izz * (1 + r["inertia_error"]), kf=p.kf * (1 + r["kf_error"]))
        res = qb.simulate("bsc", "paper-ramp", duration=2.0, ctrl_params=model)
        assert res.metrics["rmse_pos"] == r["rmse_pos"], r
    assert len({r["rmse_pos"] for r in rows}) == 8  # every error reaches the law


def test_sweep_warns_when_its_disturbance_scales_cannot_act(tmp_path):
    # paper-ramp's ramp starts at t = 10 s: runs of 10 s never see it, so every scale gives
    # the same run (checked), and the sweep says so; runs of 12 s do see it: no warning
    import pandas as pd

    def sweep(duration, out):
        return subprocess.run(
            [sys.executable, "-m", "quadbench", "sweep", "--controllers", "pd",
             "--scales", "0,0.5", "--seeds", "1", "--duration", str(duration), "--out",
             str(tmp_path / out)], capture_output=True, text=True, timeout=600)

    short = sweep(10, "short")
    assert short.returncode == 0, short.stderr
    warned = [ln for ln in short.stderr.splitlines() if "warning" in ln]
    assert len(warned) == 1 and "'paper-ramp'" in warned[0] and "t = 10 s" in warned[0]
    rows = pd.read_parquet(tmp_path / "short").sort_values("disturbance_scale")
    assert rows.rmse_pos.nunique() == 1 and rows.ise_x.nunique() == 1
    longer = sweep(12, "long")
    assert longer.returncode == 0, longer.stderr
    assert "warning" not in longer.stderr
    rows = pd.read_parquet(tmp_path / "long")
    assert rows.rmse_pos.nunique() == 2


def test_a_force_switched_on_at_the_last_instant_changes_no_metric():
    # the idle-scales warning counts a disturbance starting at the runs' end as idle
    import quadbench as qb
    from quadbench.disturbances import ConstantForce

    def run(fx):
        return qb.simulate("pd", "paper-nominal", duration=5.0, log_every=0,
                           disturbances=[ConstantForce(force=(fx, 0.0, 0.0), t0=5.0)]).metrics

    assert run(5.0) == run(0.0)
    assert qb.simulate("pd", "paper-nominal", duration=5.0, log_every=0, disturbances=[
        ConstantForce(force=(5.0, 0.0, 0.0), t0=4.9)]).metrics != run(0.0)  # earlier: it acts
