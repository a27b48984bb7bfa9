"""Sphinx configuration of the cartesian_lq documentation.

Sphinx rather than MkDocs: the docstrings are written for it (Google style, read by
napoleon, with Sphinx roles throughout), autodoc/autosummary turn them into the API
reference, sphinx-argparse turns the command line's parsers into its reference, and MyST
lets the pages be Markdown. Notebooks are rendered by myst-nb as committed (without
outputs), never executed at build time: ``tests/test_notebooks.py`` executes them.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cartesian_lq  # noqa: E402

project = "cartesian_lq"
author = "the cartesian_lq authors"
copyright = "the cartesian_lq authors"
release = cartesian_lq.__version__
version = release

extensions = [
    "myst_nb",  # Markdown pages (it brings myst_parser) and the notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinxarg.ext",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "sweeps"]
templates_path = ["_templates"]

# MyST: $...$ maths, ::: fences, heading anchors for links to sections of a page.
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# The notebooks are executed by the tests, not by the documentation build.
nb_execution_mode = "off"

# The API reference: every module of the package, found by recursion, so that new and
# renamed modules are covered without editing a page.
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
# A summary's keys read like arguments.
napoleon_custom_sections = [("Keys", "params_style")]

# The optional extras' packages, where they are not installed, are mocked so that the
# reference of their modules still builds from their docstrings (CI installs them all).
_OPTIONAL = [
    "rclpy",
    "std_msgs",
    "sensor_msgs",
    "geometry_msgs",
    "nav_msgs",
    "trajectory_msgs",
    "diagnostic_msgs",
    "builtin_interfaces",
    "pylibfranka",
    "dask",
    "distributed",
    "optuna",
    "pyarrow",
    "yaml",
    "mujoco",
]
autodoc_mock_imports = [name for name in _OPTIONAL if importlib.util.find_spec(name) is None]


_CODE = re.compile(r"(``.*?``|`[^`]*`)")
_TABLE_RULE = re.compile(r"^\s*[+|][-=+|\s]*$")


def _escape_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Read ``|x|`` in docstring prose as bars, not as a reST substitution reference.

    The docstrings write absolute values and norms as plain text (``|u_a,i| <= u_max``);
    reST would take ``|u_a,i|`` for a substitution. Bars inside code spans, literal
    blocks and directive bodies are left as they are.
    """
    block_indent: int | None = None
    for index, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if block_indent is not None:
            if not line.strip() or indent > block_indent:
                continue
            block_indent = None
        stripped = line.strip()
        if stripped.endswith("::") or stripped.startswith(".. "):
            block_indent = indent
        if "|" in line and not _TABLE_RULE.match(line):
            parts = _CODE.split(line)
            lines[index] = "".join(
                part if i % 2 else part.replace("|", "\\|") for i, part in enumerate(parts)
            )


def _documented_by_its_class(app, what, name, obj, skip, options) -> bool | None:
    """Skip a property that its class's ``Attributes:`` section documents already.

    napoleon turns that section into attribute entries; autodoc would describe the
    property a second time under the same name.
    """
    getter = getattr(obj, "fget", None)
    if what != "class" or getter is None:
        return None
    owner_name = getter.__qualname__.rpartition(".")[0]
    owner = sys.modules.get(getter.__module__)
    for part in owner_name.split("."):
        owner = getattr(owner, part, None)
    doc = getattr(owner, "__doc__", None) or ""
    if re.search(rf"^\s*Attributes:\s*$.*?^\s+{re.escape(name)}\b[^:\n]*:", doc, re.M | re.S):
        return True
    return None


def setup(app) -> None:
    """Connect the docstring hooks."""
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)  # before napoleon
    app.connect("autodoc-skip-member", _documented_by_its_class)


html_theme = "furo"
html_title = f"cartesian_lq {release}"
html_static_path: list[str] = []
