"""Issue 6: fair gain tuning, resumable studies, gains files, the fair-comparison report."""

import html
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import quadbench as qb
from quadbench.control.registry import controller_spec
from quadbench.experiments.tune import (
    CONSTRAINT_PENALTY,
    TuneObjective,
    TuneSpec,
    evaluate,
    parse_scenarios,
    tune,
)
from quadbench.files.gainsfile import GainsFile, dumps_gains, load_gains, parse_gains, save_gains
from studydb import count_trials


@pytest.mark.parametrize("controller", ["pd", "bsc", "smc"])
def test_40_trials_lower_the_objective_below_the_defaults(controller):
    spec = TuneSpec(controller, trials=40, seed=0)
    r = tune(spec, None)
    assert r.trials == 40
    assert r.default_gains == controller_spec(controller).default_gains()
    assert r.best_objective < 0.9 * r.default_objective
    # the reported best is reproducible and respects the search space and the cascade rule
    assert evaluate(spec, r.best_gains) == r.best_objective
    for k, (lo, hi) in r.best_gains.search_space().items():
        assert lo <= getattr(r.best_gains, k) <= hi
    att, pos = r.best_gains.bandwidths()
    assert att >= spec.separation * pos


def test_objective_penalises_a_collapse_of_the_paper_ramp():
    # the objective's terms and its penalty are checked by hand, on runs whose errors are
    # known in closed form, in test_logic_edges.py; here: the penalty of a real collapse
    w = TuneObjective(collapse_penalty=50.0)
    t = 20.0 * math.pi
    crash = qb.simulate("pd", "paper-ramp", disturbance_scale=1.0, log_every=0)
    assert crash.status.failed and 10.0 < crash.collapse_time < 20.0
    tracking = TuneObjective(collapse_penalty=0.0).of_run(crash, t)
    assert w.of_run(crash, t) == pytest.approx(tracking + 50.0 * (2 - crash.collapse_time / t),
                                               rel=1e-12)


def test_cascade_rule_scores_a_penalty_without_simulating():
    spec = TuneSpec("bsc")
    slow_attitude = controller_spec("bsc").default_gains().with_values(k1_att=5.0, k2_att=5.0)
    assert evaluate(spec, slow_attitude) >= CONSTRAINT_PENALTY


def test_scenario_set_parsing():
    assert parse_scenarios("paper-nominal, paper-ramp:0.05") == (
        ("paper-nominal", 1.0), ("paper-ramp", 0.05))
    with pytest.raises(qb.QuadbenchError, match="nope"):
        parse_scenarios("nope")
    with pytest.raises(qb.QuadbenchError, match="scale"):
        parse_scenarios("paper-ramp:x")


def _tune_cmd(out: Path, trials: int) -> list[str]:
    return [sys.executable, "-m", "quadbench", "tune", "-c", "pd", "--trials", str(trials),
            "--duration", "10", "--out", str(out)]


def test_kill_9_then_resume_continues_the_stored_study(tmp_path):
    out = tmp_path / "t"
    db = out / "study.db"
    proc = subprocess.Popen(_tune_cmd(out, 80), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and count_trials(db, "COMPLETE") < 5 and proc.poll() is None:
        time.sleep(0.02)
    assert proc.poll() is None, f"tune ended early with exit status {proc.returncode}"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = count_trials(db, "COMPLETE")
    assert 5 <= before < 80, "the kill must land midway"
    assert not (out / "gains.toml").exists()  # nothing that looks finished
    subprocess.run(_tune_cmd(out, 80), check=True, capture_output=True, timeout=600)
    assert count_trials(db, "COMPLETE") == 80  # the stored trials count: 80 in all, not 80 more
    gf = load_gains(out / "gains.toml")
    assert gf.tuning["pd"]["trials"] == 80
    # a rerun with the budget reached adds nothing
    subprocess.run(_tune_cmd(out, 80), check=True, capture_output=True, timeout=600)
    assert count_trials(db, "COMPLETE") == 80
    # and the resumed study is the uninterrupted one: same trials, same best gains
    ref = tmp_path / "ref"
    subprocess.run(_tune_cmd(ref, 80), check=True, capture_output=True, timeout=600)
    assert _complete_params(db) == _complete_params(ref / "study.db")
    assert load_gains(ref / "gains.toml").gains == gf.gains


def _complete_params(db: Path) -> list[tuple]:
    import optuna

    study = optuna.load_study(study_name="pd", storage=f"sqlite:///{db}")
    done = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    return [(t.params, t.value) for t in sorted(done, key=lambda t: t.number)]


def test_gains_file_round_trip(tmp_path):
    g = controller_spec("bsc").default_gains().with_values(k1_att=23.456789012345678, k2_z=0.1)
    h = controller_spec("smc").default_gains().with_values(k_att=1e-5)
    gf = GainsFile({"bsc": g, "smc": h}, {"bsc": {"objective": 0.125, "trials": 40,
                                                  "scenarios": ["a:1.0", "b:0.05"]}})
    path = tmp_path / "gains.toml"
    save_gains(path, gf)
    back = load_gains(path)
    assert back.gains["bsc"].as_dict() == g.as_dict()  # exact, not approximate
    assert back.gains["smc"].as_dict() == h.as_dict()
    assert back.tuning == gf.tuning
    assert dumps_gains(back) == dumps_gains(gf)
    # a partial table keeps the other defaults
    part = parse_gains({"gains": {"pd": {"kp_att": 900}}})
    assert part.gains["pd"].kp_att == 900.0 and part.gains["pd"].kd_att == 40.0


@pytest.mark.parametrize(("text", "key"), [
    ("[gains.bsc]\nk1_att = -1.0\n", "gains.bsc.k1_att"),
    ("[gains.bsc]\nk9 = 1.0\n", "gains.bsc.k9"),
    ("[gains.bsc]\nk1_att = \"fast\"\n", "gains.bsc.k1_att"),
    ("[gains.nope]\nk1 = 1.0\n", "gains.nope"),
    ("[gainz.bsc]\nk1_att = 1.0\n", "gainz"),
    ("[gains.bsc]\nk1_att = nan\n", "gains.bsc.k1_att"),
    ("[gains.bsc\nk1_att = 1.0\n", "not valid TOML"),
])
def test_malformed_gains_file_exits_2_naming_the_key(tmp_path, text, key):
    f = tmp_path / "g.toml"
    f.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "quadbench", "run", "-c", "bsc", "-s", "hover",
                           "--gains", str(f), "--json"], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 2
    assert key in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert proc.stdout == ""


