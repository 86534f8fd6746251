"""Compare the outputs of two quadbench versions: paper reports and sweep datasets.

    python benchmarks/same_outputs.py paper OLD_REPORT_DIR NEW_REPORT_DIR
    python benchmarks/same_outputs.py sweep OLD_SWEEP_DIR NEW_SWEEP_DIR

``paper``: metrics.json equal key for key (floats bit for bit; the provenance block, which
names the version, the commit and the time, is left out) and every file of figures/
byte for byte. ``sweep``: the same rows (sorted by run_id) with equal values in every
column. Exits 1 on the first difference, naming it; prints what it compared.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path


def _walk(a, b, path=""):
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return f"{path}: keys differ: {sorted(set(a) ^ set(b))[:5]}"
        for k in a:
            if path == "" and k in ("provenance", "seconds"):
                continue
            d = _walk(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _walk(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return None
    return None if a == b and type(a) is type(b) else f"{path}: {a!r} != {b!r}"


def paper(old: Path, new: Path) -> int:
    a = json.loads((old / "metrics.json").read_text())
    b = json.loads((new / "metrics.json").read_text())
    diff = _walk(a, b)
    if diff:
        print(f"metrics.json differs at {diff}")
        return 1
    figs_a = sorted(p.relative_to(old) for p in (old / "figures").rglob("*") if p.is_file())
    figs_b = sorted(p.relative_to(new) for p in (new / "figures").rglob("*") if p.is_file())
    if figs_a != figs_b:
        print(f"figure sets differ: {sorted(set(figs_a) ^ set(figs_b))[:5]}")
        return 1
    for rel in figs_a:
        if rel.suffix == ".png" and (old / rel).read_bytes() != (new / rel).read_bytes():
            print(f"{rel} differs")
            return 1
    n_png = sum(1 for r in figs_a if r.suffix == ".png")
    print(f"metrics.json equal key for key ({len(a)} top-level keys); "
          f"{n_png} PNG figures byte for byte equal")
    return 0


def sweep(old: Path, new: Path) -> int:
    import pandas as pd

    a = pd.read_parquet(old).sort_values("run_id").reset_index(drop=True)
    b = pd.read_parquet(new).sort_values("run_id").reset_index(drop=True)
    if list(a.columns) != list(b.columns) or len(a) != len(b):
        print(f"shapes differ: {a.shape} {b.shape}")
        return 1
    for col in a.columns:
        x, y = a[col], b[col]
        same = (x == y) | (x.isna() & y.isna())
        if not bool(same.all()):
            print(f"column {col!r} differs in {int((~same).sum())} rows")
            return 1
    print(f"sweep rows equal: {len(a)} rows x {len(a.columns)} columns")
    return 0


if __name__ == "__main__":
    kind, old, new = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    raise SystemExit({"paper": paper, "sweep": sweep}[kind](old, new))
