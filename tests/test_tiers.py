"""The tier table (``tests/tiers.py``) names tests that exist, with registered markers."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest
import tiers

ROOT = Path(__file__).resolve().parent.parent


def defined_tests(path: str) -> set[str]:
    """The names of the test functions a test file defines (at any depth: classes too).

    Args:
        path: the file, relative to the repository root.
    """
    tree = ast.parse((ROOT / path).read_text(encoding="utf-8"))
    return {
        node.name
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef) and node.name.startswith("test")
    }


KEYS = sorted({*tiers.TESTS, *tiers.SLOW_BUT_ONE})


@pytest.mark.parametrize("key", KEYS)
def test_every_entry_names_a_test_that_exists(key):
    path, _, function = key.partition("::")
    assert (ROOT / path).is_file(), f"tests/tiers.py names {path}, which does not exist"
    assert function in defined_tests(path), (
        f"tests/tiers.py names {key}, but {path} defines no {function}: renamed or removed?"
    )


@pytest.mark.parametrize("path", sorted(tiers.FILES))
def test_every_file_entry_exists(path):
    assert (ROOT / path).is_file(), f"tests/tiers.py names {path}, which does not exist"


def test_every_marker_is_registered(pytestconfig):
    registered = {line.split(":")[0] for line in pytestconfig.getini("markers")}
    used = {m for marks in (*tiers.FILES.values(), *tiers.TESTS.values()) for m in marks}
    assert used | {"slow"} <= registered, f"unregistered: {sorted(used - registered)}"


@pytest.mark.parametrize(
    ("nodeid", "first", "expected"),
    [
        ("tests/test_notebooks.py::test_notebook_runs_headless[01]", True, ("notebooks", "slow")),
        ("tests/test_fast_path.py::test_warm_variants[a]", True, ()),
        ("tests/test_fast_path.py::test_warm_variants[b]", False, ("slow",)),
        ("tests/test_view.py::test_every_catalog_arm_is_drawn_with_its_meshes[ur3]", False, ()),
        (
            "tests/test_view.py::test_every_catalog_arm_is_drawn_with_its_meshes[ur5]",
            True,
            ("slow",),
        ),
        ("tests/test_lq.py::test_anything", True, ()),
    ],
)
def test_markers_of_reads_the_table(nodeid, first, expected):
    assert tiers.markers_of(nodeid, first_case=first) == expected


def test_every_case_kept_quick_is_collected():
    named = {key: case for key, case in tiers.SLOW_BUT_ONE.items() if case}
    files = sorted({key.partition("::")[0] for key in named})
    collected = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *files],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    ).stdout.splitlines()
    missing = [f"{key}[{case}]" for key, case in named.items() if f"{key}[{case}]" not in collected]
    assert not missing, f"tests/tiers.py keeps cases quick that are not collected: {missing}"
