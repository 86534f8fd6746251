"""Issue 12: nothing the user owns is lost; one writer per folder; validate before writing;
tuning resumes exactly after kill -9 mid-trial; Ctrl-C; full disks; cmaes."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quadbench.cli.main import INTERRUPTED
from quadbench.files.outdir import LOCK_NAME, MANIFEST_NAME, OutputDir
from studydb import count_trials

SWEEP = ["sweep", "--controllers", "bsc,pd", "--scenarios", "paper-ramp", "--scales", "0,0.1",
         "--duration", "2"]
TUNE = ["tune", "-c", "pd", "--trials", "3", "--duration", "2", "--scenarios", "paper-nominal"]


def _cli(*args, cwd=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "quadbench", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd)


def _popen(*args, cwd=None):
    return subprocess.Popen([sys.executable, "-m", "quadbench", *args], cwd=cwd, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _thesis(folder: Path) -> dict[str, bytes]:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "sub").mkdir(exist_ok=True)
    (folder / "thesis.tex").write_text("\\documentclass{article} % months of work\n")
    (folder / "sub" / "data.csv").write_text("a,b\n1,2\n")
    return _snapshot(folder)


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in folder.rglob("*") if p.is_file()}


def _assert_only_ours_added(folder: Path, before: dict[str, bytes]) -> None:
    """The user's files are byte-identical, and every other file is quadbench's."""
    now = _snapshot(folder)
    for rel, data in before.items():
        assert now.get(rel) == data, f"{rel} was changed or removed"
    man = json.loads((folder / MANIFEST_NAME).read_text())
    import fnmatch

    for rel in set(now) - set(before):
        ours = (rel in man["files"] or rel == MANIFEST_NAME
                or any(fnmatch.fnmatchcase(rel, p) for p in man["patterns"]))
        assert ours, f"{rel} is not listed in the manifest"
    assert not (folder / LOCK_NAME).exists()


def _one_line_2(proc):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


# -- item 1: --force deletes only what quadbench wrote -------------------------------------

@pytest.mark.parametrize("command", ["sweep", "tune"])
@pytest.mark.parametrize("here", [False, True], ids=["out-dir", "out-dot"])
def test_user_files_survive_the_command_and_force(tmp_path, command, here):
    folder = tmp_path / "thesis"
    before = _thesis(folder)
    argv = SWEEP if command == "sweep" else TUNE
    out = "." if here else str(folder)
    for extra in ([], [], ["--force"]):  # first run, a rerun (resume), then --force
        proc = _cli(*argv, "--out", out, *extra, cwd=folder)
        assert proc.returncode == 0, proc.stderr
        _assert_only_ours_added(folder, before)
    if command == "sweep":
        import pandas as pd

        (folder / "thesis.tex").rename(tmp_path / "t.tex")  # readers need a clean folder
        (folder / "sub" / "data.csv").rename(tmp_path / "d.csv")
        (folder / "sub").rmdir()
        assert len(pd.read_parquet(folder)) == 4
    else:
        assert (folder / "gains.toml").exists() and (folder / "study.db").exists()


def test_hand_written_outputs_are_never_replaced(tmp_path):
    folder = tmp_path / "t"
    folder.mkdir()
    (folder / "gains.toml").write_text("[gains.pd]\nkp_att = 500.0\n")  # mine, no provenance
    for extra in ([], ["--force"]):
        line = _one_line_2(_cli(*TUNE, "--out", str(folder), *extra))
        assert "gains.toml" in line and "did not write" in line
    assert (folder / "gains.toml").read_text() == "[gains.pd]\nkp_att = 500.0\n"
    assert sorted(p.name for p in folder.iterdir()) == ["gains.toml"]
    s = tmp_path / "s"
    s.mkdir()
    (s / "_summary.html").write_text("my page")
    assert "did not write" in _one_line_2(_cli(*SWEEP, "--out", str(s), "--force"))
    assert sorted(p.name for p in s.iterdir()) == ["_summary.html"]


def test_symlinked_out_is_followed_and_left_alone(tmp_path):
    target = tmp_path / "real"
    target.mkdir()
    (target / "keep.txt").write_text("k")
    link = tmp_path / "link"
    link.symlink_to(target, target_is_directory=True)
    for extra in ([], ["--force"]):
        assert _cli(*SWEEP, "--out", str(link), *extra).returncode == 0
        assert link.is_symlink() and link.resolve() == target.resolve()
    assert (target / "keep.txt").read_text() == "k"
    assert (target / "_sweep.json").exists() and list(target.glob("chunk-*.parquet"))
    broken = tmp_path / "broken"
    broken.symlink_to(tmp_path / "nowhere")
    assert "broken symbolic link" in _one_line_2(_cli(*SWEEP, "--out", str(broken)))


def test_paper_one_writer_out_dot_and_force(tmp_path):
    """Two concurrent paper --quick on one folder (holding a thesis): the first completes,
    the second exits 2 naming the first; then --force replaces only quadbench's files."""
    folder = tmp_path / "thesis"
    before = _thesis(folder)
    hand = tmp_path / "hand"  # a hand-written gains file for the fair comparison
    hand.mkdir()
    (hand / "gains.toml").write_text("[gains.bsc]\nk1_att = 25.0\n")
    first = _popen("paper", "--quick", "--out", ".", "--tuned", str(hand), cwd=folder)
    deadline = time.time() + 120
    while time.time() < deadline and not (folder / LOCK_NAME).exists():
        time.sleep(0.02)
    second = _cli("paper", "--quick", "--out", str(folder), timeout=120)
    line = _one_line_2(second)
    assert f"pid {first.pid}" in line and "in use" in line
    out, err = first.communicate(timeout=900)
    assert first.returncode == 0, err
    page = (folder / "report.html").read_text()
    # the hand-written gain is in the fair comparison's gains table (name, then value)
    fair = page[page.index('id="fair"'):]
    assert __import__("re").search(r"k1_att.{0,400}?>25(\.0)?<", fair, __import__("re").S)
    _assert_only_ours_added(folder, before)
    assert "--force" in _one_line_2(_cli("paper", "--quick", "--out", ".", cwd=folder))
    report = (folder / "report.html").read_bytes()
    proc = _cli("paper", "--quick", "--out", ".", "--force", "--note", "again", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    _assert_only_ours_added(folder, before)
    assert (folder / "report.html").read_bytes() != report  # replaced (the note differs)
    assert not (folder / "_quadbench-partial").exists()


# -- item 2: one writer per folder ---------------------------------------------------------

def test_lock_names_the_holder_and_is_released_when_it_dies(tmp_path):
    folder = tmp_path / "busy"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time\nfrom quadbench.files.outdir import OutputDir\n"
         f"OutputDir({str(folder)!r}, 'sweep').open()\nprint('held', flush=True)\n"
         "time.sleep(120)"], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    line = _one_line_2(_cli(*SWEEP, "--out", str(folder)))
    assert f"pid {holder.pid}" in line
    assert not list(folder.glob("chunk-*"))
    with pytest.raises(Exception, match="in use"):  # also within one process
        OutputDir(folder, "sweep").open()
    holder.kill()  # kill -9: the kernel releases the lock
    holder.wait()
    assert _cli(*SWEEP, "--out", str(folder)).returncode == 0
    assert len(list(folder.glob("chunk-*.parquet"))) == 1


