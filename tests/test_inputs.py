"""Issue 12: bad input is one line and exit 2 (a QuadbenchError from Python), never a
traceback or a hang; seeds; memory estimates; run --config with --dt."""

import json
import math
import os
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadbench as qb
from quadbench.cli.main import main
from quadbench.disturbances import ConstantForce, DrydenWind, PaperRamp, Sinusoid
from quadbench.trajectories import Circle, Helix, Step, Waypoints, trajectory


def _cli(*args, timeout=120, **kw):
    return subprocess.run([sys.executable, "-m", "quadbench", *args], capture_output=True,
                          text=True, timeout=timeout, **kw)


def _one_line_2(proc_or_rc, err=None):
    """Exit status 2, exactly one line on stderr, no traceback; returns the line."""
    if err is None:
        rc, err = proc_or_rc.returncode, proc_or_rc.stderr
    else:
        rc = proc_or_rc
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("quadbench: error: ")
    assert len(lines[0]) < 800, "a message quotes at most ~200 characters of a bad value"
    return lines[0]


def _run_main(capsys, *argv):
    rc = main(list(argv))
    return rc, capsys.readouterr().err


# -- special, large and deep files -------------------------------------------------------

@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.toml"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("flag", ["--config", "--gains"])
def test_fifo_and_dev_zero_are_not_regular_files(tmp_path, fifo, flag):
    for path in (fifo, "/dev/zero", tmp_path):
        t0 = time.perf_counter()
        proc = _cli("run", "-c", "bsc", "-s", "hover", flag, str(path), "--json", timeout=60)
        line = _one_line_2(proc)
        assert "not a regular file" in line
        assert time.perf_counter() - t0 < 30  # refused, never read (a FIFO would block)


def test_oversized_deep_and_binary_files_are_refused(tmp_path, capsys):
    cases = {
        "big.toml": ("# x\n" * 300_000, "limit"),
        "deep.toml": ("a = " + "[" * 50_000 + "]" * 50_000 + "\n", "nested"),
        "deep2.toml": ("a = " + "[" * 40 + "1" + "]" * 40 + "\n", "nested"),
        "tables.toml": ("[" + ".".join(f"t{i}" for i in range(200)) + "]\nx = 1\n", "nested"),
        "digits.toml": ('controller = "bsc"\nscenario = "hover"\nseed = ' + "9" * 5000 + "\n",
                        "TOML"),
    }
    for name, (text, word) in cases.items():
        f = tmp_path / name
        f.write_text(text)
        for flag in ("--config", "--gains"):
            rc, err = _run_main(capsys, "run", "-c", "bsc", "-s", "hover", flag, str(f), "--json")
            assert word in _one_line_2(rc, err), (name, flag)
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00garbage")
    rc, err = _run_main(capsys, "run", "--config", str(f))
    assert "UTF-8" in _one_line_2(rc, err)


def test_overflowing_values_are_refused(tmp_path, capsys):
    for argv, word in [
        (["--duration", "1e308", "--dt", "1e-308"], "duration"),
        (["--seed", str(2**64)], "seed"),
        (["--seed", "-1"], "seed"),
        (["--seed", "1" * 10_000], "seed"),
        (["--disturbance-scale", "1e400"], "disturbance-scale"),
    ]:
        rc, err = _run_main(capsys, "run", "-c", "bsc", "-s", "hover", *argv, "--json")
        assert word in _one_line_2(rc, err), argv
    f = tmp_path / "run.toml"
    for text, word in [
        ('controller = "bsc"\nscenario = "hover"\ncontrol_period = 1e300\n', "control_period"),
        ('controller = "bsc"\nscenario = "hover"\ndt = 1e-308\nduration = 1e308\n', "duration"),
        ('controller = "bsc"\nscenario = "hover"\nseed = 18446744073709551616\n', "seed"),
        ('controller = "bsc"\nscenario = "hover"\n[params]\nm = 1e-320\n', "m"),
        ('controller = "bsc"\nscenario = "hover"\n[params]\nomega_max = 1e200\n', "omega_max"),
    ]:
        f.write_text(text)
        rc, err = _run_main(capsys, "run", "--config", str(f), "--json")
        assert word in _one_line_2(rc, err), text


