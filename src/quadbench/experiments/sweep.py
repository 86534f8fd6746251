"""Sweeps and Monte Carlo over a TOML-described grid, stored as a resumable dataset.

Runs execute in compiled batches and land in a Parquet dataset, one file per chunk, each
written atomically (layout and schema: :mod:`quadbench.experiments.dataset`).

A sweep expands, in a fixed order, to runs over controllers × scenarios × disturbance
scales × mass/inertia/Kf errors of the controller's model × initial offsets × wind and
noise intensity × seeds. With ``mode = "random"`` each swept key gives ``[low, high]`` and
``samples`` points are drawn uniformly (seeded by ``sample_seed``) instead of a grid.
Chunk ``i`` holds runs ``[i·chunk, (i+1)·chunk)`` and lands as ``chunk-000i.parquet`` via a
temporary file and a rename, so an interrupted sweep loses at most the chunk in flight and
rerunning the same command computes only the missing chunks. The run list is never built:
run ``k``'s values are decoded from ``k`` (and random-mode draws are taken from the seeded
stream at their offset), so a chunk costs the same in a sweep of any size. Everything is
validated, and the memory and disk the sweep needs are estimated, before the folder is
touched.
"""

from __future__ import annotations

import hashlib
import json
import math
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._jit.rng import seed_key
from ..control.registry import PluginError
from ..errors import InvalidParameterError, quote
from ..files.config import GRID_KEYS as _GRID_KEYS
from ..files.config import SweepFile, load_config, parse_config
from ..files.outdir import OutputDir, preflight
from ..params import QuadParams
from ..scenarios import scenario as get_scenario
from ..sim import check_run, prepare, run_batch, run_memory, run_outcome, tables_needed
from ..store import resources
from . import dataset

__all__ = ["SweepSpec", "check_spec", "check_sweep", "chunk_runs", "idle_scales", "parse_sweep",
           "read_sweep_file", "run_sweep", "sweep_runs"]

ROW_BYTES = 6500
"""Memory of one row read back as a Python dict for the summary [bytes] (measured 5.8 kB,
6.3 kB at the peak of reading)."""
DISK_ROW_BYTES = 300
"""Disk space of one stored row [bytes] (Parquet, measured 10-180 B; rounded up)."""
DISK_CHUNK_BYTES = 20_000
"""Disk space of one chunk file besides its rows [bytes] (schema and footer, ~16.5 kB)."""

_NEUTRAL = {"disturbance_scale": 1.0, "wind_scale": 1.0, "noise_scale": 1.0}


