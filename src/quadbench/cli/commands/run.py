"""``quadbench run``: one simulation, printed as a table or JSON, or saved."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from ...errors import QuadbenchError, quote

__all__ = ["command"]


def command(ns: argparse.Namespace) -> int:
    """Run one simulation as the flags describe; return the exit status."""
    if getattr(ns, "check", False):
        return _check(ns)
    if ns.json:
        from ...control.plugins import stdout_to_stderr

        # stdout carries the JSON only: what plugins print meanwhile (Python or compiled
        # code) goes to stderr
        with stdout_to_stderr():
            res = _simulate(ns)
        metrics = {k: (v if math.isfinite(v) else None) for k, v in res.metrics.items()}
        print(json.dumps({
            "controller": res.controller, "scenario": res.scenario, "status": str(res.status),
            "collapse_time": res.collapse_time, "metrics": metrics,
            "config": {k: v for k, v in res.config.items() if k not in ("params", "ctrl_params")},
        }))
        return 0
    res = _simulate(ns)
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    t = Table(title=escape(f"{res.controller} on {res.scenario}: {res.status}"
                           + (f" at t = {res.collapse_time:.3f} s"
                              if res.collapse_time is not None else "")))
    t.add_column("metric")
    t.add_column("value", justify="right")
    for k, v in res.metrics.items():
        t.add_row(escape(k), f"{v:.6g}")
    Console().print(t)
    return 0


def _check(ns: argparse.Namespace) -> int:
    # ``run --check``: the run, shortened, with every index checked (quadbench.sim.check)
    from ...sim.check import check_controller
    from ..progress import compile_kernels, tasks_for

    if ns.save is not None or ns.log_every is not None or ns.force:
        raise QuadbenchError("--check runs no simulation to save: leave out --save, "
                             "--log-every and --force")
    controller, scenario, overrides = _run_overrides(ns)
    from ...sim import prepare

    setup = prepare(controller, scenario, **overrides)
    compile_kernels(tasks_for([controller], [setup.plant]))
    gains = overrides.get("gains")
    if gains is not None:
        overrides["gains"] = gains.as_dict()
    lines = check_controller(controller, scenario, **overrides)
    if ns.json:
        print(json.dumps({"controller": controller, "scenario": scenario, "passed": lines}))
    else:
        for line in lines:
            print(f"ok: {line}")
    return 0


def _run_overrides(ns: argparse.Namespace) -> tuple[str, str, dict[str, Any]]:
    """Return the controller, scenario and overrides the flags (and --config) describe."""
    overrides: dict[str, Any] = {}
    controller, scenario = ns.controller, ns.scenario
    if ns.config is not None:
        from ...files.config import RunConfig, load_config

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
    for key in ("duration", "dt", "actuators", "plant", "seed"):
        if getattr(ns, key) is not None:
            overrides[key] = getattr(ns, key)
    if ns.disturbance_scale is not None:
        overrides["disturbance_scale"] = ns.disturbance_scale
    if ns.gains is not None:
        from ...control.registry import controller_spec
        from ...files.gainsfile import load_gains

        controller_spec(controller)  # an unknown name is reported as such first
        g = load_gains(ns.gains).gains.get(controller)
        if g is None:
            raise QuadbenchError(f"gains file {quote(ns.gains)} has no [gains.{controller}]")
        overrides["gains"] = g
    return controller, scenario, overrides


def _simulate(ns: argparse.Namespace) -> Any:
    """Validate the flags, check the --save file, run, save; return the SimResult."""
    from ...sim import prepare, run_setup
    from ..progress import compile_kernels, preflight_output, tasks_for

    controller, scenario, overrides = _run_overrides(ns)
    overrides["log_every"] = 0
    save = None
    if ns.save is not None:
        from ...store.export import FORMATS

        # before simulating: the suffix as the writers take it, and a folder that takes files
        save = preflight_output(ns.save, "--save", ns.force, FORMATS)
        overrides["log_every"] = 1 if ns.log_every is None else ns.log_every
    elif ns.force:
        raise QuadbenchError("--force only applies to --save FILE")
    elif ns.log_every is not None:
        raise QuadbenchError("--log-every sets the rows of the --save log: give --save FILE")
    log_every = overrides["log_every"]
    setup = prepare(controller, scenario, **overrides)  # log_every: in the memory estimate
    if save is not None:
        from ...store import resources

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
    return res
