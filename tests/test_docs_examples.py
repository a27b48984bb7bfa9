"""Every Python example of the documentation and of the README runs.

Each page's ```` ```python ```` blocks run in order in one namespace, from the repository's
root, as a reader would paste them. A block written as a ``{code-block} python`` directive
is shown but not run (it needs an extra, a robot or files of the reader's). Where the
text right after a block says what it prints (``prints `...```), the output must contain it.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted(
    path
    for path in [ROOT / "README.md", *(ROOT / "docs").rglob("*.md")]
    if "_build" not in path.parts and "generated" not in path.parts
)
BLOCK = re.compile(r"^```python\n(.*?)^```\n(?P<after>(?:.*\n){0,2})", re.M | re.S)
PRINTS = re.compile(r"prints `([^`]+)`")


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
