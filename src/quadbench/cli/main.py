"""Command-line interface (docs/model.md §10): ``quadbench run|paper|sweep|tune|...``.

A user's mistake (unknown name, bad value, a folder in use) prints one line on stderr and
exits with status 2; it never shows a traceback. Ctrl-C prints one line
(:data:`INTERRUPTED`) and exits with status 130, whatever was running (simulations,
Optuna trials, Dask); what was finished is kept and the same command resumes. SIGTERM (a
``kill``, a job scheduler's time limit) is handled the same way: one line
(:data:`TERMINATED`), the folder's lock released, status 143.

Output folders follow :mod:`quadbench.files.outdir`: one writer per folder, and ``--force``
removes only the files quadbench wrote there. ``paper``, ``sweep`` and ``tune`` parse their
arguments, call the Python function that does the work with the same safety
(:func:`quadbench.workflows.write_paper`, :func:`quadbench.workflows.write_sweep`,
:func:`quadbench.workflows.write_tuning`) and print what it returns.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any, NoReturn

from ..errors import QuadbenchError, quote

__all__ = ["INTERRUPTED", "TERMINATED", "main"]

INTERRUPTED = "quadbench: interrupted; run the same command again to resume"
"""The one line printed on Ctrl-C."""

TERMINATED = "quadbench: terminated; run the same command again to resume"
"""The one line printed on SIGTERM."""

_LINES: dict[int, str] = {signal.SIGINT: INTERRUPTED, signal.SIGTERM: TERMINATED}


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in one line with exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"quadbench: error: {message}\n")
        raise SystemExit(2)

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> Any:
        # argparse drops a "--" value (``--runs=--``) and hands the option an empty list,
        # bypassing its type; here "--" is the option's value like any other string
        if action.nargs is None and action.option_strings and arg_strings == ["--"]:
            value = self._get_value(action, "--")
            self._check_value(action, value)
            return value
        return super()._get_values(action, arg_strings)


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{quote(text)} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{quote(text)} is not a finite number")
    return v


def _int(text: str, low: int = -(2**63), high: int = 2**63 - 1) -> int:
    # every count reaches compiled code as an int64: a larger one would overflow there
    if len(text) > 100:  # int() of a huge string is slow, and no count needs 100 digits
        raise argparse.ArgumentTypeError(f"{quote(text)} is not an integer of at most "
                                         "100 digits")
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{quote(text)} is not an integer") from None
    if v < low:
        raise argparse.ArgumentTypeError(f"{quote(text)} must be >= {low}")
    if v > high:
        raise argparse.ArgumentTypeError(f"{quote(text)} must be <= {high}")
    return v


def _nonneg_int(text: str) -> int:
    return _int(text, low=0)


def _pos_int(text: str) -> int:
    return _int(text, low=1)


def _seed(text: str) -> int:
    # seeds are uint64 (quadbench._jit.rng.check_seed), the one range beyond int64
    try:
        return _int(text, low=0, high=2**64 - 1)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"{quote(text)} must be an integer in "
                                         "[0, 2**64)") from None


def _build_parser() -> _Parser:
    from .. import __version__

    p = _Parser(prog="quadbench", description="Quadrotor controller benchmark; the model, its "
                "corrections of the paper and every definition: docs/model.md.")
    p.add_argument("--version", action="version", version=f"quadbench {__version__}")
    plug = _Parser(add_help=False)
    plug.add_argument("--plugin", action="append", default=[], metavar="FILE.py",
                      help="load controllers from a plugin file (repeatable; also the "
                      "QUADBENCH_PLUGINS variable, paths separated by ':')")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", parents=[plug],
                       help="simulate one controller on one scenario")
    r.add_argument("-c", "--controller", help="controller name (or in --config)")
    r.add_argument("-s", "--scenario", help="scenario name (or in --config)")
    r.add_argument("--config", metavar="FILE", help="experiment file (TOML); flags override it")
    r.add_argument("--duration", type=_finite_float, help="simulated time [s]")
    r.add_argument("--dt", type=_finite_float, help="RK4 step [s]")
    r.add_argument("--disturbance-scale", type=_finite_float, default=None)
    r.add_argument("--actuators", choices=("ideal", "physical"))
    r.add_argument("--plant", choices=("paper", "full"))
    r.add_argument("--seed", type=_seed, help="noise seed, 0 <= N < 2**64")
    r.add_argument("--gains", metavar="FILE", help="gains file (TOML, e.g. from tune)")
    r.add_argument("--save", metavar="FILE", help="write the logged run to FILE.csv, "
                   ".parquet, .mat (MATLAB) or .npz")
    r.add_argument("--force", action="store_true", help="replace an existing --save FILE")
    r.add_argument("--log-every", type=_pos_int, default=None, metavar="N",
                   help="control steps between rows of the --save log (default 1: every step)")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--check", action="store_true",
                   help="check the controller instead: its run (at most 1 s) and a batch "
                        "with every index checked (plain Python), compared with the "
                        "compiled run")

    pp = sub.add_parser("paper", parents=[plug],
                       help="reproduce the paper and write the report")
    pp.add_argument("--out", default="report", help="output folder (default: report)")
    pp.add_argument("--quick", action="store_true", help="the paper's controllers only, "
                    "coarser breaking points, PNG figures only")
    pp.add_argument("--gains", metavar="FILE", help="use these gains instead of the defaults")
    pp.add_argument("--force", action="store_true", help="replace an earlier report in --out "
                    "(only the files quadbench wrote; other files are never touched)")
    pp.add_argument("--note", help="a note shown at the top of the report")
    pp.add_argument("--tuned", metavar="DIR", help="add a fair-comparison section: default vs "
                    "the tuned gains in DIR/gains.toml (from quadbench tune --out DIR)")
    pp.add_argument("--controllers", metavar="NAME,...", help="the report's controller set, "
                    "comma-separated (default: every registered controller)")

    sw = sub.add_parser("sweep", parents=[plug],
                       help="run a sweep (a TOML file, or flags for a simple grid)")
    sw.add_argument("file", nargs="?", help="sweep description (TOML)")
    sw.add_argument("--controllers", help="comma-separated names (instead of a file)")
    # no argparse defaults for the flags a sweep FILE decides: the command tells a flag
    # given from one left out (quadbench.cli.commands.sweep fills in the defaults)
    sw.add_argument("--scenarios", help="comma-separated names (default: paper-ramp)")
    sw.add_argument("--scales", help="disturbance scales, comma-separated (default: 1)")
    sw.add_argument("--mass-errors",
                    help="model mass errors, e.g. --mass-errors=-0.2,0,0.2 (default: 0)")
    sw.add_argument("--seeds", type=_pos_int, help="seeds per grid cell (>= 1; default: 1)")
    sw.add_argument("--duration", type=_finite_float)
    sw.add_argument("--out", default="results", help="dataset folder (default: results)")
    sw.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://HOST:8786")
    sw.add_argument("--dask-local", type=_nonneg_int, default=0, metavar="N",
                    help="start a local Dask cluster with N workers")

    sw.add_argument("--gains", metavar="FILE", help="gains file (TOML, e.g. from tune)")
    sw.add_argument("--force", action="store_true",
                    help="delete the earlier sweep in --out (only the files quadbench wrote) "
                    "and start again")

    tu = sub.add_parser("tune", parents=[plug],
                       help="tune a controller's gains (Optuna), resumable")
    tu.add_argument("-c", "--controller", help="name, comma-separated names, or 'all'")
    tu.add_argument("--config", metavar="FILE", help="tuning file (TOML); flags override it")
    tu.add_argument("--force", action="store_true",
                    help="discard the studies and gains quadbench wrote in --out and start "
                    "again")
    tu.add_argument("--scenarios", help="objective scenario set, NAME[:SCALE],... (default: "
                    "paper-nominal, paper-ramp:0.05, lemniscate-dryden, helix-noise)")
    tu.add_argument("--trials", type=_pos_int, help="trial budget per study (default 40)")
    tu.add_argument("--sampler", choices=("tpe", "cmaes"))
    tu.add_argument("--seed", type=_seed, help="sampler seed (default 0); machines "
                    "sharing one study through --storage should each use their own")
    tu.add_argument("--setting", choices=("ideal", "physical"))
    tu.add_argument("--duration", type=_finite_float, help="override scenario durations [s]")
    tu.add_argument("--out", default="tuned", help="folder for gains.toml and the default "
                    "SQLite study (default: tuned)")
    tu.add_argument("--storage", help="Optuna storage URL (default: sqlite:///OUT/study.db)")
    tu.add_argument("--jobs", type=_pos_int, help="parallel trials (threads, default 1)")

    an = sub.add_parser("animate", parents=[plug],
                       help="3D animation of a run (GIF, or MP4 with ffmpeg)")
    an.add_argument("run", metavar="RUN_OR_SCENARIO",
                    help="a run saved with run --save FILE.npz, or a scenario name (with -c)")
    an.add_argument("-c", "--controller", help="controller to simulate (scenario input)")
    an.add_argument("--out", required=True, help="FILE.gif or FILE.mp4")
    an.add_argument("--duration", type=_finite_float, help="simulated time [s]")
    an.add_argument("--disturbance-scale", type=_finite_float)
    an.add_argument("--fps", type=_pos_int, default=20)
    an.add_argument("--frames", type=_pos_int, default=150, help="most frames (>= 2)")
    an.add_argument("--force", action="store_true", help="replace an existing --out file")

    sub.add_parser("list", parents=[plug], help="list controllers, scenarios, trajectories, "
                   "disturbances, presets")

    sh = sub.add_parser("screenshots", help="PNG pictures of a report's paper and comparison "
                        "sections, taken in headless Chromium (the README's)")
    sh.add_argument("report", metavar="REPORT",
                    help="folder written by quadbench paper, or its report.html")
    sh.add_argument("--out", default="docs/img", help="folder for the PNG files")

    b = sub.add_parser("bench", parents=[plug],
                       help="measure engine speed (ns per run-step)")
    b.add_argument("--json", action="store_true")
    b.add_argument("--runs", type=_pos_int, default=1000, help="runs in the batch")
    return p


_interrupted = False
_signum: int = signal.SIGINT  # the signal that interrupted the command (its exit status: 128 + it)


def _silence_stderr() -> None:
    # after the one line, nothing else: library shutdown noise (threads, Dask, Optuna) is
    # not the user's business
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
        sys.stderr = open(os.devnull, "w")  # noqa: SIM115 - lives until the process ends
    except OSError:
        pass


def _on_signal(signum: int, frame: Any) -> None:
    # SIGINT and SIGTERM: one line, then unwind as a KeyboardInterrupt, so that every
    # ``finally`` runs (locks released, scratch removed) and compiled work is halted
    global _interrupted, _signum
    if not _interrupted:
        _interrupted = True
        _signum = signum
        try:
            sys.stderr.flush()
            os.write(2, (_LINES.get(signum, INTERRUPTED) + "\n").encode())
        except (OSError, ValueError):
            pass
        _silence_stderr()
    raise KeyboardInterrupt


_COMMANDS = {"run": "run", "list": "listing", "bench": "bench", "paper": "paper",
             "sweep": "sweep", "tune": "tune", "animate": "animate", "screenshots": "screenshots"}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``quadbench`` console script; returns the exit status."""
    global _interrupted, _signum
    _interrupted = False
    _signum = signal.SIGINT
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for sig in _LINES:
            previous[sig] = signal.signal(sig, _on_signal)
    try:
        try:
            ns = _build_parser().parse_args(argv)
        except SystemExit as exc:  # a usage error (2), --help or --version (0)
            return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        # one module per command, imported when it runs (the package stays light)
        module = importlib.import_module(f".commands.{_COMMANDS[ns.command]}", __package__)
        handler = module.command
        if getattr(ns, "plugin", None):
            from ..control.plugins import load_plugins

            load_plugins(ns.plugin)
        status = handler(ns)
        return 128 + _signum if _interrupted else status
    except QuadbenchError as exc:
        if _interrupted:
            return 128 + _signum
        sys.stderr.write(f"quadbench: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        if not _interrupted:  # raised without our handler (e.g. main called from a thread)
            sys.stderr.write(INTERRUPTED + "\n")
        return 128 + _signum
    except OSError as exc:  # the machine, not the user: one line, no traceback
        if _interrupted:
            return 128 + _signum
        sys.stderr.write(f"quadbench: error: {exc.strerror or exc}"
                         + (f": {quote(exc.filename)}" if exc.filename else "") + "\n")
        return 1
    except BaseException:
        if _interrupted:  # whatever the interrupt turned into while unwinding
            return 128 + _signum
        raise
    finally:
        if _interrupted:
            # CPython quirk: a KeyboardInterrupt raised inside code run by exec() of a
            # string (SciPy runs "from numpy import *" that way while importing) sets an
            # interpreter flag that makes the process kill itself with SIGINT at exit even
            # though the interrupt was handled here; the next exec() of a string resets it
            exec("pass", {})  # noqa: S102 - a constant, to reset that flag
        # as the process's entry point (no argv): the work is over, so a late Ctrl-C or
        # SIGTERM during interpreter shutdown is ignored rather than killing the process
        # with the signal's status; called in-process (argv given), the caller's handlers
        # return
        done = _interrupted or argv is None
        for signo, handler_was in previous.items():
            signal.signal(signo, signal.SIG_IGN if done else handler_was)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