def test_long_bad_values_are_quoted_short(capsys):
    rc, err = _run_main(capsys, "run", "-c", "x" * 100_000, "-s", "hover")
    line = _one_line_2(rc, err)
    assert "xxxx" in line and len(line) < 800


# -- output paths --------------------------------------------------------------------------

def test_save_and_out_paths_are_checked_before_simulating(tmp_path, capsys):
    (tmp_path / "dir.csv").mkdir()
    (tmp_path / "file").write_text("x")
    long = "a" * 300 + ".csv"
    for argv, word in [
        (["run", "-c", "bsc", "-s", "hover", "--save", str(tmp_path / "dir.csv")], "folder"),
        (["run", "-c", "bsc", "-s", "hover", "--save", str(tmp_path / long)], "longer"),
        (["run", "-c", "bsc", "-s", "hover", "--save", str(tmp_path / "no" / "x.csv")],
         "does not exist"),
        (["run", "-c", "bsc", "-s", "hover", "--save", str(tmp_path / "x.txt")], "suffix"),
        (["sweep", "--controllers", "bsc", "--out", str(tmp_path / "file")], "not a folder"),
        (["paper", "--quick", "--out", str(tmp_path / "file")], "not a folder"),
        (["tune", "-c", "pd", "--out", str(tmp_path / "file" / "sub")], "not a folder"),
        (["sweep", "--controllers", "bsc", "--out", str(tmp_path / ("b" * 300))], "longer"),
    ]:
        t0 = time.perf_counter()
        rc, err = _run_main(capsys, *argv)
        assert word in _one_line_2(rc, err), argv
        assert time.perf_counter() - t0 < 5, "refused before any simulation"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.csv", "file"]


def _read_only_folder(tmp_path):
    """A folder this process cannot write into (a read-only tmpfs when run as root)."""
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() != 0:
        ro.chmod(0o555)
        return ro, lambda: ro.chmod(0o755)
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(ro)],
                          capture_output=True)
    if proc.returncode != 0:
        pytest.skip(f"root cannot mount a read-only tmpfs here: {proc.stderr!r}")
    return ro, lambda: subprocess.run(["umount", str(ro)], check=True)


def test_read_only_out_is_refused_before_simulating(tmp_path, capsys):
    ro, undo = _read_only_folder(tmp_path)
    try:
        for argv in (["sweep", "--controllers", "bsc", "--out", str(ro / "s")],
                     ["paper", "--quick", "--out", str(ro)],
                     ["tune", "-c", "pd", "--out", str(ro / "t")],
                     ["run", "-c", "bsc", "-s", "hover", "--save", str(ro / "x.npz")],
                     ["animate", "hover", "-c", "bsc", "--out", str(ro / "x.gif")]):
            t0 = time.perf_counter()
            rc, err = _run_main(capsys, *argv)
            line = _one_line_2(rc, err)
            assert "read-only" in line or "not writable" in line, line
            assert time.perf_counter() - t0 < 5
    finally:
        undo()


def test_bad_and_unreachable_scheduler(tmp_path, capsys):
    for url in ("localhost", "tcp://host-without-port", "http://127.0.0.1:8786",
                "tcp://127.0.0.1:99999", "tcp://" + "a" * 300 + ":1", "tls://127.0.0.1:1",
                "tcp://127.0.0.1:8786?x=1", "tcp://user@127.0.0.1:8786"):
        rc, err = _run_main(capsys, "sweep", "--controllers", "bsc", "--duration", "1",
                            "--scheduler", url, "--out", str(tmp_path / "s"))
        assert "--scheduler" in _one_line_2(rc, err)
    assert not (tmp_path / "s").exists()
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.perf_counter()
    proc = _cli("sweep", "--controllers", "bsc", "--duration", "1", "--scheduler",
                f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "s"), timeout=90)
    assert "no Dask scheduler answered" in _one_line_2(proc)
    assert time.perf_counter() - t0 < 60  # bounded wait
    assert not any((tmp_path / "s").glob("*")) if (tmp_path / "s").exists() else True


