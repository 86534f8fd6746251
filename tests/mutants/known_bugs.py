"""Test of the tests: the plausible one-line bugs of issue 14, each applied alone.

Not collected by pytest. Run from the repository root, in the project's environment::

    python tests/mutants/known_bugs.py            # every bug
    python tests/mutants/known_bugs.py -k wind    # bugs whose name contains "wind"

Each bug is a one-line patch (an exact text replacement that must match exactly once) to a
scratch copy of ``src/``; the tests named for it run against that copy with
``NUMBA_DISABLE_JIT=1`` (no compilation) and ``PYTHONPATH`` on the copy. A bug is caught
when those tests fail. A patch that no longer applies (the code moved on) is reported as
such, never as caught. Exit status 1 if any bug is not caught or does not apply.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# (name, file under src/quadbench, text, replacement, pytest arguments)
BUGS: list[tuple[str, str, str, str, str]] = [
    ("paper model: gyroscopic term of roll flipped", "dynamics/paper.py",
     "- a2 * dtheta * omega_r", "+ a2 * dtheta * omega_r",
     "tests/test_physics_independent.py"),
    ("paper model: gyroscopic term of pitch flipped", "dynamics/paper.py",
     "+ a4 * dphi * omega_r", "- a4 * dphi * omega_r",
     "tests/test_physics_independent.py"),
    ("full model: rotor momentum term (roll row) flipped", "dynamics/rigid_body.py",
     "- wq * h - kr * wp", "+ wq * h - kr * wp", "tests/test_physics_independent.py"),
    ("full model: rotor momentum term (pitch row) flipped", "dynamics/rigid_body.py",
     "+ wp * h - kr * wq", "- wp * h - kr * wq", "tests/test_physics_independent.py"),
    ("integral backstepping: wrong coefficient of e1", "control/channels.py",
     "(1.0 - c1 * c1 + lam) * e1", "(1.0 + c1 * c1 + lam) * e1",
     "tests/test_law_theory.py -k ibs"),
    ("integral backstepping: wrong coefficient of chi", "control/channels.py",
     "- c1 * lam * chi", "- c2 * lam * chi", "tests/test_law_theory.py -k ibs"),
    ("sweep resume recomputes every chunk", "experiments/sweep.py",
     "todo = (i for i in range(spec.n_chunks) if i not in done_set)",
     "todo = (i for i in range(spec.n_chunks))",
     "tests/test_logic_edges.py -k 'sweep and not diverged'"),
    ("sweep guard against another sweep removed", "experiments/sweep.py",
     "if (stored is not None and stored != want) or other is not None:",
     "if False:", "tests/test_logic_edges.py -k 'sweep and not diverged'"),
    ("collapse check ignores pitch", "_core/engine.py",
     "elif (abs(xl[X_PHI]) >= opts[O_COLLAPSE_TILT] or abs(xl[X_THETA]) >= opts[O_COLLAPSE_TILT]",
     "elif (abs(xl[X_PHI]) >= opts[O_COLLAPSE_TILT]",
     "tests/test_logic_edges.py -k 'collapse and not diverged'"),
    ("collapse check uses another tilt threshold", "_core/engine.py",
     "elif (abs(xl[X_PHI]) >= opts[O_COLLAPSE_TILT] or abs(xl[X_THETA]) >= opts[O_COLLAPSE_TILT]",
     "elif (abs(xl[X_PHI]) >= 0.5 * math.pi or abs(xl[X_THETA]) >= 0.5 * math.pi",
     "tests/test_logic_edges.py -k 'collapse and not diverged'"),
    ("collapse check ignores the grace period", "_core/engine.py",
     "(t >= opts[O_COLLAPSE_GRACE] and en > opts[O_COLLAPSE_RADIUS])",
     "(en > opts[O_COLLAPSE_RADIUS])",
     "tests/test_logic_edges.py -k 'collapse and not diverged'"),
    ("wind drag force flipped", "_core/integrate.py",
     "+ kt * ld(b, DS + (D_WIND + i) * L + l) * w)",
     "- kt * ld(b, DS + (D_WIND + i) * L + l) * w)",
     "tests/test_physics_independent.py -k wind"),
    ("tuning collapse penalty of the wrong size", "experiments/tune.py",
     "self.collapse_penalty * (2.0 - flown)", "self.collapse_penalty * (1.0 - flown)",
     "tests/test_logic_edges.py -k tune"),
    ("tuning collapse penalty too large", "experiments/tune.py",
     "self.collapse_penalty * (2.0 - flown)", "self.collapse_penalty * (3.0 - flown)",
     "tests/test_logic_edges.py -k tune"),
]


def _apply(tree: Path, rel: str, old: str, new: str) -> str | None:
    path = tree / "src" / "quadbench" / rel
    text = path.read_text()
    n = text.count(old)
    if n != 1:
        return f"patch does not apply ({n} matches in {rel})"
    path.write_text(text.replace(old, new))
    return None


def main(argv: list[str] | None = None) -> int:
    """Apply each bug alone and report whether the suite catches it."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only bugs whose name contains this text")
    ap.add_argument("--tests", help="pytest arguments replacing every bug's own")
    ap.add_argument("--tests-rev", help="run the tests of this git revision instead")
    args = ap.parse_args(argv)
    bugs = [b for b in BUGS if args.k in b[0]]
    bad = 0
    passing: dict[str, bool] = {}  # test selection -> passes on the unpatched tree
    with tempfile.TemporaryDirectory(prefix="qb-known-bugs-") as tmp:
        for name, rel, old, new, tests in bugs:
            tree = Path(tmp) / "tree"
            shutil.rmtree(tree, ignore_errors=True)
            shutil.copytree(ROOT / "src", tree / "src", ignore=shutil.ignore_patterns(
                "__pycache__", "*.nbi", "*.nbc", "*.egg-info"))
            shutil.copy2(ROOT / "pyproject.toml", tree / "pyproject.toml")
            if args.tests_rev is None:
                shutil.copytree(ROOT / "tests", tree / "tests",
                                ignore=shutil.ignore_patterns("__pycache__"))
            else:
                archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.tests_rev,
                                          "tests"], check=True, capture_output=True).stdout
                subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
            if args.tests is not None:
                tests = args.tests
            env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(tree / "src"),
                       PYTHONDONTWRITEBYTECODE="1")
            if tests not in passing:  # a selection that fails anyway would catch everything
                base = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                                       "no:cacheprovider", *shlex.split(tests)], cwd=tree,
                                      env=env, capture_output=True, text=True)
                passing[tests] = base.returncode == 0
            if not passing[tests]:
                print(f"NO BASELINE  {name}: its tests fail without the bug ({tests})",
                      flush=True)
                bad += 1
                continue
            problem = _apply(tree, rel, old, new)
            if problem is not None:
                print(f"NOT APPLIED  {name}: {problem}", flush=True)
                bad += 1
                continue
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q",
                                   "-p", "no:cacheprovider", *shlex.split(tests)], cwd=tree,
                                  env=env, capture_output=True, text=True)
            secs = time.perf_counter() - t0
            failed = [ln for ln in proc.stdout.splitlines() if ln.startswith("FAILED")]
            if proc.returncode == 1 and failed:
                print(f"caught       {name} ({secs:.0f} s): {failed[0][7:]}", flush=True)
            else:
                bad += 1
                last = proc.stdout.strip().splitlines()[-1:] or ["(no output)"]
                print(f"NOT CAUGHT   {name} (pytest exit {proc.returncode}): {last[0]}",
                      flush=True)
    print(f"{len(bugs) - bad} of {len(bugs)} caught")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
