"""Fuzz the command line as a careless or hostile user would (issue 12's closing table).

Run: ``python tests/fuzz_cli.py [--quick] [--seed N] [--out table.md]``. Every case runs
``python -m quadbench`` in a subprocess with a deadline and checks:

- **traceback**: "Traceback" (or a Python exception name at the start of a line) on stderr;
- **hang**: the deadline passed (the process is killed);
- **lost**: a sentinel file of the user's (placed in and next to every output folder) is
  missing or changed afterwards;
- **bad message**: a failure that is not exactly one line on stderr (exit 2), or an
  interrupt that does not print exactly the interrupted line with exit 130;
- **no resume**: after an interruption, kill or full disk, the same command (with room
  again) must complete and give the uninterrupted result.

- **wrong**: a silently wrong result (stdout of ``--json`` that is not the JSON, a batch
  row that differs from its single run, a NaN reward, a file outside ``--out`` touched);
- **left**: a process of the command still alive after it was killed, or its folder still
  locked (the rerun says "in use");
- **slow**: an interrupt that took more than 2 s to stop the command (each class notes the
  slowest).

It prints a Markdown table: class, cases, outcomes by exit status, and the counts.
Classes: bad values and overflow, special files, over-large and deep files, output paths,
bad scheduler URLs, concurrency, Ctrl-C at random moments, kill -9 at random moments,
disk full on a 16 MiB tmpfs (root only); and (issue 28) manifest tampering, kill -9 and
SIGTERM at random phases of ``paper``, Ctrl-C latency in a long run, a sweep chunk and an
endless plugin loop, hostile plugins, foreign dataset folders, Gymnasium inputs. Nothing
here is part of the test suite's timing; ``tests/test_inputs.py`` runs a quick in-process
sample of the value class.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from test_hardening_core import TEMPLATE  # the hostile plugins' template (a PD cascade)

INTERRUPTED = "quadbench: interrupted; run the same command again to resume"
PY = [sys.executable, "-m", "quadbench"]
_EXC = re.compile(r"^(Traceback|\w+(Error|Exception|Interrupt)\b)", re.M)


def _informational(line: str) -> bool:
    return bool(re.match(r"quadbench [\w -]+: ", line)) or line.startswith(
        ("quadbench: compiling ", "quadbench: compiled in "))


def _interrupted_line(err: str) -> bool:
    # the interruption is one line, the last; before it only progress lines of the work done
    lines = err.strip().splitlines()
    return bool(lines) and lines[-1] == INTERRUPTED and all(
        re.match(r"quadbench [\w -]+: ", ln) for ln in lines[:-1])


@dataclass
class Tally:
    cases: int = 0
    codes: collections.Counter = field(default_factory=collections.Counter)
    tracebacks: int = 0
    hangs: int = 0
    lost: int = 0
    bad_message: int = 0
    no_resume: int = 0
    wrong: int = 0
    left: int = 0
    slow: int = 0
    worst_latency: float = 0.0
    notes: list[str] = field(default_factory=list)


TABLE: dict[str, Tally] = collections.OrderedDict()


def _sentinels(*folders: Path) -> dict[Path, bytes]:
    out = {}
    for d in folders:
        d.mkdir(parents=True, exist_ok=True)
        p = d / "USER-thesis.tex"
        p.write_bytes(b"months of work " + os.urandom(8))
        out[p] = p.read_bytes()
    return out


def _lost(sent: dict[Path, bytes]) -> int:
    return sum(1 for p, b in sent.items() if not p.exists() or p.read_bytes() != b)


def run(cls: str, argv: list[str], *, timeout: float = 300, cwd: Path | None = None,
        sentinels: dict[Path, bytes] | None = None, expect: tuple[int, ...] = (0, 2),
        one_line: bool = True, note: str = "",
        stderr_ok: bool = False) -> subprocess.CompletedProcess | None:
    t = TABLE.setdefault(cls, Tally())
    t.cases += 1
    try:
        proc = subprocess.run(PY + argv, capture_output=True, text=True, timeout=timeout,
                              cwd=cwd, errors="replace")
    except subprocess.TimeoutExpired:
        t.hangs += 1
        t.codes["hang"] += 1
        t.notes.append(f"hang: {note or argv[:4]}")
        return None
    t.codes[proc.returncode] += 1
    if _EXC.search(proc.stderr):
        t.tracebacks += 1
        t.notes.append(f"traceback: {note or argv[:4]}: {proc.stderr[-300:]!r}")
    # progress lines of long work ("quadbench sweep: [3 s] ...") and the one-time compilation
    # notice are information, not messages about the input
    lines = [ln for ln in proc.stderr.strip().splitlines() if not _informational(ln)]
    if proc.returncode not in expect or (proc.returncode != 0 and one_line and len(lines) != 1) \
            or (proc.returncode == 0 and lines and not stderr_ok):  # a success: no more
        t.bad_message += 1
        t.notes.append(f"rc {proc.returncode}, {len(lines)} lines: {note or argv[:6]}: "
                       f"{proc.stderr[-200:]!r}")
    if sentinels is not None:
        n = _lost(sentinels)
        t.lost += n
        if n:
            t.notes.append(f"LOST {n} user files: {note or argv[:4]}")
    return proc


# -- value generators -------------------------------------------------------------------------

def junk_numbers(rng: random.Random) -> str:
    return rng.choice([
        "0", "-0", "-1", "1e308", "-1e308", "1e-308", "5e-324", "1e400", "nan", "inf", "-inf",
        "NaN", "1_000", "0x10", "", " ", "abc", "1,2", "1e9", "1e15", str(2**63), str(2**64),
        str(2**64 - 1), "9" * 400, "-" + "9" * 50, "1" * 5000, "1.5", "\u0661", "😀", "'",
        "--", "0" * 300 + "1", "+1", "1e-9", str(rng.uniform(-1e3, 1e3)),
        str(rng.randint(-10, 10**6)), "x" * 100_000,
    ])


def value_cases(rng: random.Random, n: int, tmp: Path) -> None:
    flags = {
        "run": ["--duration", "--dt", "--disturbance-scale", "--seed"],
        "sweep": ["--scales", "--mass-errors", "--seeds", "--duration"],
        "tune": ["--trials", "--seed", "--duration", "--jobs", "--scenarios"],
        "bench": ["--runs"],
        "animate": ["--fps", "--frames", "--duration", "--disturbance-scale"],
    }
    base = {
        "run": ["run", "-c", "bsc", "-s", "hover", "--json"],
        "sweep": ["sweep", "--controllers", "bsc", "--duration", "1"],
        "tune": ["tune", "-c", "pd", "--trials", "2", "--duration", "1", "--scenarios",
                 "hover"],
        "bench": ["bench", "--json"],
        "animate": ["animate", "hover", "-c", "bsc", "--duration", "1", "--frames", "3"],
    }
    names = ["bsc", "pd", "nope", "", "BSC", "all", "x" * 300, "../../etc", "bsc,pd,nope"]
    for i in range(n):
        cmd = rng.choice(list(flags))
        argv = list(base[cmd])
        for flag in rng.sample(flags[cmd], k=rng.randint(1, len(flags[cmd]))):
            val = junk_numbers(rng)
            argv += [f"{flag}={val}"]
        if rng.random() < 0.2 and cmd in ("run", "sweep", "tune"):
            argv[2] = rng.choice(names)
        out = tmp / f"v{i}"
        sent = _sentinels(out.parent)
        if cmd in ("sweep", "tune"):
            argv += ["--out", str(out)]
        if cmd == "animate":
            argv += ["--out", str(out) + ".gif"]
        if cmd == "bench" and not any(a.startswith("--runs=") for a in argv):
            continue
        if cmd == "bench":
            runs = next(a for a in argv if a.startswith("--runs="))[7:]
            try:
                if 0 < int(runs) <= 20000:  # a real benchmark: not what is fuzzed here
                    continue
            except ValueError:
                pass
        run("bad values, overflow", argv, timeout=300, sentinels=sent, note=" ".join(argv)[:80])


def special_file_cases(tmp: Path) -> None:
    d = tmp / "special"
    d.mkdir()
    fifo = d / "fifo.toml"
    os.mkfifo(fifo)
    loop = d / "loop.toml"
    loop.symlink_to(loop)
    dangling = d / "dangling.toml"
    dangling.symlink_to(d / "nowhere")
    sock_dir = d / "sockdir"
    sock_dir.mkdir()
    import socket

    s = socket.socket(socket.AF_UNIX)
    s.bind(str(d / "sock.toml"))
    files = [str(fifo), "/dev/zero", "/dev/null", "/dev/urandom", str(d), str(loop),
             str(dangling), str(d / "sock.toml"), "/proc/self/mem", "/etc/shadow"]
    for f in files:
        for argv in (["run", "--config", f, "--json"],
                     ["run", "-c", "bsc", "-s", "hover", "--gains", f],
                     ["sweep", f, "--out", str(tmp / "sp-out")],
                     ["tune", "--config", f, "--out", str(tmp / "sp-out")],
                     ["paper", "--quick", "--gains", f, "--out", str(tmp / "sp-out")]):
            run("special files", argv, timeout=60, expect=(2,), note=f"{argv[0]} {f}")
    for f in (str(fifo), "/dev/zero", str(d), str(d / "nope.npz")):
        target = f if f.endswith(".npz") else f
        run("special files", ["animate", target, "--out", str(tmp / "a.gif")], timeout=60,
            expect=(2,), note=f"animate {f}")
    # special files as run --save / animate --out targets
    for f in ("/dev/null", str(fifo), str(d)):
        run("special files", ["run", "-c", "bsc", "-s", "hover", "--duration", "1",
                              "--save", f + ("" if f.endswith(".csv") else "")],
            timeout=60, expect=(2,), note=f"--save {f}")
    s.close()


def large_and_deep_cases(tmp: Path) -> None:
    d = tmp / "large"
    d.mkdir()
    texts = {
        "1MiB+1.toml": "#" * (1 << 20) + "\n",
        "10MiB.toml": "# x\n" * (10 << 18),
        "deep-array.toml": "a = " + "[" * 100_000 + "]" * 100_000,
        "deep-inline.toml": "a = " + "{b = " * 5_000 + "1" + "}" * 5_000,
        "deep-tables.toml": "[" + ".".join(["t"] * 2_000) + "]\nx = 1\n",
        "wide.toml": "\n".join(f"k{i} = {i}" for i in range(60_000)),
        "long-string.toml": 'controller = "' + "b" * 900_000 + '"\nscenario = "hover"\n',
        "huge-int.toml": "seed = " + "9" * 10_000 + "\n",
        "binary.toml": None,
        "bom.toml": '\ufeffcontroller = "bsc"\nscenario = "hover"\n',
        "nul.toml": 'controller = "bsc\x00"\nscenario = "hover"\n',
    }
    for name, text in texts.items():
        p = d / name
        if text is None:
            p.write_bytes(os.urandom(4096))
        else:
            p.write_text(text)
        for argv in (["run", "--config", str(p), "--json"],
                     ["run", "-c", "bsc", "-s", "hover", "--gains", str(p)],
                     ["sweep", str(p), "--out", str(tmp / "lg-out")],
                     ["tune", "--config", str(p), "--out", str(tmp / "lg-out")]):
            # a byte-order mark is no error (issue 28): that file is a valid run file
            ok = (0, 2) if name == "bom.toml" else (2,)
            run("over-large and deep files", argv, timeout=120, expect=ok, note=name)


def output_path_cases(tmp: Path) -> None:
    d = tmp / "paths"
    d.mkdir()
    (d / "file").write_text("x")
    sent = _sentinels(d)
    targets = [str(d / "file"), str(d / "file" / "sub"), str(d / ("n" * 300)),
               str(d / "x" / ("n" * 250) / "y"), "/proc/self", "/dev/null", "/sys/kernel",
               ""]
    for t in targets:
        for argv in (["sweep", "--controllers", "bsc", "--duration", "1", "--out", t],
                     ["tune", "-c", "pd", "--trials", "2", "--duration", "1", "--out", t],
                     ["paper", "--quick", "--out", t],
                     ["run", "-c", "bsc", "-s", "hover", "--duration", "1", "--save",
                      t + ".csv"],
                     ["animate", "hover", "-c", "bsc", "--duration", "1", "--out", t + ".gif"]):
            # some of these are valid new paths (a sibling of a file): 0 or a one-line 2
            run("output paths", argv, timeout=300, sentinels=sent, note=f"{argv[0]} {t[:40]}")


def scheduler_cases(rng: random.Random, tmp: Path) -> None:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        closed = s.getsockname()[1]
    urls = ["", "localhost", "tcp://", "tcp://:1", "tcp://host", "tcp://127.0.0.1:0",
            "tcp://127.0.0.1:65536", "tcp://127.0.0.1:-1", "udp://127.0.0.1:8786",
            "http://127.0.0.1:8786", "tcp://[::1", "tcp://" + "a" * 300 + ":1",
            f"tcp://127.0.0.1:{closed}", "tcp://10.255.255.1:8786", "tls://127.0.0.1:1",
            "tcp://127.0.0.1:8786/path", "tcp://127.0.0.1:8786?x=1"]
    for u in urls:
        t0 = time.time()
        run("bad scheduler URLs", ["sweep", "--controllers", "bsc", "--duration", "1",
                                   "--scheduler", u, "--out", str(tmp / "sch")],
            timeout=90, expect=(2,), note=repr(u)[:40])
        if time.time() - t0 > 60:
            TABLE["bad scheduler URLs"].notes.append(f"slow ({time.time() - t0:.0f} s): {u}")


def _sweep_args(out: Path) -> list[str]:
    return ["sweep", "--controllers", "bsc,pd", "--scales", "0,0.05,0.1", "--seeds", "4",
            "--duration", "3", "--out", str(out)]


def _rows(out: Path) -> list[dict]:
    from quadbench.experiments.summary import load_rows

    return load_rows(out)


def concurrency_cases(tmp: Path, reference: Path, n_rounds: int) -> None:
    ref_rows = _rows(reference)
    for r in range(n_rounds):
        out = tmp / f"conc{r}"
        sent = _sentinels(out)
        procs = [subprocess.Popen(PY + _sweep_args(out), stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True) for _ in range(3)]
        t = TABLE.setdefault("concurrency (3 writers, one folder)", Tally())
        codes = []
        for p in procs:
            try:
                _, err = p.communicate(timeout=600)
            except subprocess.TimeoutExpired:
                p.kill()
                t.hangs += 1
                continue
            codes.append(p.returncode)
            t.cases += 1
            t.codes[p.returncode] += 1
            if _EXC.search(err):
                t.tracebacks += 1
            if p.returncode == 2 and ("in use" not in err or len(err.strip().splitlines()) != 1):
                t.bad_message += 1
                t.notes.append(f"refusal: {err[-200:]!r}")
        if codes.count(0) < 1:
            t.no_resume += 1
        t.lost += _lost(sent)
        # whoever won, the dataset is the uninterrupted one (or completes on a rerun)
        if _rows(out) != ref_rows:
            p = run("concurrency (3 writers, one folder)", _sweep_args(out), sentinels=sent)
            if p is None or _rows(out) != ref_rows:
                t.no_resume += 1


def _interrupt_case(cls: str, argv: list[str], delay: float, sig: int, sent: dict,
                    check, timeout: float = 600) -> None:
    t = TABLE.setdefault(cls, Tally())
    t.cases += 1
    p = subprocess.Popen(PY + argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    time.sleep(delay)
    try:
        if sig == signal.SIGINT:
            os.killpg(p.pid, signal.SIGINT)  # the whole process group, as a terminal does
        else:
            os.kill(p.pid, sig)
        _, err = p.communicate(timeout=timeout)
    except ProcessLookupError:
        _, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        t.hangs += 1
        t.codes["hang"] += 1
        t.notes.append(f"hang after signal at {delay:.2f} s: {argv[:3]}")
        return
    t.codes[p.returncode] += 1
    if _EXC.search(err):
        t.tracebacks += 1
        t.notes.append(f"traceback at {delay:.2f} s {argv[:2]}: {err[-400:]!r}")
    if sig == signal.SIGINT and p.returncode == 130 and not _interrupted_line(err):
        t.bad_message += 1
        t.notes.append(f"message at {delay:.2f} s: {err[-300:]!r}")
    if sig == signal.SIGINT and p.returncode not in (0, 130):
        t.bad_message += 1
        t.notes.append(f"rc {p.returncode} at {delay:.2f} s: {err[-300:]!r}")
    t.lost += _lost(sent)
    again = subprocess.run(PY + argv, capture_output=True, text=True, timeout=timeout)
    if again.returncode != 0 or not check():
        t.no_resume += 1
        t.notes.append(f"no resume after {delay:.2f} s {argv[:2]}: {again.stderr[-300:]!r}")
    t.lost += _lost(sent)


def interrupt_cases(rng: random.Random, tmp: Path, reference: Path, tune_ref: list,
                    n: int, sig: int, cls: str) -> None:
    ref_rows = _rows(reference)
    kinds = ["sweep", "tune", "tune-jobs", "run", "paper", "sweep-dask", "animate"]
    for i in range(n):
        kind = kinds[i % len(kinds)]
        out = tmp / f"{cls[:4]}{i}-{kind}"
        sent = _sentinels(out)
        if kind == "sweep":
            argv, delay = _sweep_args(out), rng.uniform(0, 12)
            check = lambda out=out: _rows(out) == ref_rows  # noqa: E731
        elif kind == "sweep-dask":
            argv, delay = _sweep_args(out) + ["--dask-local", "1"], rng.uniform(0, 25)
            check = lambda out=out: _rows(out) == ref_rows  # noqa: E731
        elif kind.startswith("tune"):
            argv = ["tune", "-c", "pd", "--trials", "8", "--duration", "5", "--out", str(out)]
            if kind == "tune-jobs":
                argv += ["--jobs", "2"]
            delay = rng.uniform(0, 15)
            if kind == "tune":
                check = lambda out=out: _tune_trials(out) == tune_ref  # noqa: E731
            else:
                check = lambda out=out: len(_tune_trials(out)) == 8  # noqa: E731
        elif kind == "run":
            argv = ["run", "-c", "bsc", "-s", "paper-ramp", "--disturbance-scale", "0.05",
                    "--save", str(out / "run.npz"), "--force"]
            delay = rng.uniform(0, 6)
            check = lambda out=out: (out / "run.npz").stat().st_size > 1000  # noqa: E731
        elif kind == "animate":
            argv = ["animate", "hover", "-c", "bsc", "--duration", "3", "--frames", "20",
                    "--out", str(out / "a.gif"), "--force"]
            delay = rng.uniform(0, 8)
            check = lambda out=out: (out / "a.gif").read_bytes()[:3] == b"GIF"  # noqa: E731
        else:
            argv = ["paper", "--quick", "--out", str(out), "--force"]
            delay = rng.uniform(0, 50)
            check = lambda out=out: (out / "report.html").exists()  # noqa: E731
        _interrupt_case(cls, argv, delay, sig, sent, check)


def _tune_trials(out: Path) -> list:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    study = optuna.load_study(study_name="pd", storage=f"sqlite:///{out / 'study.db'}")
    done = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    return [(t.params, t.value) for t in sorted(done, key=lambda t: t.number)]


def disk_full_cases(tmp: Path, reference: Path) -> None:
    # 16 MiB: a report embeds its plotting library (~5 MB), so a smaller disk never fits it
    cls = "disk full (16 MiB tmpfs)"
    if os.geteuid() != 0:
        TABLE.setdefault(cls, Tally()).notes.append("skipped: needs root to mount a tmpfs")
        return
    mnt = tmp / "tmpfs"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(mnt)]).returncode:
        TABLE.setdefault(cls, Tally()).notes.append("skipped: mount failed")
        return
    try:
        sent = _sentinels(mnt)
        cases = [
            ["run", "-c", "bsc", "-s", "paper-ramp", "--save", str(mnt / "r.csv")],
            ["run", "-c", "bsc", "-s", "paper-ramp", "--save", str(mnt / "r.mat")],
            ["paper", "--quick", "--out", str(mnt / "rep")],
            ["animate", "paper-ramp", "-c", "bsc", "--frames", "150", "--out",
             str(mnt / "a.gif")],
            ["sweep", "--controllers", "bsc,pd,smc", "--scales", "0,0.05,0.1,0.15",
             "--seeds", "3", "--duration", "2", "--out", str(mnt / "sw")],
            ["tune", "-c", "pd", "--trials", "4", "--duration", "2", "--scenarios", "hover",
             "--out", str(mnt / "tu")],
        ]
        for fill in (12_500_000, 15_900_000, 16_700_000):
            for argv in cases:
                filler = mnt / "filler"
                free = os.statvfs(mnt).f_bavail * os.statvfs(mnt).f_frsize
                filler.write_bytes(b"\0" * max(0, min(fill, free - 4096)))
                p = run(cls, argv, timeout=600, sentinels=sent, note=f"{argv[0]} fill {fill}")
                partial = [q for q in mnt.rglob(".*") if q.is_file()]
                if partial:
                    TABLE[cls].lost += 0
                    TABLE[cls].notes.append(f"temporary files left: {partial[:3]}")
                    TABLE[cls].bad_message += 1
                filler.unlink()
                if p is not None and p.returncode == 2:  # with room again, it completes
                    again = subprocess.run(PY + argv + (["--force"] if argv[0] in (
                        "run", "animate") else []), capture_output=True, text=True,
                        timeout=600)
                    err = again.stderr.strip()
                    if again.returncode == 2 and len(err.splitlines()) == 1 and (
                            "No space left" in err or "of disk" in err):
                        TABLE[cls].notes.append(f"{argv[0]}: larger than the empty disk, "
                                                "refused again in one line")
                    elif again.returncode != 0:
                        TABLE[cls].no_resume += 1
                        TABLE[cls].notes.append(f"no resume {argv[0]}: {again.stderr[-200:]}")
                for q in mnt.iterdir():  # start the next case empty (but the user's file)
                    if q not in sent:
                        shutil.rmtree(q) if q.is_dir() else q.unlink()
    finally:
        subprocess.run(["umount", str(mnt)])


# -- issue 28: manifests, kills of paper, interrupt latency, hostile plugins, Python entries ---

def _tamper(out: Path, victims: Path) -> None:
    # the manifest of a finished output folder, made to list the user's files outside it
    m = out / "_quadbench-manifest.json"
    doc = json.loads(m.read_text())
    (out / "_x").mkdir(exist_ok=True)
    link = out / "link-out.parquet"
    if not link.exists():
        link.symlink_to(victims / "USER-thesis.tex")
    (out / "dirlink").symlink_to(victims / "dir") if not (out / "dirlink").exists() else None
    doc["files"] = [*doc.get("files", []), "../victims/USER-thesis.tex",
                    str(victims / "USER-thesis.tex"), "_x/../../victims/USER-thesis.tex",
                    "link-out.parquet", "dirlink/USER-thesis.tex", "chunk-9999.parquet/../.."]
    doc["dirs"] = [*doc.get("dirs", []), "../victims/dir", str(victims / "dir"),
                   "_x/../../victims/dir", "dirlink", "..", "/"]
    m.write_text(json.dumps(doc))


def manifest_cases(tmp: Path) -> None:
    cls = "manifest tampering (--force)"
    victims = tmp / "victims"
    sent = _sentinels(victims, victims / "dir")
    small = {
        "sweep": ["sweep", "--controllers", "bsc", "--scales", "0,0.05", "--seeds", "2",
                  "--duration", "1"],
        "paper": ["paper", "--quick", "--controllers", "pd"],
        "tune": ["tune", "-c", "pd", "--trials", "2", "--duration", "1", "--scenarios",
                 "hover"],
    }
    for kind, argv in small.items():
        out = tmp / f"man-{kind}"
        subprocess.run(PY + argv + ["--out", str(out)], capture_output=True, timeout=900)
        if not (out / "_quadbench-manifest.json").exists():
            TABLE.setdefault(cls, Tally()).notes.append(f"{kind}: no first output to tamper")
            continue
        for force in (["--force"], []):
            _tamper(out, victims)
            p = run(cls, argv + ["--out", str(out), *force], timeout=900, sentinels=sent,
                    note=f"{kind} {' '.join(force)}")
            t = TABLE[cls]
            if p is not None and p.returncode:
                t.notes.append(f"{kind} {' '.join(force)}: {p.stderr.strip()[-160:]}")
            outside = [p for p in victims.rglob("*") if p not in sent and p.is_file()]
            if not (victims / "dir").is_dir() or outside:
                t.wrong += 1
                t.notes.append(f"{kind}: the victims' folder changed: {outside[:3]}")


def _alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def paper_kill_cases(rng: random.Random, tmp: Path, n: int) -> None:
    # kill -9 and SIGTERM anywhere in paper, "report: figures" (forked workers) included:
    # no process of the group survives, the folder is not left locked, the rerun completes
    cls = "kill -9 / SIGTERM in paper"
    argv0 = ["paper", "--quick", "--controllers", "pd", "--force"]
    t_start = time.monotonic()
    subprocess.run(PY + argv0 + ["--out", str(tmp / "pk-timing")], capture_output=True,
                   timeout=900)
    length = time.monotonic() - t_start  # the signals land anywhere in a run this long
    for i in range(2 * n):
        sig = signal.SIGKILL if i % 2 == 0 else signal.SIGTERM
        out = tmp / f"pk{i}"
        sent = _sentinels(out)
        t = TABLE.setdefault(cls, Tally())
        t.cases += 1
        p = subprocess.Popen(PY + argv0 + ["--out", str(out)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)
        time.sleep(rng.uniform(0.5, max(length - 0.5, 1.0)))
        t0 = time.monotonic()
        try:
            os.kill(p.pid, sig)  # the parent only: its children must not outlive it
        except ProcessLookupError:
            pass
        try:
            _, err = p.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            _, err = p.communicate()
            t.hangs += 1
            t.codes["hang"] += 1
            continue
        if sig == signal.SIGTERM and p.returncode == 143:
            t.worst_latency = max(t.worst_latency, time.monotonic() - t0)
        t.codes[p.returncode] += 1
        if _EXC.search(err):
            t.tracebacks += 1
            t.notes.append(f"traceback ({sig.name}): {err[-300:]!r}")
        if sig == signal.SIGTERM and p.returncode == 143 and \
                err.strip().splitlines()[-1:] != ["quadbench: terminated; run the same "
                                                  "command again to resume"]:
            t.bad_message += 1
            t.notes.append(f"SIGTERM message: {err[-200:]!r}")
        deadline = time.monotonic() + 5.0
        while _alive(p.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        if _alive(p.pid):
            t.left += 1
            t.notes.append(f"{sig.name}: processes of the group still alive after 5 s")
            os.killpg(p.pid, signal.SIGKILL)
        again = subprocess.run(PY + argv0 + ["--out", str(out)], capture_output=True,
                               text=True, timeout=900)
        if "in use" in again.stderr:
            t.left += 1
            t.notes.append(f"{sig.name}: the folder stayed locked: {again.stderr[-200:]!r}")
        elif again.returncode != 0 or not (out / "report.html").exists():
            t.no_resume += 1
            t.notes.append(f"no resume after {sig.name}: {again.stderr[-200:]!r}")
        t.lost += _lost(sent)


def _latency(cls: str, argv: list[str], delay: float, cwd: Path | None = None) -> float | None:
    t = TABLE.setdefault(cls, Tally())
    t.cases += 1
    p = subprocess.Popen(PY + argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True, cwd=cwd)
    time.sleep(delay)
    t0 = time.monotonic()
    os.killpg(p.pid, signal.SIGINT)
    try:
        _, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        t.hangs += 1
        t.codes["hang"] += 1
        return None
    took = time.monotonic() - t0
    t.codes[p.returncode] += 1
    t.worst_latency = max(t.worst_latency, took)
    if took > 2.0:
        t.slow += 1
        t.notes.append(f"{took:.2f} s to stop: {argv[:4]}")
    if _EXC.search(err):
        t.tracebacks += 1
    if p.returncode != 130 or not _interrupted_line(err):
        t.bad_message += 1
        t.notes.append(f"rc {p.returncode}: {err[-200:]!r}")
    return took


HOSTILE = {  # name: (imports, mischief, what must happen)
    "oob-u10": ("", "u[10] = 1.0", "refused"),
    "oob-big": ("", "u[100000] = 1.0", "refused"),
    "oob-neg": ("", "aux[-40] = 1.0", "refused"),
    "write-r": ("", "r[0] = x[8]", "refused"),
    "write-g": ("", "g[0] = g[0] + 1.0", "refused"),
    "write-x": ("", "x[8] = 0.0", "refused"),
    "helper-oob": ("from fz_helper import poke", "poke(u)", "refused"),
    "late-r": ("", "if t > 0.5:\n    r[0] = x[8]\n    r[1] = x[10]", "harmless"),
    "late-g": ("", "if t > 0.5:\n    g[0] = 40.0", "harmless"),
    "raises": ("", "if t > 0.3:\n    raise ValueError('boom')", "refused"),
    "printer": ("print('hello from import')", "print(t)", "json"),
    "exits": ("import sys\nsys.exit(7)", "", "refused"),
    "endless-now": ("", "k = 0.0\nwhile t >= 0.0:\n    k += 1.0\nu[3] = k", "refused"),
}

def _write_hostile(folder: Path) -> dict[str, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "fz_helper.py").write_text("from numba import njit\n@njit\ndef poke(u):\n"
                                         "    u[6] = 2.0\n")
    out = {}
    for name, (imports, mischief, _) in HOSTILE.items():
        indented = "\n".join("    " + ln for ln in mischief.splitlines())
        path = folder / f"{name.replace('-', '_')}.py"
        path.write_text(TEMPLATE.format(name=name, imports=imports, mischief=indented))
        out[name] = path
    return out


def hostile_plugin_cases(tmp: Path) -> None:
    cls = "hostile plugins"
    folder = tmp / "hostile"
    files = _write_hostile(folder)
    sent = _sentinels(folder)
    for name, path in files.items():
        want = HOSTILE[name][2]
        base = ["run", "--plugin", str(path), "-c", name, "-s", "paper-nominal",
                "--duration", "2", "--json"]
        # a plugin's own prints go to stderr (the "printer" prints at import and per step)
        p = run(cls, base, timeout=300, cwd=folder, sentinels=sent,
                expect=(2,) if want == "refused" else (0,), note=name,
                stderr_ok=want == "json")
        t = TABLE[cls]
        if p is None:
            continue
        if want in ("json", "harmless") and p.returncode == 0:
            try:
                single = json.loads(p.stdout)["metrics"]
            except (ValueError, KeyError):
                t.wrong += 1
                t.notes.append(f"{name}: stdout is not the JSON: {p.stdout[:120]!r}")
                continue
            if want == "harmless":
                # the same law in a sweep (a batch): its rows equal the single run
                out = tmp / f"hs-{name}"
                q = run(cls, ["sweep", "--plugin", str(path), "--controllers", name,
                              "--scenarios", "paper-nominal", "--seeds", "3", "--duration",
                              "2", "--out", str(out)], timeout=300, cwd=folder, note=name)
                if q is not None and q.returncode == 0:
                    rows = _rows(out)
                    if any(r["rmse_x"] != single["rmse_x"] for r in rows):
                        t.wrong += 1
                        t.notes.append(f"{name}: batch rows differ from the single run")
    # Ctrl-C in an endless loop that starts after the check's inputs
    endless = folder / "endless_later.py"
    endless.write_text(TEMPLATE.format(
        name="endless-later", imports="",
        mischief="    k = 0.0\n    while t >= 0.5:\n        k += 1.0\n    u[3] = k"))
    subprocess.run(PY + ["run", "--plugin", str(endless), "-c", "endless-later", "-s",
                         "hover", "--duration", "0.3"], capture_output=True, timeout=600)
    _latency("Ctrl-C latency: endless plugin loop", ["run", "--plugin", str(endless), "-c",
                                                     "endless-later", "-s", "hover",
                                                     "--duration", "2"], 6.0)


def latency_cases(rng: random.Random, tmp: Path, n: int) -> None:
    # Ctrl-C in a long single run and in a sweep chunk (compiled work of minutes): the
    # command stops within 2 s and the sweep resumes to the uninterrupted dataset
    subprocess.run(PY + ["run", "-c", "bsc", "-s", "hover", "--duration", "1"],
                   capture_output=True, timeout=600)
    for _ in range(n):
        _latency("Ctrl-C latency: long single run", ["run", "-c", "bsc", "-s", "hover",
                                                     "--duration", "40000"],
                 rng.uniform(3.0, 8.0))
    # 64 runs of 3e6 steps in one chunk: 10-20 s of compiled work
    sweep = ["sweep", "--controllers", "bsc", "--scenarios", "hover", "--seeds", "64",
             "--duration", "3000"]
    ref = tmp / "lat-ref"
    subprocess.run(PY + sweep + ["--out", str(ref)], capture_output=True, timeout=900)
    ref_rows = _rows(ref)
    cls = "Ctrl-C latency: sweep chunk"
    for i in range(n):
        out = tmp / f"lat-sweep{i}"
        sent = _sentinels(out)
        _latency(cls, sweep + ["--out", str(out)], rng.uniform(3.0, 8.0))
        t = TABLE[cls]
        again = subprocess.run(PY + sweep + ["--out", str(out)], capture_output=True,
                               text=True, timeout=900)
        if "in use" in again.stderr:
            t.left += 1
        elif again.returncode != 0 or _rows(out) != ref_rows:
            t.no_resume += 1
            t.notes.append(f"no resume: {again.stderr[-200:]!r}")
        t.lost += _lost(sent)


# Python entry points in a subprocess: each case prints one JSON line with its outcome
_PY_HARNESS = r"""
import json, sys, traceback
import numpy as np
from quadbench.errors import QuadbenchError
cases = json.loads(sys.argv[1])
for name, code in cases:
    out = {"case": name}
    try:
        value = eval(code, {"np": np, "__import__": __import__})
        out["outcome"] = "ok"
        out["wrong"] = bool(isinstance(value, float) and value != value)
    except QuadbenchError as exc:
        out["outcome"] = "refused"
        out["lines"] = len(str(exc).splitlines())
    except Exception as exc:
        out["outcome"] = "traceback"
        out["error"] = type(exc).__name__ + ": " + str(exc)[:200]
    print(json.dumps(out), flush=True)
