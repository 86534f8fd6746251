"""``quadbench paper`` as a Python function: the reproduction written as a report folder."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..control.gains import Gains
from ..control.registry import controller_spec
from ..errors import QuadbenchError, quote
from ..experiments.paper.results import (
    PaperResults,
)
from ..experiments.paper.run import run_paper
from ..files.outdir import OutputDir, preflight

__all__ = ["PAPER_FILES", "PaperReport", "load_tuned", "write_paper"]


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

    The file comes from ``quadbench tune --out DIR``
    (:func:`quadbench.workflows.write_tuning`) or is written by hand with ``[gains.NAME]``
    tables.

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
    from ..files.gainsfile import load_gains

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
    from ..store.userfiles import parse_json, read_text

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

    from ..files.gainsfile import load_gains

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
            from ..report.drawing import FigureJobs, can_fork
            from ..report.figures import figure_specs, paper_figure_specs
            from ..report.html import write_report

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
        except BaseException:
            for jobs in early:  # an interrupt: stop the figure worker now
                jobs.close(kill=True)
            early.clear()
            raise
        finally:
            for jobs in early:
                jobs.close()
            shutil.rmtree(staged, ignore_errors=True)
            od.dirs.discard(staged.name)
            od.save()
    return PaperReport(real / "report.html", res)
