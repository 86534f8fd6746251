#!/usr/bin/env bash
# First start on a fresh install (issue 16): a new virtual environment with quadbench
# installed from this checkout, empty caches, then
#   1. the first `quadbench run -c bsc -s paper-nominal`   (target <= 30 s, compiling included)
#   2. a second process running the same, cached          (target <= 1.5 s)
#   3. the first `quadbench paper`, with empty caches again (target <= 90 s)
# Installation time is not counted. Usage: benchmarks/bench_cold_start.sh [--check]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d /tmp/qb-cold-XXXXXX)"
trap 'rm -rf "$work"' EXIT

python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet --upgrade pip
"$work/venv/bin/python" -m pip install --quiet "$repo"
cd "$work"  # not the checkout: the installed package is what runs

wall() {  # wall seconds of a command, its output discarded
  local t0 t1
  t0=$(date +%s.%N)
  "$@" >/dev/null 2>&1
  t1=$(date +%s.%N)
  python3 -c "print(round($t1 - $t0, 2))"
}

qb="$work/venv/bin/quadbench"
export QUADBENCH_CACHE_DIR="$work/cache1"
first_run=$(wall "$qb" run -c bsc -s paper-nominal)
second_run=$(wall "$qb" run -c bsc -s paper-nominal)
export QUADBENCH_CACHE_DIR="$work/cache2"
first_paper=$(wall "$qb" paper --out "$work/report")

printf '{"first_run_s": %s, "second_run_s": %s, "first_paper_s": %s}\n' \
  "$first_run" "$second_run" "$first_paper"
if [ "${1:-}" = "--check" ]; then
  python3 -c "import sys; sys.exit(0 if $first_run <= 30 and $second_run <= 1.5 and $first_paper <= 90 else 1)"
fi
