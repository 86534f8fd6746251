"""Fair gain tuning: every controller, the same objective, the same budget (Optuna).

The objective sums, over a scenario set, the mean squared position error, the
time-weighted absolute error, the yaw error and a small control-effort term, plus a large
penalty when a run collapses. The search space of each controller is declared next to its
gains dataclass (``gain(..., tune=(low, high))``, log-uniform), and the cascade is kept
sensible by requiring the attitude loop to be ``separation`` times faster than the
position loop (``Gains.bandwidths``); a trial that breaks that rule is not simulated and
scores a penalty. The default gains are the first trial, so they share the budget.

Studies live in an Optuna storage (SQLite by default), so an interrupted tuning resumes
from the stored trials, and several machines can tune one study through a shared RDB URL.

A trial left RUNNING by a process that died (``kill -9``, a power cut) is settled before
the study continues: it is marked FAIL, which the samplers ignore, and the next trial is
drawn again by the sampler seeded with the count of finished trials, so the resumed
study equals an uninterrupted one. A trial is known dead when the study is exclusive to
this process (the default SQLite file inside a locked ``--out`` folder), or when its
owner (host, PID and process start time, stored with the trial) is this host and that
process no longer runs; a RUNNING trial of a live worker elsewhere is left alone (Optuna's
heartbeat fails it if that worker dies).
"""

from __future__ import annotations

import math
import os
import socket
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from .._checks import integer
from .._jit.rng import check_seed
from ..control.gains import Gains
from ..control.registry import controller_spec
from ..errors import InvalidParameterError, OutputError, first_line, quote
from ..files.config import parse_scenarios
from ..results import ExitStatus, SimResult
from ..sim import check_run, simulate
from .paper import RAMP_SCALE, SETTINGS

__all__ = ["DEFAULT_SCENARIOS", "SAMPLERS", "TuneObjective", "TuneResult", "TuneSpec",
           "check_storage", "check_tune", "evaluate", "parse_scenarios", "settle_dead_trials",
           "tune"]

DEFAULT_SCENARIOS: tuple[tuple[str, float], ...] = (
    ("paper-nominal", 1.0), ("paper-ramp", RAMP_SCALE), ("lemniscate-dryden", 1.0),
    ("helix-noise", 1.0))
"""The two paper scenarios (the ramp at a feasible scale), one wind and one noise case."""

SAMPLERS = ("tpe", "cmaes")
CONSTRAINT_PENALTY = 1e4
"""Objective of a trial whose cascade bandwidths are out of order (not simulated)."""


@dataclass(frozen=True)
class TuneObjective:
    """Weights of the tuning objective, per scenario of duration T [s].

    ``J = w_ise·Σ ISE_pos/T + w_itae·Σ ITAE_pos/T² + w_yaw·ISE_ψ/T
    + w_effort·(E_U2 + E_U3 + E_U4)/T + collapse_penalty·(1 + unflown fraction)``,
    with ISE in m²·s, ITAE in m·s², effort E = ∫U² dt; summed over scenarios.
    """

    w_ise: float = 1.0
    w_itae: float = 1.0
    w_yaw: float = 1.0
    w_effort: float = 0.01
    collapse_penalty: float = 100.0

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise InvalidParameterError(f"objective weight {k} must be >= 0, got {v!r}")

    def of_run(self, res: SimResult, duration: float) -> float:
        """Objective contribution of one run."""
        m = res.metrics
        t = duration
        j = (self.w_ise * (m["ise_x"] + m["ise_y"] + m["ise_z"]) / t
             + self.w_itae * (m["itae_x"] + m["itae_y"] + m["itae_z"]) / (t * t)
             + self.w_yaw * m["ise_psi"] / t
             + self.w_effort * (m["effort_u2"] + m["effort_u3"] + m["effort_u4"]) / t)
        if res.status is not ExitStatus.OK or not math.isfinite(j):
            flown = (res.collapse_time or 0.0) / t
            j = (0.0 if not math.isfinite(j) else j) + self.collapse_penalty * (2.0 - flown)
        return j