# -- item 3: validate everything before writing anything -----------------------------------

def test_rejected_values_leave_nothing_behind(tmp_path):
    f = tmp_path / "kf.toml"  # valid as a file; the model it gives is not (kf overflows)
    f.write_text('controllers = ["bsc"]\nscenarios = ["hover"]\n[grid]\nkf_error = [0.0, 1e308]\n')
    for argv in (["sweep", "--controllers", "bsc", "--duration", "1e9"],
                 ["tune", "-c", "pd", "--duration", "1e9"],
                 ["sweep", str(f)],
                 ["paper", "--quick", "--gains", str(tmp_path / "none.toml")]):
        out = tmp_path / "new"
        line = _one_line_2(_cli(*argv, "--out", str(out)))
        assert not out.exists(), line
        existing = tmp_path / "existing"
        existing.mkdir(exist_ok=True)
        _one_line_2(_cli(*argv, "--out", str(existing)))
        assert not any(existing.iterdir())
    assert _cli("sweep", "--controllers", "bsc", "--duration", "2", "--out",
                str(tmp_path / "new")).returncode == 0  # the corrected command just works


# -- item 5: tuning resumes exactly after kill -9 in the middle of a trial -----------------

# 300 s runs: a trial lasts long enough (about a tenth of a second) for the test below to
# catch it running; with 60 s runs a faster engine let the tune end before the kill
TUNE12 = ["tune", "-c", "pd", "--trials", "12", "--duration", "300"]


