"""Issue 7: experiment files, bad input, kill -9 during paper, determinism, escaping."""

import html
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

from hypothesis import event, given, settings
from hypothesis import strategies as st

import quadbench as qb
from quadbench.files.config import ConfigError, RunConfig, SweepFile, TuneFile, parse_config
from quadbench.scenarios import scenarios

_RUN_KEYS = ["controller", "scenario", "duration", "dt", "control_period", "disturbance_scale",
             "actuators", "plant", "seed", "x0", "collapse_radius", "gains", "params", "bogus"]
_bad = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, True, "1.0",
                                  None, [1.0]]), st.text(max_size=4))
_scalars = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-3, 5),
                     st.booleans(), st.text(max_size=5))


def _either(good):
    """Mostly valid values, a bad one in about 1 of 8: both sides of every check get run."""
    return st.integers(0, 7).flatmap(lambda i: _bad if i == 0 else good)


_RUN_VALUES = {
    "controller": _either(st.sampled_from(["bsc", "pd", "smc", "lqr", "se3", "dobsc"])),
    "scenario": _either(st.sampled_from(["hover", "paper-ramp", "hover-gust", "helix-noise"])),
    "duration": _either(st.floats(0.01, 0.3)),
    "dt": _either(st.sampled_from([5e-4, 1e-3, 2e-3])),
    "control_period": _either(st.sampled_from([1e-3, 2e-3, 1.5e-3, 4e-3])),
    "disturbance_scale": _either(st.floats(0, 2)),
    "actuators": _either(st.sampled_from(["ideal", "physical", "real"])),
    "plant": _either(st.sampled_from(["paper", "full", "toy"])),
    "seed": _either(st.integers(0, 10 ** 6)),
    "x0": _either(st.lists(st.floats(-1, 1), min_size=11, max_size=13)),
    "collapse_radius": _either(st.floats(0.1, 5)),
    "gains": _either(st.dictionaries(st.sampled_from(["k1_att", "kp_att", "lam_att", "bad"]),
                                     st.one_of(st.floats(0.5, 50), _scalars), max_size=2)),
    "params": _either(st.dictionaries(st.sampled_from(["m", "preset", "Ixx", "omega_min", "mass"]),
                                      st.one_of(st.floats(0.05, 5), st.sampled_from(
                                          ["paper", "os4", "crazyflie", "big"]), _scalars),
                                      max_size=2)),
    "bogus": _scalars,
}
_values = st.one_of(_scalars, st.lists(st.floats(-2, 2), max_size=3),
                    st.dictionaries(st.sampled_from(["k1_att", "m", "w_ise", "x"]), _scalars,
                                    max_size=2))


def _key_of(msg: str) -> str:
    """The key an error message names: ``f.toml: KEY: ...`` or ``unknown/missing key 'KEY'``."""
    body = msg.removeprefix("f.toml: ")
    for marker in ("unknown key '", "missing key '"):
        if body.startswith(marker):
            return body[len(marker):].split("'")[0]
    return body.split(":")[0].split(" ")[0]


def _check_rejection(exc: ConfigError, doc: dict, keys: list[str]) -> None:
    key = _key_of(str(exc))
    top = key.split(".")[0]
    assert top in keys and (top in doc or "missing" in str(exc)), str(exc)
    event(f"rejected: {key.split('.')[0]}")


def _outcome(doc, model):
    """Parse ``doc``; return the model or the ConfigError (anything else fails the test)."""
    try:
        return parse_config(doc, model, "f.toml")
    except ConfigError as exc:
        msg = str(exc)
        assert msg.startswith("f.toml: ") and "\n" not in msg
        return exc


@settings(max_examples=400, deadline=None)
@given(doc=st.fixed_dictionaries(
    {k: _RUN_VALUES[k] for k in ("controller", "scenario")},
    optional={k: v for k, v in _RUN_VALUES.items() if k not in ("controller", "scenario")}))
