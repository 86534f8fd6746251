"""An adversarial user's report on output folders, caches, tuning storage and sweeps.

Each test is one numbered item's reproducer: untrusted manifests, locks kept by orphaned
workers, a shared kernel cache, unusable tuning storage, plugins on Dask workers, sweep
flags ignored with a FILE, duplicate names, foreign sweep folders, unvalidated SweepSpecs,
and the smaller ones (link loops, BOMs, /proc, overflowed metrics).
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import quadbench as qb
from quadbench.errors import ResourceError
from quadbench.files.outdir import MANIFEST_NAME, OutputDir

ROOT = Path(__file__).resolve().parents[1]
MY_PD = ROOT / "examples" / "plugin_controller" / "single_file" / "my_pd.py"
SWEEP_FILE = 'controllers = ["pd"]\nscenarios = ["hover"]\nduration = 0.5\n'
TUNE = ["tune", "-c", "pd", "--trials", "2", "--duration", "1", "--scenarios",
        "paper-nominal"]


def _cli(*args, cwd=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "quadbench", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd)


def _problems(stderr):
    # stderr without the compilation notices (a fresh kernel cache prints them first)
    return [ln for ln in stderr.strip().splitlines()
            if not ln.startswith(("quadbench: compiling ", "quadbench: compiled in "))]


def _one_line_2(proc):
    assert proc.returncode == 2, proc.stderr
    lines = _problems(proc.stderr)
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith("quadbench: error: ")
    return lines[0]


def _manifest(folder: Path, command: str, files=(), dirs=()) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / MANIFEST_NAME).write_text(json.dumps(
        {"tool": "quadbench", "format": 1, "command": command, "complete": False,
         "files": list(files), "dirs": list(dirs), "patterns": []}))


# -- item 1: --force deletes only inside --out, only what quadbench may have written -------

def _victims(tmp_path: Path) -> Path:
    v = tmp_path / "victims"
    (v / "dir").mkdir(parents=True)
    for name in ("precious.txt", "abs.txt", "linked.txt", "dir/inside.txt", "meta.json"):
        (v / name).write_text("months of work\n")
    return v


def _survived(v: Path) -> None:
    for name in ("precious.txt", "abs.txt", "linked.txt", "dir/inside.txt", "meta.json"):
        assert (v / name).read_text() == "months of work\n", name


def test_force_never_follows_the_manifest_out_of_the_folder(tmp_path):
    v = _victims(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "link").symlink_to(v)
    (out / "thesis.tex").write_text("mine\n")  # inside, but no sweep output's name
    _manifest(out, "sweep",
              files=["../victims/precious.txt", str(v / "abs.txt"), "link/linked.txt",
                     "thesis.tex", "./thesis.tex"],
              dirs=["_x/../../victims/dir", "link", str(v)])
    f = tmp_path / "s.toml"
    f.write_text(SWEEP_FILE)
    proc = _cli("sweep", f, "--out", out, "--force")
    assert proc.returncode == 0, proc.stderr
    _survived(v)
    assert (out / "thesis.tex").read_text() == "mine\n"
    assert (out / "link").is_symlink()
    man = json.loads((out / MANIFEST_NAME).read_text())
    assert man["dirs"] == [] and not any("victims" in x or "thesis" in x or "link" in x
                                         for x in man["files"])
    assert len(qb.load_sweep(out)) == 1


@pytest.mark.parametrize("command", ["paper", "sweep", "tune"])
def test_untrusted_manifest_entries_are_dropped_never_deleted(tmp_path, command):
    v = _victims(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    # an output's name that is a link out of the folder, or a folder at a file's name
    named = {"paper": "figures", "sweep": "_sweep.json", "tune": "gains.toml"}[command]
    (out / named).symlink_to(v / "meta.json" if command != "paper" else v)
    (out / "chunk-000000.parquet").mkdir()
    (out / "chunk-000000.parquet" / "notes.txt").write_text("mine\n")
    (out / "mine.txt").write_text("mine\n")
    _manifest(out, command,
              files=["../victims/precious.txt", str(v / "abs.txt"), "figures/../../victims/"
                     "linked.txt", named, "mine.txt", "figures/x.png"],
              dirs=["_x/../../victims/dir", named, "_quadbench-partial/../../victims"])
    with OutputDir(out, command, patterns=["chunk-[0-9]*.parquet"]) as od:
        trusted = od.files | od.dirs
        od.remove_owned()
    _survived(v)
    assert trusted <= {"figures/x.png"}
    assert (out / named).is_symlink()
    assert (out / "chunk-000000.parquet" / "notes.txt").read_text() == "mine\n"
    assert (out / "mine.txt").read_text() == "mine\n"
    man = json.loads((out / MANIFEST_NAME).read_text())
    assert set(man["files"]) <= {"figures/x.png"} and man["dirs"] == []


def test_output_patterns_cover_what_each_command_writes():
    import fnmatch

    from quadbench.experiments import dataset
    from quadbench.files.outdir import OUTPUTS
    from quadbench.workflows import GAINS_FILE, PAPER_FILES, STUDY_FILES

    def allowed(cmd, rel):
        return any(fnmatch.fnmatchcase(rel, p) for p in OUTPUTS[cmd])

    for rel in (*PAPER_FILES, "figures", "figures/fig1.png", "figures/a.svg", "figures/a.pdf",
                "_quadbench-partial"):
        assert allowed("paper", rel), rel
    for rel in (dataset.META, dataset.SUMMARY, dataset.LEGACY_META, dataset.LEGACY_SUMMARY,
                dataset.chunk_name(12)):
        assert allowed("sweep", rel), rel
    assert dataset.CHUNK_PATTERN in OUTPUTS["sweep"]
    for rel in (GAINS_FILE, *STUDY_FILES):
        assert allowed("tune", rel), rel


# -- item 2: a kill -9 leaves no worker alive and no folder locked -------------------------

def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie is dead
    except FileNotFoundError:
        return False
    except OSError:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True


def _kill_orphan(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


_FORKED_CHILD = """
import multiprocessing as mp, sys, time
from quadbench.files.outdir import OutputDir
OutputDir(sys.argv[1], "paper").open()
child = mp.get_context("fork").Process(target=time.sleep, args=(120,))
child.start()
print(child.pid, flush=True)
time.sleep(120)
"""


def test_a_forked_child_does_not_keep_the_folder_locked(tmp_path):
    folder = tmp_path / "P"
    proc = subprocess.Popen([sys.executable, "-c", _FORKED_CHILD, str(folder)],
                            stdout=subprocess.PIPE, text=True)
    child = int(proc.stdout.readline())
    try:
        proc.kill()  # kill -9 of the parent; its forked child lives on
        proc.wait()
        assert _alive(child)
        # free once the child ran its fork handler, which closes its copy of the lock (a
        # child not yet scheduled when its parent dies holds it for those milliseconds)
        deadline = time.monotonic() + 10.0
        while True:
            try:
                with OutputDir(folder, "paper"):
                    break
            except ResourceError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        assert _alive(child)  # freed by the living child, not by its death
    finally:
        _kill_orphan(child)


_FIGURE_WORKER = """
import os, sys, time
from pathlib import Path
from quadbench.files.outdir import OutputDir
from quadbench.report.drawing import FigureJobs
folder, pidfile = Path(sys.argv[1]), Path(sys.argv[2])
OutputDir(folder, "paper").open()
def slow():
    pidfile.write_text(str(os.getpid()))
    time.sleep(120)
