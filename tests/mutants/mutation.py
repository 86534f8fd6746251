"""Mutation testing of the physics and logic modules with cosmic-ray (issue 14).

Not collected by pytest. Configuration: ``[tool.quadbench.mutation]`` in ``pyproject.toml``
(module groups, the tests each group runs, the operators kept, the timeout).

Run (from the repository root, in the project's virtual environment)::

    python tests/mutants/mutation.py                 # every group, every mutant
    python tests/mutants/mutation.py -g dynamics -g metrics --sample 100

What it does, per group: copies ``src/``, ``tests/`` and ``pyproject.toml`` into a scratch
folder (cosmic-ray edits the source on disk, so the working tree is never touched), writes
a cosmic-ray config, ``cosmic-ray init``, marks as skipped the mutants of operators not
kept (see the pyproject table) and, for files with a ``lines`` pattern, those on lines
that do not match it, optionally keeps a seeded random sample, then ``cosmic-ray exec``
with ``NUMBA_DISABLE_JIT=1`` (no mutant pays a compilation) and ``PYTHONPATH`` on the
copy. The report lists, per group, killed /
survived / timed out / incompetent and the score ``killed / (killed + survived)``, then
every surviving mutant with its diff (``--report FILE`` writes it to a file as well).
cosmic-ray counts a timeout as killed; here timeouts are reported apart, because on a
loaded machine a slow suite times out without any test failing: give the group a larger
``timeout`` and ``--recheck`` the kept session (a mutant that makes a loop endless times
out again, and is then rightly counted as killed).
"""

from __future__ import annotations

import argparse
import os
import random
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

# the cosmic-ray next to this interpreter (the venv need not be activated), else on PATH
_NEXT = Path(sys.executable).with_name("cosmic-ray")
_COSMIC_RAY = [str(_NEXT)] if _NEXT.exists() else ["cosmic-ray"]
ROOT = Path(__file__).resolve().parents[2]


def _config() -> dict:
    with open(ROOT / "pyproject.toml", "rb") as fh:
        return tomllib.load(fh)["tool"]["quadbench"]["mutation"]


def _copy_tree(dest: Path, tests_rev: str | None) -> None:
    shutil.copytree(ROOT / "src", dest / "src", ignore=shutil.ignore_patterns(
        "__pycache__", "*.nbi", "*.nbc", "*.egg-info"))
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")
    if tests_rev is None:
        shutil.copytree(ROOT / "tests", dest / "tests",
                        ignore=shutil.ignore_patterns("__pycache__"))
    else:  # the suite as it was at another commit (the BEFORE score)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", tests_rev, "tests"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    (dest / "tests" / "mutants").mkdir(exist_ok=True)


def _write_config(path: Path, modules: list[str], test_args: str, timeout: float) -> None:
    cmd = f"{sys.executable} -m pytest -x -q -p no:cacheprovider {test_args}"
    mods = ", ".join(repr(m) for m in modules)
    path.write_text(
        "[cosmic-ray]\n"
        f"module-path = [{mods}]\n"
        f"timeout = {float(timeout)}\n"
        "excluded-modules = []\n"
        f"test-command = {cmd!r}\n"
        "[cosmic-ray.distributor]\nname = \"local\"\n")


