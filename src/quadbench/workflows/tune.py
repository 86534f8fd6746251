"""``quadbench tune`` as a Python function: tuning studies written into a folder."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from ..errors import QuadbenchError, quote
from ..experiments.paper import SETTINGS
from ..experiments.tune import (
    TuneResult,
    TuneSpec,
    check_storage,
    check_tune,
    tune,
)
from ..files.outdir import OutputDir, preflight

__all__ = ["GAINS_FILE", "STUDY_FILES", "TuningReport", "write_tuning"]


STUDY_FILES = ("study.db", "study.db-journal", "study.db-wal", "study.db-shm")
"""The default SQLite study of a tuning folder and its side files."""
GAINS_FILE = "gains.toml"
"""The tuned gains of a tuning folder (:mod:`quadbench.files.gainsfile`)."""


@dataclass(frozen=True)
class TuningReport:
    """What :func:`write_tuning` wrote.

    Attributes
    ----------
    path : Path
        The gains file, ``OUT/gains.toml`` (``OUT`` resolved), with every controller tuned
        there so far.
    storage : str
        The Optuna storage URL of the studies.
    results : tuple of TuneResult
        One per spec, in order.
    """

    path: Path
    storage: str
    results: tuple[TuneResult, ...]


def _adopt_old_tuning(od: OutputDir) -> None:
    """Adopt ``study.db`` and ``gains.toml`` written by an earlier ``quadbench tune``."""
    import sqlite3

    from ..files.gainsfile import load_gains

    if od.files:
        return
    old = []
    db = od.path / "study.db"
    if db.is_file() and not db.is_symlink():
        try:
            with open(db, "rb") as f:
                magic = f.read(16)
            con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
            try:
                names = {r[0] for r in con.execute(
                    "SELECT name FROM sqlite_master WHERE type = 'table'")}
            finally:
                con.close()
            if magic == b"SQLite format 3\x00" and {"studies", "trials"} <= names:
                old += [f for f in STUDY_FILES if od.exists(f)]
        except (OSError, sqlite3.Error):
            pass
    g = od.path / GAINS_FILE
    if g.is_file() and not g.is_symlink():  # a link is never a file quadbench wrote
        try:
            gf = load_gains(g)
        except QuadbenchError:
            gf = None
        # tune writes a [tuning.NAME] record, with the study name, for every [gains.NAME]
        if gf is not None and gf.gains and all(
                "study" in gf.tuning.get(c, {}) for c in gf.gains):
            old.append(GAINS_FILE)
    if old:
        od.adopt(old)


def write_tuning(out: str | Path, specs: TuneSpec | Iterable[TuneSpec], *,
                 storage: str | None = None, jobs: int = 1, force: bool = False,
                 progress: Callable[[str, int, int, float | None], None] | None = None,
                 on_result: Callable[[TuneSpec, TuneResult, float], None] | None = None,
                 say: Callable[[str], None] | None = None) -> TuningReport:
    """Tune controllers into the folder ``out``: ``quadbench tune`` in Python, resumable.

    Every objective run of every spec is checked before the folder is touched
    (:func:`check_tune`); then the folder is locked (one writer at a time) and each study
    runs (or resumes, see :func:`tune`) in turn. After each one ``OUT/gains.toml`` is
    rewritten atomically with that controller's best gains, a ``[tuning.NAME]`` record and
    the provenance, keeping the controllers tuned there before. Only the files quadbench
    wrote are ever replaced; a folder of an earlier quadbench version (no manifest) is
    adopted as quadbench's.

    Parameters
    ----------
    out : str or Path
        The tuning folder: ``gains.toml`` and, unless ``storage`` is given, the SQLite study
        ``study.db``.
    specs : TuneSpec or iterable of TuneSpec
        What to tune, one study per controller.
    storage : str or None
        An Optuna storage URL shared with other processes or machines (default: the SQLite
        file in ``out``, which this process then holds alone); not an in-memory database
        (:func:`check_storage`).
    jobs : int
        Parallel trials (threads) per study; one keeps a study reproducible.
    force : bool
        Discard the studies and gains quadbench wrote in ``out`` and start again; with
        ``storage``, each study tuned now is deleted from that storage first (with the
        trials every machine added to it; a study quadbench did not make is refused).
    progress : callable or None
        ``progress(controller, finished, total, best)``: once when a study starts
        (``finished`` 0, ``best`` None), then after every trial with the best objective.
    on_result : callable or None
        ``on_result(spec, result, seconds)`` after each study, once its gains are written.
    say : callable or None
        Receives the kernel compilation's announcement and its end (nothing when every
        kernel is cached).

    Returns
    -------
    TuningReport
        The gains file, the storage URL and the results.

    Raises
    ------
    QuadbenchError
        A bad spec, or a folder that cannot be used (in use, a foreign file where an output
        goes), before anything is written; a study made with other settings.
    """
    from ..files.gainsfile import GainsFile, dumps_gains, load_gains
    from ..files.provenance import provenance
    from ..sim import PLANTS
    from ..sim.compile import compile_for

    todo = [specs] if isinstance(specs, TuneSpec) else list(specs)
    names = [sp.controller for sp in todo]
    twice = next((c for c in names if names.count(c) > 1), None)
    if twice is not None:  # one study (and one gains table) per controller
        raise QuadbenchError(f"controller {quote(twice)} is listed twice; list each once")
    for spec in todo:
        check_tune(spec)  # every objective run is valid and fits: before any study exists
    if storage:
        check_storage(storage)
    real = preflight(out)
    results = []
    with OutputDir(real, "tune") as od:
        _adopt_old_tuning(od)
        od.refuse_foreign([GAINS_FILE, *([] if storage else STUDY_FILES)])
        if force:
            od.remove_owned()
        existing = load_gains(od.path / GAINS_FILE) if od.exists(GAINS_FILE) else GainsFile()
        if not storage:
            od.claim(STUDY_FILES)
        url = storage or f"sqlite:///{od.path / 'study.db'}"
        # after every check of the input and the folder: a mistake is reported first
        compile_for([sp.controller for sp in todo],
                    [PLANTS.index(SETTINGS[sp.setting]["plant"]) for sp in todo], say=say)
        for spec in todo:
            name = spec.controller

            def tick(done: int, total: int, best: float, name: str = name) -> None:
                if progress is not None:
                    progress(name, done, total, best)

            if progress is not None:
                progress(name, 0, spec.trials, None)
            t0 = time.perf_counter()
            r = tune(spec, url, jobs=jobs, exclusive=not storage, fresh=force, progress=tick)
            existing = existing.merged(GainsFile({name: r.best_gains},
                                                 {name: r.tuning_record(spec)},
                                                 {name: provenance()}))
            od.write_bytes(GAINS_FILE, dumps_gains(existing).encode())  # kept per controller
            results.append(r)
            if on_result is not None:
                on_result(spec, r, time.perf_counter() - t0)
    return TuningReport(real / GAINS_FILE, url, tuple(results))