def _trials(db: Path) -> list[tuple]:
    import optuna

    study = optuna.load_study(study_name="pd", storage=f"sqlite:///{db}")
    done = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    return [(t.params, t.value) for t in sorted(done, key=lambda t: t.number)]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "t"
    proc = _cli(*TUNE12, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    from quadbench.files.gainsfile import load_gains

    return _trials(out / "study.db"), load_gains(out / "gains.toml").gains


@pytest.mark.parametrize("complete_before", [0, 1, 4, 9])
def test_kill_9_mid_trial_resumes_to_the_uninterrupted_study(tmp_path, uninterrupted,
                                                              complete_before):
    from quadbench.files.gainsfile import load_gains

    out = tmp_path / "t"
    db = out / "study.db"
    proc = _popen(*TUNE12, "--out", str(out))
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        if count_trials(db, "COMPLETE") == complete_before and count_trials(db, "RUNNING") == 1:
            break
        time.sleep(0.003)
    assert proc.poll() is None, "the tune ended before the kill could land mid-trial"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert count_trials(db, "RUNNING") == 1, "the kill must land while a trial runs"
    assert count_trials(db, "COMPLETE") == complete_before
    res = _cli(*TUNE12, "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "marked failed and drawn again" in res.stdout
    trials, gains = uninterrupted
    assert _trials(db) == trials  # the same completed trials, in the same order
    assert load_gains(out / "gains.toml").gains == gains
    assert count_trials(db, "RUNNING") == 0 and count_trials(db, "FAIL") == 1


def test_a_running_trial_of_a_live_worker_is_not_settled(tmp_path):
    import socket

    import optuna

    from quadbench.experiments.tune import _start_time, settle_dead_trials

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    study = optuna.create_study(storage=f"sqlite:///{tmp_path / 's.db'}")
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    host = socket.gethostname()
    owners = {"live": f"{host}|{live.pid}|{_start_time(live.pid)}",
              "dead": f"{host}|{gone.pid}|12345",
              "reused": f"{host}|{live.pid}|1",  # the PID now belongs to another process
              "elsewhere": f"other-host|{os.getpid()}|1", "unknown": None}
    ids = {}
    for name, owner in owners.items():
        t = study.ask()
        if owner is not None:
            t.set_user_attr("owner", owner)
        ids[name] = t.number
    try:
        assert settle_dead_trials(study, exclusive=False) == 2
        state = {n: study.trials[i].state.name for n, i in ids.items()}
        assert state == {"live": "RUNNING", "dead": "FAIL", "reused": "FAIL",
                         "elsewhere": "RUNNING", "unknown": "RUNNING"}
        assert settle_dead_trials(study, exclusive=True) == 3
    finally:
        live.kill()
        live.wait()


def test_resuming_with_another_seed_is_refused_or_recorded(tmp_path):
    out = tmp_path / "t"
    assert _cli(*TUNE, "--out", str(out)).returncode == 0
    line = _one_line_2(_cli(*TUNE, "--trials", "4", "--seed", "1", "--out", str(out)))
    assert "seed 0" in line
    shared = f"sqlite:///{tmp_path / 'shared.db'}"
    assert _cli(*TUNE, "--storage", shared, "--out", str(tmp_path / "a")).returncode == 0
    proc = _cli(*TUNE, "--trials", "5", "--seed", "7", "--storage", shared, "--out",
                str(tmp_path / "b"))
    assert proc.returncode == 0, proc.stderr
    assert "seeds 0, 7" in proc.stdout
    from quadbench.files.gainsfile import load_gains

    rec = load_gains(tmp_path / "b" / "gains.toml").tuning["pd"]
    assert rec["seeds"] == ["0", "7"] and rec["trials"] == 5


# -- item 7: Ctrl-C -------------------------------------------------------------------------

def _interrupt(proc, when) -> tuple[int, str]:
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None and not when():
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.mark.parametrize("case", ["sweep", "tune", "tune-jobs", "run"])
def test_ctrl_c_is_one_line_exit_130_and_the_command_resumes(tmp_path, case):
    out = tmp_path / "o"
    if case == "sweep":
        f = tmp_path / "s.toml"  # 8 chunks: the signal lands with chunks still to run
        f.write_text('controllers = ["bsc", "pd"]\nscenarios = ["paper-ramp"]\nseeds = 3\n'
                     'duration = 4.0\nchunk_size = 3\n[grid]\n'
                     'disturbance_scale = [0.0, 0.05, 0.1, 0.15]\n')
        argv = ["sweep", str(f), "--out", str(out)]

        def when():
            return len(list(out.glob("chunk-*.parquet"))) >= 1
    elif case.startswith("tune"):
        argv = [*TUNE12, "--out", str(out)] + (["--jobs", "2"] if case == "tune-jobs" else [])

        def when():
            return count_trials(out / "study.db", "COMPLETE") >= 2 and \
                count_trials(out / "study.db", "RUNNING") >= 1
    else:
        # 1e7 steps of the full plant (seconds): the signal lands while it simulates
        argv = ["run", "-c", "bsc", "-s", "paper-ramp", "--disturbance-scale", "0.05",
                "--plant", "full", "--duration", "10000", "--log-every", "100",
                "--save", str(tmp_path / "r.npz")]
        t0 = time.time()

        def when():
            return time.time() - t0 > 1.5
    rc, err = _interrupt(_popen(*argv), when)
    assert rc == 130, err
    # one line for the interruption; before it, only the progress lines of the work done
    lines = err.strip().splitlines()
    assert lines[-1] == INTERRUPTED and "Traceback" not in err, err
    assert all(ln.startswith(("quadbench tune", "quadbench sweep")) for ln in lines[:-1]), err
    again = _cli(*argv)
    assert again.returncode == 0, again.stderr
    if case == "sweep":
        from quadbench.experiments.summary import load_rows

        assert len(load_rows(out)) == 2 * 4 * 3
    elif case.startswith("tune"):
        assert count_trials(out / "study.db", "COMPLETE") == 12


# -- disk full ------------------------------------------------------------------------------

def _tmpfs(d, size):
    d.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(d)],
                          capture_output=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr!r}")
    return d


