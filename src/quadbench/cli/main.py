"""Command-line interface (docs/model.md §10): ``quadbench run|paper|sweep|tune|...``.

A user's mistake (unknown name, bad value, a folder in use) prints one line on stderr and
exits with status 2; it never shows a traceback. Ctrl-C prints one line
(:data:`INTERRUPTED`) and exits with status 130, whatever was running (simulations,
Optuna trials, Dask); what was finished is kept and the same command resumes.

Output folders follow :mod:`quadbench.files.outdir`: one writer per folder, and ``--force``
removes only the files quadbench wrote there. ``paper``, ``sweep`` and ``tune`` parse their
arguments, call the Python function that does the work with the same safety
(:func:`quadbench.experiments.paper.write_paper`,
:func:`quadbench.experiments.sweep.write_sweep`,
:func:`quadbench.experiments.tune.write_tuning`) and print what it returns.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any, NoReturn

from ..errors import QuadbenchError, quote

__all__ = ["INTERRUPTED", "main"]

INTERRUPTED = "quadbench: interrupted; run the same command again to resume"
"""The one line printed on Ctrl-C."""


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


def _int(text: str) -> int:
    if len(text) > 100:  # int() of a huge string is slow, and no count needs 100 digits
        raise argparse.ArgumentTypeError(f"{quote(text)} is not an integer of at most "
                                         "100 digits")
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{quote(text)} is not an integer") from None


def _nonneg_int(text: str) -> int:
    v = _int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"{quote(text)} must be >= 0")
    return v


def _pos_int(text: str) -> int:
    v = _int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"{quote(text)} must be >= 1")
    return v


def _seed(text: str) -> int:
    v = _int(text)
    if not 0 <= v < 2**64:
        raise argparse.ArgumentTypeError(f"{quote(text)} must be in [0, 2**64)")
    return v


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
    sw.add_argument("--scenarios", default="paper-ramp", help="comma-separated names")
    sw.add_argument("--scales", default="1", help="disturbance scales, comma-separated")
    sw.add_argument("--mass-errors", default="0",
                    help="model mass errors, e.g. --mass-errors=-0.2,0,0.2")
    sw.add_argument("--seeds", type=_pos_int, default=1, help="seeds per grid cell (>= 1)")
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


def _cmd_run(ns: argparse.Namespace) -> int:
    from ..sim import prepare, run_setup
    from .progress import compile_kernels, tasks_for

    overrides: dict[str, Any] = {}
    controller, scenario = ns.controller, ns.scenario
    if ns.config is not None:
        from ..files.config import RunConfig, load_config

        cfg = load_config(ns.config, RunConfig)
        controller = controller or cfg.controller
        scenario = scenario or cfg.scenario
        if controller != cfg.controller and cfg.gains is not None:
            raise QuadbenchError(f"{quote(ns.config)} sets gains for {cfg.controller!r}, but -c "
                                 f"chose {quote(controller)}")
        # --dt keeps the file's control period (re-checked against the new dt)
        overrides.update(cfg.overrides(dt=ns.dt, source=ns.config))
    if controller is None or scenario is None:
        raise QuadbenchError("give -c NAME and -s SCENARIO (or a --config file that sets "
                             "controller and scenario)")
    overrides["log_every"] = 0
    save = None
    if ns.save is not None:
        from ..files.export import FORMATS
        from ..files.outdir import preflight_file

        save = preflight_file(ns.save, "--save", ns.force, FORMATS)  # before simulating
        overrides["log_every"] = 1 if ns.log_every is None else ns.log_every
    elif ns.force:
        raise QuadbenchError("--force only applies to --save FILE")
    elif ns.log_every is not None:
        raise QuadbenchError("--log-every sets the rows of the --save log: give --save FILE")
    for key in ("duration", "dt", "actuators", "plant", "seed"):
        if getattr(ns, key) is not None:
            overrides[key] = getattr(ns, key)
    if ns.disturbance_scale is not None:
        overrides["disturbance_scale"] = ns.disturbance_scale
    if ns.gains is not None:
        from ..control.registry import controller_spec
        from ..files.gainsfile import load_gains

        controller_spec(controller)  # an unknown name is reported as such first
        g = load_gains(ns.gains).gains.get(controller)
        if g is None:
            raise QuadbenchError(f"gains file {quote(ns.gains)} has no [gains.{controller}]")
        overrides["gains"] = g
    log_every = overrides["log_every"]
    setup = prepare(controller, scenario, **overrides)  # log_every: in the memory estimate
    if save is not None:
        from ..sim import resources

        rows = setup.n_steps // (setup.ctrl_every * log_every) + 1
        # a lower bound (>= 10 characters per CSV value; binary formats compress at most
        # ~4x here): refuse only a file that surely cannot fit, before simulating
        least = rows * (46 * 10 if save.suffix == ".csv" else 63 * 2)
        resources.require_disk("--save", least, save.parent,
                               "free some space, save elsewhere, or shorten the run")
    compile_kernels(tasks_for([controller], [setup.plant]))
    res = run_setup(setup, log_every)
    if save is not None:
        res.save(save)
    if ns.json:
        metrics = {k: (v if math.isfinite(v) else None) for k, v in res.metrics.items()}
        print(json.dumps({
            "controller": res.controller, "scenario": res.scenario, "status": str(res.status),
            "collapse_time": res.collapse_time, "metrics": metrics,
            "config": {k: v for k, v in res.config.items() if k not in ("params", "ctrl_params")},
        }))
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{res.controller} on {res.scenario}: {res.status}"
              + (f" at t = {res.collapse_time:.3f} s" if res.collapse_time is not None else ""))
    t.add_column("metric")
    t.add_column("value", justify="right")
    for k, v in res.metrics.items():
        t.add_row(k, f"{v:.6g}")
    Console().print(t)
    return 0


def _cmd_paper(ns: argparse.Namespace) -> int:
    from ..experiments.paper import write_paper
    from .progress import Progress

    with Progress("paper") as bar:
        # write_paper compiles the kernels it needs first (in parallel) and says so
        report = write_paper(ns.out, quick=ns.quick, controllers=ns.controllers,
                             gains=ns.gains, tuned=ns.tuned, note=ns.note, force=ns.force,
                             progress=bar)
    res = report.results
    print(f"wrote {report.path} ({res.seconds:.1f} s of simulation)")
    for c in res.claims:
        print(f"  [{c.verdict}] {c.claim}")
    return 0


def _flags_doc(ns: argparse.Namespace) -> dict[str, Any]:
    """Return the sweep document that the command-line flags describe."""

    def numbers(flag: str, text: str) -> list[float]:
        try:
            return [float(x) for x in text.split(",")]
        except ValueError:
            raise QuadbenchError(f"{flag} {quote(text)}: expected comma-separated numbers") \
                from None

    doc: dict[str, Any] = {
        "name": "cli", "controllers": ns.controllers.split(","),
        "scenarios": ns.scenarios.split(","), "seeds": ns.seeds,
        "grid": {"disturbance_scale": numbers("--scales", ns.scales),
                 "mass_error": numbers("--mass-errors", ns.mass_errors)},
    }
    if ns.duration is not None:
        doc["duration"] = ns.duration
    return doc


def _cmd_sweep(ns: argparse.Namespace) -> int:
    import time

    from rich.progress import BarColumn, TextColumn, TimeRemainingColumn

    from ..experiments.sweep import parse_sweep, read_sweep_file, write_sweep
    from .progress import Bars, say

    if (ns.file is None) == (ns.controllers is None):
        raise QuadbenchError("give either a sweep FILE or --controllers (not both)")
    if ns.file is not None:
        spec = read_sweep_file(ns.file)  # validates everything before anything is written
    else:
        spec = parse_sweep(_flags_doc(ns), "command line")
    columns = (TextColumn("sweep"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
               TextColumn("{task.fields[rate]} runs/s"), TimeRemainingColumn())
    t0 = 0.0

    def tick(done: int, total: int) -> None:
        nonlocal t0
        bar, new = bars.get("sweep", total=total, columns=columns)
        if new:  # the runs start: the folder is held
            t0 = time.perf_counter()
            bar.update(description="runs", completed=0, rate="-")
            return
        rate = done / max(time.perf_counter() - t0, 1e-9)
        bar.update(completed=done, rate=f"{rate:.0f}")

    with Bars() as bars:
        report = write_sweep(spec, ns.out, gains=ns.gains, scheduler=ns.scheduler,
                             dask_local=ns.dask_local, force=ns.force, progress=tick, say=say)
    print(f"{report.runs} runs in {report.path} ({report.seconds:.1f} s); summary "
          f"{report.summary}")
    for msg in report.warnings:
        print(f"quadbench sweep: warning: {msg}", file=sys.stderr, flush=True)
    return 0


def _cmd_tune(ns: argparse.Namespace) -> int:
    from rich.progress import BarColumn, TextColumn, TimeRemainingColumn

    from ..experiments.tune import (
        DEFAULT_SCENARIOS,
        TuneObjective,
        TuneResult,
        TuneSpec,
        parse_scenarios,
        write_tuning,
    )
    from ..files.config import TuneFile, load_config, parse_config
    from .progress import Bars, say

    if ns.controller is not None:  # -c wins over the file's controllers
        chosen = ns.controller if ns.controller == "all" else ns.controller.split(",")
        sel = parse_config({"controllers": chosen}, TuneFile, "-c")
        cfg = load_config(ns.config, TuneFile) if ns.config is not None else sel
        names = sel.names()
    elif ns.config is not None:
        cfg = load_config(ns.config, TuneFile)
        names = cfg.names()
    else:
        raise QuadbenchError("give -c NAME (or a --config tuning file)")
    scns = parse_scenarios(ns.scenarios) if ns.scenarios else (
        parse_scenarios(",".join(cfg.scenarios)) if cfg.scenarios else DEFAULT_SCENARIOS)
    trials = ns.trials if ns.trials is not None else cfg.trials
    jobs = ns.jobs if ns.jobs is not None else cfg.jobs
    objective = TuneObjective(**cfg.objective.model_dump())
    specs = [TuneSpec(c, scenarios=scns, trials=trials, sampler=ns.sampler or cfg.sampler,
                      seed=ns.seed if ns.seed is not None else cfg.seed,
                      setting=ns.setting or cfg.setting, separation=cfg.separation,
                      duration=ns.duration if ns.duration is not None else cfg.duration,
                      objective=objective) for c in names]
    columns = (TextColumn("{task.description}"), BarColumn(),
               TextColumn("trial {task.completed}/{task.total}"),
               TextColumn("best {task.fields[best]}"), TimeRemainingColumn())

    def tick(controller: str, done: int, total: int, best: float | None) -> None:
        bar, _ = bars.get(f"tune {controller}", total=total, columns=columns)
        if best is None:  # the study starts
            bar.update(description=f"tune {controller}", completed=0, best="-")
        else:
            bar.update(completed=done, best=f"{best:.4g}")

    def tuned(spec: TuneSpec, r: TuneResult, seconds: float) -> None:
        bars.close()
        change = (r.best_objective / r.default_objective - 1) * 100 \
            if r.default_objective > 0 else 0.0
        print(f"{spec.controller}: objective {r.default_objective:.4g} (default) -> "
              f"{r.best_objective:.4g} ({change:+.0f} %), {r.trials} trials, {seconds:.1f} s")
        if r.settled:
            print(f"  resumed: {r.settled} trial(s) left running by a stopped process "
                  "were marked failed and drawn again")
        if len(r.seeds) > 1:
            print(f"  note: this study has trials from seeds {', '.join(map(str, r.seeds))}"
                  " (recorded in gains.toml)")

    with Bars() as bars:
        report = write_tuning(ns.out, specs, storage=ns.storage or cfg.storage, jobs=jobs,
                              force=ns.force, progress=tick, on_result=tuned, say=say)
    print(f"wrote {report.path} (study: {report.storage})")
    return 0


def _cmd_animate(ns: argparse.Namespace) -> int:
    import shutil
    from pathlib import Path

    from ..files.outdir import preflight_file
    from ..params import P_G, P_M
    from ..report.animate import animate
    from .progress import Progress, compile_kernels, tasks_for

    out = preflight_file(ns.out, "--out", ns.force, (".gif", ".mp4"))  # before any work
    if out.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise QuadbenchError("MP4 needs ffmpeg (apt-get install ffmpeg); or use .gif")
    if ns.frames < 2:
        raise QuadbenchError(f"--frames must be >= 2, got {ns.frames}")
    src = Path(ns.run)
    if src.suffix == ".npz":
        from ..files.export import load_run_npz

        run = load_run_npz(src)
        mass, g = run["mass"], run["g"]
        t, x, u, ref = run["t"], run["x"], run["u"], run["ref"]
        title = f"{run['info']['controller']} on {run['info']['scenario']}"
    else:
        from ..sim import prepare, run_setup

        if ns.controller is None:
            raise QuadbenchError(f"{quote(ns.run)} is not a .npz run file; to simulate a "
                                 "scenario, give -c CONTROLLER")
        kw: dict[str, Any] = {}
        if ns.duration is not None:
            kw["duration"] = ns.duration
        if ns.disturbance_scale is not None:
            kw["disturbance_scale"] = ns.disturbance_scale
        setup = prepare(ns.controller, ns.run, log_every=10, **kw)
        compile_kernels(tasks_for([ns.controller], [setup.plant]))
        with Progress("animate") as bar:
            bar.update(description=f"simulate: {ns.controller} on {ns.run}")
            res = run_setup(setup, log_every=10)
        mass, g = float(setup.p_plant[P_M]), float(setup.p_plant[P_G])
        t, x, u, ref = res.t, res.x, res.u, res.ref
        title = f"{res.controller} on {res.scenario}: {res.status}"
    with Progress("animate") as bar:
        bar.update(description="render: frames")
        path = animate(t, x, u, ref, out, mass=mass, g=g, fps=ns.fps, max_frames=ns.frames,
                       title=title, progress=bar)
    print(f"wrote {path}")
    return 0


def _cmd_list(ns: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from ..control.registry import CONTROLLERS, controllers
    from ..params import PRESETS
    from ..scenarios import SCENARIOS
    from ..trajectories import TRAJECTORIES

    con = Console()
    t = Table(title="controllers")
    t.add_column("name")
    t.add_column("law")
    t.add_column("from")
    for name in controllers():  # plugins from the environment and packages included
        spec = CONTROLLERS[name]
        t.add_row(name, spec.summary, spec.origin)
    con.print(t)
    t = Table(title="scenarios")
    t.add_column("name")
    t.add_column("v")
    t.add_column("description")
    for name, scn in SCENARIOS.items():
        t.add_row(name, str(scn.version), scn.description)
    con.print(t)
    con.print("trajectories: " + ", ".join(TRAJECTORIES))
    from rich.markup import escape

    from ..disturbances import DISTURBANCES

    t = Table(title="disturbance types")
    t.add_column("name")
    t.add_column("description")
    for name, cls in DISTURBANCES.items():  # units in brackets are text, not rich markup
        t.add_row(name, escape((cls.__doc__ or "").strip().splitlines()[0].replace("``", "")))
    con.print(t)
    con.print("presets: " + ", ".join(PRESETS))
    return 0


def _cmd_bench(ns: argparse.Namespace) -> int:
    from ..sim import resources
    from ..sim.bench import run_benchmark

    if ns.runs > MAX_BENCH_RUNS:
        raise QuadbenchError(f"--runs {ns.runs} is more than {MAX_BENCH_RUNS:,} (the batch "
                             "would run for hours); use fewer runs")
    # the batch's per-run input and output arrays (parameters, gains, states, metrics)
    resources.require_memory(f"bench --runs {ns.runs}",
                             {"batch arrays": ns.runs * _BENCH_RUN_BYTES},
                             "use fewer --runs")
    r = run_benchmark(batch_runs=ns.runs)
    if ns.json:
        print(json.dumps(r.as_dict()))
        return 0
    print(f"{r.controller} on {r.scenario} (paper plant):")
    print(f"  single run     {r.single_ns:9.1f} ns/step")
    print(f"  plain Python   {r.python_ns:9.1f} ns/step  (compiled is {r.speedup_vs_python:.0f}x"
          " faster)")
    print(f"  batch of {r.batch_runs}: {r.batch_ns_per_run_step:9.1f} ns/run-step = "
          f"{r.batch_run_steps_per_s:.3g} run-steps/s on {r.threads} threads")
    return 0


MAX_BENCH_RUNS = 1_000_000
"""Most runs of ``quadbench bench --runs``."""
_BENCH_RUN_BYTES = 8 * 400
"""Bytes per batch run in ``bench`` (two parameter arrays, gains, state, metrics), rounded up."""

_interrupted = False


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


def _on_sigint(signum: int, frame: Any) -> None:
    global _interrupted
    if not _interrupted:
        _interrupted = True
        try:
            sys.stderr.flush()
            os.write(2, (INTERRUPTED + "\n").encode())
        except (OSError, ValueError):
            pass
        _silence_stderr()
    raise KeyboardInterrupt


def _cmd_screenshots(ns: argparse.Namespace) -> int:
    from pathlib import Path

    from ..report.screenshots import take_screenshots

    for path in take_screenshots(Path(ns.report), Path(ns.out)):
        print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``quadbench`` console script; returns the exit status."""
    global _interrupted
    _interrupted = False
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, _on_sigint)
    try:
        try:
            ns = _build_parser().parse_args(argv)
        except SystemExit as exc:  # a usage error (2), --help or --version (0)
            return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        handler = {"run": _cmd_run, "list": _cmd_list, "bench": _cmd_bench,
                   "paper": _cmd_paper, "sweep": _cmd_sweep, "tune": _cmd_tune,
                   "animate": _cmd_animate, "screenshots": _cmd_screenshots}[ns.command]
        if getattr(ns, "plugin", None):
            from ..control.plugins import load_plugins

            load_plugins(ns.plugin)
        status = handler(ns)
        return 130 if _interrupted else status
    except QuadbenchError as exc:
        if _interrupted:
            return 130
        sys.stderr.write(f"quadbench: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        if not _interrupted:  # raised without our handler (e.g. main called from a thread)
            sys.stderr.write(INTERRUPTED + "\n")
        return 130
    except OSError as exc:  # the machine, not the user: one line, no traceback
        if _interrupted:
            return 130
        sys.stderr.write(f"quadbench: error: {exc.strerror or exc}"
                         + (f": {quote(exc.filename)}" if exc.filename else "") + "\n")
        return 1
    except BaseException:
        if _interrupted:  # whatever the interrupt turned into while unwinding
            return 130
        raise
    finally:
        if _interrupted:
            # CPython quirk: a KeyboardInterrupt raised inside code run by exec() of a
            # string (SciPy runs "from numpy import *" that way while importing) sets an
            # interpreter flag that makes the process kill itself with SIGINT at exit even
            # though the interrupt was handled here; the next exec() of a string resets it
            exec("pass", {})  # noqa: S102 - a constant, to reset that flag
        if previous is not None:
            # as the process's entry point (no argv): the work is over, so a late Ctrl-C
            # during interpreter shutdown is ignored rather than killing the process with
            # SIGINT's status; called in-process (argv given), the caller's handler returns
            done = _interrupted or argv is None
            signal.signal(signal.SIGINT, signal.SIG_IGN if done else previous)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
