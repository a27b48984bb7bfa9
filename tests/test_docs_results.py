"""The results pages are what their JSON generates (``benchmarks/results_pages.py``).

A page edited by hand, or a JSON rerun without regenerating the pages, fails here; the
fix is ``python benchmarks/results_pages.py``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT / "benchmarks"
PAGES = ROOT / "docs" / "results"


@pytest.fixture(scope="module")
def generated() -> dict[str, str]:
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import results_pages

        return results_pages.pages()
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_every_results_page_is_generated(generated):
    on_disk = {path.name for path in PAGES.glob("*.md")}
    assert on_disk == set(generated), (
        f"pages without a generator: {sorted(on_disk - set(generated))}; "
        f"generated pages missing: {sorted(set(generated) - on_disk)}"
    )


@pytest.mark.parametrize("name", sorted(p.name for p in PAGES.glob("*.md")))
def test_results_page_matches_its_json(generated, name):
    text = (PAGES / name).read_text()
    assert text == generated[name], (
        f"docs/results/{name} differs from what its JSON generates: "
        "run python benchmarks/results_pages.py"
    )


def test_every_source_says_command_machine_and_date(generated):
    for name, text in generated.items():
        sources = text.count("- source: `benchmarks/results/")
        assert name == "index.md" or sources >= 1, f"{name} names no source"
        for key in ("produced by", "machine", "when", "to regenerate"):
            assert text.count(f"- {key}: ") == sources, f"{name}: a source lacks '{key}'"


def test_pages_carry_no_load_average_and_no_commit(generated):
    for name, text in generated.items():
        lowered = text.lower()
        assert "load average" not in lowered, f"{name} mentions the machine's load"
        assert "load_average" not in lowered, f"{name} mentions the machine's load"
        hashes = re.findall(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b", text)
        assert not hashes, f"{name} carries commit-like hashes {hashes}"
