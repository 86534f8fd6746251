"""Issue 15 items 7–8: long work talks without a terminal, near misses get a suggestion,
``list`` shows disturbance types, ``run --log-every``."""

import io
import os
import subprocess
import sys

import numpy as np
import pytest

from quadbench.cli.main import main
from quadbench.cli.progress import Progress
from quadbench.disturbances import DISTURBANCES
from quadbench.errors import UnknownNameError, suggest


@pytest.mark.parametrize(("argv", "hint"), [
    (["run", "-c", "BSC", "-s", "hover"], "did you mean bsc?"),
    (["run", "-c", "pdc", "-s", "hover"], "did you mean pd"),
    (["run", "-c", "pd", "-s", "paper-rmp"], "did you mean paper-ramp"),
])
def test_near_misses_get_a_suggestion(argv, hint, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert hint in err and err.count("\n") == 1


def test_suggest_prefers_a_case_fold_and_stays_quiet_for_nonsense():
    names = ["bsc", "bsc-paper", "pd", "pd-hover", "pid", "smc"]
    assert suggest("BSC", names) == ["bsc"]
    assert suggest("pdc", names)[0] == "pd"
    assert suggest("xyzzy", names) == []
    assert "did you mean" not in str(UnknownNameError("controller", "xyzzy", names))


def test_list_shows_disturbance_types(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "disturbance types" in out
    assert DISTURBANCES and all(name in out for name in DISTURBANCES)


def test_run_log_every_sets_the_rows_of_the_saved_log(tmp_path, capsys):
    rows = {}
    for every in (1, 10):
        f = tmp_path / f"r{every}.npz"
        assert main(["run", "-c", "pd", "-s", "hover", "--duration", "1", "--save", str(f),
                     "--log-every", str(every)]) == 0
        t = np.load(f)["t"]
        rows[every] = t
    dt = float(np.diff(rows[1]).mean())
    assert np.allclose(np.diff(rows[10]), 10 * dt)
    assert np.array_equal(rows[10], rows[1][::10])  # the same instants, every tenth
    capsys.readouterr()
    assert main(["run", "-c", "pd", "-s", "hover", "--log-every", "5"]) == 2  # needs --save
    assert "--save" in capsys.readouterr().err


def test_progress_prints_a_line_per_phase_without_a_terminal(monkeypatch):
    import quadbench.cli.progress

    monkeypatch.setattr(quadbench.cli.progress, "QUIET_START", 0.0)
    buf = io.StringIO()
    with Progress("paper", tty=False, stream=buf, every=60.0) as bar:
        bar("ideal setting: pd")
        bar("ideal setting: smc")  # same phase within 60 s: quiet
        bar("physical setting: pd")  # a new phase: a line
        bar.update(description="report: figures")
    lines = buf.getvalue().splitlines()
    assert [ln.split("] ", 1)[1] for ln in lines[:-1]] == [
        "ideal setting: pd", "physical setting: pd", "report: figures"]
    assert all(ln.startswith("quadbench paper: ") for ln in lines)
    assert lines[-1].startswith("quadbench paper: done in")


def test_progress_stays_quiet_when_the_work_fails_at_once():
    # a user's mistake found in the first second: its error line is the only line
    buf = io.StringIO()
    with pytest.raises(ValueError), Progress("sweep", tty=False, stream=buf, every=0.0) as bar:
        bar("runs")
        raise ValueError("bad input")
    assert buf.getvalue() == ""


def test_progress_counts_and_estimates_with_a_total(monkeypatch):
    import quadbench.cli.progress

    monkeypatch.setattr(quadbench.cli.progress, "QUIET_START", 0.0)
    buf = io.StringIO()
    with Progress("sweep", total=100, tty=False, stream=buf, every=0.0) as bar:
        bar.update(description="runs", completed=25)
    first = buf.getvalue().splitlines()[0]
    assert "runs 25/100" in first and "s left" in first


def test_sweep_in_a_pipe_prints_progress_on_stderr(tmp_path):
    # 400 runs of 250 s (1e8 run-steps): several seconds even at 3e7 run-steps/s, well past
    # the quiet first second (1e7 run-steps once finished inside it and printed nothing)
    scales = ",".join(str(0.001 * i) for i in range(100))
    proc = subprocess.run([sys.executable, "-m", "quadbench", "sweep", "--controllers", "pd",
                           "--scales", scales, "--mass-errors=-0.1,0,0.1,0.2", "--seeds", "1",
                           "--duration", "250", "--out", str(tmp_path / "s")],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("quadbench sweep: ")]
    assert lines and lines[-1].startswith("quadbench sweep: done in")
    assert "\r" not in proc.stderr and "\x1b[" not in proc.stderr  # no terminal bar


def test_compilation_announces_itself_when_the_cache_is_empty(tmp_path):
    # an empty kernel cache: the first run compiles (engine and law in parallel) and says
    # so in one line first; the second process finds everything cached and says nothing
    env = {**os.environ, "QUADBENCH_CACHE_DIR": str(tmp_path / "cache")}
    cmd = [sys.executable, "-m", "quadbench", "run", "-c", "pd-hover", "-s", "hover",
           "--duration", "0.2"]
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert first.returncode == 0, first.stderr
    notes = [ln for ln in first.stderr.splitlines() if "compiling simulation kernels" in ln]
    assert len(notes) == 1 and "one time, about " in notes[0] and "2 kernels" in notes[0]
    second = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert second.returncode == 0 and "compiling" not in second.stderr
    assert second.stdout == first.stdout