def test_run_files_either_run_or_are_rejected_naming_the_key(doc):
    out = _outcome(doc, RunConfig)
    if isinstance(out, ConfigError):
        _check_rejection(out, doc, _RUN_KEYS)
        return
    kw = out.overrides()
    kw["duration"] = min(kw.get("duration", 0.3), 0.3)  # bounded time per example
    try:
        res = qb.simulate(out.controller, out.scenario, log_every=0, **kw)
    except qb.QuadbenchError as exc:  # valid file, but the combination is not (documented)
        event("rejected at run")
        assert "\n" not in str(exc)
        return
    event(f"ran: {res.status}")
    # the run reached its end, or stopped at the time it reports
    end = res.collapse_time if res.status.failed else res.config["duration"]
    assert res.metrics["t_end"] == end


_SWEEP_KEYS = ["name", "controllers", "scenarios", "seeds", "duration", "dt", "plant",
               "actuators", "chunk_size", "grid", "mode", "samples", "sample_seed", "bogus"]


_SWEEP_VALUES = {
    "name": _either(st.text(max_size=8)),
    "controllers": _either(st.lists(st.sampled_from(["bsc", "pd", "smc", "nope"]), min_size=1,
                                    max_size=2)),
    "scenarios": _either(st.lists(st.sampled_from(["hover", "paper-ramp", "hover-gust", "nope"]),
                                  min_size=1, max_size=2)),
    "seeds": _either(st.integers(1, 5)), "duration": _either(st.floats(0.1, 5)),
    "dt": _either(st.sampled_from([1e-3, 2e-3])), "plant": _either(st.sampled_from(["paper"])),
    "actuators": _either(st.sampled_from(["ideal", "physical"])),
    "chunk_size": _either(st.integers(1, 100)), "mode": _either(st.sampled_from(["grid"])),
    "samples": _either(st.integers(0, 5)), "sample_seed": _either(st.integers(0, 5)),
    "grid": _either(st.dictionaries(
        st.sampled_from(["mass_error", "disturbance_scale", "initial_offset", "mass"]),
        st.one_of(st.floats(-0.5, 0.5), st.lists(st.floats(-1.5, 2), min_size=1, max_size=3)),
        max_size=2)),
    "bogus": _scalars,
}


@settings(max_examples=300, deadline=None)
@given(doc=st.fixed_dictionaries(
    {k: _SWEEP_VALUES[k] for k in ("controllers", "scenarios")},
    optional={k: v for k, v in _SWEEP_VALUES.items() if k not in ("controllers", "scenarios")}))
def test_sweep_files_are_valid_or_rejected_naming_the_key(doc):
    out = _outcome(doc, SweepFile)
    if isinstance(out, ConfigError):
        _check_rejection(out, doc, _SWEEP_KEYS)
    else:
        event("valid")
        assert out.seeds >= 1 and out.chunk_size >= 1


_TUNE_KEYS = ["controllers", "scenarios", "trials", "sampler", "seed", "setting",
              "separation", "duration", "jobs", "storage", "objective", "bogus"]


_TUNE_VALUES = {
    "controllers": _either(st.one_of(st.just("all"), st.lists(
        st.sampled_from(["bsc", "pd", "nope"]), max_size=2))),
    "scenarios": _either(st.lists(st.sampled_from(["paper-ramp:0.05", "hover", "nope", "hover:x"]),
                                  max_size=2)),
    "trials": _either(st.integers(0, 100)), "sampler": _either(st.sampled_from(["tpe", "cmaes"])),
    "seed": _either(st.integers(0, 9)), "setting": _either(st.sampled_from(["ideal", "physical"])),
    "separation": _either(st.floats(0.5, 10)), "duration": _either(st.floats(0.1, 50)),
    "jobs": _either(st.integers(1, 4)), "storage": _either(st.just("sqlite:///x.db")),
    "objective": _either(st.dictionaries(st.sampled_from(["w_ise", "w_effort", "w"]),
                                         st.one_of(st.floats(0, 5), _scalars), max_size=2)),
    "bogus": _scalars,
}


@settings(max_examples=300, deadline=None)
@given(doc=st.fixed_dictionaries(
    {"controllers": _TUNE_VALUES["controllers"]},
    optional={k: v for k, v in _TUNE_VALUES.items() if k != "controllers"}))
