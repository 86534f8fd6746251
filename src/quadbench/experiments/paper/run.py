"""Running the paper reproduction: every simulation of the report.

:func:`run_paper` runs every experiment and returns a :class:`~.results.PaperResults`;
writing it as a report folder is :func:`quadbench.workflows.write_paper`
(``quadbench paper``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from typing import Any

from ...control.gains import Gains
from ...control.registry import controller_spec, controllers
from ...params import QuadParams
from ...results import SimResult
from ...scenarios import scenario
from ...sim import prepare, simulate
from ..breaking import breaking_point, feasibility_bound, tracking_bound
from ..damping import closed_loop_damping
from .claims import paper_claims
from .results import (
    ALT_RADII,
    COLLAPSE_RADIUS,
    FIGURE_SET,
    LITERAL_LOG_EVERY,
    LITERAL_SCALE,
    LOSS_RADIUS,
    NOISE_SEEDS,
    PAPER_TRIO,
    RAMP_SCALE,
    RUN_LOG_EVERY,
    SCENARIOS,
    SETTINGS,
    FairRow,
    InputTrace,
    PaperResults,
    input_trace,
    setting_tilt,
)

__all__ = ["decimate", "run_paper"]


def decimate(res: SimResult, every: int, scn: str) -> SimResult:
    """Return the same run as if logged every ``every`` control steps (rows 0, every, ...).

    The reference rows are those of scenario ``scn``'s trajectory at the rows kept (the
    run's own, which it evaluates at every logged step, are not needed).
    """
    t = res.t[::every]
    return replace(res, t=t, x=res.x[::every], u=res.u[::every],
                   _ref=scenario(scn).trajectory.sample(t), aux=res.aux[::every],
                   s=res.s[::every])


def _fair(res: PaperResults, tuned: dict[str, Gains], tuning: dict[str, dict[str, Any]],
          tick: Callable[[str], None]) -> list[FairRow]:
    rows = []
    for c in res.controllers:
        g = tuned.get(c)
        metrics: dict[str, tuple[float, float | None]] = {}
        for setting, kw in SETTINGS.items():
            for scn in SCENARIOS:
                d = res.runs[(setting, scn, c)].metrics["rmse_pos"]
                t = None
                if g is not None:
                    tick(f"fair comparison: {setting} {scn} {c}")
                    extra = {"disturbance_scale": RAMP_SCALE} if scn == "paper-ramp" else {}
                    t = simulate(c, scn, gains=g, log_every=0, **kw, **extra).metrics["rmse_pos"]
                metrics[f"rmse_pos {setting} {scn}"] = (d, t)
        bp_t = None
        if g is not None:
            tick(f"fair comparison: breaking point {c}")
            bp_t = breaking_point(c, "paper-ramp", rel_tol=0.05 if res.quick else 0.01,
                                  gains=g, **SETTINGS["ideal"]).scale
        metrics["breaking scale ideal"] = (res.breaking[("ideal", c)].scale, bp_t)
        tick(f"fair comparison: damping {c}")
        damping = (closed_loop_damping(c, res.gains.get(c)),
                   None if g is None else closed_loop_damping(c, g))
        meta = tuning.get(c, {})
        trials = meta.get("trials")
        d_obj = meta.get("default_objective")
        t_obj = meta.get("objective")
        rows.append(FairRow(
            controller=c, default_gains=controller_spec(c).default_gains().as_dict(),
            tuned_gains=None if g is None else g.as_dict(),
            trials=int(trials) if isinstance(trials, int) else None,
            default_objective=float(d_obj) if isinstance(d_obj, int | float) else None,
            tuned_objective=float(t_obj) if isinstance(t_obj, int | float) else None,
            metrics=metrics, tuning=dict(meta), damping=damping,
            breaking_tol=0.05 if res.quick else 0.01))
    return rows


def run_paper(quick: bool = False, progress: Callable[[str], None] | None = None,
              controller_names: tuple[str, ...] | None = None,
              gains: dict[str, Gains] | None = None,
              tuned: dict[str, Gains] | None = None,
              tuning: dict[str, dict[str, Any]] | None = None,
              on_paper_runs: Callable[[PaperResults], None] | None = None) -> PaperResults:
    """Run the reproduction; ``quick`` keeps the paper's three controllers and ``bsc``.

    Parameters
    ----------
    quick : bool
        Fewer controllers, coarser breaking points.
    progress : callable or None
        Called with a short description before each step, ``"phase: detail"`` (a
        progress display may print one line per phase).
    controller_names : tuple of str or None
        Controllers to compare (default: all, or the quick set); the paper's three
        (:data:`PAPER_TRIO`) are always included, since the claims are about them.
    gains : dict or None
        ``{controller: Gains}`` used instead of the defaults everywhere.
    tuned, tuning : dict or None
        Tuned gains (and their tuning records) for the fair-comparison section: every
        controller's default-gain results next to its tuned-gain results.
    on_paper_runs : callable or None
        Called once with the results so far when the ideal setting's paper-scenario runs
        (``runs`` and ``inputs``, what the paper's figures show) are done: the caller may
        start drawing them while the rest is simulated.
    """
    from ..._core.kernels import Task, ensure
    from ...files.provenance import provenance

    names = controller_names or (PAPER_TRIO + ("bsc",) if quick else tuple(controllers()))
    names = tuple(dict.fromkeys((*names, *PAPER_TRIO)))
    for c in names:
        controller_spec(c)  # an unknown name is reported before anything runs
    tick = progress or (lambda _msg: None)
    # every kernel the reproduction needs, compiled in parallel processes the first time
    ensure([Task(plant=0), Task(plant=1), *(Task(controller=c) for c in names)], tick)
    t0 = time.perf_counter()  # simulation time: a first run's compilation is not part of it
    chosen = dict(gains or {})
    res = PaperResults(controllers=names, quick=quick, gains=chosen, provenance=provenance())
    rel_tol = 0.05 if quick else 0.01

    def gkw(c: str) -> dict[str, Any]:
        return {"gains": chosen[c]} if c in chosen else {}

    threads = max(1, min(2, os.cpu_count() or 1))
    for setting, kw in SETTINGS.items():
        def scenario_run(job: tuple[str, str], setting: str = setting, kw: dict[str, Any] = kw
                         ) -> tuple[InputTrace | None, SimResult]:
            scn, c = job
            extra: dict[str, Any] = {"disturbance_scale": RAMP_SCALE} if scn == "paper-ramp" \
                else {}
            if setting == "ideal" and c in FIGURE_SET:
                # every control step, for the input envelope; then the usual 10 ms log
                full = simulate(c, scn, log_every=1, **kw, **extra, **gkw(c))
                return input_trace(full), decimate(full, RUN_LOG_EVERY, scn)
            return None, simulate(c, scn, log_every=RUN_LOG_EVERY, **kw, **extra, **gkw(c))

        # independent runs on two threads (the compiled runs release the GIL), stored in
        # the order of the serial loop
        jobs = [(scn, c) for scn in SCENARIOS for c in names]
        with ThreadPoolExecutor(threads) as pool:
            runs = zip(jobs, pool.map(scenario_run, jobs), strict=True)
            for i, ((scn, c), (trace, run)) in enumerate(runs):
                tick(f"{setting} setting, paper scenarios: {scn} {c} done ({i + 1}/{len(jobs)})")
                if trace is not None:
                    res.inputs[(scn, c)] = trace
                res.runs[(setting, scn, c)] = run
        if setting == "ideal" and on_paper_runs is not None:
            on_paper_runs(res)
        tilt = setting_tilt(setting)
        physical = kw["actuators"] == "physical"
        res.feasibility[setting] = feasibility_bound(QuadParams.paper(), tilt,
                                                     thrust_limit=physical)
        setup = prepare(names[0], "paper-ramp", **kw)
        res.tracking[setting] = tracking_bound(
            QuadParams.from_array(setup.p_plant), tilt, setup.reference(setup.grid(10)),
            setup.disturbance(setup.grid(10))[:, 0:3],
            kt=float(QuadParams.from_array(setup.p_plant).kt), thrust_limit=physical)
        # one job per controller: its searches with the smaller collapse radii first, so
        # the larger ones take the runs that held from them (the same runs, see
        # breaking_point); the jobs are independent and the compiled runs release the GIL:
        # two threads (same results, in the same order, as one after the other)
        # the loss-of-control search (LOSS_RADIUS) is the same search with the largest radius
        def search(c: str, kw: dict[str, Any] = kw) -> dict[float, Any]:
            shared: dict[float, list[tuple[float, float]]] = {}
            return {r: breaking_point(c, "paper-ramp", rel_tol=rel_tol, collapse_radius=r,
                                      shared=shared, **kw, **gkw(c))
                    for r in sorted((COLLAPSE_RADIUS, *ALT_RADII, LOSS_RADIUS))}

        with ThreadPoolExecutor(threads) as pool:
            found_all = zip(names, pool.map(search, names), strict=True)
            for i, (c, found) in enumerate(found_all):
                tick(f"{setting} setting, breaking points: {c} done ({i + 1}/{len(names)})")
                res.breaking[(setting, c)] = found[COLLAPSE_RADIUS]
                for r in ALT_RADII:
                    res.breaking_alt[(setting, c, r)] = found[r]
                res.loss[(setting, c)] = found[LOSS_RADIUS]
        for i, c in enumerate(names):
            tick(f"{setting} setting, literal 9 N ramp: {c} ({i + 1}/{len(names)})")
            res.literal[(setting, c)] = simulate(c, "paper-ramp", disturbance_scale=LITERAL_SCALE,
                                                 log_every=LITERAL_LOG_EVERY, **kw, **gkw(c))
    for c in PAPER_TRIO + ("bsc",):
        if c in names:
            tick(f"sensor noise: {c}")
            noisy = [simulate(c, "helix-noise", log_every=0, seed=k, **gkw(c))
                     for k in NOISE_SEEDS]
            clean = simulate(c, "paper-nominal", log_every=0, **gkw(c))
            res.noise[c] = {"tv_u2_noisy": noisy[0].metrics["tv_u2"],
                            "tv_u2_clean": clean.metrics["tv_u2"],
                            "tv_u2_noisy_seeds": [r.metrics["tv_u2"] for r in noisy]}
            res.noise_runs[c] = noisy[0]
    res.claims = paper_claims(res)
    if tuned is not None:
        res.fair = _fair(res, tuned, tuning or {}, tick)
    res.seconds = time.perf_counter() - t0
    return res
