"""Command-line interface (SPEC §10): ``quadbench run|paper|sweep|tune|animate|list|bench``.

A user's mistake (unknown name, bad value) prints one line on stderr and exits with
status 2; it never shows a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from .errors import QuadbenchError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in one line with exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"quadbench: error: {message}\n")
        raise SystemExit(2)


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return v


def _build_parser() -> _Parser:
    from . import __version__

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
    r.add_argument("--seed", type=_nonneg_int)
    r.add_argument("--gains", metavar="FILE", help="gains file (TOML, e.g. from tune)")
    r.add_argument("--save", metavar="FILE", help="write the logged run to FILE.csv, "
                   ".parquet, .mat (MATLAB) or .npz")
    r.add_argument("--log-every", type=_nonneg_int, default=None, metavar="N",
                   help="control steps between rows of the --save log (default 1: every step)")
    r.add_argument("--json", action="store_true", help="print one JSON object")

    pp = sub.add_parser("paper", parents=[plug],
                       help="reproduce the paper and write the report")
    pp.add_argument("--out", default="report", help="output folder (default: report)")
    pp.add_argument("--quick", action="store_true", help="the paper's controllers only, "
                    "coarser breaking points, PNG figures only")
    pp.add_argument("--gains", metavar="FILE", help="use these gains instead of the defaults")
    pp.add_argument("--force", action="store_true", help="replace an existing report folder")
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
    sw.add_argument("--seeds", type=_nonneg_int, default=1)
    sw.add_argument("--duration", type=_finite_float)
    sw.add_argument("--out", default="results", help="dataset folder (default: results)")
    sw.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://HOST:8786")
    sw.add_argument("--dask-local", type=_nonneg_int, default=0, metavar="N",
                    help="start a local Dask cluster with N workers")

    sw.add_argument("--gains", metavar="FILE", help="gains file (TOML, e.g. from tune)")
    sw.add_argument("--force", action="store_true",
                    help="delete an existing dataset in --out and start again")

    tu = sub.add_parser("tune", parents=[plug],
                       help="tune a controller's gains (Optuna), resumable")
    tu.add_argument("-c", "--controller", help="name, comma-separated names, or 'all'")
    tu.add_argument("--config", metavar="FILE", help="tuning file (TOML); flags override it")
    tu.add_argument("--force", action="store_true",
                    help="discard the studies and gains in --out and start again")
    tu.add_argument("--scenarios", help="objective scenario set, NAME[:SCALE],... (default: "
                    "paper-nominal, paper-ramp:0.05, lemniscate-dryden, helix-noise)")
    tu.add_argument("--trials", type=_nonneg_int, help="trial budget per study (default 40)")
    tu.add_argument("--sampler", choices=("tpe", "cmaes"))
    tu.add_argument("--seed", type=_nonneg_int, help="sampler seed (default 0); machines "
                    "sharing one study through --storage should each use their own")
    tu.add_argument("--setting", choices=("ideal", "physical"))
    tu.add_argument("--duration", type=_finite_float, help="override scenario durations [s]")
    tu.add_argument("--out", default="tuned", help="folder for gains.toml and the default "
                    "SQLite study (default: tuned)")
    tu.add_argument("--storage", help="Optuna storage URL (default: sqlite:///OUT/study.db)")
    tu.add_argument("--jobs", type=_nonneg_int, help="parallel trials (threads, default 1)")

    an = sub.add_parser("animate", parents=[plug],
                       help="3D animation of a run (GIF, or MP4 with ffmpeg)")
    an.add_argument("run", metavar="RUN_OR_SCENARIO",
                    help="a run saved with run --save FILE.npz, or a scenario name (with -c)")
    an.add_argument("-c", "--controller", help="controller to simulate (scenario input)")
    an.add_argument("--out", required=True, help="FILE.gif or FILE.mp4")
    an.add_argument("--duration", type=_finite_float, help="simulated time [s]")
    an.add_argument("--disturbance-scale", type=_finite_float)
    an.add_argument("--fps", type=_nonneg_int, default=20)
    an.add_argument("--frames", type=_nonneg_int, default=150, help="most frames")

    sub.add_parser("list", parents=[plug], help="list controllers, scenarios, trajectories, "
                   "disturbances, presets")

    sh = sub.add_parser("screenshots", help="PNG pictures of a report's paper and comparison "
                        "sections, taken in headless Chromium (the README's)")
    sh.add_argument("report", metavar="REPORT", help="folder written by quadbench paper")
    sh.add_argument("--out", default="docs/img", help="folder for the PNG files")

    b = sub.add_parser("bench", parents=[plug],
                       help="measure engine speed (ns per run-step)")
    b.add_argument("--json", action="store_true")
    b.add_argument("--runs", type=_nonneg_int, default=1000, help="runs in the batch")
    return p


def _cmd_run(ns: argparse.Namespace) -> int:
    from pathlib import Path

    from .progress import compile_kernels, tasks_for
    from .simulate import prepare, run_setup

    overrides: dict[str, Any] = {}
    controller, scenario = ns.controller, ns.scenario
    if ns.config is not None:
        from .config import RunConfig, load_config

        cfg = load_config(ns.config, RunConfig)
        controller = controller or cfg.controller
        scenario = scenario or cfg.scenario
        if controller != cfg.controller and cfg.gains is not None:
            raise QuadbenchError(f"{ns.config!r} sets gains for {cfg.controller!r}, but -c "
                                 f"chose {controller!r}")
        overrides.update(cfg.overrides())
    if controller is None or scenario is None:
        raise QuadbenchError("give -c NAME and -s SCENARIO (or a --config file that sets "
                             "controller and scenario)")
    overrides["log_every"] = 0
    if ns.save is not None:
        from .export import FORMATS

        if Path(ns.save).suffix not in FORMATS:
            raise QuadbenchError(f"--save {ns.save!r}: the suffix must be one of "
                                 f"{', '.join(FORMATS)}")
        if not Path(ns.save).resolve().parent.is_dir():
            raise QuadbenchError(f"--save {ns.save!r}: the folder does not exist")
        overrides["log_every"] = 1 if ns.log_every is None else ns.log_every
        if overrides["log_every"] < 1:
            raise QuadbenchError(f"--log-every must be >= 1, got {ns.log_every}")
    elif ns.log_every is not None:
        raise QuadbenchError("--log-every sets the rows of the --save log: give --save FILE")
    for key in ("duration", "dt", "actuators", "plant", "seed"):
        if getattr(ns, key) is not None:
            overrides[key] = getattr(ns, key)
    if ns.disturbance_scale is not None:
        overrides["disturbance_scale"] = ns.disturbance_scale
    if ns.gains is not None:
        from .control.registry import controller_spec
        from .gainsfile import load_gains

        controller_spec(controller)  # an unknown name is reported as such first
        g = load_gains(ns.gains).gains.get(controller)
        if g is None:
            raise QuadbenchError(f"gains file {ns.gains!r} has no [gains.{controller}]")
        overrides["gains"] = g
    log_every = overrides.pop("log_every")
    setup = prepare(controller, scenario, **overrides)
    compile_kernels(tasks_for([controller], [setup.plant]))
    res = run_setup(setup, log_every)
    if ns.save is not None:
        res.save(ns.save)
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
    from pathlib import Path

    from .atomic import check_replaceable, publish_dir, staging_dir
    from .experiments.paper import run_paper
    from .gainsfile import load_gains
    from .progress import Progress

    out = Path(ns.out)
    check_replaceable(out, ns.force, ("report.html", "metrics.json"))
    if ns.gains is not None and ns.tuned is not None:
        raise QuadbenchError("give --gains or --tuned, not both (--tuned compares the defaults "
                             "with the tuned gains)")
    gains = load_gains(ns.gains).gains if ns.gains is not None else None
    tuned = tuning = None
    if ns.tuned is not None:
        gf = load_gains(Path(ns.tuned) / "gains.toml")
        tuned, tuning = gf.gains, gf.tuning
    names = None
    if ns.controllers is not None:
        names = tuple(c.strip() for c in ns.controllers.split(",") if c.strip())
        if not names:
            raise QuadbenchError(f"--controllers {ns.controllers!r}: give at least one "
                                 "controller name")
    with Progress("paper") as bar:
        # run_paper compiles the kernels it needs first (in parallel) and says so
        res = run_paper(quick=ns.quick, progress=bar, controller_names=names, gains=gains,
                        tuned=tuned, tuning=tuning)
        bar.update(description="report: figures and page")
        from .report.figures import figure_specs
        from .report.html import write_report

        # built aside and renamed into place: a killed run leaves no report that looks done
        staged = staging_dir(out)
        write_report(res, staged, figure_specs(res),
                     formats=("png",) if ns.quick else ("png", "svg", "pdf"), note=ns.note)
        publish_dir(staged, out)
    print(f"wrote {out / 'report.html'} ({res.seconds:.1f} s of simulation)")
    for c in res.claims:
        print(f"  [{c.verdict}] {c.claim}")
    return 0


def _flags_doc(ns: argparse.Namespace) -> dict[str, Any]:
    """Return the sweep document that the command-line flags describe."""

    def numbers(flag: str, text: str) -> list[float]:
        try:
            return [float(x) for x in text.split(",")]
        except ValueError:
            raise QuadbenchError(f"{flag} {text!r}: expected comma-separated numbers") from None

    doc: dict[str, Any] = {
        "name": "cli", "controllers": ns.controllers.split(","),
        "scenarios": ns.scenarios.split(","), "seeds": max(ns.seeds, 1),
        "grid": {"disturbance_scale": numbers("--scales", ns.scales),
                 "mass_error": numbers("--mass-errors", ns.mass_errors)},
    }
    if ns.duration is not None:
        doc["duration"] = ns.duration
    return doc


def _cmd_sweep(ns: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from rich.progress import BarColumn, TextColumn, TimeRemainingColumn

    from .experiments.summary import load_rows
    from .experiments.sweep import load_sweep, parse_sweep, run_sweep
    from .progress import Progress, compile_kernels, tasks_for
    from .report.sweep_html import write_sweep_summary

    if (ns.file is None) == (ns.controllers is None):
        raise QuadbenchError("give either a sweep FILE or --controllers (not both)")
    if ns.file is not None:
        spec = load_sweep(ns.file)  # validates everything before anything is written
    else:
        spec = parse_sweep(_flags_doc(ns))
    if ns.gains is not None:
        from dataclasses import replace

        from .gainsfile import load_gains

        gf = load_gains(ns.gains)
        spec = replace(spec, gains=tuple(
            (c, tuple(gf.gains[c].as_dict().items())) for c in spec.controllers
            if c in gf.gains))
    if ns.force:
        import shutil

        from .atomic import check_replaceable

        check_replaceable(ns.out, True, ("sweep.json",))
        shutil.rmtree(ns.out, ignore_errors=True)
    if ns.scheduler is None:  # a cluster's workers compile (and cache) on their own machines
        from .kernels import LANES
        from .simulate import PLANTS

        compile_kernels(tasks_for(spec.controllers, [PLANTS.index(spec.plant)], LANES))
    t0 = time.perf_counter()
    columns = (TextColumn("sweep"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
               TextColumn("{task.fields[rate]} runs/s"), TimeRemainingColumn())
    with Progress("sweep", total=spec.n_runs, columns=columns) as bar:
        bar.update(description="runs", completed=0, rate="-")

        def tick(done: int, total: int) -> None:
            rate = done / max(time.perf_counter() - t0, 1e-9)
            bar.update(completed=done, rate=f"{rate:.0f}")

        out = run_sweep(spec, Path(ns.out), scheduler=ns.scheduler, dask_local=ns.dask_local,
                        progress=tick)
    rows = load_rows(out)
    write_sweep_summary(rows, out / "summary.html")
    print(f"{len(rows)} runs in {out} ({time.perf_counter() - t0:.1f} s); summary "
          f"{out / 'summary.html'}")
    return 0


def _cmd_tune(ns: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from rich.progress import BarColumn, TextColumn, TimeRemainingColumn

    from .config import TuneFile, load_config, parse_config
    from .experiments.tune import (
        DEFAULT_SCENARIOS,
        TuneObjective,
        TuneSpec,
        parse_scenarios,
        tune,
    )
    from .gainsfile import GainsFile, load_gains, save_gains
    from .progress import Progress, compile_kernels, tasks_for
    from .provenance import provenance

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
    if trials < 1:
        raise QuadbenchError(f"--trials must be >= 1, got {trials}")
    if jobs < 1:
        raise QuadbenchError(f"--jobs must be >= 1, got {jobs}")
    objective = TuneObjective(**cfg.objective.model_dump())
    specs = [TuneSpec(c, scenarios=scns, trials=trials, sampler=ns.sampler or cfg.sampler,
                      seed=ns.seed if ns.seed is not None else cfg.seed,
                      setting=ns.setting or cfg.setting, separation=cfg.separation,
                      duration=ns.duration if ns.duration is not None else cfg.duration,
                      objective=objective) for c in names]
    if ns.force:
        import shutil

        from .atomic import check_replaceable

        check_replaceable(ns.out, True, ("gains.toml", "study.db"))
        shutil.rmtree(ns.out, ignore_errors=True)
    out = Path(ns.out)
    if out.exists() and not out.is_dir():
        raise QuadbenchError(f"--out {ns.out!r} exists and is not a folder")
    gains_path = out / "gains.toml"
    existing = load_gains(gains_path) if gains_path.exists() else GainsFile()
    out.mkdir(parents=True, exist_ok=True)
    storage = ns.storage or cfg.storage or f"sqlite:///{(out / 'study.db').resolve()}"
    columns = (TextColumn("{task.description}"), BarColumn(),
               TextColumn("trial {task.completed}/{task.total}"),
               TextColumn("best {task.fields[best]}"), TimeRemainingColumn())
    from .experiments.paper import SETTINGS
    from .simulate import PLANTS

    compile_kernels(tasks_for([sp.controller for sp in specs],
                              [PLANTS.index(SETTINGS[sp.setting]["plant"]) for sp in specs]))
    for spec in specs:
        with Progress(f"tune {spec.controller}", total=spec.trials, columns=columns) as bar:
            bar.update(description=f"tune {spec.controller}", completed=0, best="-")

            def tick(done: int, total: int, best: float, bar: Any = bar) -> None:
                bar.update(completed=done, best=f"{best:.4g}")

            t0 = time.perf_counter()
            r = tune(spec, storage, jobs=jobs, progress=tick)
        existing = existing.merged(GainsFile({spec.controller: r.best_gains},
                                             {spec.controller: r.tuning_record(spec)},
                                             {spec.controller: provenance()}))
        save_gains(gains_path, existing)  # after every controller: finished work is kept
        change = (r.best_objective / r.default_objective - 1) * 100 \
            if r.default_objective > 0 else 0.0
        print(f"{spec.controller}: objective {r.default_objective:.4g} (default) -> "
              f"{r.best_objective:.4g} ({change:+.0f} %), {r.trials} trials, "
              f"{time.perf_counter() - t0:.1f} s")
    print(f"wrote {gains_path} (study: {storage})")
    return 0


def _cmd_animate(ns: argparse.Namespace) -> int:
    from pathlib import Path

    from .params import P_G, P_M
    from .progress import Progress, compile_kernels, tasks_for
    from .report.animate import animate

    if Path(ns.out).suffix not in (".gif", ".mp4"):  # before any work (and progress lines)
        raise QuadbenchError(f"cannot animate to {ns.out!r}: use .gif or .mp4")
    src = Path(ns.run)
    if src.suffix == ".npz":
        if not src.is_file():
            raise QuadbenchError(f"run file {ns.run!r} does not exist")
        from .export import load_npz

        run = load_npz(src)
        cfg = run["info"]["config"]
        mass, g = float(cfg["params"]["m"]), float(cfg["params"]["g"])
        t, x, u, ref = run["t"], run["x"], run["u"], run["ref"]
        title = f"{run['info']['controller']} on {run['info']['scenario']}"
    else:
        from .simulate import prepare, run_setup

        if ns.controller is None:
            raise QuadbenchError(f"{ns.run!r} is not a .npz run file; to simulate a scenario, "
                                 "give -c CONTROLLER")
        kw: dict[str, Any] = {}
        if ns.duration is not None:
            kw["duration"] = ns.duration
        if ns.disturbance_scale is not None:
            kw["disturbance_scale"] = ns.disturbance_scale
        setup = prepare(ns.controller, ns.run, **kw)
        compile_kernels(tasks_for([ns.controller], [setup.plant]))
        with Progress("animate") as bar:
            bar.update(description=f"simulate: {ns.controller} on {ns.run}")
            res = run_setup(setup, log_every=10)
        mass, g = float(setup.p_plant[P_M]), float(setup.p_plant[P_G])
        t, x, u, ref = res.t, res.x, res.u, res.ref
        title = f"{res.controller} on {res.scenario}: {res.status}"
    with Progress("animate") as bar:
        bar.update(description="render: frames")
        path = animate(t, x, u, ref, ns.out, mass=mass, g=g, fps=max(ns.fps, 1),
                       max_frames=ns.frames, title=title, progress=bar)
    print(f"wrote {path}")
    return 0


def _cmd_list(ns: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from .control.registry import CONTROLLERS, controllers
    from .params import PRESETS
    from .scenarios import SCENARIOS
    from .trajectories import TRAJECTORIES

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
    from .disturbances import DISTURBANCES

    t = Table(title="disturbance types")
    t.add_column("name")
    t.add_column("description")
    from rich.markup import escape

    for name, cls in DISTURBANCES.items():  # units in brackets are text, not rich markup
        t.add_row(name, escape((cls.__doc__ or "").strip().splitlines()[0].replace("``", "")))
    con.print(t)
    con.print("presets: " + ", ".join(PRESETS))
    return 0


def _cmd_bench(ns: argparse.Namespace) -> int:
    from .bench import run_benchmark

    if ns.runs < 1:
        raise QuadbenchError(f"--runs must be >= 1, got {ns.runs}")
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


def _cmd_screenshots(ns: argparse.Namespace) -> int:
    from pathlib import Path

    from .report.screenshots import take_screenshots

    for path in take_screenshots(Path(ns.report), Path(ns.out)):
        print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``quadbench`` console script; returns the exit status."""
    ns = _build_parser().parse_args(argv)
    handler = {"run": _cmd_run, "list": _cmd_list, "bench": _cmd_bench,
               "paper": _cmd_paper, "sweep": _cmd_sweep, "tune": _cmd_tune,
               "animate": _cmd_animate, "screenshots": _cmd_screenshots}[ns.command]
    try:
        if ns.plugin:
            from .plugins import load_plugins

            load_plugins(ns.plugin)
        return handler(ns)
    except QuadbenchError as exc:
        sys.stderr.write(f"quadbench: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("quadbench: interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
