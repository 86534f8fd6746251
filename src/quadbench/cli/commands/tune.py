"""``quadbench tune``: tuning studies (:func:`quadbench.workflows.write_tuning`)."""

from __future__ import annotations

import argparse

from ...errors import QuadbenchError

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Tune the controllers the flags name; return the exit status."""
    from rich.progress import BarColumn, TextColumn, TimeRemainingColumn

    from ...experiments.tune import (
        DEFAULT_SCENARIOS,
        TuneObjective,
        TuneResult,
        TuneSpec,
        parse_scenarios,
    )
    from ...files.config import TuneFile, load_config, parse_config
    from ...workflows import write_tuning
    from ..progress import Bars, say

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
