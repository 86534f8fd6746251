"""The documented import paths of modules that moved into a layer's folder still import."""

import importlib
import subprocess
import sys

import pytest

MOVED = {
    "quadbench.simulate": "quadbench.sim", "quadbench.stepper": "quadbench.sim.stepper",
    "quadbench.resources": "quadbench.store.resources",
    "quadbench.config": "quadbench.files.config",
    "quadbench.gainsfile": "quadbench.files.gainsfile",
    "quadbench.export": "quadbench.store.export", "quadbench.outdir": "quadbench.files.outdir",
    "quadbench.provenance": "quadbench.files.provenance",
    "quadbench.plugins": "quadbench.control.plugins", "quadbench._kmath": "quadbench._jit.kmath",
}


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_is_the_moved_module_itself(old):
    # in a fresh interpreter, the old path imported first: the same module object, which
    # keeps its own name and spec
    code = (f"import importlib, sys\nm = importlib.import_module({old!r})\n"
            f"new = importlib.import_module({MOVED[old]!r})\n"
            f"assert sys.modules[{old!r}] is new, 'not the same module'\n"
            f"assert new.__spec__.name == {MOVED[old]!r}, new.__spec__.name\n"
            "import quadbench\nassert callable(quadbench.simulate)\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_names_documented_under_the_old_paths_import():
    from quadbench._kmath import sqrt  # noqa: F401  (docs/plugins.md, lane forms)
    from quadbench.config import ConfigError  # noqa: F401  (docs/files.md)
    from quadbench.simulate import prepare, simulate  # noqa: F401
    from quadbench.stepper import simulate_policy  # noqa: F401  (docs/guide.md)

    assert importlib.import_module("quadbench.simulate") is importlib.import_module(
        "quadbench.sim")