def _filter(session: Path, work: Path, keep_ops: list[str], lines: dict[str, str],
            sample: int | None, seed: int) -> tuple[int, int, int]:
    """Skip unwanted mutants; return (run, eligible, total)."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    keep = re.compile("|".join(f"(?:{k})" for k in keep_ops))
    texts: dict[str, list[str]] = {}
    with use_db(str(session), WorkDB.Mode.open) as db:
        items = list(db.pending_work_items)
        wanted = []
        for item in items:
            mut = item.mutations[0]
            rel = str(Path(mut.module_path))
            ok = keep.fullmatch(mut.operator_name) is not None
            pattern = next((p for f, p in lines.items() if rel.endswith(f)), None)
            if ok and pattern is not None:
                src = texts.setdefault(rel, (work / rel).read_text().splitlines())
                ok = re.search(pattern, src[mut.start_pos[0] - 1]) is not None
            if ok:
                wanted.append(item)
        eligible = len(wanted)
        if sample is not None and sample < len(wanted):
            wanted.sort(key=lambda it: (str(it.mutations[0].module_path),
                                        it.mutations[0].operator_name,
                                        it.mutations[0].occurrence))
            wanted = random.Random(seed).sample(wanted, sample)
        chosen = {it.job_id for it in wanted}
        skip = [it.job_id for it in items if it.job_id not in chosen]
        if skip:
            db.set_multiple_results(skip, WorkResult(output="filtered",
                                                     worker_outcome=WorkerOutcome.SKIPPED))
    return len(chosen), eligible, len(items)


def _summary(session: Path, work: Path) -> tuple[dict[str, int], list[str]]:
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import TestOutcome, WorkerOutcome

    counts = {"killed": 0, "survived": 0, "timeout": 0, "incompetent": 0, "pending": 0}
    survivors = []
    with use_db(str(session), WorkDB.Mode.open) as db:
        results = dict(db.results)
        for item in db.work_items:
            res = results.get(item.job_id)
            mut = item.mutations[0]
            if res is None:
                counts["pending"] += 1
                continue
            if res.worker_outcome == WorkerOutcome.SKIPPED:
                continue
            if res.worker_outcome != WorkerOutcome.NORMAL:
                counts["incompetent"] += 1
            elif res.test_outcome == TestOutcome.SURVIVED:
                counts["survived"] += 1
                rel = Path(mut.module_path)
                survivors.append(f"{rel}:{mut.start_pos[0]} {mut.operator_name} "
                                 f"#{mut.occurrence}\n{res.diff or ''}")
            elif res.test_outcome == TestOutcome.INCOMPETENT:
                counts["incompetent"] += 1
            elif res.output == "timeout":  # cosmic-ray counts these as killed
                counts["timeout"] += 1
            else:
                counts["killed"] += 1
    return counts, survivors


def _recheck(work: Path, groups: list[dict], cfg: dict, args: argparse.Namespace) -> int:
    import sqlite3

    tree = work / "tree"
    shutil.rmtree(tree / "tests")
    shutil.copytree(ROOT / "tests", tree / "tests", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(ROOT / "pyproject.toml", tree / "pyproject.toml")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(tree / "src"),
               PYTHONDONTWRITEBYTECODE="1")
    out_lines = []
    for g in groups:
        session = work / f"{g['name']}.sqlite"
        if not session.exists():
            continue
        conf = work / f"{g['name']}.toml"
        test_args = args.tests if args.tests is not None else g["tests"]
        _write_config(conf, g["paths"], test_args, g.get("timeout", cfg["timeout"]))
        base = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                               "no:cacheprovider", *shlex.split(test_args)], cwd=tree,
                              env=env, capture_output=True, text=True)
        if base.returncode != 0:
            print(f"[{g['name']}] the tests fail on the unmutated tree", file=sys.stderr)
            return 1
        with sqlite3.connect(session) as con:
            n = con.execute("DELETE FROM work_results WHERE test_outcome = 'SURVIVED' "
                            "OR output = 'timeout'").rowcount
        print(f"[{g['name']}] re-running {n} surviving or timed-out mutants", flush=True)
        subprocess.run([*_COSMIC_RAY, "exec", str(conf), str(session)], cwd=tree, env=env,
                       check=True)
        out_lines.extend(_report_group(g["name"], session, tree))
    text = "\n".join(out_lines) + "\n"
    print(text)
    if args.report is not None:
        args.report.write_text(text)
    return 0


def _report_group(name: str, session: Path, tree: Path) -> list[str]:
    counts, survivors = _summary(session, tree)
    done = counts["killed"] + counts["survived"]
    score = 100.0 * counts["killed"] / done if done else float("nan")
    line = (f"[{name}] killed {counts['killed']}, survived {counts['survived']}, "
            f"timed out {counts['timeout']}, incompetent {counts['incompetent']}, "
            f"pending {counts['pending']}: score {score:.1f} % (timeouts apart)")
    print(line, flush=True)
    return [line, *(f"  survived: {s}" for s in survivors)]


def main(argv: list[str] | None = None) -> int:
    """Run the configured groups and print the scores."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-g", "--group", action="append", help="group name (default: all)")
    ap.add_argument("--sample", type=int, help="mutants per group, seeded random sample")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tests-rev", help="run the tests of this git revision (BEFORE score)")
    ap.add_argument("--tests", help="pytest arguments replacing every group's own")
    ap.add_argument("--keep", type=Path, help="keep the scratch folder here")
    ap.add_argument("--recheck", type=Path, metavar="DIR",
                    help="a folder kept by --keep: run its surviving mutants again against "
                         "the current tests (the other results stand)")
    ap.add_argument("--count-only", action="store_true", help="count the mutants, run none")
    ap.add_argument("--report", type=Path, help="also write the report to this file")
    args = ap.parse_args(argv)
    cfg = _config()
    groups = [g for g in cfg["groups"] if not args.group or g["name"] in args.group]
    if args.group and len(groups) != len(set(args.group)):
        known = ", ".join(g["name"] for g in cfg["groups"])
        print(f"unknown group in {args.group}; known: {known}", file=sys.stderr)
        return 2
    if args.recheck is not None:
        return _recheck(args.recheck, groups, cfg, args)
    work = Path(tempfile.mkdtemp(prefix="qb-mutants-")) if args.keep is None else args.keep
    work.mkdir(parents=True, exist_ok=True)
    _copy_tree(work / "tree", args.tests_rev)
    tree = work / "tree"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(tree / "src"),
               PYTHONDONTWRITEBYTECODE="1")
    out_lines = []
    for g in groups:
        name = g["name"]
        conf = work / f"{name}.toml"
        session = work / f"{name}.sqlite"
        test_args = args.tests if args.tests is not None else g["tests"]
        _write_config(conf, g["paths"], test_args, g.get("timeout", cfg["timeout"]))
        subprocess.run([*_COSMIC_RAY, "init", str(conf), str(session)], cwd=tree, env=env,
                       check=True)
        # the unmutated tree must pass, or every mutant would count as killed
        base = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                               "no:cacheprovider", *shlex.split(test_args)], cwd=tree,
                              env=env, capture_output=True, text=True)
        if base.returncode != 0:
            tail = base.stdout.strip().splitlines()[-1:] or ["(no output)"]
            print(f"[{name}] the tests fail on the unmutated tree: {tail[0]}",
                  file=sys.stderr)
            return 1
        run, eligible, total = _filter(session, tree, cfg["operators"], g.get("lines", {}),
                                       args.sample, args.seed)
        print(f"[{name}] {total} mutants, {eligible} of kept operators/lines, running {run}",
              flush=True)
        if args.count_only:
            continue
        subprocess.run([*_COSMIC_RAY, "exec", str(conf), str(session)], cwd=tree, env=env,
                       check=True)
        out_lines.extend(_report_group(name, session, tree))
    text = "\n".join(out_lines) + "\n"
    print(text)
    if args.report is not None:
        args.report.write_text(text)
    if args.keep is None:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
