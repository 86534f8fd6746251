"""Issue 12: a sweep folder is a Parquet dataset; the run list is streamed; old folders,
empty metadata and 0-byte chunks are handled."""

import itertools
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import quadbench as qb
from quadbench.experiments import dataset
from quadbench.experiments.summary import load_rows
from quadbench.experiments.sweep import chunk_runs, parse_sweep, run_sweep, sweep_runs
from quadbench.files.config import GRID_KEYS
from quadbench.report.sweep_html import write_dataset_summary

ROOT = Path(__file__).resolve().parent.parent

_DOC = {
    "name": "ds", "controllers": ["bsc", "pd"], "scenarios": ["paper-nominal", "paper-ramp"],
    "seeds": 2, "duration": 11.0, "chunk_size": 5,
    "grid": {"disturbance_scale": [0.0, 0.1], "mass_error": [-0.2, 0.2]},
}

_TOML = """
name = "ds"
controllers = ["bsc", "pd"]
scenarios = ["paper-nominal", "paper-ramp"]
seeds = 2
duration = 11.0
chunk_size = 5
[grid]
disturbance_scale = [0.0, 0.1]
mass_error = [-0.2, 0.2]
"""


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished sweep folder (32 runs in 7 chunks, two scenarios, one with an onset).

    11 s: past the ramp's onset at 10 s, so its runs have recovery metrics.
    """
    out = tmp_path_factory.mktemp("ds") / "results"
    spec = parse_sweep(_DOC)
    run_sweep(spec, out)
    write_dataset_summary(out)
    return spec, out


def test_standard_readers_read_every_row_and_nothing_else(finished):
    import duckdb
    import pandas as pd
    import pyarrow.dataset as ds

    spec, out = finished
    names = sorted(p.name for p in out.iterdir())
    assert dataset.SUMMARY in names and dataset.META in names
    assert not {"summary.html", "sweep.json"} & set(names)
    df = qb.load_sweep(out)
    assert len(df) == spec.n_runs == 32 and list(df["run_id"]) == list(range(32))
    key = ["run_id"]
    via_pandas = pd.read_parquet(out).sort_values(key).reset_index(drop=True)
    via_arrow = ds.dataset(out).to_table().to_pandas().sort_values(key).reset_index(drop=True)
    via_duck = duckdb.sql(f"SELECT * FROM read_parquet('{out}/*.parquet') ORDER BY run_id").df()
    for other in (via_pandas, via_arrow, via_duck):
        assert list(other.columns) == list(df.columns)
        assert len(other) == len(df)
        for col in df.columns:
            a = df[col].astype(object).where(df[col].notna(), None).tolist()
            b = other[col].astype(object).where(other[col].notna(), None).tolist()
            if df[col].dtype.kind == "f":
                assert np.allclose(np.array(a, dtype=float), np.array(b, dtype=float),
                                   rtol=0, atol=0, equal_nan=True), col
            else:
                assert [str(x) for x in a] == [str(x) for x in b], col
    rows = load_rows(out)
    assert [r["run_id"] for r in rows] == list(range(32))


def test_load_sweep_types(finished):
    spec, out = finished
    df = qb.load_sweep(out)
    for col in ("scenario", "controller", "status", "sweep"):
        assert str(df[col].dtype) == "category", col
    assert list(df["controller"].cat.categories) == ["bsc", "pd"]
    assert list(df["scenario"].cat.categories) == ["paper-nominal", "paper-ramp"]
    assert list(df["status"].cat.categories) == ["ok", "collapsed", "diverged"]
    assert df["run_id"].dtype == np.int64 and df["seed"].dtype == np.int64
    for k in GRID_KEYS:
        assert df[k].dtype == np.float64
    assert sorted(set(df["mass_error"])) == [-0.2, 0.2]
    # paper-nominal has no onset: its recovery metrics are NaN, the ramp's are numbers
    nominal = df[df["scenario"] == "paper-nominal"]
    assert nominal["peak_after_onset"].isna().all()
    assert df[df["scenario"] == "paper-ramp"]["peak_after_onset"].notna().all()
    assert df.attrs["sweep"]["controllers"] == ["bsc", "pd"]
    # the same numbers as a direct simulation
    r = df.iloc[0]
    direct = qb.simulate(str(r["controller"]), str(r["scenario"]), duration=11.0,
                         disturbance_scale=float(r["disturbance_scale"]), log_every=0)
    if r["mass_error"] == 0.0:
        assert r["rmse_pos"] == direct.metrics["rmse_pos"]


def test_schema_is_documented():
    """Every column of a dataset has a row in docs/dataset.md, and nothing else does."""
    text = (ROOT / "docs" / "dataset.md").read_text()
    table = text[text.index("| column |"):]
    documented = set()
    for line in table.splitlines()[2:]:
        if not line.startswith("|"):
            break
        documented |= set(re.findall(r"`([a-z0-9_]+)`", line.split("|")[1]))
    cols = dataset.chunk_schema(["run_id", "scenario", "controller", "seed", *GRID_KEYS,
                                 "status", "collapse_time", "config_hash", "version",
                                 "sweep"]).names
    assert documented == set(cols)


def _old_chunks(folder: Path) -> None:
    """Rewrite a folder as an earlier quadbench wrote it: inferred schemas, old names."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    for f in dataset.chunk_files(folder):
        rows = [{k: v for k, v in r.items() if v is not None or k == "collapse_time"}
                for r in pq.read_table(f).to_pylist()]
        for r in rows:
            r["version"] = "0.0-old"  # tells a kept row from a recomputed one
        pq.write_table(pa.Table.from_pylist(rows), f)
    meta = json.loads((folder / dataset.META).read_text())
    (folder / dataset.META).unlink()
    (folder / "sweep.json").write_text(json.dumps({"config_hash": meta["config_hash"],
                                                   "spec": meta["spec"]}))
    (folder / dataset.SUMMARY).rename(folder / "summary.html")
    (folder / "_quadbench-manifest.json").unlink()


