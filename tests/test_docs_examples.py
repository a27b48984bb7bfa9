"""Every Python example of the documentation and of the README runs.

Each page's ```` ```python ```` blocks run in order in one namespace, from the repository's
root, as a reader would paste them. A block written as a ``{code-block} python`` directive
is shown but not run (it needs an extra, a robot or files of the reader's). Where the
text right after a block says what it prints (``prints `...```), the output must contain it.

A ```` ```console ```` block is a command and its output: its first line
``$ cartesian-lq ...`` runs (in the same process, from the repository's root) and what it
prints must be the rest of the block, line for line, so that an output shown on a page is
the output of today's code.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted(
    path
    for path in [ROOT / "README.md", *(ROOT / "docs").rglob("*.md")]
    if "_build" not in path.parts and "generated" not in path.parts
)
BLOCK = re.compile(r"^```python\n(.*?)^```\n(?P<after>(?:[^\n]*\n){0,2})", re.M | re.S)
PRINTS = re.compile(r"prints `([^`]+)`")
CONSOLE = re.compile(r"^```console\n\$ cartesian-lq ([^\n]*)\n(.*?)^```\n", re.M | re.S)


def blocks(page: Path) -> list[tuple[str, str | None]]:
    """The page's Python blocks, each with the output the text after it announces."""
    found = []
    for match in BLOCK.finditer(page.read_text()):
        printed = PRINTS.search(match.group("after"))
        found.append((match.group(1), printed.group(1) if printed else None))
    return found


PAGES_WITH_CODE = [page for page in PAGES if blocks(page)]


def test_the_quick_start_is_among_the_examples():
    names = {page.relative_to(ROOT).as_posix() for page in PAGES_WITH_CODE}
    assert {"README.md", "docs/getting-started/quickstart.md"} <= names, names


@pytest.mark.parametrize(
    "page", PAGES_WITH_CODE, ids=[p.relative_to(ROOT).as_posix() for p in PAGES_WITH_CODE]
)
def test_page_examples_run(page, monkeypatch):
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {"__name__": "__docs__"}
    for index, (code, announced) in enumerate(blocks(page)):
        output = io.StringIO()
        with contextlib.redirect_stdout(output):
            exec(compile(code, f"{page.name}, block {index + 1}", "exec"), namespace)
        if announced is not None:
            assert announced in output.getvalue(), (
                f"{page.name}, block {index + 1}: the text says it prints {announced!r}, "
                f"it printed {output.getvalue()!r}"
            )
    assert os.getcwd() == str(ROOT)


def console_blocks(page: Path) -> list[tuple[str, str]]:
    """The page's ``cartesian-lq`` commands, each with the output the page shows."""
    return [(match.group(1), match.group(2)) for match in CONSOLE.finditer(page.read_text())]


PAGES_WITH_COMMANDS = [page for page in PAGES if console_blocks(page)]


def test_the_inspect_output_is_among_the_commands():
    names = {page.relative_to(ROOT).as_posix() for page in PAGES_WITH_COMMANDS}
    assert "docs/getting-started/your-arm.md" in names, names


@pytest.mark.parametrize(
    "page", PAGES_WITH_COMMANDS, ids=[p.relative_to(ROOT).as_posix() for p in PAGES_WITH_COMMANDS]
)
def test_page_commands_print_what_the_page_shows(page, monkeypatch, capsys):
    from cartesian_lq.apps import cli

    monkeypatch.chdir(ROOT)
    for arguments, shown in console_blocks(page):
        capsys.readouterr()
        code = cli.main(shlex.split(arguments))
        printed = capsys.readouterr().out
        assert code == 0, f"{page.name}: cartesian-lq {arguments} exited with {code}"
        assert printed.rstrip("\n").splitlines() == shown.rstrip("\n").splitlines(), (
            f"{page.name}: cartesian-lq {arguments} printed\n{printed}\nthe page shows\n{shown}"
        )
