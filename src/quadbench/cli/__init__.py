"""The command line: one thin module per command over the Python API.

Importing it is light (no NumPy, no Numba), so ``quadbench --help`` and Ctrl-C are quick.
"""

from .main import main

__all__ = ["main"]
