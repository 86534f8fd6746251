"""``quadbench sweep`` as a Python function: a grid run into a dataset folder with its summary."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from ..control.gains import Gains
from ..errors import InvalidParameterError
from ..experiments import dataset
from ..experiments.sweep import (
    SweepSpec,
    check_scheduler,
    check_sweep,
    idle_scales,
    read_sweep_file,
    run_sweep,
)
from ..files.outdir import OutputDir, preflight

__all__ = ["SweepReport", "with_gains", "write_sweep"]


@dataclass(frozen=True)
class SweepReport:
    """What :func:`write_sweep` wrote.

    Attributes
    ----------
    path : Path
        The dataset folder (resolved: a symbolic link is followed).
    summary : Path
        Its summary page, ``_summary.html``.
    runs : int
        Runs in the sweep (those computed now and those found done).
    seconds : float
        Wall time of the runs and the summary [s], after the kernels are compiled.
    warnings : tuple of str
        Sentences about the grid worth knowing, e.g. disturbance scales that cannot change
        a run (:func:`idle_scales`).
    """

    path: Path
    summary: Path
    runs: int
    seconds: float
    warnings: tuple[str, ...] = ()


def with_gains(spec: SweepSpec, gains: str | Path | Mapping[str, Gains]) -> SweepSpec:
    """Return ``spec`` with the gains of its controllers found in ``gains`` (others: defaults).

    ``gains`` is a gains file (TOML, e.g. from ``quadbench tune``) or ``{controller: Gains}``.
    """
    if isinstance(gains, str | Path):
        from ..files.gainsfile import load_gains

        gains = load_gains(gains).gains
    return replace(spec, gains=tuple(
        (c, tuple(gains[c].as_dict().items())) for c in spec.controllers if c in gains))


def write_sweep(sweep: SweepSpec | str | Path, out: str | Path, *,
                gains: str | Path | Mapping[str, Gains] | None = None,
                scheduler: str | None = None, dask_local: int = 0, force: bool = False,
                progress: Callable[[int, int], None] | None = None,
                say: Callable[[str], None] | None = None) -> SweepReport:
    """Run a sweep into ``out`` and write its summary: ``quadbench sweep`` in Python.

    Everything is checked before the folder is touched: the sweep (every run, the model
    errors), the gains, the scheduler address, the memory and disk it needs, the folder;
    then the kernels are compiled, the folder is locked (one writer at a time) and the
    chunks land one by one, each atomically (:func:`run_sweep`: finished chunks are
    skipped, so the same call resumes an interrupted sweep); last the summary page
    ``_summary.html`` is written. Only the files quadbench wrote are ever replaced.

    Parameters
    ----------
    sweep : SweepSpec, str or Path
        What to run: a spec (:func:`parse_sweep`) or a sweep file (TOML,
        :func:`read_sweep_file`).
    out : str or Path
        Dataset folder (see :mod:`quadbench.experiments.dataset`).
    gains : str, Path, mapping or None
        Gains instead of the defaults (:func:`with_gains`): a gains file or
        ``{controller: Gains}``.
    scheduler : str or None
        ``tcp://HOST:PORT`` of a Dask scheduler: chunks go to its workers (which compile
        their own kernels, and load this process's plugin files by the same paths: on a
        cluster they must be reachable there, see :func:`run_sweep`). Not with
        ``dask_local``.
    dask_local : int
        Start a local Dask cluster with this many workers (0: in this process); they load
        this process's plugin files.
    force : bool
        Delete the earlier sweep in ``out`` (only the files quadbench wrote) and start again.
    progress : callable or None
        ``progress(runs_done, runs_total)``: first once the folder is held, then after
        every chunk.
    say : callable or None
        Receives the kernel compilation's announcement and its end (nothing when every
        kernel is cached).

    Returns
    -------
    SweepReport
        The folder, its summary page, the run count and time, and the grid's warnings.

    Raises
    ------
    QuadbenchError
        A bad input, a sweep that cannot fit, or a folder that cannot be used (in use, a
        foreign file where an output goes, a different sweep without ``force``), before
        anything is written.
    """
    import time

    spec = sweep if isinstance(sweep, SweepSpec) else read_sweep_file(sweep)
    if gains is not None:
        spec = with_gains(spec, gains)
    if scheduler is not None:
        check_scheduler(scheduler)
        if dask_local:
            raise InvalidParameterError("give --scheduler or --dask-local, not both")
    real = preflight(out)
    check_sweep(spec, real, dask_local=dask_local)  # every run, memory and disk: no writes
    idle = idle_scales(spec)  # reported once the sweep is done: an error stays the only line
    if scheduler is None:  # a cluster's workers compile (and cache) on their own machines
        from .._core.kernels import LANES
        from ..sim import PLANTS
        from ..sim.compile import compile_for

        compile_for(spec.controllers, [PLANTS.index(spec.plant)], LANES, say)
    t0 = time.perf_counter()
    with OutputDir(real, "sweep", patterns=[dataset.CHUNK_PATTERN]) as od:
        od.refuse_foreign([dataset.META, dataset.SUMMARY])
        if progress is not None:
            progress(0, spec.n_runs)
        run_sweep(spec, od, scheduler=scheduler, dask_local=dask_local, progress=progress,
                  force=force)
        from ..report.sweep_html import write_dataset_summary

        summary = write_dataset_summary(od)
    return SweepReport(real, summary, spec.n_runs, time.perf_counter() - t0, tuple(idle))
