"""Running the paper reproduction: the simulations, and the report folder written safely.

:func:`run_paper` runs every experiment and returns a
:class:`~.results.PaperResults`; :func:`write_paper` is ``quadbench paper``: it checks
the input and the folder first, then runs, draws and publishes the report with the same
safety as the command (manifest, lock, atomic publication).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ...control.gains import Gains
from ...control.registry import controller_spec, controllers
from ...errors import QuadbenchError, quote
from ...files.outdir import OutputDir, preflight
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

__all__ = ["PAPER_FILES", "PaperReport", "load_tuned", "run_paper", "write_paper"]


def _decimate(res: SimResult, every: int, scn: str) -> SimResult:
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
                return input_trace(full), _decimate(full, RUN_LOG_EVERY, scn)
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
        def search(c: str, kw: dict[str, Any] = kw) -> dict[float, Any]:
            shared: dict[float, list[tuple[float, float]]] = {}
            return {r: breaking_point(c, "paper-ramp", rel_tol=rel_tol, collapse_radius=r,
                                      shared=shared, **kw, **gkw(c))
                    for r in sorted((COLLAPSE_RADIUS, *ALT_RADII))}

        with ThreadPoolExecutor(threads) as pool:
            found_all = zip(names, pool.map(search, names), strict=True)
            for i, (c, found) in enumerate(found_all):
                tick(f"{setting} setting, breaking points: {c} done ({i + 1}/{len(names)})")
                res.breaking[(setting, c)] = found[COLLAPSE_RADIUS]
                for r in ALT_RADII:
                    res.breaking_alt[(setting, c, r)] = found[r]
        for i, c in enumerate(names):
            tick(f"{setting} setting, literal 9 N ramp: {c} ({i + 1}/{len(names)})")
            res.literal[(setting, c)] = simulate(c, "paper-ramp", disturbance_scale=LITERAL_SCALE,
                                                 log_every=LITERAL_LOG_EVERY, **kw, **gkw(c))
    for c in PAPER_TRIO + ("bsc",):
        if c in names:
            tick(f"sensor noise: {c}")
            noisy = simulate(c, "helix-noise", log_every=0, **gkw(c))
            clean = simulate(c, "paper-nominal", log_every=0, **gkw(c))
            res.noise[c] = {"tv_u2_noisy": noisy.metrics["tv_u2"],
                            "tv_u2_clean": clean.metrics["tv_u2"]}
    res.claims = paper_claims(res)
    if tuned is not None:
        res.fair = _fair(res, tuned, tuning or {}, tick)
    res.seconds = time.perf_counter() - t0
    return res


# -- the report folder: quadbench paper ---------------------------------------------------
PAPER_FILES = ("report.html", "metrics.csv", "metrics.json")
"""The files of a report folder besides ``figures/`` (``report.html`` is written last)."""


@dataclass(frozen=True)
class PaperReport:
    """What :func:`write_paper` wrote.

    Attributes
    ----------
    path : Path
        The page, ``OUT/report.html`` (``OUT`` resolved: a symbolic link is followed).
    results : PaperResults
        The reproduction shown in it (:func:`run_paper`); ``results.claims`` are the
        verdicts and ``results.seconds`` the simulation time.
    """

    path: Path
    results: PaperResults


def load_tuned(folder: str | Path) -> tuple[dict[str, Gains], dict[str, dict[str, Any]]]:
    """Read the tuned gains of a tuning folder: ``folder/gains.toml``.

    The file comes from ``quadbench tune --out DIR`` (:func:`quadbench.experiments.tune.
    write_tuning`) or is written by hand with ``[gains.NAME]`` tables.

    Returns
    -------
    tuple of dict
        ``({controller: Gains}, {controller: tuning record})``; a hand-written file has no
        tuning records (``{}``).

    Raises
    ------
    QuadbenchError
        When ``folder`` is not a folder, has no ``gains.toml``, or the file has no
        ``[gains.NAME]`` table.
    """
    from ...files.gainsfile import load_gains

    d = Path(folder)
    text = str(folder)
    if not d.is_dir():
        raise QuadbenchError(f"--tuned {quote(text)} is not a folder (give the --out folder "
                             "of quadbench tune)")
    path = d / "gains.toml"
    if not path.exists():
        raise QuadbenchError(f"--tuned {quote(text)} has no gains.toml (write it with "
                             "quadbench tune --out DIR, or by hand with [gains.NAME] tables)")
    gf = load_gains(path)
    if not gf.gains:
        raise QuadbenchError(f"{quote(str(path))} has no [gains.NAME] table: nothing to "
                             "compare with the defaults")
    return gf.gains, gf.tuning


def _adopt_old_report(od: OutputDir) -> None:
    """Adopt a report folder written by an earlier quadbench (no manifest yet)."""
    from ...files.userfiles import parse_json, read_text

    if od.files or not od.exists("report.html") or od.owns("report.html"):
        return
    try:
        head = (od.path / "report.html").read_bytes()[:4000]
        meta = parse_json(read_text(od.path / "metrics.json", "metrics"), "metrics.json")
    except (OSError, QuadbenchError):
        return
    if b"<title>quadbench: paper reproduction</title>" not in head or not (
            isinstance(meta, dict) and "claims" in meta):
        return
    old = [f for f in PAPER_FILES if od.exists(f)]
    figs = od.path / "figures"
    if figs.is_dir() and not figs.is_symlink():
        old += [f"figures/{p.name}" for p in figs.iterdir()
                if p.is_file() and p.suffix in (".png", ".svg")]
    od.adopt(old)
    od.complete = True
    od.save()


def _controller_names(controllers: str | Sequence[str] | None) -> tuple[str, ...] | None:
    """Return the report's controller set: names, or one comma-separated string; checked."""
    if controllers is None:
        return None
    if isinstance(controllers, str):
        names = tuple(c.strip() for c in controllers.split(",") if c.strip())
        if not names:
            raise QuadbenchError(f"--controllers {quote(controllers)}: give at least one "
                                 "controller name")
    else:
        names = tuple(controllers)
        if not names:
            raise QuadbenchError("--controllers: give at least one controller name")
    for c in names:
        controller_spec(c)
    return names