def test_old_folders_stay_readable_and_resume(finished, tmp_path):
    spec, src = finished
    old = tmp_path / "old"
    shutil.copytree(src, old)
    _old_chunks(old)
    want = qb.load_sweep(src)
    got = qb.load_sweep(old)
    assert len(got) == len(want) and list(got["run_id"]) == list(range(32))
    assert np.allclose(got["rmse_pos"], want["rmse_pos"], rtol=0, atol=0)
    # resume: a missing chunk is computed, the old ones are kept, the names migrate
    last = dataset.chunk_files(old)[-1]
    last.unlink()
    n_last = len(want) - 5 * (len(dataset.chunk_files(src)) - 1)
    from quadbench.cli.main import main

    toml = tmp_path / "ds.toml"
    toml.write_text(_TOML)
    assert main(["sweep", str(toml), "--out", str(old)]) == 0
    versions = qb.load_sweep(old)["version"].tolist()
    assert versions.count("0.0-old") == len(want) - n_last  # kept, only the last recomputed
    names = {p.name for p in old.iterdir()}
    assert "sweep.json" not in names and "summary.html" not in names
    assert dataset.META in names and dataset.SUMMARY in names
    import pandas as pd

    assert len(pd.read_parquet(old)) == 32
    assert qb.load_sweep(old)["rmse_pos"].tolist() == want["rmse_pos"].tolist()


def test_empty_metadata_and_zero_byte_chunks_are_not_trusted(finished, tmp_path):
    spec, src = finished
    out = tmp_path / "r"
    shutil.copytree(src, out)
    (out / dataset.META).write_bytes(b"")
    files = dataset.chunk_files(out)
    files[2].write_bytes(b"")  # a 0-byte chunk: computed again
    files[4].write_bytes(b"PAR1 garbage")  # damaged: computed again (the folder is ours)
    with pytest.raises(qb.QuadbenchError, match="chunk-000004"):  # said, not skipped
        qb.load_sweep(out)
    run_sweep(spec, out)
    assert json.loads((out / dataset.META).read_text())["config_hash"] == spec.config_hash()
    assert load_rows(out) == load_rows(src)
    # a chunk of another sweep in the folder is not overwritten
    other = parse_sweep({**_DOC, "name": "other"})
    with pytest.raises(qb.QuadbenchError, match="different sweep"):
        run_sweep(other, out)
    assert load_rows(out) == load_rows(src)


