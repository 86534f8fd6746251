"""The kernels' cache key follows the code: an edit in an engine's import closure changes
it, an edit anywhere else does not (quadbench._core.cachekey)."""

import os
import shutil
import subprocess
import sys

import pytest

from quadbench._core import cachekey, kernels

ENGINE_ROOTS = cachekey.imports_of_source(kernels._engine_source(0, 1))


@pytest.fixture
def package(tmp_path):
    # a copy of the package's sources to edit
    dst = tmp_path / "quadbench"
    shutil.copytree(cachekey.PACKAGE_DIR, dst, ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def _append(path, text="\n# an edit\n"):
    path.write_text(path.read_text() + text)


def test_the_engine_closure_is_what_importing_it_loads():
    # independent of the source reading: importing the roots in a fresh interpreter loads
    # every module of the closure (and more: parent packages run their __init__)
    found = cachekey.closure(ENGINE_ROOTS)
    code = ("import sys, importlib\n"
            f"for m in {list(ENGINE_ROOTS)!r}: importlib.import_module(m)\n"
            "print('\\n'.join(m for m in sys.modules if m.startswith('quadbench')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=dict(os.environ, NUMBA_DISABLE_JIT="1")).stdout
    assert set(found) <= set(out.split())
    # the loop body and what it inlines; nothing of the report or the command line
    for mod in ("quadbench._core.engine", "quadbench._core.integrate",
                "quadbench.dynamics.rigid_body", "quadbench.trajectories",
                "quadbench.control.allocation", "quadbench._jit.kmath"):
        assert mod in found
    assert not any(m.startswith(("quadbench.report", "quadbench.cli")) for m in found)


@pytest.mark.parametrize("module", ["_core/engine.py", "_core/integrate.py",
                                    "dynamics/rigid_body.py", "control/allocation.py",
                                    "_jit/kmath.py", "layout.py"])
def test_an_edit_inside_the_closure_changes_the_key(package, module):
    before = cachekey.key(ENGINE_ROOTS, pkg_dir=package)
    _append(package / module)
    assert cachekey.key(ENGINE_ROOTS, pkg_dir=package) != before


@pytest.mark.parametrize("module", ["report/html.py", "cli/main.py", "sim/run.py",
                                    "experiments/sweep.py"])
def test_an_edit_outside_the_closure_leaves_the_key(package, module):
    before = cachekey.key(ENGINE_ROOTS, pkg_dir=package)
    _append(package / module)
    assert cachekey.key(ENGINE_ROOTS, pkg_dir=package) == before


def test_a_new_module_the_engine_starts_to_import_enters_the_key(package):
    # the failure a hand-kept list allowed: the engine inlines code from a new module
    (package / "_core" / "newpart.py").write_text("X = 1\n")
    before = cachekey.key(ENGINE_ROOTS, pkg_dir=package)
    engine = package / "_core" / "engine.py"
    engine.write_text(engine.read_text().replace(
        "from .lawcall import", "from .newpart import X\nfrom .lawcall import", 1))
    assert "quadbench._core.newpart" in cachekey.closure(ENGINE_ROOTS, package)
    after = cachekey.key(ENGINE_ROOTS, pkg_dir=package)
    assert after != before
    _append(package / "_core" / "newpart.py")
    assert cachekey.key(ENGINE_ROOTS, pkg_dir=package) != after


def test_imports_inside_functions_and_type_checking_are_not_followed(package):
    mod = package / "_core" / "integrate.py"
    mod.write_text(mod.read_text() + (
        "\nfrom typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    from ..report import html\n\n\ndef _later():\n    from ..cli import main\n"))
    found = cachekey.closure(ENGINE_ROOTS, package)
    assert "quadbench.report.html" not in found and "quadbench.cli.main" not in found


def test_the_kernel_file_names_carry_the_key():
    from quadbench import controller_spec

    key = cachekey.key(ENGINE_ROOTS, kernels._VERSIONS, kernels._engine_source(0, 1).encode(),
                       b"")
    assert kernels._engine_path(0, 1).name.endswith(f"_{key}.py")
    # a built-in law's kernel depends on its own module: bsc's key differs from pd's
    assert kernels._law_path(controller_spec("bsc")).name.rsplit("_", 1)[1] != \
        kernels._law_path(controller_spec("pd")).name.rsplit("_", 1)[1]