def write_paper(out: str | Path, *, quick: bool = False,
                controllers: str | Sequence[str] | None = None,
                gains: str | Path | Mapping[str, Gains] | None = None,
                tuned: str | Path | None = None, note: str | None = None,
                force: bool = False, progress: Callable[[str], None] | None = None
                ) -> PaperReport:
    """Reproduce the paper and write its report into ``out``: ``quadbench paper`` in Python.

    Everything is checked before the folder is touched (the gains, the tuned folder, the
    controller names, the folder itself); then the folder is locked (one writer at a time),
    the report is built in a scratch folder and moved into place file by file,
    ``report.html`` last, so a killed run leaves no report that looks complete. Only the
    files quadbench wrote are ever replaced (see :mod:`quadbench.files.outdir`); a report
    folder of an earlier quadbench version (no manifest) is adopted as quadbench's.

    Parameters
    ----------
    out : str or Path
        The report folder: ``report.html``, ``metrics.csv``, ``metrics.json`` and
        ``figures/`` (created with its parents; other files in it are never touched).
    quick : bool
        The paper's controllers and ``bsc`` only, coarser breaking points (5 %), PNG
        figures only (otherwise also SVG and PDF).
    controllers : str, sequence of str or None
        The report's controller set (comma-separated in a string); default: every
        registered controller (the quick set with ``quick``). The paper's three are always
        included.
    gains : str, Path, mapping or None
        Gains used instead of the defaults everywhere: a gains file (TOML, e.g. from
        ``quadbench tune``) or ``{controller: Gains}``. Not with ``tuned``.
    tuned : str, Path or None
        A tuning folder (``quadbench tune --out DIR``, see :func:`load_tuned`): adds the
        fair-comparison section, default vs tuned gains. Not with ``gains``.
    note : str or None
        A note shown at the top of the report.
    force : bool
        Replace an earlier report in ``out`` (only the files quadbench wrote).
    progress : callable or None
        Called with a short description before each step, ``"phase: detail"``
        (:class:`quadbench.cli.progress.Progress` shows it as a bar or as lines).

    Returns
    -------
    PaperReport
        The page's path and the results it shows.

    Raises
    ------
    QuadbenchError
        A bad input or a folder that cannot be used (in use, a foreign file where an
        output goes, an earlier report without ``force``), before anything is written.
    """
    import shutil

    from ...files.gainsfile import load_gains

    if gains is not None and tuned is not None:
        raise QuadbenchError("give --gains or --tuned, not both (--tuned compares the defaults "
                             "with the tuned gains)")
    chosen = (load_gains(gains).gains if isinstance(gains, str | Path)
              else None if gains is None else dict(gains))
    tuned_gains = tuning = None
    if tuned is not None:
        tuned_gains, tuning = load_tuned(tuned)
    names = _controller_names(controllers)  # checked before the folder is touched
    tick = progress or (lambda _msg: None)
    real = preflight(out)
    with OutputDir(real, "paper") as od:
        _adopt_old_report(od)
        od.refuse_foreign(PAPER_FILES)
        if od.complete and od.exists("report.html") and not force:
            raise QuadbenchError(f"--out {quote(str(out))} holds a report from an earlier run; "
                                 "use --force to replace it (only the files quadbench wrote "
                                 "are replaced)")
        formats = ("png",) if quick else ("png", "svg", "pdf")
        # built in a scratch folder and moved into place file by file, report.html last:
        # a killed run leaves no report that looks done, and other files are untouched
        staged = od.scratch("quadbench-partial")
        early: list[Any] = []
        try:
            from ...report.drawing import FigureJobs, can_fork
            from ...report.figures import figure_specs, paper_figure_specs
            from ...report.html import write_report

            def draw_paper_figures(partial: PaperResults) -> None:
                # one worker draws the paper's figures while the rest is simulated
                if can_fork():
                    (staged / "figures").mkdir(exist_ok=True)
                    early.append(FigureJobs(paper_figure_specs(partial), formats,
                                            staged / "figures", 1))

            # run_paper compiles the kernels it needs first (in parallel) and says so
            res = run_paper(quick=quick, progress=tick, controller_names=names, gains=chosen,
                            tuned=tuned_gains, tuning=tuning, on_paper_runs=draw_paper_figures)
            tick("report: figures and page")
            write_report(res, staged, figure_specs(res), formats=formats, note=note,
                         started=early[0] if early else None)
            od.publish(staged, last="report.html")
        finally:
            for jobs in early:
                jobs.close()
            shutil.rmtree(staged, ignore_errors=True)
            od.dirs.discard(staged.name)
            od.save()
    return PaperReport(real / "report.html", res)
