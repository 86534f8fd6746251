"""A sweep folder as a Parquet dataset: layout, chunk schema, validation and readers.

Layout of ``DIR`` (names starting with ``_`` are metadata, skipped by dataset readers)::

    chunk-000000.parquet ...   the rows, one file per chunk, all with one schema
    _sweep.json                the sweep description and its configuration hash
    _summary.html              the summary page (``quadbench sweep``)
    _quadbench-manifest.json   what quadbench wrote here (see quadbench.files.outdir)

so ``pandas.read_parquet(DIR)``, ``pyarrow.dataset.dataset(DIR)`` and DuckDB's
``read_parquet('DIR/*.parquet')`` read every row and nothing else. Folders written by
earlier versions (``sweep.json``, ``summary.html``) are read too, and a resumed sweep
renames them. :func:`load_sweep` returns the rows as a typed DataFrame. The columns and
their units are documented in ``docs/dataset.md``.

``status`` is ``ok`` (the run reached its end), ``collapsed`` (it left the collapse
radius or tilt) or ``diverged``: its state became infinite or NaN, or its state stayed
finite but a metric overflowed (errors or inputs beyond about 1e154, whose squares are
infinite in float64; ``collapse_time`` is then the end of the run). A metric column is
null where the metric is undefined (NaN: no onset, no steady-state window) or overflowed
(±inf, only in a ``diverged`` row): an ``ok`` row's metrics are all finite or undefined.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InvalidParameterError, first_line, quote
from ..files.config import GRID_KEYS

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

__all__ = ["CHUNK_PATTERN", "LEGACY_META", "LEGACY_SUMMARY", "META", "NAME_COLUMNS", "SUMMARY",
           "chunk_files", "chunk_index", "chunk_name", "chunk_schema", "chunk_table",
           "is_chunk", "load_rows", "load_sweep", "normalize_chunk", "read_meta"]

META = "_sweep.json"
SUMMARY = "_summary.html"
LEGACY_META = "sweep.json"
LEGACY_SUMMARY = "summary.html"
CHUNK_PATTERN = "chunk-[0-9][0-9][0-9][0-9][0-9][0-9].parquet"
_CHUNK_RE = re.compile(r"^chunk-(\d{6,})\.parquet$")

NAME_COLUMNS = ("scenario", "controller", "status", "sweep")
"""Columns that hold names (categoricals in :func:`load_sweep`)."""

_INT_COLUMNS = ("run_id", "seed")
_STR_COLUMNS = ("scenario", "controller", "status", "config_hash", "version", "sweep")
STATUSES = ("ok", "collapsed", "diverged")


def chunk_name(index: int) -> str:
    """File name of chunk ``index``."""
    return f"chunk-{index:06d}.parquet"


def chunk_index(name: str) -> int | None:
    """Index of a chunk file name, or None for any other name."""
    m = _CHUNK_RE.match(name)
    return int(m.group(1)) if m else None


def chunk_files(folder: str | Path) -> list[Path]:
    """Return the chunk files of a sweep folder, in index order."""
    p = Path(folder)
    found = [(i, f) for f in p.glob("chunk-*.parquet") if (i := chunk_index(f.name)) is not None]
    return [f for _, f in sorted(found)]


def _metric_names() -> list[str]:
    import numpy as np

    from ..metrics import NMET, finalize

    return list(finalize(np.zeros(NMET), 0.0))  # with an onset: every metric there is


def chunk_schema(columns: Sequence[str]) -> pa.Schema:
    """Return the Arrow schema of a chunk with ``columns`` (and every metric column).

    ``run_id`` and ``seed`` are int64, names and provenance strings, everything else
    float64 (nulls where a metric is undefined or overflowed, see the module docstring).
    Every chunk of every sweep has the same types, so readers can concatenate them.
    """
    import pyarrow as pa

    names = list(columns)
    for m in _metric_names():  # a chunk of runs without an onset still has these columns
        if m not in names:
            pos = names.index("config_hash") if "config_hash" in names else len(names)
            names.insert(pos, m)
    fields = []
    for n in names:
        if n in _INT_COLUMNS:
            fields.append(pa.field(n, pa.int64()))
        elif n in _STR_COLUMNS:
            fields.append(pa.field(n, pa.string()))
        else:
            fields.append(pa.field(n, pa.float64()))
    return pa.schema(fields)


def chunk_table(rows: list[dict[str, Any]]) -> pa.Table:
    """Return the rows of a chunk as an Arrow table with :func:`chunk_schema`."""
    import pyarrow as pa

    cols: dict[str, None] = {}  # the keys of every row, in order of first appearance
    for r in rows:
        cols.update(dict.fromkeys(r))
    schema = chunk_schema(list(cols))
    data = {f.name: [_cell(r.get(f.name)) for r in rows] for f in schema}
    return pa.Table.from_pydict(data, schema=schema)


def _cell(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def is_chunk(path: str | Path, config_hash: str | None = None) -> bool:
    """Whether ``path`` is a readable chunk written by quadbench (of ``config_hash``)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        pf = pq.ParquetFile(path)
        names = pf.schema_arrow.names
        if "run_id" not in names or "config_hash" not in names:
            return False
        if config_hash is None:
            return True
        col = pf.read(columns=["config_hash"]).column(0)
        return bool(col.length() == 0 or set(col.to_pylist()) == {config_hash})
    except (OSError, pa.ArrowException, ValueError):
        return False