def test_run_and_sweep_use_the_gains_file(tmp_path):
    import json

    from quadbench.experiments.summary import load_rows

    f = tmp_path / "g.toml"
    save_gains(f, GainsFile({"bsc": controller_spec("bsc").default_gains().with_values(
        k1_xy=6.0, k2_xy=6.0)}))
    base = [sys.executable, "-m", "quadbench", "run", "-c", "bsc", "-s", "paper-nominal",
            "--duration", "10", "--json"]
    d = json.loads(subprocess.run(base, check=True, capture_output=True, text=True).stdout)
    t = json.loads(subprocess.run([*base, "--gains", str(f)], check=True, capture_output=True,
                                  text=True).stdout)
    direct = qb.simulate("bsc", "paper-nominal", duration=10.0, log_every=0,
                         gains={"k1_xy": 6.0, "k2_xy": 6.0})
    assert t["metrics"]["rmse_pos"] == pytest.approx(direct.metrics["rmse_pos"], rel=1e-12)
    assert t["metrics"]["rmse_pos"] != d["metrics"]["rmse_pos"]
    sweep = [sys.executable, "-m", "quadbench", "sweep", "--controllers", "bsc",
             "--scenarios", "paper-nominal", "--duration", "10"]
    subprocess.run([*sweep, "--out", str(tmp_path / "a")], check=True, capture_output=True)
    subprocess.run([*sweep, "--gains", str(f), "--out", str(tmp_path / "b")], check=True,
                   capture_output=True)
    ra, rb = load_rows(tmp_path / "a"), load_rows(tmp_path / "b")
    assert rb[0]["rmse_pos"] == pytest.approx(direct.metrics["rmse_pos"], rel=1e-12)
    assert ra[0]["config_hash"] != rb[0]["config_hash"]


def test_fair_comparison_section_lists_every_controller(tmp_path):
    from quadbench.experiments.paper import run_paper
    from quadbench.report.html import write_report

    tuned = {"bsc": controller_spec("bsc").default_gains().with_values(k1_att=31.0)}
    tuning = {"bsc": {"objective": 0.2, "default_objective": 0.4, "trials": 7,
                      "scenarios": ["paper-nominal:1.0"], "setting": "ideal"}}
    res = run_paper(quick=True, tuned=tuned, tuning=tuning)
    assert [r.controller for r in res.fair] == ["pd", "smc", "bsc-paper", "bsc"]
    bsc = res.fair[3]
    assert bsc.tuned_gains["k1_att"] == 31.0 and bsc.default_gains["k1_att"] == 20.0
    assert all(t is not None for _, t in bsc.metrics.values())
    assert all(t is None for _, t in res.fair[0].metrics.values())
    d, t = bsc.metrics["rmse_pos ideal paper-nominal"]
    assert d == res.runs[("ideal", "paper-nominal", "bsc")].metrics["rmse_pos"]
    assert t == pytest.approx(qb.simulate("bsc", "paper-nominal", gains=tuned["bsc"],
                                          log_every=0).metrics["rmse_pos"], rel=1e-12)
    page = write_report(res, tmp_path / "r", [], formats=("png",)).read_text()
    section = html.unescape(page[page.index('id="fair"'):page.index('id="metrics-all"')])
    assert "not tuned" in section
    # issue 15: gains as a table with units, default next to tuned, not raw JSON
    gains = section[section.index('id="fair-gains-bsc"'):]
    assert "<td>k1_att</td><td>1/s</td><td>20</td><td>31</td>" in gains
    assert '"k1_att"' not in page
    assert 'id="gains-pd"' in page and "<td>kp_att</td><td>1/s²</td><td>400</td>" in page
    assert math.isfinite(bsc.metrics["breaking scale ideal"][1])
    from quadbench.report.figures import all_figures

    assert "fair_comparison" in [stem for stem, _, _ in all_figures(res)]
