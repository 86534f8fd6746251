"""File plumbing: atomic writes, output folders, user files, schemas, exports, provenance.

Atomic writes (:mod:`.atomic`), output folders with their manifest and lock
(:mod:`.outdir`), reading a user's files (:mod:`.userfiles`), the run, sweep and tune file
schemas (:mod:`.config`), gains files (:mod:`.gainsfile`), run exports (:mod:`.export`) and
provenance records (:mod:`.provenance`).
"""