def normalize_chunk(path: Path) -> bytes | None:
    """Return a chunk's bytes rewritten with :func:`chunk_schema`, or None if it has it.

    Chunks of earlier versions had per-file inferred types (a column of nulls typed
    ``null``), which dataset readers cannot concatenate; the rows are unchanged.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pq.read_schema(path)
    want = chunk_schema(schema.names)
    if schema.remove_metadata().equals(want):
        return None
    sink = pa.BufferOutputStream()
    pq.write_table(chunk_table(pq.read_table(path).to_pylist()), sink)
    return bytes(sink.getvalue().to_pybytes())


def chunk_state(path: Path, config_hash: str, run_ids: range) -> str:
    """Classify a chunk file: ``"done"``, ``"missing"`` or ``"other"``.

    ``"done"``: complete and of this sweep; ``"missing"``: absent, empty, damaged or short
    (computed again); ``"other"``: a complete chunk of another sweep.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        if not path.exists() or path.stat().st_size == 0:
            return "missing"
        table = pq.read_table(path, columns=["run_id", "config_hash"])
    except (OSError, pa.ArrowException, ValueError):
        return "missing"
    hashes = set(table.column("config_hash").to_pylist())
    if hashes and hashes != {config_hash}:
        return "other"
    if table.column("run_id").to_pylist() != list(run_ids):
        return "missing"
    return "done"


def read_meta(folder: str | Path) -> dict[str, Any] | None:
    """Return the stored sweep description (``_sweep.json``, or an old ``sweep.json``).

    None when there is none, or when it is empty or damaged (then it is not trusted: the
    chunks' own configuration hashes decide).
    """
    from ..store.userfiles import parse_json, read_text

    p = Path(folder)
    for name in (META, LEGACY_META):
        f = p / name
        if not f.exists():
            continue
        try:
            doc = parse_json(read_text(f, "sweep metadata"), f"sweep metadata {str(f)!r}")
        except InvalidParameterError:
            continue
        if isinstance(doc, dict) and isinstance(doc.get("config_hash"), str):
            return doc
    return None


REQUIRED_COLUMNS = ("run_id", "scenario", "controller", "seed", "status", "config_hash")
"""Columns every chunk has (a Parquet file without them is not a sweep chunk)."""


def _folder(folder: Any) -> Path:
    """Return ``folder`` as a Path to an existing folder; refuse anything else, in one line."""
    if isinstance(folder, bool) or not isinstance(folder, str | os.PathLike):
        raise InvalidParameterError(f"sweep folder {quote(folder)}: expected a path (a str "
                                    "or a pathlib.Path)")
    text = os.fsdecode(os.fspath(folder))
    if not text:
        raise InvalidParameterError("sweep folder '': empty path")
    p = Path(text)
    try:
        is_dir = p.is_dir()
    except (OSError, ValueError):  # a NUL byte, a name too long
        is_dir = False
    if not is_dir:
        raise InvalidParameterError(f"sweep folder {quote(text)} does not exist or is not "
                                    "a folder")
    return p


