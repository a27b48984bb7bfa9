"""The import graph, read from the source with ``ast``: the library never imports upwards.

Layers, bottom to top: the library core (everything in ``cartesian_lq/`` that is not
listed below), the viewer (``cartesian_lq/view/``, imported lazily), the studies
(``cartesian_lq/studies/``), the applications (``cartesian_lq/apps/``). An import may
point down or sideways, never up. Every import statement counts, including those inside
functions (a lazy import is still a dependency) and ``if TYPE_CHECKING`` blocks, except
in an ``if __name__ == "__main__":`` block (what the file runs as a script is not what
importing it loads).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "cartesian_lq"

NOT_CORE: set[str] = set()
"""Modules outside the core besides the subpackages of the viewer, studies and applications."""

NAMED_CORE = (
    "arm",
    "loading",
    "charts",
    "coordinates",
    "state_space",
    "lq",
    "controller",
    "simulation",
    "references",
    "weights",
    "defaults",
)
"""Modules (or packages) the core must hold, so that the test cannot pass by their absence."""


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _is_main_block(node: ast.AST) -> bool:
    return (
        isinstance(node, ast.If)
        and isinstance(node.test, ast.Compare)
        and isinstance(node.test.left, ast.Name)
        and node.test.left.id == "__name__"
        and any(
            isinstance(c, ast.Constant) and c.value == "__main__" for c in node.test.comparators
        )
    )


def _nodes(tree: ast.AST):
    """ast.walk without the subtrees of ``if __name__ == "__main__":`` blocks."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(child for child in ast.iter_child_nodes(node) if not _is_main_block(child))


def imports(name: str, path: Path) -> set[str]:
    """Every ``cartesian_lq`` module a file imports (relative imports resolved)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in _nodes(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            found.add(target)
            # ``from . import studies`` imports the subpackage cartesian_lq.studies
            found.update(f"{target}.{alias.name}" for alias in node.names)
    known = modules()
    return {module for module in found if module in known}


INTERFACES = ("cartesian_lq.sweep", "cartesian_lq.ros", "cartesian_lq.franka")
"""Interface packages, each behind its extra: they import the library; nothing imports them."""

INTERFACE_ENTRY_POINTS = {
    f"cartesian_lq.apps.commands.{command}" for command in ("sweep", "tune", "ros", "franka")
}
"""Modules that may import an interface: the commands that run one (lazily, inside the
command's run function, so that the other commands work without the extra)."""


def _in_package(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def layer(name: str) -> int:
    """0 core, 1 viewer, 2 studies, 3 applications, 4 interfaces."""
    if any(_in_package(name, interface) for interface in INTERFACES):
        return 4
    if name.startswith("cartesian_lq.apps"):
        return 3
    if name.startswith("cartesian_lq.studies"):
        return 2
    if _in_package(name, "cartesian_lq.view"):
        return 1
    return 0


def core() -> dict[str, Path]:
    return {
        name: path
        for name, path in modules().items()
        if layer(name) == 0 and name not in NOT_CORE and not name.startswith("cartesian_lq.apps")
    }


def test_the_import_reader_sees_relative_and_lazy_imports(tmp_path):
    found = imports("cartesian_lq.apps.commands.track", PACKAGE / "apps" / "commands" / "track.py")
    # lazy imports inside the command's run function: three levels up, two up, and sideways
    expected = {
        "cartesian_lq.studies.paper",
        "cartesian_lq.apps.track",
        "cartesian_lq.errors",
        "cartesian_lq.apps.commands._options",
    }
    assert expected <= found, sorted(found)
    source = tmp_path / "fake.py"
    source.write_text(
        "from . import studies\n"
        "from .studies import paper\n"
        "def f():\n    from .apps.track import run_track\n"
        "if __name__ == '__main__':\n    from .apps.view import main\n"
    )
    found = imports("cartesian_lq.fake", source)
    assert found == {
        "cartesian_lq",
        "cartesian_lq.studies",
        "cartesian_lq.studies.paper",
        "cartesian_lq.apps.track",
    }


def test_the_core_holds_the_named_modules():
    names = core()
    missing = [m for m in NAMED_CORE if f"cartesian_lq.{m}" not in names]
    assert not missing, f"core modules not found: {missing} (core: {sorted(names)})"


@pytest.mark.parametrize("name", sorted(core()))
def test_the_core_imports_no_study_and_no_application(name):
    upward = sorted(m for m in imports(name, core()[name]) if layer(m) > 0)
    assert not upward, f"{name} imports {upward}: the core may import only the core"


@pytest.mark.parametrize("name", sorted(n for n in modules() if layer(n) in (1, 2)))
def test_the_viewer_and_the_studies_import_no_application(name):
    own = layer(name)
    upward = sorted(m for m in imports(name, modules()[name]) if layer(m) > own)
    assert not upward, f"{name} imports {upward}, a layer above its own"


def test_the_interfaces_are_where_the_rules_say():
    for interface in INTERFACES:
        assert interface in modules(), f"interface package {interface} not found"


@pytest.mark.parametrize("name", sorted(n for n in modules() if layer(n) < 4))
def test_nothing_imports_an_interface_but_the_command_line(name):
    found = sorted(m for m in imports(name, modules()[name]) if layer(m) == 4)
    if name in INTERFACE_ENTRY_POINTS:
        tree = ast.parse(modules()[name].read_text())
        top_level = {
            node.module
            for node in tree.body
            if isinstance(node, ast.ImportFrom) and node.module is not None
        }
        eager = sorted(m for m in found if any(m.endswith(t.lstrip(".")) for t in top_level))
        assert not eager, f"{name} imports {eager} at import time: only inside a handler"
        return
    assert not found, f"{name} imports the interface(s) {found}: nothing may import them"
