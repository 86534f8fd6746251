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
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidParameterError, quote
from .atomic import atomic_write_bytes

if TYPE_CHECKING:
    import pandas as pd

    from ..results import SimResult

__all__ = ["AUX_NAMES", "FORMATS", "REF_NAMES", "UNITS", "U_NAMES", "X_NAMES", "load_npz",
           "load_run_npz", "save", "to_pandas"]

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
    """Read an ``.npz`` written by :func:`save` back into arrays and dicts.

    The file must be a regular file holding what :func:`save` writes (arrays ``t, x, u,
    ref, aux, s`` with consistent shapes; ``s`` has 17 columns for the full plant, 12 for
    the paper plant, ``metrics`` and ``info`` as JSON); a damaged or
    foreign file raises :class:`~quadbench.errors.InvalidParameterError` saying what is
    wrong, never a low-level error.
    """
    import zipfile

    from ..layout import NAUX, NREF, NS, NU, NX
    from ..store import resources
    from .userfiles import check_regular, parse_json

    text = str(path)
    check_regular(path, "run file")

    def bad(why: str) -> InvalidParameterError:
        return InvalidParameterError(f"run file {text!r} is not a run saved by quadbench "
                                     f"run --save FILE.npz: {why}")

    try:
        with zipfile.ZipFile(path) as zf:
            size = sum(i.file_size for i in zf.infolist())
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise bad(f"not a readable .npz archive ({quote(str(exc))})") from None
    resources.require_memory(f"reading {text!r}", {"arrays": size}, "it is too large to load")
    widths = {"t": None, "x": NX, "u": NU, "ref": NREF, "aux": NAUX, "s": NS}
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in (*widths, "metrics", "info") if k not in z.files]
            if missing:
                raise bad(f"no {missing[0]!r} array")
            out: dict[str, Any] = {k: np.asarray(z[k]) for k in widths}
            metrics = parse_json(str(z["metrics"]), "its metrics")
            info = parse_json(str(z["info"]), "its info")
    except InvalidParameterError as exc:
        if str(exc).startswith("run file"):
            raise
        raise bad(str(exc)) from None
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise bad(quote(str(exc))) from None
    n = out["t"].shape[0] if out["t"].ndim == 1 else -1
    if out["s"].ndim == 2 and out["s"].shape[1] == NX:
        widths["s"] = NX  # the paper plant's raw state is its paper-order state
    for k, w in widths.items():
        a = out[k]
        want = (n,) if w is None else (n, w)
        if n < 0 or a.shape != want or a.dtype.kind != "f":
            raise bad(f"array {k!r} has shape {a.shape} and dtype {a.dtype}, expected "
                      f"{want} floats")
    if not isinstance(metrics, dict) or not isinstance(info, dict):
        raise bad("metrics and info must be JSON objects")
    out["metrics"] = metrics
    out["info"] = info
    return out


def load_run_npz(path: str | Path) -> dict[str, Any]:
    """:func:`load_npz` plus the vehicle's ``mass`` [kg] and ``g`` [m/s²] from its config."""
    run = load_npz(path)
    info = run["info"]
    try:
        params = info["config"]["params"]
        mass, g = float(params["m"]), float(params["g"])
        _ = str(info["controller"]), str(info["scenario"])
    except (KeyError, TypeError, ValueError):
        raise InvalidParameterError(f"run file {str(path)!r}: its info has no controller, "
                                    "scenario and config.params (m, g)") from None
    if not (math.isfinite(mass) and mass > 0 and math.isfinite(g)):
        raise InvalidParameterError(f"run file {str(path)!r}: mass {mass!r} and g {g!r} must "
                                    "be finite, mass > 0")
    run["mass"], run["g"] = mass, g
    return run
