"""The public surface: every ``__all__`` name resolves, ``import electrograsp`` is cheap, no ``print``
in library code."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import electrograsp

PACKAGE = Path(electrograsp.__file__).resolve().parent
MODULES = ["electrograsp", "electrograsp.errors", "electrograsp.objects", "electrograsp.electrostatics",
           "electrograsp.render", "electrograsp.cli", "electrograsp.kinematics", "electrograsp.robots",
           "electrograsp.sim", "electrograsp.planning", "electrograsp.planning.maps", "electrograsp.grasp",
           "electrograsp.transfer", "electrograsp.sim.verify", "capture", "capture.polhemus", "capture.kinect",
           "capture.pointcloud", "capture.fusion", "capture.hand", "capture.session", "capture.synth",
           "capture.ingest", "capture.depth_render", "hil", "hil.fri", "hil.can", "hil.safety", "hil.runner"]
#: Where printing is allowed: the command line.
PRINT_ALLOWED = (PACKAGE / "cli",)
#: Heavy modules that ``import electrograsp`` must not pull in.
HEAVY = ("numpy", "numba", "scipy", "trimesh", "matplotlib")


@pytest.mark.parametrize("name", MODULES)
def test_all_names_resolve(name):
    module = importlib.import_module(name)
    names = module.__all__
    assert len(names) == len(set(names)), f"{name}.__all__ has duplicates"
    missing = [n for n in names if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ names that do not resolve: {missing}"


def test_version():
    assert isinstance(electrograsp.__version__, str) and electrograsp.__version__.count(".") >= 1


def test_import_is_cheap():
    code = f"import sys, electrograsp; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "", f"import electrograsp imports {out}"


def test_unknown_attribute_names_the_public_ones():
    with pytest.raises(AttributeError, match="public names"):
        electrograsp.no_such_thing  # noqa: B018


def _library_files():
    for path in sorted(PACKAGE.rglob("*.py")):
        if not any(path.is_relative_to(p) for p in PRINT_ALLOWED):
            yield path


def test_no_print_in_library_code():
    offenders = []
    for path in _library_files():
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                offenders.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}")
    assert not offenders, "print() in library code (use logging): " + ", ".join(offenders)


def test_the_core_never_imports_capture_hil_or_eg():
    """The design card's rule: ``electrograsp`` imports neither ``capture``, ``hil`` nor ``eg`` (the CLI finds
    their subcommands through entry points)."""
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for name in names:
                if name.split(".")[0] in ("capture", "hil", "eg"):
                    offenders.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno} imports {name}")
    assert not offenders, "; ".join(offenders)


def test_library_code_of_capture_and_hil_does_not_print():
    root = PACKAGE.parent
    offenders = []
    for pkg in ("capture", "hil"):
        for path in sorted((root / pkg).rglob("*.py")):
            if path.name == "cli.py":
                continue
            tree = ast.parse(path.read_text(), filename=str(path))
            for node in ast.walk(tree):
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                    offenders.append(f"{path.relative_to(root)}:{node.lineno}")
    assert not offenders, "print() in library code (use logging): " + ", ".join(offenders)
