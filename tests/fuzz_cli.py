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

It prints a Markdown table: class, cases, outcomes by exit status, and the four counts.
Classes: bad values and overflow, special files, over-large and deep files, output paths,
bad scheduler URLs, concurrency, Ctrl-C at random moments, kill -9 at random moments,
disk full on a 16 MiB tmpfs (root only). Nothing here is part of the test suite's timing;
``tests/test_inputs.py`` runs a quick in-process sample of the value class.
"""

from __future__ import annotations

import argparse
import collections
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
        one_line: bool = True, note: str = "") -> subprocess.CompletedProcess | None:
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
            or (proc.returncode == 0 and lines):  # a success prints nothing else on stderr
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
            run("over-large and deep files", argv, timeout=120, expect=(2,), note=name)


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


def table() -> str:
    head = ("| class | cases | outcomes (exit status: count) | tracebacks | hangs | files lost "
            "| bad messages | failed resumes |\n|---|---|---|---|---|---|---|---|\n")
    rows = []
    tot = Tally()
    for cls, t in TABLE.items():
        codes = ", ".join(f"{k}: {v}" for k, v in sorted(t.codes.items(), key=str))
        rows.append(f"| {cls} | {t.cases} | {codes} | {t.tracebacks} | {t.hangs} | {t.lost} "
                    f"| {t.bad_message} | {t.no_resume} |")
        tot.cases += t.cases
        tot.tracebacks += t.tracebacks
        tot.hangs += t.hangs
        tot.lost += t.lost
        tot.bad_message += t.bad_message
        tot.no_resume += t.no_resume
    rows.append(f"| **total** | {tot.cases} | | {tot.tracebacks} | {tot.hangs} | {tot.lost} | "
                f"{tot.bad_message} | {tot.no_resume} |")
    notes = [f"- {cls}: {n}" for cls, t in TABLE.items() for n in t.notes[:8]]
    return head + "\n".join(rows) + ("\n\nNotes:\n" + "\n".join(notes) if notes else "")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer cases per class")
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--out", help="also write the table to this Markdown file")
    ap.add_argument("--only", help="comma-separated class keys: values,special,large,paths,"
                    "scheduler,concurrency,ctrlc,kill,disk")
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


def _finish(text: str, ns: argparse.Namespace, tmp: Path) -> int:
    print(text)
    if ns.out:
        Path(ns.out).write_text(text)
    shutil.rmtree(tmp, ignore_errors=True)
    bad = sum(t.tracebacks + t.hangs + t.lost + t.bad_message + t.no_resume
              for t in TABLE.values())
    return 1 if bad or "harness" in TABLE else 0


if __name__ == "__main__":
    sys.exit(main())