def test_tune_files_are_valid_or_rejected_naming_the_key(doc):
    out = _outcome(doc, TuneFile)
    if isinstance(out, ConfigError):
        _check_rejection(out, doc, _TUNE_KEYS)
    else:
        event("valid")
        assert out.trials >= 1 and out.names()


@settings(max_examples=150, deadline=None)
@given(x0=st.lists(st.floats(-50, 50), min_size=12, max_size=12),
       poison=st.one_of(st.none(), st.tuples(st.integers(0, 11),
                                             st.sampled_from([math.nan, math.inf, -math.inf]))),
       ctrl=st.sampled_from(qb.controllers()))
def test_initial_states_are_rejected_or_end_with_a_status(x0, poison, ctrl):
    if poison is not None:
        x0[poison[0]] = poison[1]
    try:
        res = qb.simulate(ctrl, "hover", x0=x0, duration=0.2, log_every=0)
    except qb.QuadbenchError as exc:
        event("rejected")
        assert "x0" in str(exc) and not all(math.isfinite(v) for v in x0)
        return
    event(f"ran: {res.status}")
    assert all(math.isfinite(v) for v in x0)
    # the run reached its end, or stopped at the time it reports
    end = res.collapse_time if res.status.failed else res.config["duration"]
    assert res.metrics["t_end"] == end


def test_huge_gains_end_as_diverged_not_as_an_exception():
    x0 = [0.1] + [0.0] * 5 + [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # 0.1 rad roll at the hover point
    res = qb.simulate("bsc", "hover", gains={"k1_att": 1e200, "k2_att": 1e200}, duration=1.0,
                      x0=x0, log_every=0)
    assert res.status in (qb.ExitStatus.DIVERGED, qb.ExitStatus.COLLAPSED)


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "quadbench", *args], capture_output=True,
                          text=True, timeout=600, **kw)


def test_run_config_file_matches_flags_and_bad_files_exit_2(tmp_path):
    f = tmp_path / "run.toml"
    f.write_text('controller = "bsc"\nscenario = "paper-ramp"\nduration = 12.0\n'
                 'disturbance_scale = 0.05\ncontrol_period = 0.002\n'
                 '[gains]\nk1_xy = 4.0\n[params]\npreset = "paper"\nm = 0.22\n')
    got = json.loads(_cli("run", "--config", str(f), "--json").stdout)
    want = qb.simulate("bsc", "paper-ramp", duration=12.0, disturbance_scale=0.05, ctrl_every=2,
                       gains={"k1_xy": 4.0}, params=replace(qb.QuadParams.paper(), m=0.22),
                       log_every=0)
    assert got["metrics"]["rmse_pos"] == want.metrics["rmse_pos"]
    for text, key in [('controller = "bsc"\nscenario = "hover"\ndt = 0.0\n', "dt"),
                      ('controller = "bsc"\nscenario = "hover"\nduration = -1\n', "duration"),
                      ('controller = "bsc"\nscenario = "hover"\ncontrol_period = 0.0015\n',
                       "control_period"),
                      ('controller = "bsc"\nscenario = "hover"\n[gains]\nk1_att = -3.0\n',
                       "gains.k1_att"),
                      ('controller = "bsc"\nscenario = "hover"\nduration = inf\n', "duration"),
                      ('controller = "bsc"\nscenario = "hover"\nspeed = 1\n', "speed"),
                      ('controller = "bsc"\nscenario = "hover"\nseed = "1"\n', "seed")]:
        f.write_text(text)
        proc = _cli("run", "--config", str(f), "--json")
        assert proc.returncode == 2, text
        assert key in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
        assert "Traceback" not in proc.stderr and proc.stdout == ""


def _staged(out: Path) -> list[Path]:
    # the report is built in a scratch folder inside --out, then moved into place
    return [p for p in [out / "_quadbench-partial"] if p.is_dir()]


