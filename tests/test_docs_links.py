"""The documentation builds, and every link inside the built site resolves.

The site is built with warnings as errors (as ``.ci/run`` does) into a temporary folder,
or read from ``$CARTESIAN_LQ_DOCS_HTML`` where ``.ci/run`` has built it already. Then, in
every page: each relative ``href`` and ``src`` names a file of the site (and an anchor of
that page where it has one), and each cross-reference written on a hand-written page
(``{class}`...```, ``{doc}`...```) resolved to a link. External links are not followed.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parent.parent


class _Page(HTMLParser):
    """The links, anchors and unlinked cross-references of one HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.anchors: set[str] = set()
        self.unlinked: list[str] = []
        self._open_links = 0
        self._xref: str | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = dict(attrs)
        if values.get("id"):
            self.anchors.add(values["id"])
        if tag == "a" and values.get("name"):
            self.anchors.add(values["name"])
        for key in ("href", "src"):
            if values.get(key) and tag in ("a", "img", "link", "script"):
                self.links.append(values[key])
        if tag == "a":
            self._open_links += 1
        classes = (values.get("class") or "").split()
        if tag in ("code", "span") and "xref" in classes and not self._open_links:
            self._xref = ""

    def handle_endtag(self, tag: str) -> None:
        if tag == "a":
            self._open_links -= 1
        if tag in ("code", "span") and self._xref is not None:
            self.unlinked.append(self._xref)
            self._xref = None

    def handle_data(self, data: str) -> None:
        if self._xref is not None:
            self._xref += data


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    built = os.environ.get("CARTESIAN_LQ_DOCS_HTML")
    if built:
        return Path(built)
    pytest.importorskip("sphinx")
    out = tmp_path_factory.mktemp("html")
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    completed = subprocess.run(
        [*command, str(ROOT / "docs"), str(out)], cwd=ROOT, capture_output=True, text=True
    )
    assert completed.returncode == 0, f"sphinx-build failed:\n{completed.stderr[-4000:]}"
    return out


def _pages(site: Path) -> dict[Path, _Page]:
    parsed = {}
    for path in site.rglob("*.html"):
        if "_static" in path.parts or "_sources" in path.parts:
            continue
        page = _Page()
        page.feed(path.read_text(encoding="utf-8"))
        parsed[path] = page
    return parsed


def test_every_internal_link_resolves(site):
    pages = _pages(site)
    assert (site / "index.html") in pages, f"no index.html in {site}"
    broken = []
    for path, page in pages.items():
        for link in page.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith(("mailto:", "javascript:")):
                continue
            target = (path.parent / unquote(parts.path)).resolve() if parts.path else path
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{path.relative_to(site)}: {link} (no such file)")
            elif parts.fragment and target.suffix == ".html":
                anchors = pages[target].anchors if target in pages else set()
                if unquote(parts.fragment) not in anchors:
                    broken.append(f"{path.relative_to(site)}: {link} (no such anchor)")
    assert not broken, "broken internal links:\n" + "\n".join(sorted(set(broken)))


def test_every_cross_reference_of_a_written_page_resolves(site):
    unresolved = []
    for path, page in _pages(site).items():
        relative = path.relative_to(site)
        if relative.parts[:2] == ("reference", "generated") or relative.parts[0] in (
            "genindex.html",
            "py-modindex.html",
            "search.html",
        ):
            continue  # the API pages: their docstrings also name numpy, pinocchio, ...
        unresolved += [f"{relative}: {name}" for name in page.unlinked]
    assert not unresolved, "cross-references that resolved to nothing:\n" + "\n".join(unresolved)


def test_every_relative_link_of_the_readme_resolves():
    text = (ROOT / "README.md").read_text()
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    relative = [t for t in targets if not urlsplit(t).scheme]
    assert relative, "the README links to no file of the repository"
    missing = [t for t in relative if not (ROOT / t).exists()]
    assert not missing, f"README links to files that do not exist: {missing}"
