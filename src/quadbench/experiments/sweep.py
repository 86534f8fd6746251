"""Sweeps and Monte Carlo over a TOML-described grid, stored as a resumable dataset.

Runs execute in compiled batches and land in a Parquet dataset, one file per chunk, each
written atomically.

A sweep expands, in a fixed order, to runs over controllers × scenarios × disturbance
scales × mass/inertia/Kf errors of the controller's model × initial offsets × wind and
noise intensity × seeds. With ``mode = "random"`` each swept key gives ``[low, high]`` and
``samples`` points are drawn uniformly (seeded by ``sample_seed``) instead of a grid.
Chunk ``i`` holds runs ``[i·chunk, (i+1)·chunk)`` and lands as ``chunk-000i.parquet`` via a
temporary file and a rename, so an interrupted sweep loses at most the chunk in flight and
rerunning the same command computes only the missing chunks.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write_bytes, atomic_write_text
from ..config import GRID_KEYS as _GRID_KEYS
from ..config import SweepFile, load_config, parse_config
from ..errors import InvalidParameterError
from ..metrics import finalize
from ..params import QuadParams
from ..results import ExitStatus
from ..rng import seed_key
from ..simulate import prepare, run_batch

__all__ = ["SweepSpec", "load_sweep", "run_sweep", "sweep_runs"]

_NEUTRAL = {"disturbance_scale": 1.0, "wind_scale": 1.0, "noise_scale": 1.0}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep description (see the module docstring and ``examples``).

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
        """Short hash of the whole description (stored as provenance)."""
        return hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode()).hexdigest()[:16]

    @property
    def n_runs(self) -> int:
        """Total number of runs."""
        n = len(self.controllers) * len(self.scenarios) * self.seeds
        if self.mode == "random":
            return n * self.samples
        for key in _GRID_KEYS:
            n *= len(self.grid_values(key))
        return n


def _to_spec(f: SweepFile) -> SweepSpec:
    grid = tuple((k, v) for k in _GRID_KEYS if (v := f.grid.values(k)) is not None)
    return SweepSpec(name=f.name, controllers=tuple(f.controllers), scenarios=tuple(f.scenarios),
                     seeds=f.seeds, duration=f.duration, dt=f.dt, plant=f.plant,
                     actuators=f.actuators, chunk_size=f.chunk_size, grid=grid, mode=f.mode,
                     samples=f.samples, sample_seed=f.sample_seed)


def parse_sweep(doc: dict[str, Any], source: str = "sweep") -> SweepSpec:
    """Validate a parsed TOML document; unknown keys and bad values raise, naming the key."""
    return _to_spec(parse_config(doc, SweepFile, source))


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep TOML file (never executed, only parsed)."""
    return _to_spec(load_config(path, SweepFile))


def sweep_runs(spec: SweepSpec) -> Iterator[dict[str, Any]]:
    """Yield every run's swept values, in the fixed order that defines run ids."""
    axes = [spec.grid_values(k) for k in _GRID_KEYS]
    draws: list[tuple[float, ...]] = []
    if spec.mode == "random":
        rng = np.random.default_rng(spec.sample_seed)
        draws = [tuple(float(rng.uniform(a[0], a[-1])) if len(a) == 2 else a[0] for a in axes)
                 for _ in range(spec.samples)]
    rid = 0
    for scn in spec.scenarios:
        for ctrl in spec.controllers:
            cells = draws if spec.mode == "random" else itertools.product(*axes)
            for values in cells:
                for seed in range(spec.seeds):
                    row = {"run_id": rid, "scenario": scn, "controller": ctrl, "seed": seed}
                    row.update(dict(zip(_GRID_KEYS, values, strict=True)))
                    yield row
                    rid += 1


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
        for i, r in enumerate(group):
            model = replace(base_model, m=base_model.m * (1 + r["mass_error"]),
                            Ixx=base_model.Ixx * (1 + r["inertia_error"]),
                            Iyy=base_model.Iyy * (1 + r["inertia_error"]),
                            Izz=base_model.Izz * (1 + r["inertia_error"]),
                            kf=base_model.kf * (1 + r["kf_error"]))
            p_ctrl[i] = model.to_array()
            gains[i] = spec_c.prepare(gains_obj, model)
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
        names = {0: ExitStatus.OK, 1: ExitStatus.COLLAPSED, 2: ExitStatus.DIVERGED}
        for i, r in enumerate(group):
            row = dict(r)
            row["status"] = str(names[int(status[i])])
            row["collapse_time"] = None if status[i] == 0 else float(stop[i] * t.dt)
            # undefined metrics (NaN) are stored as nulls
            row.update({k: (v if math.isfinite(v) else None)
                        for k, v in finalize(acc[i], t.onset, status[i] != 0).items()})
            row["config_hash"] = config_hash
            row["version"] = __version__
            row["sweep"] = spec.name
            rows.append(row)
    rows.sort(key=lambda r: r["run_id"])
    return rows


def _write_chunk(out: Path, index: int, rows: list[dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    # atomic: a chunk file is complete or absent
    atomic_write_bytes(out / f"chunk-{index:06d}.parquet", sink.getvalue().to_pybytes())


def _chunks(spec: SweepSpec) -> list[list[dict[str, Any]]]:
    runs = list(sweep_runs(spec))
    k = spec.chunk_size
    return [runs[i:i + k] for i in range(0, len(runs), k)]


def run_sweep(spec: SweepSpec, out: str | Path, *, scheduler: str | None = None,
              dask_local: int = 0, progress: Callable[[int, int], None] | None = None) -> Path:
    """Run the sweep into ``out`` (a Parquet dataset folder); finished chunks are skipped.

    Parameters
    ----------
    spec : SweepSpec
        What to run.
    out : path
        Dataset folder; holds ``sweep.json`` (the spec) and ``chunk-*.parquet``.
    scheduler : str or None
        ``tcp://HOST:PORT`` of a Dask scheduler; chunks go to its workers.
    dask_local : int
        Start a ``distributed.LocalCluster`` with this many workers (0: in-process).
    progress : callable
        Called as ``progress(runs_done, runs_total)``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = out / "sweep.json"
    stored = json.loads(meta.read_text()) if meta.exists() else None
    if stored is not None and stored.get("config_hash") != spec.config_hash():
        raise InvalidParameterError(
            f"{str(out)!r} holds a different sweep (config {stored.get('config_hash')}); "
            "use another --out folder")
    if stored is None:
        from ..provenance import provenance

        atomic_write_text(meta, json.dumps({"config_hash": spec.config_hash(),
                                             "spec": asdict(spec),
                                             "provenance": provenance()}))
    chunks = _chunks(spec)
    todo = [i for i in range(len(chunks)) if not (out / f"chunk-{i:06d}.parquet").exists()]
    done = sum(len(chunks[i]) for i in range(len(chunks)) if i not in set(todo))
    tick = progress or (lambda _d, _t: None)
    tick(done, spec.n_runs)
    if scheduler or dask_local:
        from distributed import Client, LocalCluster, as_completed

        cluster = LocalCluster(n_workers=dask_local, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None) if dask_local else None
        client = Client(cluster if cluster is not None else scheduler)
        try:
            futures = {client.submit(run_chunk, spec, chunks[i], pure=False): i for i in todo}
            for fut in as_completed(futures):
                i = futures[fut]
                _write_chunk(out, i, fut.result())
                done += len(chunks[i])
                tick(done, spec.n_runs)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    else:
        for i in todo:
            _write_chunk(out, i, run_chunk(spec, chunks[i]))
            done += len(chunks[i])
            tick(done, spec.n_runs)
    return out