def _chunk(f: Path) -> pa.Table:
    """Read one chunk and give it :func:`chunk_schema`'s types; refuse what is not a chunk."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    def bad(why: str) -> InvalidParameterError:
        return InvalidParameterError(f"sweep chunk {str(f)!r} {why}")

    if not f.is_file():
        raise bad("is not a regular file")
    try:
        table = pq.read_table(f)
    except (OSError, pa.ArrowException, ValueError) as exc:
        raise bad(f"cannot be read: {quote(first_line(exc))}") from None
    names = table.column_names
    if len(set(names)) != len(names):
        raise bad("is not a quadbench sweep chunk (a column name is repeated)")
    missing = [c for c in REQUIRED_COLUMNS if c not in names]
    if missing:
        raise bad(f"is not a quadbench sweep chunk (no {missing[0]!r} column)")
    want = chunk_schema(names)
    fields = [want.field(n) for n in names]
    for have, field in zip(table.schema, fields, strict=True):
        try:  # the types every chunk has (an earlier version's null-typed columns too)
            if not have.type.equals(field.type):
                table = table.set_column(table.column_names.index(field.name), field,
                                         table.column(field.name).cast(field.type))
        except (pa.ArrowException, ValueError, TypeError):
            raise bad(f"is not a quadbench sweep chunk (column {field.name!r} is "
                      f"{have.type}, not {field.type})") from None
    for col in _INT_COLUMNS:
        if table.column(col).null_count:
            raise bad(f"is not a quadbench sweep chunk (column {col!r} has empty values)")
    return table


def _read_chunks(folder: Path) -> pa.Table | None:
    import pyarrow as pa

    tables = []
    for f in chunk_files(folder):
        try:
            if f.stat().st_size == 0 and f.is_file():
                continue  # an empty file is a chunk still to compute, not data
        except OSError as exc:
            raise InvalidParameterError(f"sweep chunk {str(f)!r} cannot be read: "
                                        f"{exc.strerror}") from None
        tables.append(_chunk(f))
    if not tables:
        return None
    try:
        return pa.concat_tables(tables, promote_options="permissive")
    except (pa.ArrowException, ValueError, TypeError) as exc:  # unreachable with one schema
        raise InvalidParameterError(f"the chunks of {str(folder)!r} do not fit together: "
                                    f"{quote(first_line(exc))}") from None


def load_rows(folder: str | Path) -> list[dict[str, Any]]:
    """Read every chunk of a sweep folder as a list of dicts, ordered by run id.

    Raises
    ------
    QuadbenchError
        ``folder`` is not a folder, or one of its chunk files is not a readable sweep
        chunk (named in the message).
    """
    table = _read_chunks(_folder(folder))
    if table is None:
        return []
    rows = table.to_pylist()
    rows.sort(key=lambda r: r["run_id"])
    return rows


def _stored_spec(p: Path, meta: dict[str, Any] | None) -> dict[str, Any]:
    """Return the stored sweep description of ``meta``, checked where it is used."""
    spec = (meta or {}).get("spec", {})
    where = f"the sweep metadata of {str(p)!r}"
    if not isinstance(spec, dict):
        raise InvalidParameterError(f"{where}: 'spec' must be an object, got "
                                    f"{type(spec).__name__}")
    for key in ("controllers", "scenarios"):
        names = spec.get(key)
        if names is None:
            continue
        if not isinstance(names, list) or not all(isinstance(x, str) for x in names):
            raise InvalidParameterError(f"{where}: spec.{key} must be a list of names, got "
                                        f"{quote(names, 80)}")
        if len(set(names)) != len(names):
            raise InvalidParameterError(f"{where}: spec.{key} lists a name twice")
    return spec


def load_sweep(folder: str | Path) -> pd.DataFrame:
    """Return a sweep folder's rows as a typed :class:`pandas.DataFrame`, one row per run.

    Parameters
    ----------
    folder : path
        A folder written by ``quadbench sweep`` or :func:`run_sweep` (any version).

    Returns
    -------
    DataFrame
        Sorted by ``run_id``. ``scenario``, ``controller``, ``status`` and ``sweep`` are
        categoricals (scenarios and controllers in the sweep's order, statuses
        ``ok, collapsed, diverged``); ``run_id`` and ``seed`` int64; the grid axes
        (``disturbance_scale``, ``mass_error``, ``inertia_error``, ``kf_error``,
        ``initial_offset``, ``wind_scale``, ``noise_scale``) and every metric float64, NaN
        where undefined. ``df.attrs["sweep"]`` holds the stored sweep description.
        Columns, units and meaning: ``docs/dataset.md``.

    Raises
    ------
    QuadbenchError
        In one line naming the folder or file: ``folder`` is not a path to a folder, holds
        no sweep, a chunk file is damaged or not a sweep chunk (a Parquet file without the
        sweep's columns or with other types), or ``_sweep.json`` has the wrong types.
    """
    import pandas as pd

    p = _folder(folder)
    meta = read_meta(p)
    spec = _stored_spec(p, meta)
    table = _read_chunks(p)
    if table is None:
        if meta is None:
            raise InvalidParameterError(f"{quote(str(p))} holds no sweep (no chunk files and "
                                        "no _sweep.json)")
        import pyarrow as pa

        base = ["run_id", "scenario", "controller", "seed", *GRID_KEYS, "status",
                "collapse_time", "config_hash", "version", "sweep"]
        table = pa.Table.from_pylist([], schema=chunk_schema(base))
    df = table.to_pandas()
    df = df.sort_values("run_id", kind="stable").reset_index(drop=True)
    for col in df.columns:
        if col in _INT_COLUMNS:
            df[col] = df[col].astype("int64")
        elif col in NAME_COLUMNS:
            order: list[str] = []
            if col == "status":
                order = list(STATUSES)
            elif col in ("scenario", "controller") and isinstance(spec.get(col + "s"), list):
                order = [str(x) for x in spec[col + "s"]]
            seen = [str(x) for x in pd.unique(df[col].dropna())]
            order += [x for x in seen if x not in order]
            df[col] = pd.Categorical(df[col], categories=order)
        elif col not in _STR_COLUMNS:
            df[col] = pd.to_numeric(df[col], errors="coerce").astype("float64")
    df.attrs["sweep"] = spec
    return df