jobs = FigureJobs([("a", "slow", slow)], ("png",), folder, 1)
while not pidfile.exists():
    time.sleep(0.05)
print("drawing", flush=True)
time.sleep(120)
"""


def test_figure_workers_die_with_their_parent(tmp_path):
    folder, pidfile = tmp_path / "P", tmp_path / "worker.pid"
    proc = subprocess.Popen([sys.executable, "-c", _FIGURE_WORKER, str(folder), str(pidfile)],
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "drawing"
    worker = int(pidfile.read_text())
    try:
        proc.kill()
        proc.wait()
        deadline = time.monotonic() + 5
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(worker), "the figure worker outlived its parent"
        with OutputDir(folder, "paper"):
            pass
    finally:
        _kill_orphan(worker)


# -- item 3: the kernel cache must be private ----------------------------------------------

def test_kernel_cache_folders_must_be_private(tmp_path, monkeypatch):
    from quadbench._jit import numbacache

    monkeypatch.setattr(numbacache.tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    new = tmp_path / "new" / "cache"
    monkeypatch.setenv("QUADBENCH_CACHE_DIR", str(new))
    assert numbacache.cache_root() == new
    assert new.stat().st_mode & 0o777 == 0o700  # created private
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setenv("QUADBENCH_CACHE_DIR", str(shared))
    with pytest.raises(qb.QuadbenchError) as exc:
        numbacache.cache_root()
    msg = str(exc.value)
    assert "\n" not in msg and str(shared) in msg and "writable by other" in msg
    assert "QUADBENCH_CACHE_DIR" in msg
    shared.chmod(0o755)  # readable by others is fine: only writing runs someone's code
    assert numbacache.cache_root() == shared
    uid = os.getuid()
    monkeypatch.setattr(numbacache.os, "getuid", lambda: uid + 1)  # as if another user's
    with pytest.raises(qb.QuadbenchError, match="owned by another user"):
        numbacache.cache_root()
    monkeypatch.setattr(numbacache.os, "getuid", lambda: uid)
    # the default folder: a bad one falls back to a private per-user folder in the
    # temporary directory, which must be a real folder of this user too
    monkeypatch.delenv("QUADBENCH_CACHE_DIR")
    xdg = tmp_path / "xdg"
    (xdg / "quadbench").mkdir(parents=True)
    (xdg / "quadbench").chmod(0o777)
    monkeypatch.setenv("XDG_CACHE_HOME", str(xdg))
    fallback = tmp_path / "tmp" / f"quadbench-{uid}"
    assert numbacache.cache_root() == fallback
    assert fallback.stat().st_mode & 0o777 == 0o700
    fallback.rmdir()
    fallback.symlink_to(xdg / "quadbench")  # planted by someone: never followed
    with pytest.raises(qb.QuadbenchError) as exc:
        numbacache.cache_root()
    assert str(xdg / "quadbench") in str(exc.value) and str(fallback) in str(exc.value)
    (xdg / "quadbench").chmod(0o700)
    assert numbacache.cache_root() == xdg / "quadbench"


# -- item 4: tuning storage ---------------------------------------------------------------

@pytest.mark.parametrize("url", ["sqlite:///:memory:", "sqlite://",
                                 "sqlite:///file::memory:?cache=shared",
                                 "sqlite:///file:x?mode=memory&uri=true", "not a url"])
def test_unusable_storage_urls_are_refused(url):
    from quadbench.experiments.tune import check_storage

    with pytest.raises(qb.QuadbenchError) as exc:
        check_storage(url)
    assert "\n" not in str(exc.value) and "storage" in str(exc.value)
    assert check_storage("sqlite:///study.db") == "sqlite:///study.db"


def test_tune_refuses_an_in_memory_storage_in_one_line(tmp_path):
    out = tmp_path / "t"
    line = _one_line_2(_cli(*TUNE, "--storage", "sqlite:///:memory:", "--out", out))
    assert "in-memory" in line and not out.exists()


def test_tune_force_with_a_storage_starts_over_and_records_the_seed_used(tmp_path):
    import optuna

    from quadbench.files.gainsfile import load_gains

    db = tmp_path / "shared.db"
    url = f"sqlite:///{db}"
    a, b = tmp_path / "a", tmp_path / "b"
    assert _cli(*TUNE, "--storage", url, "--out", a).returncode == 0
    proc = _cli(*TUNE, "--storage", url, "--out", a, "--seed", "3", "--force")
    assert proc.returncode == 0, proc.stderr
    study = optuna.load_study(study_name="pd", storage=url)
    assert len(study.trials) == 2 and study.user_attrs["seeds"] == [3]  # really over
    rec = load_gains(a / "gains.toml").tuning["pd"]
    assert rec["seed"] == 3 and "seeds" not in rec
    # the budget is spent: seed 5 draws nothing, so the record names the seed used (3)
    proc = _cli(*TUNE, "--storage", url, "--out", b, "--seed", "5")
    assert proc.returncode == 0, proc.stderr
    rec = load_gains(b / "gains.toml").tuning["pd"]
    assert rec["seed"] == 3 and "seeds" not in rec
    assert optuna.load_study(study_name="pd", storage=url).user_attrs["seeds"] == [3]
    # a study quadbench did not make is never deleted
    other = f"sqlite:///{tmp_path / 'other.db'}"
    optuna.create_study(study_name="pd", storage=other)
    line = _one_line_2(_cli(*TUNE, "--storage", other, "--out", tmp_path / "c", "--force"))
    assert "not made by quadbench" in line
    assert optuna.load_study(study_name="pd", storage=other) is not None


# -- item 5: --plugin reaches the Dask workers ---------------------------------------------

def test_plugin_controllers_run_on_dask_local_workers(tmp_path):
    out = tmp_path / "d"
    proc = _cli("sweep", "--plugin", MY_PD, "--controllers", "my-pd", "--scenarios", "hover",
                "--duration", "0.5", "--dask-local", "1", "--out", out)
    assert proc.returncode == 0, proc.stderr
    df = qb.load_sweep(out)
    assert list(df["controller"]) == ["my-pd"] and list(df["status"]) == ["ok"]


# -- item 6: flags a sweep FILE decides are refused with the FILE --------------------------

@pytest.mark.parametrize("flag", [["--seeds", "3"], ["--scales", "0,1"], ["--duration", "1"],
                                  ["--mass-errors=-0.1,0.1"], ["--scenarios", "paper-ramp,hover"]])
def test_sweep_flags_cannot_be_combined_with_a_file(tmp_path, flag):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP_FILE)
    out = tmp_path / "o"
    line = _one_line_2(_cli("sweep", f, *flag, "--out", out))
    assert flag[0].split("=")[0] in line and "FILE" in line and "set it in the file" in line
    assert not out.exists()


# -- item 7: duplicate names ---------------------------------------------------------------

def test_duplicate_controllers_and_scenarios_are_refused_at_parse_time(tmp_path):
    from quadbench.experiments.sweep import parse_sweep

    line = _one_line_2(_cli("sweep", "--controllers", "pd,bsc,pd", "--scenarios", "hover",
                            "--out", tmp_path / "o"))
    assert "'pd' is listed twice" in line and not (tmp_path / "o").exists()
    f = tmp_path / "s.toml"
    f.write_text('controllers = ["pd"]\nscenarios = ["hover", "paper-ramp", "hover"]\n')
    line = _one_line_2(_cli("sweep", f, "--out", tmp_path / "o"))
    assert "scenarios" in line and "'hover' is listed twice" in line
    with pytest.raises(qb.QuadbenchError, match=r"grid.mass_error: 0.1 is listed twice"):
        parse_sweep({"controllers": ["pd"], "scenarios": ["hover"],
                     "grid": {"mass_error": [0.1, 0.1]}})
    line = _one_line_2(_cli("tune", "-c", "pd,pd", "--out", tmp_path / "t"))
    assert "'pd' is listed twice" in line
    from quadbench.experiments.tune import TuneSpec
    from quadbench.workflows import write_tuning

    with pytest.raises(qb.QuadbenchError, match="'pd' is listed twice"):
        write_tuning(tmp_path / "t", [TuneSpec("pd"), TuneSpec("pd")])
    assert not (tmp_path / "t").exists()


# -- item 8: load_sweep on foreign or malformed folders -----------------------------------

def _parquet(path: Path, **cols) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table(cols), path)


_ROW = {"scenario": ["hover"], "controller": ["pd"], "seed": [0], "status": ["ok"],
        "config_hash": ["h"]}


def _foreign(case: str, f: Path):
    import pandas as pd

    c = f / "chunk-000000.parquet"
    if case == "random parquet":
        pd.DataFrame({"a": [1.0, None], "b": ["x", "y"]}).to_parquet(c)
    elif case == "null run ids":
        _parquet(c, run_id=[None], **_ROW)
    elif case == "mixed types":
        _parquet(c, run_id=[0], **_ROW)
        _parquet(f / "chunk-000001.parquet", run_id=["one"], **_ROW)
    elif case == "nested column":
        _parquet(c, run_id=[0], **{**_ROW, "status": [["ok"]]})
    elif case == "truncated":
        _parquet(c, run_id=list(range(50)), **{k: v * 50 for k, v in _ROW.items()})
        c.write_bytes(c.read_bytes()[:300])
    elif case == "chunk is a folder":
        c.mkdir()
        _parquet(c / "x.parquet", a=[1])
    elif case.startswith("meta"):
        spec = {"meta list": ["x"], "meta names": {"controllers": "pd"},
                "meta ints": {"scenarios": [1, 2]}}[case]
        _parquet(c, run_id=[0], **_ROW)
        (f / "_sweep.json").write_text(json.dumps({"config_hash": "h", "spec": spec}))
    return f


@pytest.mark.parametrize("case", ["random parquet", "null run ids", "mixed types",
                                  "nested column", "truncated", "chunk is a folder",
                                  "meta list", "meta names", "meta ints"])
def test_load_sweep_refuses_foreign_folders_in_one_line(tmp_path, case):
    folder = tmp_path / "f"
    folder.mkdir()
    _foreign(case, folder)
    with pytest.raises(qb.QuadbenchError) as exc:
        qb.load_sweep(folder)
    assert "\n" not in str(exc.value) and str(folder) in str(exc.value)


@pytest.mark.parametrize("arg", [None, 3, "", b"/tmp", "file"])
def test_load_sweep_refuses_bad_arguments(tmp_path, arg):
    if arg == "file":
        arg = tmp_path / "a.txt"
        arg.write_text("x")
    with pytest.raises(qb.QuadbenchError, match="sweep folder"):
        qb.load_sweep(arg)


# -- item 9: a SweepSpec built in Python is validated like a file --------------------------

@pytest.mark.parametrize("kw, key", [
    ({"chunk_size": 0}, "chunk_size"),
    ({"grid": (("disturbance_scale", (0.0, math.nan)),)}, "disturbance_scale"),
    ({"grid": (("mass_eror", (0.1,)),)}, "grid.mass_eror"),
    ({"grid": (("mass_error", (0.1,)), ("mass_error", (0.2,)))}, "twice"),
    ({"seeds": 0}, "seeds"),
    ({"controllers": ("pd", "pd")}, "listed twice"),
    ({"mode": "random", "samples": 3}, "samples"),
    ({"gains": (("bsc", (("k", 1.0),)),)}, "bsc"),
])
def test_a_python_sweepspec_is_validated_like_a_file(tmp_path, kw, key):
    from quadbench.experiments.sweep import SweepSpec, check_sweep, run_sweep

    base = {"name": "py", "controllers": ("pd",), "scenarios": ("hover",), "duration": 0.5}
    if kw.get("mode") == "random":
        kw = {**kw, "grid": (("disturbance_scale", (1.0, 0.0)),)}  # high < low
        key = "disturbance_scale"
    spec = SweepSpec(**{**base, **kw})
    with pytest.raises(qb.QuadbenchError, match=key):
        check_sweep(spec)
    with pytest.raises(qb.QuadbenchError, match=key):
        run_sweep(spec, tmp_path / "o")
    assert not (tmp_path / "o").exists()


# -- item 10: the smaller ones ------------------------------------------------------------

def test_a_symlink_loop_as_out_is_called_a_loop(tmp_path):
    from quadbench.files.outdir import preflight

    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    for out in (tmp_path / "a", tmp_path / "a" / "sub"):
        with pytest.raises(qb.QuadbenchError, match="loop of symbolic links"):
            preflight(out)
    (tmp_path / "broken").symlink_to(tmp_path / "nowhere")
    with pytest.raises(qb.QuadbenchError, match="broken symbolic link"):
        preflight(tmp_path / "broken")


def test_toml_files_may_start_with_a_byte_order_mark(tmp_path):
    from quadbench.experiments.sweep import read_sweep_file
    from quadbench.files.config import TuneFile, load_config
    from quadbench.files.gainsfile import load_gains

    bom = "\ufeff"
    s = tmp_path / "s.toml"
    s.write_text(bom + SWEEP_FILE, encoding="utf-8")
    assert read_sweep_file(s).controllers == ("pd",)
    t = tmp_path / "t.toml"
    t.write_text(bom + 'controllers = ["pd"]\ntrials = 3\n', encoding="utf-8")
    assert load_config(t, TuneFile).trials == 3
    g = tmp_path / "g.toml"
    g.write_text(bom + "[gains.pd]\n", encoding="utf-8")
    assert "pd" in load_gains(g).gains


def test_screenshots_into_an_unwritable_out_is_one_line_exit_2(tmp_path):
    report = tmp_path / "report"
    report.mkdir()
    (report / "report.html").write_text("<html></html>")
    line = _one_line_2(_cli("screenshots", report, "--out", "/proc/shots"))
    assert "/proc" in line


def test_a_run_whose_metrics_overflow_is_not_ok():
    from quadbench.experiments.sweep import SweepSpec, chunk_runs, run_chunk

    # errors of 1e200 m: finite, but their squares overflow the metric sums
    spec = SweepSpec(name="inf", controllers=("pd",), scenarios=("paper-ramp",),
                     duration=1.0, grid=(("initial_offset", (0.0, 1e200)),))
    calm, wild = run_chunk(spec, chunk_runs(spec, 0))
    assert calm["status"] == "ok" and all(v is not None for k, v in calm.items()
                                          if k.startswith("rmse"))
    assert wild["status"] == "diverged" and wild["rmse_pos"] is None
    assert wild["collapse_time"] == pytest.approx(wild["t_end"])


def test_a_single_run_whose_metrics_overflow_is_not_ok_either():
    # the same rule as a sweep row's (one function decides both)
    import math

    import quadbench as qb

    x0 = np.zeros(12)
    x0[8] = 1e200
    res = qb.simulate("pd", "paper-ramp", duration=1.0, x0=x0)
    assert str(res.status) == "diverged" and math.isinf(res.metrics["rmse_pos"])
    assert res.collapse_time == pytest.approx(res.metrics["t_end"])