@dataclass(frozen=True)
class TuneSpec:
    """What to tune and how.

    Attributes
    ----------
    controller : str
        Registry name.
    scenarios : tuple of (name, disturbance scale)
        Scenario set of the objective.
    trials : int
        Total trial budget of the study (the default gains are trial 0).
    sampler : str
        ``"tpe"`` (multivariate TPE; the default, best at small budgets) or ``"cmaes"``.
    seed : int
        Sampler seed.
    setting : str
        ``"ideal"`` (paper model, ideal actuators) or ``"physical"`` (full model).
    separation : float
        Required ratio of attitude to position bandwidth.
    duration : float or None
        Override of every scenario's duration [s] (for quick studies).
    objective : TuneObjective
        Weights.
    """

    controller: str
    scenarios: tuple[tuple[str, float], ...] = DEFAULT_SCENARIOS
    trials: int = 40
    sampler: str = "tpe"
    seed: int = 0
    setting: str = "ideal"
    separation: float = 3.0
    duration: float | None = None
    objective: TuneObjective = field(default_factory=TuneObjective)

    def __post_init__(self) -> None:
        spec = controller_spec(self.controller)
        if not spec.default_gains().search_space():
            raise InvalidParameterError(f"controller {self.controller!r} has no tunable gains")
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 1:
            raise InvalidParameterError(f"trials must be an integer >= 1, got {self.trials!r}")
        check_seed(self.seed)
        if self.sampler not in SAMPLERS:
            raise InvalidParameterError(
                f"sampler must be one of {', '.join(SAMPLERS)}, got {self.sampler!r}")
        if self.setting not in SETTINGS:
            raise InvalidParameterError(
                f"setting must be one of {', '.join(SETTINGS)}, got {self.setting!r}")
        if not self.scenarios:
            raise InvalidParameterError("the scenario set is empty")
        if not (math.isfinite(self.separation) and self.separation >= 1.0):
            raise InvalidParameterError(f"separation must be >= 1, got {self.separation!r}")
        if self.duration is not None and not (math.isfinite(self.duration)
                                              and self.duration > 0):
            raise InvalidParameterError(f"duration must be > 0, got {self.duration!r}")

    def fingerprint(self) -> dict[str, Any]:
        """Everything that defines the objective (a resumed study must match it)."""
        return {"controller": self.controller,
                "scenarios": [f"{n}:{s!r}" for n, s in self.scenarios],
                "setting": self.setting, "separation": self.separation,
                "duration": self.duration, "objective": asdict(self.objective)}


def evaluate(spec: TuneSpec, gains: Gains) -> float:
    """Objective of ``gains`` over the spec's scenario set (lower is better)."""
    bw = gains.bandwidths()
    if bw is not None and bw[0] < spec.separation * bw[1]:
        return CONSTRAINT_PENALTY * (2.0 - bw[0] / (spec.separation * bw[1]))
    kw: dict[str, Any] = dict(SETTINGS[spec.setting])
    if spec.duration is not None:
        kw["duration"] = spec.duration
    total = 0.0
    for name, scale in spec.scenarios:
        res = simulate(spec.controller, name, gains=gains, disturbance_scale=scale,
                       log_every=0, **kw)
        total += spec.objective.of_run(res, float(res.config["duration"]))
    return total


@dataclass(frozen=True)
class TuneResult:
    """Outcome of a tuning study."""

    controller: str
    default_gains: Gains
    best_gains: Gains
    default_objective: float
    best_objective: float
    trials: int
    study_name: str
    seconds: float
    seeds: tuple[int, ...] = ()
    settled: int = 0

    def tuning_record(self, spec: TuneSpec) -> dict[str, Any]:
        """Provenance written next to the gains in a gains file.

        ``seed`` is a sampler seed the study's trials were drawn with: ``spec.seed`` when
        it drew some, else the study's first seed (a resumed study whose budget was
        already spent draws nothing with a new seed); ``seeds`` lists them all when there
        are several.
        """
        from .. import __version__

        seed = spec.seed if spec.seed in self.seeds or not self.seeds else self.seeds[0]
        rec = {"objective": self.best_objective, "default_objective": self.default_objective,
               "trials": self.trials, "sampler": spec.sampler, "seed": seed,
               "setting": spec.setting, "separation": spec.separation,
               "scenarios": [f"{n}:{s!r}" for n, s in spec.scenarios],
               "study": self.study_name, "version": __version__}
        if len(self.seeds) > 1:  # a shared study: every sampler seed that added trials
            rec["seeds"] = [str(x) for x in self.seeds]
        return rec