@pytest.fixture
def small_disk(tmp_path):
    yield _tmpfs(tmp_path / "small", "2m")
    subprocess.run(["umount", str(tmp_path / "small")], check=True)


@pytest.fixture
def sweep_disk(tmp_path):
    # room for a sweep's summary page (it embeds the plotting library, ~5 MB)
    yield _tmpfs(tmp_path / "mid", "16m")
    subprocess.run(["umount", str(tmp_path / "mid")], check=True)


def test_a_full_disk_is_one_line_and_leaves_nothing_partial(small_disk, sweep_disk, tmp_path):
    (small_disk / "keep.txt").write_text("mine")
    line = _one_line_2(_cli("run", "-c", "bsc", "-s", "paper-ramp", "--duration", "30",
                            "--save", str(small_disk / "big.csv")))
    assert "of disk" in line and "2.0 MiB free" in line  # surely too big: before simulating
    line = _one_line_2(_cli("run", "-c", "bsc", "-s", "paper-ramp", "--duration", "4",
                            "--save", str(small_disk / "big.csv")))
    assert "No space left" in line  # found full while writing: nothing partial is left
    assert sorted(p.name for p in small_disk.iterdir()) == ["keep.txt"]
    # a sweep whose disk fills up midway: finished chunks are complete, the rest resumes
    (sweep_disk / "keep.txt").write_text("mine")
    f = tmp_path / "chunky.toml"
    f.write_text('controllers = ["bsc", "pd"]\nscenarios = ["paper-ramp"]\nseeds = 4\n'
                 'duration = 2.0\nchunk_size = 2\n[grid]\n'
                 'disturbance_scale = [0.0, 0.05, 0.1, 0.15, 0.2]\n')
    argv = ["sweep", str(f), "--out", str(sweep_disk / "s")]
    proc = subprocess.Popen([sys.executable, "-m", "quadbench", *argv], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 300
    while time.time() < deadline and len(list((sweep_disk / "s").glob("chunk-*"))) < 2:
        time.sleep(0.002)
    # someone else fills the disk; the sweep is held meanwhile, so that it cannot finish
    # its remaining chunks before the disk is full (it simulates them faster than that)
    proc.send_signal(signal.SIGSTOP)
    filler = sweep_disk / "filler.bin"
    with open(filler, "wb") as fill:
        try:
            while True:
                fill.write(b"\0" * 65536)
                fill.flush()
        except OSError:
            pass
    proc.send_signal(signal.SIGCONT)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 2, err
    assert len(err.strip().splitlines()) == 1 and "No space left" in err, err
    from quadbench.experiments import dataset

    files = dataset.chunk_files(sweep_disk / "s")
    assert 2 <= len(files) < 20
    for c in files:
        assert dataset.is_chunk(c), c
    assert not [p for p in (sweep_disk / "s").iterdir() if p.name.startswith(".")]
    assert (sweep_disk / "keep.txt").read_text() == "mine"
    filler.unlink()
    assert _cli(*argv).returncode == 0
    from quadbench.experiments.summary import load_rows

    assert len(load_rows(sweep_disk / "s")) == 40


# -- item 8: --sampler cmaes ----------------------------------------------------------------

def test_cmaes_sampler_runs_on_a_fresh_install(tmp_path):
    from importlib.metadata import requires

    assert any(r.startswith("cmaes") for r in requires("quadbench"))
    out = tmp_path / "c"
    proc = _cli("tune", "-c", "pd", "--sampler", "cmaes", "--trials", "5", "--duration", "2",
                "--scenarios", "paper-nominal", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    import optuna

    study = optuna.load_study(study_name="pd", storage=f"sqlite:///{out / 'study.db'}")
    done = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    assert len(done) == 5
    # CMA-ES itself proposed the later trials (it records its generation in each)
    assert any(any(k.startswith("cma:") for k in t.system_attrs) for t in done[1:])