def test_bench_runs_limit(capsys):
    for n in ("1000000000", "0"):
        rc, err = _run_main(capsys, "bench", "--runs", n)
        assert "runs" in _one_line_2(rc, err)


# -- animate ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def saved_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("anim")
    path = d / "run.npz"
    qb.simulate("bsc", "hover", duration=1.0).save(path)
    return path


def test_animate_bad_inputs_and_no_silent_overwrite(tmp_path, saved_run, capsys):
    out = tmp_path / "a.gif"
    (tmp_path / "folder.gif").mkdir()
    (tmp_path / "text.npz").write_text("not a zip")
    np.savez(tmp_path / "partial.npz", t=np.zeros(3))
    good = saved_run.read_bytes()
    (tmp_path / "cut.npz").write_bytes(good[: len(good) // 2])
    for argv, word in [
        ([str(saved_run), "--out", str(tmp_path / "missing" / "a.gif")], "does not exist"),
        ([str(saved_run), "--out", str(tmp_path / "folder.gif")], "folder"),
        ([str(tmp_path / "text.npz"), "--out", str(out)], "not a run saved"),
        ([str(tmp_path / "partial.npz"), "--out", str(out)], "not a run saved"),
        ([str(tmp_path / "cut.npz"), "--out", str(out)], "not a run saved"),
        ([str(tmp_path / "nope.npz"), "--out", str(out)], "does not exist"),
        ([str(saved_run), "--out", str(tmp_path / "a.png")], "suffix"),
    ]:
        rc, err = _run_main(capsys, "animate", *argv, "--frames", "3")
        assert word in _one_line_2(rc, err), argv
    assert not out.exists()
    out.write_bytes(b"my own animation")
    rc, err = _run_main(capsys, "animate", str(saved_run), "--out", str(out), "--frames", "3")
    assert "--force" in _one_line_2(rc, err)
    assert out.read_bytes() == b"my own animation"
    assert main(["animate", str(saved_run), "--out", str(out), "--frames", "3", "--force"]) == 0
    assert out.read_bytes()[:3] == b"GIF"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


# -- paper --tuned with a hand-written gains file ----------------------------------------

def test_paper_tuned_with_a_hand_written_gains_file(tmp_path, capsys):
    rc, err = _run_main(capsys, "paper", "--quick", "--tuned", str(tmp_path / "none"),
                        "--out", str(tmp_path / "r"))
    assert "not a folder" in _one_line_2(rc, err)
    rc, err = _run_main(capsys, "paper", "--quick", "--tuned", str(tmp_path),
                        "--out", str(tmp_path / "r"))
    assert "no gains.toml" in _one_line_2(rc, err)
    (tmp_path / "gains.toml").write_text("# mine\n")
    rc, err = _run_main(capsys, "paper", "--quick", "--tuned", str(tmp_path),
                        "--out", str(tmp_path / "r"))
    assert "no [gains.NAME]" in _one_line_2(rc, err)
    assert not (tmp_path / "r").exists()
    # a hand-written file (no [tuning] records) is accepted as it is; the full report with
    # it is built in test_safety.test_paper_one_writer_out_dot_and_force
    from quadbench.workflows import load_tuned

    (tmp_path / "gains.toml").write_text("[gains.bsc]\nk1_att = 25.0\n")
    tuned, tuning = load_tuned(str(tmp_path))
    assert tuning == {} and tuned["bsc"].k1_att == 25.0


# -- run --config with --dt (item 9) -------------------------------------------------------

def test_run_config_dt_keeps_the_control_period(tmp_path, capsys):
    f = tmp_path / "run.toml"
    f.write_text('controller = "bsc"\nscenario = "paper-ramp"\nduration = 3.0\n'
                 'disturbance_scale = 0.05\ncontrol_period = 0.002\n')
    assert main(["run", "--config", str(f), "--dt", "0.0005", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["config"]["ctrl_every"] == 4 and got["config"]["dt"] == 0.0005
    want = qb.simulate("bsc", "paper-ramp", duration=3.0, disturbance_scale=0.05, dt=0.0005,
                       ctrl_every=4, log_every=0)
    assert got["metrics"]["rmse_pos"] == want.metrics["rmse_pos"]
    rc, err = _run_main(capsys, "run", "--config", str(f), "--dt", "0.0015", "--json")
    line = _one_line_2(rc, err)
    assert "control_period" in line and "--dt" in line


# -- seeds (item 10) ------------------------------------------------------------------------

def test_seed_keys_are_distinct_and_fit_int64():
    from quadbench._jit.rng import check_seed, seed_key

    m = 2**31 - 1  # the old reduction mapped s and s + m onto one stream
    seeds = [0, 1, 2, m, m + 1, 2 * m, 2**32, 2**62, 2**63 - 1, 2**63, 2**63 + 1,
             2**64 - 2, 2**64 - 1, *range(3, 2000)]
    keys = [seed_key(s) for s in seeds]
    assert len(set(keys)) == len(keys)
    assert all(0 <= k < 2**63 for k in keys)
    assert seed_key(np.uint64(2**64 - 1)) == seed_key(2**64 - 1)
    for bad in (-1, 2**64, 1.0, True, "3", None):
        with pytest.raises(qb.QuadbenchError, match="seed"):
            check_seed(bad)


def test_distinct_seeds_give_distinct_noise_streams():
    from quadbench._jit.rng import rng_init, rng_uniform, seed_key

    m = 2**31 - 1
    streams = {}
    for s in (0, m, 2 * m, 2**63, 2**63 - 1, 2**64 - 1, 2**64 - 2):
        st = np.zeros(4, dtype=np.int64)
        rng_init(seed_key(s), st)
        streams[s] = tuple(rng_uniform(st) for _ in range(4))
        assert all(0.0 < u < 1.0 for u in streams[s])
    assert len(set(streams.values())) == len(streams)
    # and through the engine: the sensor noise differs seed by seed, and repeats per seed
    tv = {s: qb.simulate("bsc", "helix-noise", duration=1.0, seed=s, log_every=0)
          .metrics["tv_u2"] for s in (0, m, 2**63, 2**64 - 1)}
    assert len(set(tv.values())) == len(tv)
    again = qb.simulate("bsc", "helix-noise", duration=1.0, seed=2**64 - 1, log_every=0)
    assert again.metrics["tv_u2"] == tv[2**64 - 1]
    assert again.config["seed"] == 2**64 - 1


def test_seed_flags(capsys, tmp_path):
    rc, err = _run_main(capsys, "sweep", "--controllers", "bsc", "--seeds", "0",
                        "--out", str(tmp_path / "s"))
    assert "seeds" in _one_line_2(rc, err)
    rc, err = _run_main(capsys, "tune", "-c", "pd", "--seed", str(2**64), "--out",
                        str(tmp_path / "t"))
    assert "seed" in _one_line_2(rc, err)
    assert not any(tmp_path.iterdir())


# -- library API (item 11) -------------------------------------------------------------------

_P = qb.QuadParams.paper()

_BAD_SIMULATE = [
    ({"x0": np.zeros((3, 4))}, "x0"),
    ({"x0": "abc"}, "x0"),
    ({"x0": [0.0] * 11}, "x0"),
    ({"noise_std": [0.1] * 4}, "noise_std"),
    ({"rotor_effectiveness": (1, 1, 1)}, "rotor_effectiveness"),
    ({"disturbances": 5}, "disturbances"),
    ({"disturbances": ConstantForce()}, "disturbances"),
    ({"disturbances": [ConstantForce(), 3]}, "disturbances"),
    ({"trajectory": "helix"}, "trajectory"),
    ({"params": {"m": 1.0}}, "params"),
    ({"ctrl_params": 3}, "ctrl_params"),
    ({"gains": {1: 2.0}}, "gains"),
    ({"gains": "fast"}, "gains"),
    ({"gains": {"k1_att": "fast"}}, "k1_att"),
    ({"seed": -1}, "seed"),
    ({"seed": 2**64}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"seed": True}, "seed"),
    ({"dt": "0.001"}, "dt"),
    ({"dt": [0.001]}, "dt"),
    ({"duration": 10**400}, "duration"),
    ({"duration": 1e308, "dt": 1e-308}, "duration"),
    ({"ctrl_every": 1.0}, "ctrl_every"),
    ({"ctrl_every": 10**30}, "ctrl_every"),
    ({"log_every": -1}, "log_every"),
    ({"collapse_radius": "2"}, "collapse_radius"),
    ({"collapse_grace": -1.0}, "collapse_grace"),
    ({"rotor_reaction": "yes"}, "rotor_reaction"),
    ({"plant": ["paper"]}, "plant"),
    ({"actuators": None}, "actuators"),
    ({"disturbance_scale": "1"}, "disturbance_scale"),
    ({"disturbance_scale": math.nan}, "disturbance_scale"),
    ({"bogus": 1}, "bogus"),
]


@pytest.mark.parametrize(("kw", "name"), _BAD_SIMULATE)
def test_simulate_names_the_bad_argument(kw, name):
    with pytest.raises(qb.QuadbenchError, match=name):
        qb.simulate("bsc", "hover", **{"duration": 0.1, **kw})
    from quadbench.sim import check_run, prepare

    if name != "log_every":
        with pytest.raises(qb.QuadbenchError, match=name):
            prepare("bsc", "hover", **{"duration": 0.1, **kw})
        with pytest.raises(qb.QuadbenchError, match=name):
            check_run("bsc", "hover", **{"duration": 0.1, **kw})


@pytest.mark.parametrize(("call", "name"), [
    (lambda: qb.simulate(123, "hover"), "controller"),
    (lambda: qb.simulate(["bsc"], "hover"), "controller"),
    (lambda: qb.simulate("bsc", 5), "scenario"),
    (lambda: qb.mix([1.0, 2.0, 3.0], _P), "u"),
    (lambda: qb.mix(np.zeros((2, 2)), _P), "u"),
    (lambda: qb.mix([1.0, 2.0, 3.0, math.inf], _P), "u"),
    (lambda: qb.mix([1.0] * 4, "paper"), "params"),
    (lambda: qb.unmix([1.0] * 5, _P), "omega_sq"),
    (lambda: qb.unmix(["a"] * 4, _P), "omega_sq"),
    (lambda: qb.paper_dynamics(np.zeros((3, 4)), [0.0] * 4, _P), "x"),
    (lambda: qb.paper_dynamics(np.zeros(12), [0.0] * 4, _P, omega_r="fast"), "omega_r"),
    (lambda: qb.paper_dynamics(np.zeros(12), [0.0] * 4, None), "params"),
    (lambda: qb.paper_dynamics(np.zeros(12), [0.0] * 4, _P, force=(1.0, 2.0)), "force"),
    (lambda: qb.full_dynamics(np.zeros(12), [0.0] * 4, _P), "s"),
    (lambda: qb.full_dynamics(np.zeros(17), [0.0] * 3, _P), "omega_cmd"),
    (lambda: qb.full_dynamics(np.zeros(17), [0.0] * 4, _P, torque=[0.0]), "torque"),
    (lambda: qb.full_dynamics(np.zeros(17), [0.0] * 4, _P, rotor_reaction=1), "rotor_reaction"),
    (lambda: qb.full_dynamics(np.zeros(17), [0.0] * 4, {}), "params"),
    (lambda: replace(_P, m=True), "QuadParams.m"),
    (lambda: replace(_P, m=10**400), "QuadParams.m"),
    (lambda: replace(_P, m=1e-320), "QuadParams.m"),
    (lambda: replace(_P, Ixx="1"), "QuadParams.Ixx"),
    (lambda: replace(_P, omega_max=1e200), "QuadParams.omega_max"),
    (lambda: Helix(radius="a"), "Helix.radius"),
    (lambda: Helix(radius=-1.0), "Helix.radius"),
    (lambda: Circle(omega=math.inf), "Circle.omega"),
    (lambda: Step(start_point=(1.0, 2.0)), "Step.start_point"),
    (lambda: Step(end_point="abc"), "Step.end_point"),
    (lambda: Waypoints(points=[[0, 0, 0], [1, "x", 1]], times=[0, 1]), "Waypoints.points"),
    (lambda: Waypoints(points=[[0, 0, i] for i in range(600)], times=list(range(600))),
     "Waypoints.points"),
    (lambda: trajectory("nope"), "trajectory"),
    (lambda: trajectory(["helix"]), "trajectory"),
    (lambda: trajectory("helix", radius="big"), "radius"),
    (lambda: PaperRamp(rate=-1.0), "PaperRamp.rate"),
    (lambda: Sinusoid(force=(1.0, 2.0)), "Sinusoid.force"),
    (lambda: ConstantForce(force="abc"), "ConstantForce.force"),
    (lambda: DrydenWind(airspeed=0.0), "DrydenWind.airspeed"),
    (lambda: DrydenWind(seed=-1), "DrydenWind.seed"),
    (lambda: DrydenWind(sigma=(1.0, -1.0, 0.0)), "DrydenWind.sigma"),
])
def test_public_functions_name_the_bad_argument(call, name):
    with pytest.raises(qb.QuadbenchError, match=name.replace(".", r"\.")):
        call()


def test_numpy_numbers_are_numbers():
    p = replace(_P, m=np.int64(1), Ixx=np.float32(2.5e-4), l=np.int32(1))
    assert p.m == 1.0 and isinstance(p.m, float) and isinstance(p.l, float)
    assert Helix(radius=np.int64(3)).radius == 3.0
    res = qb.simulate("bsc", "hover", duration=np.int64(1), dt=np.float64(1e-3),
                      seed=np.uint64(2**64 - 1), ctrl_every=np.int64(2), log_every=0)
    assert res.status is qb.ExitStatus.OK


def test_public_modules_export_no_unchecked_kernels():
    """Compiled kernels read arrays without bounds checks: none is public here."""
    import importlib

    from numba.core.registry import CPUDispatcher

    for name in ("quadbench.dynamics", "quadbench.dynamics.mixer", "quadbench.dynamics.paper",
                 "quadbench.dynamics.rigid_body", "quadbench._jit.rng", "quadbench.trajectories",
                 "quadbench.disturbances", "quadbench.params", "quadbench.simulate"):
        mod = importlib.import_module(name)
        for attr in mod.__all__:
            assert not isinstance(getattr(mod, attr), CPUDispatcher), f"{name}.{attr}"
    assert not any(isinstance(getattr(qb, a), CPUDispatcher) for a in qb.__all__)


# -- memory estimates (item 4) -------------------------------------------------------------

def test_work_that_cannot_fit_is_refused_in_under_a_second(tmp_path, capsys):
    from quadbench.store.resources import physical_memory

    qb.simulate("bsc", "hover", duration=0.01)  # warm imports: time only the refusal
    grid = "\n".join(f"{k} = {[i / 100 for i in range(100)]}" for k in (
        "disturbance_scale", "mass_error", "inertia_error", "kf_error", "initial_offset",
        "wind_scale", "noise_scale"))
    f = tmp_path / "huge.toml"
    f.write_text(f'controllers = ["bsc"]\nscenarios = ["hover"]\n[grid]\n{grid}\n')
    cases = [
        # the longest run (5e7 steps) logged in full, with a sampled wind table: > 40 GB
        ["run", "-c", "bsc", "-s", "lemniscate-dryden", "--plant", "full", "--duration", "5000",
         "--dt", "1e-4", "--save", str(tmp_path / "x.npz")],
        ["sweep", "--controllers", "bsc", "--seeds", str(10**14), "--out", str(tmp_path / "a")],
        ["sweep", str(f), "--out", str(tmp_path / "b")],
    ]
    for argv in cases:
        t0 = time.perf_counter()
        rc, err = _run_main(capsys, *argv)
        elapsed = time.perf_counter() - t0
        line = _one_line_2(rc, err)
        assert "memory" in line and "this machine has" in line and "shrink" in line, line
        assert elapsed < 1.0, (argv, elapsed)
    assert physical_memory() > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["huge.toml"]
    with pytest.raises(qb.QuadbenchError, match="memory"):
        qb.simulate("bsc", "lemniscate-dryden", plant="full", duration=5000.0, dt=1e-4,
                    log_every=1)


class _OwnHelix(Helix):
    """A user's trajectory class: no kernel program, so it is sampled into a table."""

    def _position_derivatives(self, t):
        out = np.zeros((5, t.size, 3))
        out[0, :, 0] = self.radius * np.sin(self.omega * t)
        out[0, :, 1] = self.radius * np.cos(self.omega * t)
        return out


def test_the_estimate_covers_what_a_run_allocates():
    from quadbench.sim import prepare, run_memory

    # built-in trajectories and deterministic disturbances are kernel programs: no tables
    s = prepare("bsc", "paper-ramp", duration=10.0)
    assert s.ref_table.size == 0 and s.dtable.size == 0
    assert run_memory(s.n_steps, ref_table=False, dist_table=False) == {}
    # a user's trajectory and stochastic wind are sampled into tables: the estimate covers them
    s = prepare("bsc", "paper-ramp", duration=10.0, trajectory=_OwnHelix(),
                disturbances=(DrydenWind(),))
    allocated = s.ref_table.nbytes + s.dtable.nbytes
    tables = run_memory(s.n_steps, s.ctrl_every)
    assert s.ref_table.size and s.dtable.size
    assert allocated <= sum(tables.values()) <= 4 * allocated
    assert run_memory(s.n_steps, 1, 1)["log"] > 0 and "log" not in tables


# -- a quick sample of the fuzz harness's value class (tests/fuzz_cli.py runs the rest) ----

_JUNK = st.one_of(
    st.sampled_from(["0", "-1", "1e308", "1e-308", "5e-324", "1e400", "nan", "inf", "", "abc",
                     "1,2", str(2**64), str(2**63), "9" * 400, "0x10", "\u0661", "--", "1_0"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(2**70), max_value=2**70).map(str),
    st.text(max_size=30))


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(dt=_JUNK, seed=_JUNK, scale=_JUNK, runs=_JUNK)
def test_junk_values_are_one_line_or_run(capsys, dt, seed, scale, runs):
    argv = ["run", "-c", "bsc", "-s", "hover", "--duration", "0.05", "--json",
            f"--dt={dt}", f"--seed={seed}", f"--disturbance-scale={scale}"]
    rc = main(argv)
    err = capsys.readouterr().err
    if rc == 0:
        assert err == ""
    else:
        _one_line_2(rc, err)
    try:
        small = 0 < int(runs) <= 10**6
    except ValueError:
        small = False
    if not small:  # a real benchmark is not what is checked here
        rc = main(["bench", f"--runs={runs}"])
        _one_line_2(rc, capsys.readouterr().err)