def _sampler(spec: TuneSpec, offset: int = 0) -> Any:
    import optuna

    # seeded by the count of finished trials: trial n's parameters depend only on the
    # stored history and the seed, so a resumed study continues exactly as an
    # uninterrupted one would (workers sharing a study need different seeds, or two of
    # them seeing the same history would propose the same trial)
    seed = spec.seed * 100_003 + offset
    if spec.sampler == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True,
                                          n_startup_trials=min(10, max(spec.trials // 4, 1)))
    # CMA-ES starts at the centre of the (log) box with sigma = range/6; the defaults are
    # trial 0 either way
    return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=1)


def check_tune(spec: TuneSpec) -> None:
    """Validate every run of the objective (names, durations, memory); create nothing."""
    kw: dict[str, Any] = dict(SETTINGS[spec.setting])
    if spec.duration is not None:
        kw["duration"] = spec.duration
    for name, scale in spec.scenarios:
        check_run(spec.controller, name, disturbance_scale=scale, **kw)


def _start_time(pid: int) -> str | None:
    """Start time of process ``pid`` in clock ticks since boot (Linux), None if unknown."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            text = f.read()
        return text[text.rindex(")") + 2:].split()[19]
    except (OSError, ValueError, IndexError):
        return None


def _owner() -> str:
    pid = os.getpid()
    return f"{socket.gethostname()}|{pid}|{_start_time(pid) or '?'}"


def _owner_dead(owner: Any) -> bool:
    """Whether the process that owned a trial is known to be gone (same host only)."""
    if not isinstance(owner, str) or owner.count("|") != 2:
        return False
    host, pid_s, start = owner.split("|")
    if host != socket.gethostname() or not pid_s.isdigit():
        return False  # another machine's worker: its heartbeat decides
    pid = int(pid_s)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # alive, another user's
        return False
    now = _start_time(pid)
    return start != "?" and now is not None and now != start  # the PID was reused


def settle_dead_trials(study: Any, exclusive: bool) -> int:
    """Mark FAIL the RUNNING trials whose process died; return how many.

    Parameters
    ----------
    study : optuna.Study
        The study.
    exclusive : bool
        No other process can be running trials of this study (its storage is a file in a
        folder this process has locked): every RUNNING trial is dead.
    """
    import optuna

    n = 0
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        owner = t.user_attrs.get("owner")
        if exclusive or _owner_dead(owner):
            store = study._storage
            store.set_trial_user_attr(t._trial_id, "settled",
                                      f"owner {owner or 'unknown'} died; resumed")
            store.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL)
            n += 1
    return n


def check_storage(storage: str) -> str:
    """Refuse a storage URL that cannot hold a resumable study, before anything is created.

    Refused: what SQLAlchemy cannot parse, and an in-memory SQLite database
    (``sqlite://``, ``sqlite:///:memory:``, ``file::memory:``, ``mode=memory``): every
    connection (the trial threads, the heartbeat) would see its own empty database, and
    the study would be lost at exit. Pass no storage to :func:`tune` for a study in memory.
    """
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    if not isinstance(storage, str) or not storage.strip():
        raise InvalidParameterError(f"storage {quote(storage)}: expected a URL such as "
                                    "sqlite:///PATH.db or postgresql://HOST/DB")
    try:
        url = make_url(storage)
        backend = url.get_backend_name()
    except (ArgumentError, ValueError, TypeError):
        raise InvalidParameterError(f"storage {quote(storage)} is not a storage URL (expected "
                                    "sqlite:///PATH.db or DIALECT://HOST/DB)") from None
    if backend == "sqlite":
        db = url.database or ""
        if db in ("", ":memory:") or db.startswith("file::memory:") \
                or url.query.get("mode") == "memory":
            raise InvalidParameterError(
                f"storage {quote(storage)} is an in-memory database: a study there is lost "
                "when quadbench exits and cannot be resumed or shared; give a file "
                "(sqlite:///PATH.db) or a database server's URL")
    return storage


def _discard_study(store: Any, name: str, storage: str) -> None:
    """Delete the study ``name`` from ``store`` (``--force``), if quadbench tune made it."""
    import optuna

    try:
        sid = store.get_study_id_from_name(name)
    except KeyError:
        return  # no such study: nothing to discard
    if "fingerprint" not in store.get_study_user_attrs(sid):
        raise InvalidParameterError(
            f"study {name!r} in {quote(storage)} was not made by quadbench tune; quadbench "
            "does not delete it: use another storage, or delete the study yourself")
    optuna.delete_study(study_name=name, storage=store)


def _storage(storage: str, exclusive: bool) -> Any:
    import optuna

    kwargs: dict[str, Any] = {}
    if storage.startswith("sqlite"):
        # a generous lock timeout: threads (--jobs) and a reader never see "database is locked"
        kwargs["engine_kwargs"] = {"connect_args": {"timeout": 120}}
    if not exclusive:
        kwargs.update(heartbeat_interval=30, grace_period=90)
    with warnings.catch_warnings():  # heartbeats are "experimental" in Optuna 5
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.storages.RDBStorage(storage, **kwargs)


def tune(spec: TuneSpec, storage: str | None = None, *, study_name: str | None = None,
         jobs: int = 1, exclusive: bool = False, fresh: bool = False,
         progress: Callable[[int, int, float], None] | None = None) -> TuneResult:
    """Run (or resume) a study until it holds ``spec.trials`` finished trials.

    Parameters
    ----------
    spec : TuneSpec
        What to tune.
    storage : str or None
        Optuna storage URL (``sqlite:///path.db``, ``postgresql://...``); None keeps the
        study in memory (no resume).
    study_name : str or None
        Defaults to the controller name.
    jobs : int
        Parallel trials in this process (threads; the compiled loop releases the GIL). With
        one job the study is reproducible, also across an interruption; with several the
        trial order depends on timing.
    exclusive : bool
        No other process uses this storage (``quadbench tune`` sets it for the SQLite file
        in its locked ``--out`` folder): trials left RUNNING are all dead and are settled,
        and resuming with a different ``spec.seed`` is refused (it would not continue the
        same sequence). Otherwise only trials of dead processes on this host are settled,
        and each seed that draws trials is recorded in the study (``TuneResult.seeds``).
    fresh : bool
        Start the study over (``--force``): a study of that name in ``storage`` is deleted
        first, with every trial of every machine that worked on it; one that quadbench
        tune did not make is refused, never deleted.
    progress : callable or None
        ``progress(finished, total, best_objective)`` after every trial.
    """
    import optuna
    from sqlalchemy.exc import SQLAlchemyError

    jobs = integer("jobs", jobs, low=1)
    check_tune(spec)
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    t0 = time.perf_counter()
    cspec = controller_spec(spec.controller)
    defaults = cspec.default_gains()
    space = defaults.search_space()
    name = study_name or spec.controller
    store: Any = None
    if storage is not None:
        check_storage(storage)
        try:
            store = _storage(storage, exclusive)
        except Exception as exc:  # bad URL, missing driver, unreachable server
            raise InvalidParameterError(f"storage {quote(storage)} cannot be opened: "
                                        f"{quote(first_line(exc))}") from None
    try:
        if fresh and store is not None:
            _discard_study(store, name, storage or "")
        study = optuna.create_study(study_name=name, storage=store, direction="minimize",
                                    sampler=_sampler(spec), load_if_exists=True)
        return _tune(spec, study, name, storage, defaults, space, jobs, exclusive, progress,
                     t0)
    except SQLAlchemyError as exc:  # disk full, read-only file, a server gone away
        reason = str(getattr(exc, "orig", None) or exc).splitlines()[0]
        raise OutputError(f"study storage {quote(storage)}: {quote(reason)}") from None


def _tune(spec: TuneSpec, study: Any, name: str, storage: str | None, defaults: Gains,
          space: dict[str, tuple[float, float]], jobs: int, exclusive: bool,
          progress: Callable[[int, int, float], None] | None, t0: float) -> TuneResult:
    import optuna

    fp = spec.fingerprint()
    stored = study.user_attrs.get("fingerprint")
    if stored is None:
        study.set_user_attr("fingerprint", fp)
    elif stored != fp:
        raise InvalidParameterError(
            f"study {name!r} in {storage!r} was made with other settings "
            f"({quote(stored)}); use another storage or study name")
    seeds = [int(x) for x in study.user_attrs.get("seeds", [])]
    if spec.seed not in seeds and exclusive and seeds:
        raise InvalidParameterError(
            f"study {name!r} was started with seed {seeds[0]}; resume it with --seed "
            f"{seeds[0]} (a resumed study continues the same sequence), or use --force "
            "to start again")

    def use_seed() -> None:
        # recorded when it is about to draw a trial: the study's seeds are those its
        # trials were drawn with, never one that drew none
        if spec.seed not in seeds:
            seeds.append(spec.seed)
            study.set_user_attr("seeds", seeds)

    settled = settle_dead_trials(study, exclusive)
    owner = _owner()

    def finished() -> list[Any]:
        states = (optuna.trial.TrialState.COMPLETE,)
        return study.get_trials(deepcopy=False, states=states)

    # the defaults are the first trial (again, if a kill interrupted it)
    waiting = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.WAITING,))
    if not any(t.user_attrs.get("default") for t in finished()) and not waiting:
        study.enqueue_trial({k: getattr(defaults, k) for k in space},
                            user_attrs={"default": True})

    def objective(trial: Any) -> float:
        trial.set_user_attr("owner", owner)  # lets a restart tell a dead trial from a live one
        values = {k: trial.suggest_float(k, lo, hi, log=True) for k, (lo, hi) in space.items()}
        return evaluate(spec, defaults.with_values(**values))

    def callback(study_: Any, trial: Any) -> None:
        if progress is not None:
            done = finished()
            best = min((t.value for t in done), default=math.inf)
            progress(len(done), spec.trials, best)

    if jobs == 1:
        while (n := len(finished())) < spec.trials:
            use_seed()
            study.sampler = _sampler(spec, n)
            study.optimize(objective, n_trials=1, callbacks=[callback])
    else:
        # parallel trials: faster, but the order (and so the sampling) is not reproducible;
        # Optuna's threaded loop was seen finishing one trial fewer than asked (7 of 8 with
        # two jobs, cause not pinned down), so the budget is topped up until it is reached
        while (remaining := spec.trials - len(finished())) > 0:
            use_seed()
            try:
                study.optimize(objective, n_trials=remaining, n_jobs=jobs, callbacks=[callback])
            except optuna.exceptions.UpdateFinishedTrialError:
                # the same race seen from the storage: two threads ran one enqueued trial,
                # and the second one's result came after the first had finished it
                pass
            except ValueError as exc:
                # Optuna's threads were seen telling a trial another thread had completed
                # ("Cannot tell a COMPLETE trial"): that trial is done; go on topping up
                if "Cannot tell a" not in str(exc):
                    raise
    done = finished()
    best = min(done, key=lambda t: t.value)
    best_gains = defaults.with_values(**best.params)
    return TuneResult(controller=spec.controller, default_gains=defaults, best_gains=best_gains,
                      default_objective=evaluate(spec, defaults),
                      best_objective=float(best.value), trials=len(done), study_name=name,
                      seconds=time.perf_counter() - t0, seeds=tuple(seeds), settled=settled)
