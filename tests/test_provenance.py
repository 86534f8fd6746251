"""Provenance: every published result says which code, environment and command made it."""

import datetime
import json
import platform
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import numpy
import pytest

import quadbench as qb
from quadbench.files.gainsfile import GainsFile, dumps_gains, load_gains, parse_gains
from quadbench.files.provenance import git_commit, provenance

KEYS = {"quadbench", "git_commit", "date", "python", "numpy", "numba", "platform", "command"}
PACKAGE = Path(qb.__file__).resolve().parent


def _expected_commit():
    """HEAD of the checkout holding the package, asked of git directly (None if none)."""
    if shutil.which("git") is None:
        return None
    proc = subprocess.run(["git", "-C", str(PACKAGE), "rev-parse", "HEAD"], capture_output=True,
                          text=True)
    return proc.stdout.strip() if proc.returncode == 0 else None


def test_record_fields():
    p = provenance(["/usr/bin/quadbench", "paper", "--out", "my report"])
    assert set(p) == KEYS
    assert p["quadbench"] == qb.__version__
    assert p["python"] == platform.python_version()
    assert p["numpy"] == numpy.__version__ and p["numba"] == numba.__version__
    assert p["platform"] == platform.platform()
    assert p["command"] == "quadbench paper --out 'my report'"
    when = datetime.datetime.fromisoformat(p["date"])
    assert when.tzinfo is not None
    assert abs((datetime.datetime.now(datetime.UTC) - when).total_seconds()) < 60


def test_git_commit_of_this_checkout():
    expected = _expected_commit()
    got = git_commit()
    if expected is None:
        assert got is None
    else:
        assert got is not None and got.split("+")[0] == expected
        assert got in (expected, expected + "+dirty")


def test_never_fails_without_git_or_outside_a_checkout(tmp_path, monkeypatch):
    assert git_commit(tmp_path) is None  # not a repository
    if shutil.which("git") is not None:  # a repository that does not hold this package
        subprocess.run(["git", "init", "-q", str(tmp_path / "other")], check=True)
        subprocess.run(["git", "-C", str(tmp_path / "other"), "-c", "user.name=t", "-c",
                        "user.email=t@t", "commit", "-q", "--allow-empty", "-m", "x"],
                       check=True)
        assert git_commit(tmp_path / "other") is None
    monkeypatch.setenv("PATH", str(tmp_path))  # no git executable at all
    assert git_commit() is None
    assert provenance()["git_commit"] is None


def test_gains_file_round_trips_provenance(tmp_path):
    g = qb.controller_spec("bsc").default_gains()
    prov = provenance(["quadbench", "tune", "-c", "bsc"])
    text = dumps_gains(GainsFile({"bsc": g}, {"bsc": {"trials": 3}}, {"bsc": prov}))
    f = tmp_path / "gains.toml"
    f.write_text(text)
    back = load_gains(f)
    assert back.provenance["bsc"] == {k: v for k, v in prov.items() if v is not None}
    with pytest.raises(qb.InvalidParameterError, match="provenance.bsc.date"):
        parse_gains({"provenance": {"bsc": {"date": 3}}})


def test_tune_writes_provenance_into_the_gains_file(tmp_path):
    out = tmp_path / "tuned"
    subprocess.run([sys.executable, "-m", "quadbench", "tune", "-c", "pd", "--trials", "2",
                    "--duration", "2", "--out", str(out)], check=True, capture_output=True,
                   timeout=600)
    gf = load_gains(out / "gains.toml")
    assert set(gf.provenance["pd"]) >= KEYS - {"git_commit"}
    assert gf.provenance["pd"]["command"].startswith("quadbench tune -c pd --trials 2")


def test_report_metrics_json_carries_provenance(tmp_path):
    from quadbench.experiments.paper import PAPER_TRIO, run_paper
    from quadbench.report.html import write_report

    res = run_paper(quick=True, controller_names=PAPER_TRIO)
    write_report(res, tmp_path, [], formats=("png",))
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert set(data["provenance"]) == KEYS
    html = (tmp_path / "report.html").read_text()
    assert 'id="provenance"' in html and data["provenance"]["date"] in html
