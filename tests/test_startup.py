"""Startup: ``import cartesian_lq`` and ``cartesian-lq --help`` load none of the numerics.

Each check runs in a fresh interpreter and reads ``sys.modules`` at its end: what a
process imported is a fact, where its time would depend on the machine.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import cartesian_lq
from cartesian_lq.apps import commands as command_modules

HEAVY = ("numba", "pinocchio", "matplotlib")
"""Libraries that take seconds to import (or load compiled kernels): never for ``--help``."""

COMMANDS = tuple(module.__name__.rpartition(".")[2] for module in command_modules.COMMANDS)
"""Every command ``cartesian-lq`` registers, by its module's name."""


def loaded_after(code: str) -> list[str]:
    """The :data:`HEAVY` libraries a fresh interpreter has imported after running ``code``."""
    probe = (
        "import contextlib, io, json, sys\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        + "".join(f"    {line}\n" for line in code.splitlines())
        + f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_importing_the_package_loads_no_numerics():
    assert loaded_after("import cartesian_lq") == []


def test_the_parser_and_every_help_load_no_numerics():
    helps = [["--help"], *([command, "--help"] for command in COMMANDS)]
    code = "from cartesian_lq.apps import cli\ncli.build_parser()\n"
    code += "".join(f"assert cli.main({argv!r}) == 0\n" for argv in helps)
    assert loaded_after(code) == []


def test_the_probe_sees_a_heavy_import():
    """The check above can fail: a public name that needs Pinocchio loads it."""
    assert "pinocchio" in loaded_after("import cartesian_lq\ncartesian_lq.Arm")


def test_every_public_name_resolves_and_is_listed_by_dir():
    names = dir(cartesian_lq)
    for name in cartesian_lq.__all__:
        assert name in names, name
        assert getattr(cartesian_lq, name) is not None, name
    assert cartesian_lq.load_arm.__module__ == "cartesian_lq.catalog"


def test_a_submodule_is_imported_on_attribute_access_and_a_typo_is_an_attribute_error():
    assert cartesian_lq.defaults.__name__ == "cartesian_lq.defaults"
    with pytest.raises(AttributeError, match="no attribute 'load_arms'"):
        cartesian_lq.load_arms  # noqa: B018


def test_the_lazy_names_are_the_names_the_type_checkers_see():
    """The ``TYPE_CHECKING`` imports and the lazy table name the same objects."""
    tree = ast.parse(Path(cartesian_lq.__file__).read_text())
    block = next(
        node
        for node in tree.body
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING"
    )
    typed = {
        alias.name: node.module
        for node in block.body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert typed == cartesian_lq._LAZY
    eager = {name for name in cartesian_lq.__all__ if name not in typed and name != "__version__"}
    assert all(getattr(cartesian_lq, name).__module__ == "cartesian_lq.errors" for name in eager), (
        sorted(eager)
    )