@dataclass(frozen=True)
class SweepSpec:
    """A sweep description (see the module docstring and ``examples``).

    One parsed from TOML is valid; one built in Python is checked by the same rules
    (:func:`check_spec`) when it is checked or run (:func:`check_sweep`, :func:`run_sweep`).

    Attributes
    ----------
    name : str
        Label stored with every row.
    controllers, scenarios : tuple of str
        Registry names.
    seeds : int
        Seeds 0..seeds−1 per grid cell (noise, initial-offset direction).
    duration, dt : float or None
        Overrides of the scenarios' values [s].
    plant, actuators : str
        Setting of every run.
    chunk_size : int
        Runs per stored chunk (and per compiled batch).
    grid : dict of tuples
        Swept values: ``disturbance_scale``; ``mass_error``, ``inertia_error``, ``kf_error``
        (relative error of the controller's model, e.g. −0.2); ``initial_offset`` [m];
        ``wind_scale`` and ``noise_scale`` (multipliers of the scenario's wind and sensor
        noise).
    mode, samples, sample_seed : str, int, int
        ``"grid"`` (every combination) or ``"random"`` (``samples`` uniform draws of the
        swept ranges per controller and scenario).
    gains : tuple
        ``((controller, ((gain, value), ...)), ...)``: gains replacing the defaults
        (``--gains FILE``); part of the configuration hash.
    """

    name: str
    controllers: tuple[str, ...]
    scenarios: tuple[str, ...]
    seeds: int = 1
    duration: float | None = None
    dt: float | None = None
    plant: str = "paper"
    actuators: str = "ideal"
    chunk_size: int = 500
    grid: tuple[tuple[str, tuple[float, ...]], ...] = ()
    mode: str = "grid"
    samples: int = 0
    sample_seed: int = 0
    gains: tuple[tuple[str, tuple[tuple[str, float], ...]], ...] = ()

    def grid_values(self, key: str) -> tuple[float, ...]:
        """Values of one grid axis (the neutral value when it is not swept)."""
        return dict(self.grid).get(key, (_NEUTRAL.get(key, 0.0),))

    def config_hash(self) -> str:
        """Short hash of the whole description (stored as provenance).

        With plugin controllers it also covers their code (the plugin file and the user's
        files it imports, :func:`quadbench._core.kernels.code_key`): a sweep resumed after
        an edit of a plugin's law is a different sweep, never a mix of two laws.
        """
        doc = asdict(self)
        codes = _plugin_code(self.controllers)
        if codes:
            doc["plugin_code"] = codes
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]

    @property
    def n_cells(self) -> int:
        """Grid cells (or random samples) per controller and scenario."""
        if self.mode == "random":
            return self.samples
        n = 1
        for key in _GRID_KEYS:
            n *= len(self.grid_values(key))
        return n

    @property
    def n_runs(self) -> int:
        """Total number of runs."""
        return len(self.controllers) * len(self.scenarios) * self.n_cells * self.seeds

    @property
    def n_chunks(self) -> int:
        """Number of chunk files."""
        return -(-self.n_runs // self.chunk_size)


def _plugin_code(controllers: Sequence[str]) -> dict[str, str]:
    # the code keys of the plugin controllers among ``controllers`` (built-in laws change
    # with quadbench's version, which every row records)
    from .._core.kernels import code_key
    from ..control.registry import CONTROLLERS

    return {c: code_key(CONTROLLERS[c]) for c in controllers
            if c in CONTROLLERS and not CONTROLLERS[c].builtin}


def _to_spec(f: SweepFile) -> SweepSpec:
    grid = tuple((k, v) for k in _GRID_KEYS if (v := f.grid.values(k)) is not None)
    return SweepSpec(name=f.name, controllers=tuple(f.controllers), scenarios=tuple(f.scenarios),
                     seeds=f.seeds, duration=f.duration, dt=f.dt, plant=f.plant,
                     actuators=f.actuators, chunk_size=f.chunk_size, grid=grid, mode=f.mode,
                     samples=f.samples, sample_seed=f.sample_seed)


def _plain(v: Any) -> Any:
    # a NumPy scalar (np.linspace's values, np.int64 seeds) is checked as the number it is
    return v.item() if isinstance(v, np.generic) else v


def _spec_doc(spec: SweepSpec) -> dict[str, Any]:
    """Return the TOML document that describes ``spec`` (for :class:`SweepFile`'s checks)."""
    def seq(v: Any) -> Any:
        return [_plain(x) for x in v] if isinstance(v, tuple | list) else _plain(v)

    grid = spec.grid
    if not isinstance(grid, tuple | list) or not all(
            isinstance(e, tuple | list) and len(e) == 2 and isinstance(e[0], str) for e in grid):
        raise InvalidParameterError(f"SweepSpec: grid must be ((axis, values), ...), got "
                                    f"{quote(grid)}")
    axes = [k for k, _v in grid]
    twice = next((k for k in axes if axes.count(k) > 1), None)
    if twice is not None:
        raise InvalidParameterError(f"SweepSpec: grid axis {quote(twice)} is given twice")
    doc = {"name": spec.name, "controllers": seq(spec.controllers),
           "scenarios": seq(spec.scenarios), "grid": {k: seq(v) for k, v in grid}}
    for key in ("seeds", "duration", "dt", "plant", "actuators", "chunk_size", "mode",
                "samples", "sample_seed"):
        value = _plain(getattr(spec, key))
        if value is not None:
            doc[key] = value
    return doc


def _check_gains(spec: SweepSpec) -> None:
    """Check the shape of ``spec.gains`` (the values are checked with every run)."""
    gains = spec.gains
    shape_ok = isinstance(gains, tuple | list) and all(
        isinstance(e, tuple | list) and len(e) == 2 and isinstance(e[0], str)
        and isinstance(e[1], tuple | list)
        and all(isinstance(g, tuple | list) and len(g) == 2 and isinstance(g[0], str)
                for g in e[1]) for e in gains)
    if not shape_ok:
        raise InvalidParameterError(f"SweepSpec: gains must be ((controller, ((gain, value), "
                                    f"...)), ...), got {quote(gains)}")
    seen: set[str] = set()
    for c, _values in gains:
        if c not in spec.controllers:
            raise InvalidParameterError(f"SweepSpec: gains for {quote(c)}, which the sweep "
                                        f"does not run (controllers: "
                                        f"{', '.join(map(str, spec.controllers))})")
        if c in seen:
            raise InvalidParameterError(f"SweepSpec: gains for {quote(c)} are given twice")
        seen.add(c)


def check_spec(spec: SweepSpec) -> None:
    """Validate a :class:`SweepSpec` exactly as a sweep file is validated.

    A spec built in Python (not parsed from TOML) is turned back into the document it
    stands for and checked by the same rules (:class:`~quadbench.files.config.SweepFile`):
    names, counts (``chunk_size`` >= 1, ...), finite grid values in range, known grid
    axes, the random mode's ranges; plus the shape of ``gains``.

    Raises
    ------
    QuadbenchError
        Naming the bad field and value, in one line.
    """
    if not isinstance(spec, SweepSpec):
        raise InvalidParameterError(f"expected a SweepSpec, got {type(spec).__name__}")
    parse_config(_spec_doc(spec), SweepFile, "SweepSpec")
    _check_gains(spec)


def parse_sweep(doc: dict[str, Any], source: str = "sweep") -> SweepSpec:
    """Validate a parsed TOML document; unknown keys and bad values raise, naming the key."""
    return _to_spec(parse_config(doc, SweepFile, source))


def read_sweep_file(path: str | Path) -> SweepSpec:
    """Read and validate a sweep TOML file (never executed, only parsed).

    (Called ``load_sweep`` before; :func:`quadbench.load_sweep` now reads a sweep's
    *results*.)
    """
    return _to_spec(load_config(path, SweepFile))


def _draws(spec: SweepSpec, first: int, count: int) -> list[tuple[float, ...]]:
    """Random-mode samples ``first .. first+count-1`` (exactly the seeded stream's values).

    Each sample takes one uniform per swept axis, in axis order, from
    ``default_rng(sample_seed)``; sample ``j`` starts ``j × (swept axes)`` draws into the
    stream, which PCG64 reaches directly with ``advance``.
    """
    axes = [spec.grid_values(k) for k in _GRID_KEYS]
    per = sum(1 for a in axes if len(a) == 2)
    bits = np.random.PCG64(spec.sample_seed)
    bits.advance(first * per)
    rng = np.random.Generator(bits)
    return [tuple(float(rng.uniform(a[0], a[-1])) if len(a) == 2 else a[0] for a in axes)
            for _ in range(count)]


def _cell(spec: SweepSpec, index: int) -> tuple[float, ...]:
    """Grid cell ``index`` in ``itertools.product`` order (the last axis varies fastest)."""
    axes = [spec.grid_values(k) for k in _GRID_KEYS]
    values = []
    for a in reversed(axes):
        index, j = divmod(index, len(a))
        values.append(a[j])
    return tuple(reversed(values))


def chunk_runs(spec: SweepSpec, index: int) -> list[dict[str, Any]]:
    """Return the runs of chunk ``index`` (their swept values), computed from run ids."""
    first = index * spec.chunk_size
    last = min(first + spec.chunk_size, spec.n_runs)
    if index < 0 or first >= spec.n_runs:
        raise InvalidParameterError(f"chunk {index} is outside the sweep "
                                    f"({spec.n_chunks} chunks)")
    n_ctrl, n_cells, n_seeds = len(spec.controllers), spec.n_cells, spec.seeds
    cells_needed: dict[int, tuple[float, ...]] = {}
    runs = []
    for rid in range(first, last):
        rest, seed = divmod(rid, n_seeds)
        rest, cell = divmod(rest, n_cells)
        scn_i, ctrl_i = divmod(rest, n_ctrl)
        runs.append((rid, spec.scenarios[scn_i], spec.controllers[ctrl_i], seed, cell))
        cells_needed[cell] = ()
    if spec.mode == "random":
        lo, hi = min(cells_needed), max(cells_needed)
        if hi - lo < 4 * len(cells_needed):  # one stretch of the stream
            for j, v in enumerate(_draws(spec, lo, hi - lo + 1)):
                if lo + j in cells_needed:
                    cells_needed[lo + j] = v
        else:
            for c in cells_needed:
                cells_needed[c] = _draws(spec, c, 1)[0]
    else:
        for c in cells_needed:
            cells_needed[c] = _cell(spec, c)
    out = []
    for rid, scn, ctrl, seed, cell in runs:
        row: dict[str, Any] = {"run_id": rid, "scenario": scn, "controller": ctrl, "seed": seed}
        row.update(dict(zip(_GRID_KEYS, cells_needed[cell], strict=True)))
        out.append(row)
    return out


def sweep_runs(spec: SweepSpec) -> Iterator[dict[str, Any]]:
    """Yield every run's swept values, in the fixed order that defines run ids (streamed)."""
    for i in range(spec.n_chunks):
        yield from chunk_runs(spec, i)


def run_chunk(spec: SweepSpec, runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Simulate a list of runs (any mix of scenarios and controllers) and return rows."""
    from .. import __version__

    base: dict[str, Any] = {"plant": spec.plant, "actuators": spec.actuators}
    if spec.duration is not None:
        base["duration"] = spec.duration
    if spec.dt is not None:
        base["dt"] = spec.dt
    config_hash = spec.config_hash()
    rows: list[dict[str, Any]] = []
    chosen = {c: dict(g) for c, g in spec.gains}
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault((r["scenario"], r["controller"]), []).append(r)
    for (scn, ctrl), group in sorted(groups.items()):
        t = prepare(ctrl, scn, **base, **({"gains": chosen[ctrl]} if ctrl in chosen else {}))
        n = len(group)
        spec_c = t.spec
        p_ctrl = np.empty((n, t.p_ctrl.size))
        gains = np.empty((n, t.gains.size))
        x0 = np.empty((n, t.x0.size))
        dscale = np.empty((n, t.dist_scale.size))
        noise = np.empty((n, t.noise_std.size))
        base_model = QuadParams.from_array(t.p_ctrl)
        gains_obj = spec_c.gains_type(**t.config["gains"])
        # the controller's model and prepared gains of each model error, made once (a
        # grid sweeps a few errors over many runs; validating a model costs ~0.1 ms)
        models: dict[tuple[float, float, float], tuple[np.ndarray, np.ndarray]] = {}
        for i, r in enumerate(group):
            err = (r["mass_error"], r["inertia_error"], r["kf_error"])
            if err not in models:
                model = replace(base_model, m=base_model.m * (1 + err[0]),
                                Ixx=base_model.Ixx * (1 + err[1]),
                                Iyy=base_model.Iyy * (1 + err[1]),
                                Izz=base_model.Izz * (1 + err[1]),
                                kf=base_model.kf * (1 + err[2]))
                prepared = spec_c.prepare(gains_obj, model)
                if prepared.shape != gains.shape[1:]:
                    # one batch holds one gains width: a hook whose length depends on the
                    # model cannot share it
                    raise PluginError(
                        f"controller {ctrl!r}: its prepare= hook returned {prepared.size} "
                        f"numbers for the model of mass error {err[0]:g}, inertia error "
                        f"{err[1]:g}, kf error {err[2]:g}, and {gains.shape[1]} for the "
                        "nominal model; it must return the same length for every model")
                models[err] = (model.to_array(), prepared)
            p_ctrl[i], gains[i] = models[err]
            x0[i] = t.x0
            if r["initial_offset"] > 0:  # a seeded random direction, fixed length
                d = np.random.default_rng(r["seed"]).standard_normal(3)
                x0[i, [8, 10, 6]] += r["initial_offset"] * d / np.linalg.norm(d)
            dscale[i] = t.dist_scale
            dscale[i, 0:6] = r["disturbance_scale"]
            dscale[i, 6:9] = r["wind_scale"]
            noise[i] = t.noise_std * r["noise_scale"]
        keys = np.array([seed_key(r["seed"]) for r in group], dtype=np.int64)
        acc, status, stop = run_batch(t, gains, p_ctrl, x0, dscale, noise, keys)
        for i, r in enumerate(group):
            row = dict(r)
            exit_status, metrics, end = run_outcome(acc[i], int(status[i]), int(stop[i]),
                                                    t.dt, t.onset)
            row["status"] = str(exit_status)
            row["collapse_time"] = end
            # undefined (NaN) and overflowed (±inf) metrics are stored as nulls
            row.update({k: (v if math.isfinite(v) else None) for k, v in metrics.items()})
            row["config_hash"] = config_hash
            row["version"] = __version__
            row["sweep"] = spec.name
            rows.append(row)
    rows.sort(key=lambda r: r["run_id"])
    return rows


def _write_chunk(od: OutputDir, index: int, rows: list[dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(dataset.chunk_table(rows), sink)
    # atomic: a chunk file is complete or absent
    od.write_bytes(dataset.chunk_name(index), sink.getvalue().to_pybytes())


def _base_overrides(spec: SweepSpec) -> dict[str, Any]:
    base: dict[str, Any] = {"plant": spec.plant, "actuators": spec.actuators}
    if spec.duration is not None:
        base["duration"] = spec.duration
    if spec.dt is not None:
        base["dt"] = spec.dt
    return base


def _check_model_errors(spec: SweepSpec) -> None:
    """Check that the grid's extreme model errors give valid parameters on every scenario.

    The errors scale positive parameters by ``1 + e``, so the ends of each axis bound
    every combination.
    """
    ends = {k: sorted({min(spec.grid_values(k)), max(spec.grid_values(k))})
            for k in ("mass_error", "inertia_error", "kf_error")}
    for scn in spec.scenarios:
        s = get_scenario(scn)
        model = replace(s.params, m=s.params.m * s.model_mass_factor)
        for me in ends["mass_error"]:
            for ie in ends["inertia_error"]:
                for ke in ends["kf_error"]:
                    try:
                        replace(model, m=model.m * (1 + me), Ixx=model.Ixx * (1 + ie),
                                Iyy=model.Iyy * (1 + ie), Izz=model.Izz * (1 + ie),
                                kf=model.kf * (1 + ke))
                    except InvalidParameterError as exc:
                        raise InvalidParameterError(
                            f"grid: mass_error {me!r}, inertia_error {ie!r}, kf_error {ke!r} "
                            f"give an invalid model on {scn}: {exc}") from None


def check_sweep(spec: SweepSpec, out: str | Path | None = None, *, dask_local: int = 0
                ) -> dict[str, int]:
    """Validate every run of ``spec`` and refuse a sweep that cannot fit; write nothing.

    Every controller × scenario template is checked as :func:`quadbench.simulate` would
    (names, durations, steps, gains), the model errors at the grid's ends, and the memory
    of the chunks in flight and of the summary's rows, and the dataset's disk space at
    ``out``. Returns the memory estimate (bytes per item).

    Raises
    ------
    QuadbenchError
        Naming the bad value, or the estimate and this machine's memory or disk.
    """
    check_spec(spec)  # a spec built in Python passes the sweep file's checks first
    base = _base_overrides(spec)
    chosen = {c: dict(g) for c, g in spec.gains}
    per_template = 0
    for scn in spec.scenarios:
        for c in spec.controllers:
            check_run(c, scn, **base, **({"gains": chosen[c]} if c in chosen else {}))
        s = get_scenario(scn)
        duration = spec.duration if spec.duration is not None else s.duration
        dt = spec.dt if spec.dt is not None else s.dt
        ref_tab, dist_tab = tables_needed(s.trajectory, s.disturbances)
        per_template = max(per_template, sum(run_memory(
            int(round(duration / dt)), s.ctrl_every, ref_table=ref_tab,
            dist_table=dist_tab).values()))
    _check_model_errors(spec)
    workers = max(dask_local, 1)
    in_chunk = min(len(spec.controllers), spec.chunk_size)
    items = {
        "chunk tables": workers * (in_chunk + 1) * per_template,
        "chunk rows": workers * spec.chunk_size * ROW_BYTES,
        "summary rows": spec.n_runs * ROW_BYTES,
    }
    shrink = ("shrink it: fewer runs (seeds, grid values, samples), a smaller chunk_size or "
              "duration, or several sweeps into separate --out folders")
    resources.require_memory(f"this sweep of {spec.n_runs:,} runs", items, shrink)
    if out is not None:
        resources.require_disk(f"this sweep of {spec.n_runs:,} runs",
                               spec.n_runs * DISK_ROW_BYTES + spec.n_chunks * DISK_CHUNK_BYTES,
                               out, shrink)
    return items


def idle_scales(spec: SweepSpec) -> list[str]:
    """Say where the grid's disturbance scales cannot change a run: one sentence each.

    A scenario with no disturbance, or whose disturbances all start when its runs have
    ended (a ``paper-ramp`` of 10 s: the ramp starts at 10 s), gives the same run at every
    ``disturbance_scale``: its rows differ in the scale only (a force switched on at the
    very end changes no metric: measured).
    """
    scales = set(spec.grid_values("disturbance_scale"))
    if len(scales) < 2:
        return []
    out = []
    for scn in spec.scenarios:
        s = get_scenario(scn)
        duration = spec.duration if spec.duration is not None else s.duration
        onsets = [d.onset for d in s.disturbances]
        if not onsets:
            out.append(f"scenario {s.name!r} has no disturbance: its {len(scales)} "
                       "disturbance scales give the same runs")
        elif all(t is not None and t >= duration for t in onsets):
            first = min(t for t in onsets if t is not None)
            out.append(f"scenario {s.name!r}: its disturbances start at t = {first:g} s, "
                       f"no earlier than its runs of {duration:g} s end: its {len(scales)} "
                       "disturbance scales give the same runs (a longer duration lets them "
                       "act)")
    return out


def check_scheduler(address: str) -> str:
    """Refuse a malformed Dask scheduler address (``tcp://HOST:PORT``) before connecting.

    ``tcp://`` and ``ws://`` only: ``tls://`` and ``wss://`` need a security configuration
    that quadbench does not pass.
    """
    from urllib.parse import urlsplit

    text = str(address)
    bad = InvalidParameterError(f"--scheduler {quote(text)}: expected tcp://HOST:PORT "
                                "(or ws://HOST:PORT)")
    try:
        parts = urlsplit(text)
        port = parts.port
        host = parts.hostname
    except ValueError:
        raise bad from None
    if parts.scheme in ("tls", "wss"):
        raise InvalidParameterError(f"--scheduler {quote(text)}: {parts.scheme}:// needs a "
                                    "Dask security configuration, which quadbench does not "
                                    "pass; use tcp:// (e.g. through an SSH tunnel)")
    if parts.scheme not in ("tcp", "ws") or not host or port is None or port == 0 \
            or parts.path not in ("", "/") or parts.query or parts.fragment \
            or parts.username or parts.password:
        raise bad
    labels = host.strip("[]").split(".")
    if len(host) > 253 or any(len(x) > 63 for x in labels) or not host.isascii():
        raise bad
    return text


CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a Dask scheduler before giving up."""


def _client(scheduler: str | None, dask_local: int) -> tuple[Any, Any]:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InvalidParameterError("Dask is not installed: pip install 'quadbench[dask]'") \
            from None
    if dask_local:
        import logging

        # workers log nothing below CRITICAL: their errors reach this process through the
        # futures, and an interrupted sweep's cancelled tasks are not errors
        cluster = LocalCluster(n_workers=dask_local, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               silence_logs=logging.CRITICAL)
        return Client(cluster), cluster
    address = check_scheduler(str(scheduler))
    try:
        return Client(address, timeout=CONNECT_TIMEOUT), None
    except (OSError, TimeoutError) as exc:
        raise InvalidParameterError(
            f"--scheduler {quote(address)}: no Dask scheduler answered within "
            f"{CONNECT_TIMEOUT:.0f} s ({type(exc).__name__}); start one (dask scheduler) or "
            "check the address") from None
    except Exception as exc:  # something answered, but not a Dask scheduler
        raise InvalidParameterError(
            f"--scheduler {quote(address)}: not a Dask scheduler ({type(exc).__name__}: "
            f"{quote(str(exc), 120)})") from None


def _chunk_rows(spec: SweepSpec, index: int, plugins: tuple[str, ...] = ()
                ) -> list[dict[str, Any]]:
    if plugins:  # a Dask worker: the controllers of the caller's plugin files (once each)
        from ..control.plugins import load_plugins

        load_plugins(plugins)
    return run_chunk(spec, chunk_runs(spec, index))


def _stored_hash(od: OutputDir, spec: SweepSpec, force: bool) -> None:
    """Adopt an old-format folder, check the stored sweep is this one, write ``_sweep.json``."""
    folder = od.path
    legacy = folder / dataset.LEGACY_META
    meta = dataset.read_meta(folder)
    if legacy.exists() and not od.owns(dataset.LEGACY_META):
        doc = dataset.read_meta(folder) if not (folder / dataset.META).exists() else None
        if doc is not None:  # written by an earlier quadbench: its files are ours
            old = [dataset.LEGACY_META]
            summ = folder / dataset.LEGACY_SUMMARY
            if summ.is_file() and b"quadbench sweep summary" in summ.read_bytes()[:2000]:
                old.append(dataset.LEGACY_SUMMARY)
            od.adopt(old)
    if not od.had_manifest and meta is None:
        # a folder quadbench has not written: chunk-like files must really be chunks (an
        # empty one too: it is not ours to overwrite)
        foreign = [f.name for f in dataset.chunk_files(folder) if not dataset.is_chunk(f)]
        if foreign:
            raise InvalidParameterError(
                f"--out {quote(str(folder))} holds {foreign[0]}, which is not a quadbench "
                "sweep chunk; move it away or choose another --out")
    if force:
        od.remove_owned()
        meta = None
    want = spec.config_hash()
    # a damaged chunk in our own folder is computed again; a complete one of another
    # sweep means the folder holds another sweep
    other = next((f.name for f in dataset.chunk_files(folder)
                  if f.stat().st_size > 0 and dataset.is_chunk(f)
                  and not dataset.is_chunk(f, want)), None)
    stored = meta.get("config_hash") if meta else None
    if (stored is not None and stored != want) or other is not None:
        raise InvalidParameterError(
            f"--out {quote(str(folder))} holds a different sweep (config "
            f"{stored or 'of ' + str(other)}); use another --out folder, or --force to "
            "replace it")
    if stored is None or not (folder / dataset.META).exists():
        from ..files.provenance import provenance

        od.write_bytes(dataset.META, json.dumps({"config_hash": want, "format": 2,
                                                 "spec": asdict(spec),
                                                 "provenance": provenance()}).encode())
    if od.owns(dataset.LEGACY_META) and (folder / dataset.LEGACY_META).exists():
        od.remove(dataset.LEGACY_META)  # migrated: _sweep.json replaces it


def run_sweep(spec: SweepSpec, out: str | Path | OutputDir, *, scheduler: str | None = None,
              dask_local: int = 0, progress: Callable[[int, int], None] | None = None,
              force: bool = False) -> Path:
    """Run the sweep into ``out`` (a Parquet dataset folder); finished chunks are skipped.

    Parameters
    ----------
    spec : SweepSpec
        What to run.
    out : path or OutputDir
        Dataset folder; holds ``_sweep.json`` (the spec) and ``chunk-*.parquet`` (see
        :mod:`quadbench.experiments.dataset`). A path is locked for the call (one writer
        per folder); pass an open :class:`~quadbench.files.outdir.OutputDir` to hold the lock
        longer.
    scheduler : str or None
        ``tcp://HOST:PORT`` of a Dask scheduler; chunks go to its workers.
    dask_local : int
        Start a ``distributed.LocalCluster`` with this many workers (0: in-process).
        The workers (local or a cluster's) load the plugin files loaded here
        (``--plugin``, :func:`quadbench.control.plugins.loaded_plugin_files`) by the same
        absolute paths before their first chunk, so on a cluster those files must be
        reachable at those paths on every worker machine (a shared file system); a worker
        that cannot find one fails the sweep with the plugin's error.
    progress : callable
        Called as ``progress(runs_done, runs_total)``.
    force : bool
        Delete this folder's earlier sweep (only the files quadbench wrote) and start again.
    """
    if scheduler is not None:
        check_scheduler(scheduler)
    if isinstance(out, OutputDir):
        check_sweep(spec, out.path, dask_local=dask_local)
        _run(spec, out, scheduler, dask_local, progress, force)
        return out.path
    real = preflight(out)
    check_sweep(spec, real, dask_local=dask_local)  # before the folder is touched
    with OutputDir(real, "sweep", patterns=[dataset.CHUNK_PATTERN]) as od:
        _run(spec, od, scheduler, dask_local, progress, force)
    return real


def _run(spec: SweepSpec, od: OutputDir, scheduler: str | None, dask_local: int,
         progress: Callable[[int, int], None] | None, force: bool) -> None:
    client = cluster = None
    mask = None
    try:
        if scheduler or dask_local:  # connect before anything is written
            if dask_local and threading.current_thread() is threading.main_thread():
                # the workers start with SIGINT ignored (an ignored signal stays ignored
                # across exec, and Python keeps it so): a Ctrl-C at the terminal reaches
                # this process only, which stops the cluster, instead of every worker
                # printing its own traceback. A Ctrl-C during these seconds is not seen.
                mask = signal.signal(signal.SIGINT, signal.SIG_IGN)
            client, cluster = _client(scheduler, dask_local)
            if mask is not None:
                signal.signal(signal.SIGINT, mask)
                mask = None
        _stored_hash(od, spec, force)
        want = spec.config_hash()
        k = spec.chunk_size
        done_set = set()
        for f in dataset.chunk_files(od.path):
            i = dataset.chunk_index(f.name)
            if i is not None and i < spec.n_chunks and dataset.chunk_state(
                    f, want, range(i * k, min((i + 1) * k, spec.n_runs))) == "done":
                done_set.add(i)
        for i in sorted(done_set):  # an earlier version's chunk: rewritten with the schema
            fixed = dataset.normalize_chunk(od.path / dataset.chunk_name(i))
            if fixed is not None:
                od.write_bytes(dataset.chunk_name(i), fixed)
        done = sum(min(k, spec.n_runs - i * k) for i in done_set)
        tick = progress or (lambda _d, _t: None)
        tick(done, spec.n_runs)
        todo = (i for i in range(spec.n_chunks) if i not in done_set)
        if client is not None:
            from distributed import as_completed

            from ..control.plugins import loaded_plugin_files

            plugins = loaded_plugin_files()
            window = 2 * max(dask_local, len(client.scheduler_info().get("workers", {})), 1)
            pending = as_completed()
            index: dict[Any, int] = {}
            for i in todo:  # a bounded window of chunks in flight, refilled as they land
                fut = client.submit(_chunk_rows, spec, i, plugins, pure=False)
                index[fut] = i
                pending.add(fut)
                if pending.count() >= window:
                    done = _land(od, pending, index, spec, done, tick)
            while pending.count():
                done = _land(od, pending, index, spec, done, tick)
        else:
            for i in todo:
                _write_chunk(od, i, _chunk_rows(spec, i))
                done += min(k, spec.n_runs - i * k)
                tick(done, spec.n_runs)
    finally:
        try:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        finally:
            if mask is not None:
                signal.signal(signal.SIGINT, mask)


def _land(od: OutputDir, pending: Any, index: dict[Any, int], spec: SweepSpec, done: int,
          tick: Callable[[int, int], None]) -> int:
    fut = next(pending)
    i = index.pop(fut)
    _write_chunk(od, i, fut.result())
    done += min(spec.chunk_size, spec.n_runs - i * spec.chunk_size)
    tick(done, spec.n_runs)
    return done
