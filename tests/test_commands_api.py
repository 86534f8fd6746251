"""The commands as Python functions (write_paper, write_sweep, write_tuning): the same
checks before any write, the same folder rules and the same results as the commands."""

import json
import subprocess
import sys

import pytest

from quadbench.errors import QuadbenchError
from quadbench.files.outdir import MANIFEST_NAME

# every name imported from quadbench.experiments.paper before it became a package
OLD_PAPER_NAMES = (
    "ALT_RADII", "COLLAPSE_RADIUS", "FIGURE_SET", "LITERAL_LOG_EVERY", "LITERAL_SCALE",
    "PAPER_TRIO", "RAMP_SCALE", "SETTINGS", "Claim", "FairRow", "InputTrace", "PaperResults",
    "fmt", "input_trace", "paper_claims", "real_tilt_deg", "run_paper", "setting_tilt",
    "SCENARIOS", "RUN_LOG_EVERY", "INPUT_WINDOW", "ZOOM", "decimate",
)


def test_the_paper_package_keeps_every_old_name():
    import quadbench.experiments.paper as paper
    from quadbench.experiments.paper import claims, results, run

    for name in OLD_PAPER_NAMES:
        assert hasattr(paper, name), name
    assert paper.PaperResults is results.PaperResults and paper.run_paper is run.run_paper
    assert paper.paper_claims is claims.paper_claims
    from quadbench.report.html import metrics_csv  # still importable from the page module

    assert metrics_csv is paper.metrics_csv


def test_the_page_statement_uses_the_computed_thrust():
    from quadbench.experiments.paper import literal_thrust
    from quadbench.params import QuadParams

    need = literal_thrust()
    p = QuadParams.paper()
    assert need.weight == p.m * p.g and f"{need.ratio:.1f}" == "7.4"
    assert need.lean > 90  # pointing below the horizon
    assert literal_thrust(force=0.0).ratio == pytest.approx(1.0)


def test_the_page_style_and_script_are_package_files():
    from quadbench.report.html import template

    assert template("report.css").startswith("body{")
    assert "data-images-loaded" in template("report.js")


@pytest.mark.parametrize(("kw", "text"), [
    ({"gains": "g.toml", "tuned": "t"}, "not both"),
    ({"tuned": "missing"}, "not a folder"),
    ({"controllers": " , "}, "at least one controller"),
    ({"controllers": []}, "at least one controller"),
    ({"controllers": ["pd", "nope"]}, "nope"),
    ({"gains": "missing.toml"}, "missing.toml"),
])
def test_write_paper_checks_everything_before_the_folder(tmp_path, kw, text):
    from quadbench.workflows import write_paper

    with pytest.raises(QuadbenchError, match=text):
        write_paper(tmp_path / "r", quick=True, **kw)
    assert not (tmp_path / "r").exists()


def test_write_paper_refuses_a_foreign_report(tmp_path):
    from quadbench.workflows import write_paper

    (tmp_path / "report.html").write_text("mine")
    with pytest.raises(QuadbenchError, match="did not write"):
        write_paper(tmp_path, quick=True)
    assert (tmp_path / "report.html").read_text() == "mine"


SWEEP_DOC = {"name": "api", "controllers": ["bsc", "pd"], "scenarios": ["paper-ramp"],
             "duration": 2.0, "grid": {"disturbance_scale": [0.0, 0.1]}}


def test_write_sweep_is_the_command(tmp_path, capsys):
    from quadbench.experiments.dataset import META, SUMMARY
    from quadbench.experiments.summary import load_rows
    from quadbench.experiments.sweep import parse_sweep
    from quadbench.workflows import write_sweep

    seen = []
    report = write_sweep(parse_sweep(SWEEP_DOC), tmp_path / "a",
                         progress=lambda d, t: seen.append((d, t)))
    assert report.runs == 4 and report.path == (tmp_path / "a").resolve()
    assert report.summary == report.path / SUMMARY and report.summary.exists()
    assert seen[0] == (0, 4) and seen[-1] == (4, 4)
    owned = json.loads((report.path / MANIFEST_NAME).read_text())["files"]
    assert META in owned and SUMMARY in owned
    proc = subprocess.run([sys.executable, "-m", "quadbench", "sweep", "--controllers", "bsc,pd",
                           "--scales", "0,0.1", "--duration", "2", "--out", str(tmp_path / "b")],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"4 runs in {(tmp_path / 'b').resolve()} (")

    def metrics(folder):
        drop = {"sweep", "config_hash"}  # the name differs ("api" and "cli")
        return [{k: v for k, v in r.items() if k not in drop} for r in load_rows(folder)]

    assert metrics(tmp_path / "a") == metrics(tmp_path / "b")
    # a foreign summary page is refused before any run
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / SUMMARY).write_text("mine")
    with pytest.raises(QuadbenchError, match="did not write"):
        write_sweep(parse_sweep(SWEEP_DOC), tmp_path / "c")
    assert sorted(p.name for p in (tmp_path / "c").iterdir())[-1] == SUMMARY
    assert not list((tmp_path / "c").glob("chunk-*"))


def test_write_sweep_checks_the_scheduler_before_the_folder(tmp_path):
    from quadbench.experiments.sweep import parse_sweep
    from quadbench.workflows import write_sweep

    with pytest.raises(QuadbenchError, match="not both"):
        write_sweep(parse_sweep(SWEEP_DOC), tmp_path / "s", scheduler="tcp://127.0.0.1:1",
                    dask_local=1)
    assert not (tmp_path / "s").exists()


def test_write_tuning_writes_gains_and_refuses_foreign_files(tmp_path):
    from quadbench.experiments.tune import TuneSpec
    from quadbench.files.gainsfile import load_gains
    from quadbench.workflows import write_tuning

    spec = TuneSpec("pd", scenarios=(("paper-nominal", 1.0),), trials=2, duration=1.0)
    seen, done = [], []
    report = write_tuning(tmp_path / "t", spec, progress=lambda *a: seen.append(a),
                          on_result=lambda s, r, secs: done.append((s.controller, r.trials)))
    assert report.path == (tmp_path / "t").resolve() / "gains.toml"
    assert report.storage == f"sqlite:///{(tmp_path / 't').resolve() / 'study.db'}"
    assert seen[0] == ("pd", 0, 2, None) and seen[-1][:3] == ("pd", 2, 2)
    assert done == [("pd", 2)] and report.results[0].trials == 2
    gf = load_gains(report.path)
    assert gf.gains["pd"] == report.results[0].best_gains and "study" in gf.tuning["pd"]
    (tmp_path / "u").mkdir()
    (tmp_path / "u" / "gains.toml").write_text("[gains.pd]\n")
    with pytest.raises(QuadbenchError, match="did not write"):
        write_tuning(tmp_path / "u", spec)
    assert sorted(p.name for p in (tmp_path / "u").iterdir()) == ["gains.toml"]
