"""Bytes to disk and back: atomic writes, safe reads of a user's files, run exports.

Atomic writes (:mod:`.atomic`), reading a file a user gave (:mod:`.userfiles`: regular
files only, size-checked, strict JSON and TOML), a run's log as CSV, Parquet, MATLAB and
NumPy files (:mod:`.export`), and the memory budget of what is read or logged
(:mod:`.resources`). Nothing here knows the experiments or the report.
"""
