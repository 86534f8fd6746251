"""The commands as Python functions: ``paper``, ``sweep`` and ``tune`` as whole jobs.

Each validates everything first, locks its output folder (one writer at a time), runs,
writes its report or dataset, and publishes atomically, touching only the files quadbench
wrote (:mod:`quadbench.files.outdir`). The command line calls them and prints.
"""

from .paper import PAPER_FILES, PaperReport, load_tuned, write_paper
from .sweep import SweepReport, with_gains, write_sweep
from .tune import GAINS_FILE, STUDY_FILES, TuningReport, write_tuning

__all__ = ["GAINS_FILE", "PAPER_FILES", "STUDY_FILES", "PaperReport", "SweepReport",
           "TuningReport", "load_tuned", "with_gains", "write_paper", "write_sweep",
           "write_tuning"]