def test_kill_9_during_paper_leaves_nothing_that_looks_complete(tmp_path):
    ref = tmp_path / "ref"
    assert _cli("paper", "--quick", "--out", str(ref)).returncode == 0
    out = tmp_path / "report"
    proc = subprocess.Popen([sys.executable, "-m", "quadbench", "paper", "--quick", "--out",
                             str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    # the staging folder is created once the simulations are done and writing starts
    while time.time() < deadline and not any(p.glob("figures/*.png") for p in _staged(out)):
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "report.html").exists(), "a killed run must not publish a report"
    assert _cli("paper", "--quick", "--out", str(out)).returncode == 0  # no --force needed
    assert not _staged(out)
    assert (out / "metrics.csv").read_bytes() == (ref / "metrics.csv").read_bytes()
    a = json.loads((out / "metrics.json").read_text())
    b = json.loads((ref / "metrics.json").read_text())
    for key in ("seconds", "provenance"):  # when and by which command: differ by design
        a.pop(key)
        b.pop(key)
    assert a == b


def test_paper_refuses_to_overwrite_without_force(tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    (out / "report.html").write_text("my own report")  # not quadbench's: never replaced
    proc = _cli("paper", "--quick", "--out", str(out), "--force")
    assert proc.returncode == 2 and "did not write" in proc.stderr
    (out / "report.html").unlink()
    assert _cli("paper", "--quick", "--out", str(out)).returncode == 0  # next to mine.txt
    proc = _cli("paper", "--quick", "--out", str(out))
    assert proc.returncode == 2 and "--force" in proc.stderr
    assert _cli("paper", "--quick", "--out", str(out), "--force").returncode == 0
    assert (out / "mine.txt").read_text() == "keep me"


def test_note_and_scenario_names_are_escaped(tmp_path):
    from quadbench.report.sweep_html import write_sweep_summary

    evil = "<script>alert('x')</script>"
    out = tmp_path / "r"
    assert _cli("paper", "--quick", "--out", str(out), "--note", evil).returncode == 0
    page = (out / "report.html").read_text()
    assert evil not in page and html.escape(evil) in page
    row = {"run_id": 0, "scenario": evil, "controller": "bsc", "seed": 0, "status": "ok",
           "disturbance_scale": 0.0, "mass_error": 0.0, "inertia_error": 0.0, "kf_error": 0.0,
           "initial_offset": 0.0, "wind_scale": 1.0, "noise_scale": 1.0, "rmse_pos": 0.1,
           "collapse_time": None, "sweep": evil}
    path = tmp_path / "summary.html"
    write_sweep_summary([row, {**row, "run_id": 1, "status": "collapsed"}], path)
    page = path.read_text()
    assert evil not in page and html.escape(evil) in page


def _all_metrics() -> dict[str, list[float]]:
    return {f"{c}/{s}": list(qb.simulate(c, s, log_every=0).metrics.values())
            for c in qb.controllers() for s in scenarios()}


def test_every_controller_and_scenario_is_bit_identical_across_runs_and_processes():
    first = _all_metrics()
    again = _all_metrics()
    assert json.dumps(first) == json.dumps(again)
    code = ("import json, quadbench as qb\n"
            "from quadbench.scenarios import scenarios\n"
            "print(json.dumps({f'{c}/{s}': list(qb.simulate(c, s, log_every=0).metrics.values())"
            " for c in qb.controllers() for s in scenarios()}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600, check=True)
    other = json.loads(proc.stdout)
    assert other.keys() == first.keys()
    for k in first:  # repr-exact floats (NaN for undefined metrics compares as a string)
        assert json.dumps(other[k]) == json.dumps(first[k]), k


def test_atomic_outputs_get_the_usual_permissions(tmp_path):
    """Temporary files are created private (0600); what is published follows the umask."""
    from quadbench.files.outdir import OutputDir
    from quadbench.store.atomic import atomic_write_text

    mask = os.umask(0)
    os.umask(mask)
    with OutputDir(tmp_path / "out", "paper") as od:
        staged = od.scratch("partial")
        atomic_write_text(staged / "a.txt", "x")
        od.publish(staged, last="a.txt")
    assert (tmp_path / "out").stat().st_mode & 0o777 == 0o777 & ~mask
    assert (tmp_path / "out" / "a.txt").stat().st_mode & 0o777 == 0o666 & ~mask