"""

DATASET_CASES = [
    ("missing folder", "__import__('quadbench').load_sweep('{tmp}/nope')"),
    ("a file", "__import__('quadbench').load_sweep('{tmp}/ds/file.txt')"),
    ("empty folder", "__import__('quadbench').load_sweep('{tmp}/ds/empty')"),
    ("random parquet", "__import__('quadbench').load_sweep('{tmp}/ds/foreign')"),
    ("truncated chunk", "__import__('quadbench').load_sweep('{tmp}/ds/trunc')"),
    ("bad _sweep.json", "__import__('quadbench').load_sweep('{tmp}/ds/badmeta')"),
    ("int argument", "__import__('quadbench').load_sweep(7)"),
    ("None argument", "__import__('quadbench').load_sweep(None)"),
    ("bytes argument", "__import__('quadbench').load_sweep(b'/tmp')"),
]

GYM_CASES = [
    ("NaN action", "__import__('quadbench.envs', fromlist=['x']).TrackingEnv()"
     ".reset(seed=1) and float(__import__('quadbench.envs', fromlist=['x']).TrackingEnv()"
     ".step(np.full(4, np.nan))[1])"),
    ("NaN action after reset", "(lambda e: (e.reset(seed=1), float(e.step(np.full(4, np.nan))"
     "[1]))[1])(__import__('quadbench.envs', fromlist=['x']).TrackingEnv())"),
    ("inf action", "(lambda e: (e.reset(seed=1), float(e.step(np.full(4, np.inf))[1]))[1])"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingEnv())"),
    ("shape (5,)", "(lambda e: (e.reset(seed=1), e.step(np.zeros(5))))"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingEnv())"),
    ("shape (4, 1)", "(lambda e: (e.reset(seed=1), e.step(np.zeros((4, 1)))))"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingEnv())"),
    ("string action", "(lambda e: (e.reset(seed=1), e.step('abcd')))"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingEnv())"),
    ("complex action", "(lambda e: (e.reset(seed=1), e.step(np.zeros(4) + 1j)))"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingEnv())"),
    ("vector (16,) for 4", "(lambda e: (e.reset(seed=1), e.step(np.zeros(16))))"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingVectorEnv(4))"),
    ("vector (4, 1) for 4", "(lambda e: (e.reset(seed=1), e.step(np.zeros((4, 1)))))"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingVectorEnv(4))"),
    ("offset 1e308", "__import__('quadbench.envs', fromlist=['x'])"
     ".TrackingEnv(initial_offset=1e308).reset(seed=1)"),
    ("offset float32", "__import__('quadbench.envs', fromlist=['x'])"
     ".TrackingEnv(initial_offset=np.float32(0.1)).reset(seed=1) and 0.0"),
    ("control_period True", "__import__('quadbench.envs', fromlist=['x'])"
     ".TrackingEnv(control_period=True)"),
    ("seed np.int64", "__import__('quadbench.envs', fromlist=['x'])"
     ".TrackingVectorEnv(2).reset(seed=np.int64(1)) and 0.0"),
    ("seed -1", "__import__('quadbench.envs', fromlist=['x']).TrackingEnv().reset(seed=-1)"),
    ("seed 'a'", "__import__('quadbench.envs', fromlist=['x']).TrackingEnv().reset(seed='a')"),
    ("num_envs 10**6", "__import__('quadbench.envs', fromlist=['x']).TrackingVectorEnv(10**6)"),
    ("num_envs 0", "__import__('quadbench.envs', fromlist=['x']).TrackingVectorEnv(0)"),
    ("step before reset", "__import__('quadbench.envs', fromlist=['x']).TrackingEnv()"
     ".step(np.zeros(4))"),
    ("close twice", "(lambda e: (e.close(), e.close()))"
     "(__import__('quadbench.envs', fromlist=['x']).TrackingEnv())"),
]


def _dataset_folders(tmp: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = tmp / "ds"
    (d / "empty").mkdir(parents=True)
    (d / "file.txt").write_text("x")
    (d / "foreign").mkdir()
    pq.write_table(pa.table({"a": [1, 2], "b": ["x", None]}), d / "foreign" / "chunk-0000.parquet")
    pq.write_table(pa.table({"run_id": ["a", "b"]}), d / "foreign" / "chunk-0001.parquet")
    src = tmp / "ds-src"
    subprocess.run(PY + ["sweep", "--controllers", "bsc", "--scales", "0,0.05", "--seeds", "2",
                         "--duration", "1", "--out", str(src)], capture_output=True,
                   timeout=900)
    for name, damage in (("trunc", "chunk"), ("badmeta", "meta")):
        dst = d / name
        shutil.copytree(src, dst)
        if damage == "chunk":
            for c in dst.glob("chunk-*.parquet"):
                c.write_bytes(c.read_bytes()[:200])
        else:
            (dst / "_sweep.json").write_text('{"config_hash": "0123456789abcdef", "spec": '
                                             '{"controllers": 7, "seeds": "x"}}')


def python_cases(cls: str, cases: list[tuple[str, str]], tmp: Path) -> None:
    if cases is DATASET_CASES:
        _dataset_folders(tmp)
    filled = [(n, c.replace("{tmp}", str(tmp))) for n, c in cases]
    t = TABLE.setdefault(cls, Tally())
    for name, code in filled:  # one process per case: a case cannot hide another's hang
        t.cases += 1
        try:
            p = subprocess.run([sys.executable, "-c", _PY_HARNESS, json.dumps([[name, code]])],
                               capture_output=True, text=True, timeout=120)
        except subprocess.TimeoutExpired:
            t.hangs += 1
            t.codes["hang"] += 1
            t.notes.append(f"hang: {name}")
            continue
        try:
            res = json.loads(p.stdout.strip().splitlines()[-1])
        except (ValueError, IndexError):
            t.tracebacks += 1
            t.notes.append(f"{name}: harness died: {p.stderr[-200:]!r}")
            continue
        t.codes[res["outcome"]] += 1
        if res["outcome"] == "traceback":
            t.tracebacks += 1
            t.notes.append(f"{name}: {res['error']}")
        elif res["outcome"] == "refused" and res["lines"] != 1:
            t.bad_message += 1
        elif res.get("wrong"):
            t.wrong += 1
            t.notes.append(f"{name}: NaN")
        elif res["outcome"] == "ok":
            t.notes.append(f"accepted: {name}")



def table() -> str:
    head = ("| class | cases | outcomes (exit status: count) | tracebacks | hangs | files lost "
            "| bad messages | failed resumes | wrong results | left running or locked "
            "| stops > 2 s (slowest) |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
    rows = []
    tot = Tally()
    keys = ("cases", "tracebacks", "hangs", "lost", "bad_message", "no_resume", "wrong",
            "left", "slow")
    for cls, t in TABLE.items():
        codes = ", ".join(f"{k}: {v}" for k, v in sorted(t.codes.items(), key=str))
        worst = f" ({t.worst_latency:.2f} s)" if t.worst_latency else ""
        rows.append(f"| {cls} | {t.cases} | {codes} | {t.tracebacks} | {t.hangs} | {t.lost} "
                    f"| {t.bad_message} | {t.no_resume} | {t.wrong} | {t.left} "
                    f"| {t.slow}{worst} |")
        for k in keys:
            setattr(tot, k, getattr(tot, k) + getattr(t, k))
        tot.worst_latency = max(tot.worst_latency, t.worst_latency)
    rows.append(f"| **total** | {tot.cases} | | {tot.tracebacks} | {tot.hangs} | {tot.lost} | "
                f"{tot.bad_message} | {tot.no_resume} | {tot.wrong} | {tot.left} "
                f"| {tot.slow} ({tot.worst_latency:.2f} s) |")
    notes = [f"- {cls}: {n}" for cls, t in TABLE.items() for n in t.notes[:8]]
    return head + "\n".join(rows) + ("\n\nNotes:\n" + "\n".join(notes) if notes else "")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer cases per class")
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--out", help="also write the table to this Markdown file")
    ap.add_argument("--only", help="comma-separated class keys: values,special,large,paths,"
                    "scheduler,concurrency,ctrlc,kill,disk,manifest,paperkill,latency,"
                    "plugins,datasets,gym")
    ns = ap.parse_args()
    rng = random.Random(ns.seed)
    only = set(ns.only.split(",")) if ns.only else None
    tmp = Path(tempfile.mkdtemp(prefix="qb-fuzz-"))
    scale = 1 if ns.quick else 3
    t0 = time.time()

    def want(key: str) -> bool:
        return only is None or key in only

    try:
        _classes(ns, rng, tmp, scale, want)
    except BaseException as exc:  # a harness failure still prints what was measured
        TABLE.setdefault("harness", Tally()).notes.append(f"stopped: {exc!r}")
    text = table() + f"\n\n({time.time() - t0:.0f} s, seed {ns.seed})\n"
    return _finish(text, ns, tmp)


def _classes(ns: argparse.Namespace, rng: random.Random, tmp: Path, scale: int,
             want) -> None:
    if want("values"):
        value_cases(rng, 40 * scale, tmp / "values")
    if want("special"):
        special_file_cases(tmp)
    if want("large"):
        large_and_deep_cases(tmp)
    if want("paths"):
        output_path_cases(tmp)
    if want("scheduler"):
        scheduler_cases(rng, tmp)
    reference = tmp / "reference"
    tune_ref: list = []
    if want("concurrency") or want("ctrlc") or want("kill") or want("disk"):
        subprocess.run(PY + _sweep_args(reference), check=True, capture_output=True)
        ref_t = tmp / "tune-reference"
        subprocess.run(PY + ["tune", "-c", "pd", "--trials", "8", "--duration", "5", "--out",
                             str(ref_t)], check=True, capture_output=True)
        tune_ref = _tune_trials(ref_t)
    if want("concurrency"):
        concurrency_cases(tmp, reference, 2 * scale)
    if want("ctrlc"):
        interrupt_cases(rng, tmp, reference, tune_ref, 7 * scale, signal.SIGINT,
                        "Ctrl-C at random moments")
    if want("kill"):
        interrupt_cases(rng, tmp, reference, tune_ref, 7 * scale, signal.SIGKILL,
                        "kill -9 at random moments")
    if want("disk"):
        disk_full_cases(tmp, reference)
    if want("manifest"):
        manifest_cases(tmp)
    if want("paperkill"):
        paper_kill_cases(rng, tmp, 3 * scale)
    if want("latency"):
        latency_cases(rng, tmp, 2 * scale)
    if want("plugins"):
        hostile_plugin_cases(tmp)
    if want("datasets"):
        python_cases("foreign dataset folders", DATASET_CASES, tmp)
    if want("gym"):
        python_cases("Gymnasium inputs", GYM_CASES, tmp)


def _finish(text: str, ns: argparse.Namespace, tmp: Path) -> int:
    print(text)
    if ns.out:
        Path(ns.out).write_text(text)
    shutil.rmtree(tmp, ignore_errors=True)
    bad = sum(t.tracebacks + t.hangs + t.lost + t.bad_message + t.no_resume + t.wrong
              + t.left + t.slow for t in TABLE.values())
    return 1 if bad or "harness" in TABLE else 0


if __name__ == "__main__":
    sys.exit(main())
