"""``quadbench paper`` warm: the whole command, kernels already compiled.

Run: ``python benchmarks/bench_paper.py [--check]``. Target (issue 17): <= 15 s wall,
best of three, after one run that compiles (or loads) every kernel. Each run writes a
fresh report folder, which is removed afterwards.
"""

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def paper_seconds(repeats: int = 3) -> list[float]:
    """Wall times [s] of a warm-up ``quadbench paper`` and then ``repeats`` warm ones."""
    tmp = Path(tempfile.mkdtemp(prefix="qb-bench-paper-"))
    times = []
    try:
        for k in range(repeats + 1):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "quadbench", "paper", "--out",
                            str(tmp / f"r{k}")], check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            times.append(time.perf_counter() - t0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return times


def main() -> None:
    times = paper_seconds()
    print(json.dumps({"first_s": times[0], "warm_s": times[1:], "warm_best_s": min(times[1:])}))
    if "--check" in sys.argv:
        sys.exit(0 if min(times[1:]) <= 15.0 else 1)


if __name__ == "__main__":
    main()
