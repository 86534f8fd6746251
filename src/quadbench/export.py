"""Export a :class:`SimResult` to pandas, CSV, Parquet, MATLAB ``.mat`` and NumPy ``.npz``.

Column names and units are the same in every format. The ``.mat`` file holds what a MATLAB
user expects: ``t`` (n×1) [s], ``x`` (n×12), ``u`` (n×4), ``ref`` (n×21) and ``aux``
(n×8) as double matrices, plus structs ``units`` and ``names`` (one field per variable,
listing what each column is), ``metrics`` (one field per metric) and ``info`` (controller,
scenario, status, collapse_time, and the run configuration as JSON text).
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .atomic import atomic_write_bytes
from .errors import InvalidParameterError

if TYPE_CHECKING:
    import pandas as pd

    from .results import SimResult

__all__ = ["AUX_NAMES", "FORMATS", "REF_NAMES", "UNITS", "U_NAMES", "X_NAMES", "load_npz",
           "save", "to_pandas"]

X_NAMES = ("phi", "dphi", "theta", "dtheta", "psi", "dpsi", "z", "dz", "x", "dx", "y", "dy")
X_UNITS = ("rad", "rad/s") * 3 + ("m", "m/s") * 3
U_NAMES = ("u1", "u2", "u3", "u4")
U_UNITS = ("N", "N", "N", "N*m")
REF_NAMES = tuple(f"{k}_{a}" for k in ("p", "v", "a", "j", "s") for a in "xyz") + (
    "psi", "dpsi", "ddpsi", "att_mode", "phi_d", "theta_d")
REF_UNITS = ("m",) * 3 + ("m/s",) * 3 + ("m/s^2",) * 3 + ("m/s^3",) * 3 + ("m/s^4",) * 3 + (
    "rad", "rad/s", "rad/s^2", "-", "rad", "rad")
AUX_NAMES = ("phi_d", "theta_d", "psi_d", "s", "aux4", "aux5", "aux6", "aux7")
AUX_UNITS = ("rad", "rad", "rad", "-", "-", "-", "-", "-")
UNITS = {"t": "s", "x": ", ".join(f"{n} [{u}]" for n, u in zip(X_NAMES, X_UNITS, strict=True)),
         "u": ", ".join(f"{n} [{u}]" for n, u in zip(U_NAMES, U_UNITS, strict=True)),
         "ref": ", ".join(f"{n} [{u}]" for n, u in zip(REF_NAMES, REF_UNITS, strict=True)),
         "aux": ", ".join(f"{n} [{u}]" for n, u in zip(AUX_NAMES, AUX_UNITS, strict=True))}
"""Unit of every column, per variable (also stored in the files)."""

FORMATS = (".csv", ".parquet", ".mat", ".npz")


def _columns(res: SimResult) -> dict[str, np.ndarray]:
    cols: dict[str, np.ndarray] = {"t": res.t}
    for block, names in ((res.x, X_NAMES), (res.u, U_NAMES), (res.ref, REF_NAMES)):
        for i, n in enumerate(names):
            cols[n if block is not res.ref else f"ref_{n}"] = block[:, i]
    for i, n in enumerate(AUX_NAMES):
        cols[f"aux_{n}"] = res.aux[:, i]
    return cols


def to_pandas(res: SimResult) -> pd.DataFrame:
    """Return the log as a DataFrame: one row per logged control step, named columns."""
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        raise InvalidParameterError("to_pandas needs pandas (pip install pandas)") from None
    return pd.DataFrame(_columns(res))


def _mat_bytes(res: SimResult) -> bytes:
    from scipy.io import savemat

    col = res.t.reshape(-1, 1)
    info = {"controller": res.controller, "scenario": res.scenario, "status": str(res.status),
            "collapse_time": np.nan if res.collapse_time is None else res.collapse_time,
            "config": json.dumps(res.config, default=str)}
    names = {"x": np.array(X_NAMES, dtype=object), "u": np.array(U_NAMES, dtype=object),
             "ref": np.array(REF_NAMES, dtype=object), "aux": np.array(AUX_NAMES, dtype=object)}
    buf = io.BytesIO()
    savemat(buf, {"t": col, "x": res.x, "u": res.u, "ref": res.ref, "aux": res.aux,
                  "units": UNITS, "names": names, "metrics": dict(res.metrics), "info": info},
            do_compression=True, oned_as="column")
    return buf.getvalue()


def _npz_bytes(res: SimResult) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, t=res.t, x=res.x, u=res.u, ref=res.ref, aux=res.aux, s=res.s,
                        metrics=json.dumps(res.metrics), units=json.dumps(UNITS),
                        info=json.dumps({"controller": res.controller, "scenario": res.scenario,
                                         "status": str(res.status),
                                         "collapse_time": res.collapse_time,
                                         "config": res.config}, default=str))
    return buf.getvalue()


def _parquet_bytes(res: SimResult) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table(_columns(res))
    meta = {b"quadbench.units": json.dumps(UNITS).encode(),
            b"quadbench.metrics": json.dumps(res.metrics).encode(),
            b"quadbench.info": json.dumps({"controller": res.controller,
                                           "scenario": res.scenario, "status": str(res.status),
                                           "collapse_time": res.collapse_time}).encode()}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return bytes(sink.getvalue().to_pybytes())


def _csv_bytes(res: SimResult) -> bytes:
    cols = _columns(res)
    units = {"t": "s", **dict(zip(X_NAMES, X_UNITS, strict=True)),
             **dict(zip(U_NAMES, U_UNITS, strict=True)),
             **{f"ref_{n}": u for n, u in zip(REF_NAMES, REF_UNITS, strict=True)},
             **{f"aux_{n}": u for n, u in zip(AUX_NAMES, AUX_UNITS, strict=True)}}
    head = ",".join(cols) + "\n" + ",".join(units[k] for k in cols) + "\n"
    data = np.column_stack(list(cols.values())) if res.t.size else np.zeros((0, len(cols)))
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", fmt="%.17g")
    return (f"# quadbench run: {res.controller} on {res.scenario}, status {res.status}; "
            "second line: units\n" + head + buf.getvalue()).encode()


def save(res: SimResult, path: str | Path) -> Path:
    """Write ``res`` to ``path``; the format follows the suffix (see :data:`FORMATS`).

    The write is atomic: the file is complete or absent.
    """
    p = Path(path)
    writers = {".csv": _csv_bytes, ".parquet": _parquet_bytes, ".mat": _mat_bytes,
               ".npz": _npz_bytes}
    if p.suffix not in writers:
        raise InvalidParameterError(f"cannot save to {str(p)!r}: the suffix must be one of "
                                    f"{', '.join(FORMATS)}")
    if not p.parent.is_dir():
        raise InvalidParameterError(f"cannot save to {str(p)!r}: folder {str(p.parent)!r} "
                                    "does not exist")
    atomic_write_bytes(p, writers[p.suffix](res))
    return p


def load_npz(path: str | Path) -> dict[str, Any]:
    """Read an ``.npz`` written by :func:`save` back into arrays and dicts."""
    with np.load(path, allow_pickle=False) as z:
        out: dict[str, Any] = {k: z[k] for k in ("t", "x", "u", "ref", "aux", "s")}
        out["metrics"] = json.loads(str(z["metrics"]))
        out["info"] = json.loads(str(z["info"]))
    return out