def test_foreign_chunk_named_files_are_never_overwritten(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "chunk-000000.parquet").write_bytes(b"my own bytes")
    with pytest.raises(qb.QuadbenchError, match="not a quadbench"):
        run_sweep(parse_sweep(_DOC), out)
    assert (out / "chunk-000000.parquet").read_bytes() == b"my own bytes"
    assert sorted(p.name for p in out.iterdir()) == ["chunk-000000.parquet"]


# -- streaming the run list (item 4) ------------------------------------------------------

def _reference_runs(spec):
    """The run list as the first implementation built it (a list, in memory)."""
    axes = [spec.grid_values(k) for k in GRID_KEYS]
    draws = []
    if spec.mode == "random":
        rng = np.random.default_rng(spec.sample_seed)
        draws = [tuple(float(rng.uniform(a[0], a[-1])) if len(a) == 2 else a[0] for a in axes)
                 for _ in range(spec.samples)]
    out, rid = [], 0
    for scn in spec.scenarios:
        for ctrl in spec.controllers:
            cells = draws if spec.mode == "random" else itertools.product(*axes)
            for values in cells:
                for seed in range(spec.seeds):
                    out.append({"run_id": rid, "scenario": scn, "controller": ctrl,
                                "seed": seed, **dict(zip(GRID_KEYS, values, strict=True))})
                    rid += 1
    return out


@pytest.mark.parametrize("doc", [
    _DOC,
    {**_DOC, "chunk_size": 7, "grid": {"disturbance_scale": [0.0, 0.1, 0.2],
                                        "initial_offset": [0.0, 0.5], "wind_scale": [1.0, 2.0]}},
    {"controllers": ["bsc", "pd", "smc"], "scenarios": ["hover"], "seeds": 3, "chunk_size": 4,
     "mode": "random", "samples": 7, "sample_seed": 5,
     "grid": {"wind_scale": [0.0, 3.0], "mass_error": [-0.3, 0.3]}},
    {"controllers": ["bsc"], "scenarios": ["hover"], "chunk_size": 1000, "mode": "random",
     "samples": 50, "grid": {"noise_scale": [0.0, 2.0]}},
])
def test_chunks_equal_the_materialised_run_list(doc):
    spec = parse_sweep(doc)
    ref = _reference_runs(spec)
    assert list(sweep_runs(spec)) == ref
    k = spec.chunk_size
    for i in range(spec.n_chunks):
        assert chunk_runs(spec, i) == ref[i * k:(i + 1) * k]
    with pytest.raises(qb.QuadbenchError, match="outside"):
        chunk_runs(spec, spec.n_chunks)


def test_a_chunk_of_a_huge_sweep_is_computed_without_the_list():
    import time

    spec = parse_sweep({"controllers": ["bsc", "pd"], "scenarios": ["hover", "paper-ramp"],
                        "seeds": 10**6, "chunk_size": 500,
                        "grid": {k: [0.0, 0.1, 0.2, 0.3] for k in GRID_KEYS}})
    assert spec.n_runs == 4 * 4**7 * 10**6
    i = spec.n_chunks // 2 + 3
    t0 = time.perf_counter()
    runs = chunk_runs(spec, i)
    assert time.perf_counter() - t0 < 0.5
    assert [r["run_id"] for r in runs] == list(range(i * 500, (i + 1) * 500))
    rid = runs[0]["run_id"]
    assert runs[0]["seed"] == rid % 10**6
    assert runs[0]["scenario"] == spec.scenarios[rid // (10**6 * 4**7 * 2)]
    spec_r = parse_sweep({"controllers": ["bsc"], "scenarios": ["hover"], "mode": "random",
                          "samples": 10**12, "grid": {"wind_scale": [0.0, 3.0]}})
    far = chunk_runs(spec_r, 10**9)  # the stream is advanced, not replayed
    assert len(far) == 500 and all(0.0 <= r["wind_scale"] <= 3.0 for r in far)
