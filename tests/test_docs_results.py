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


def _made_up_first_run(first_wall: float, second_wall: float) -> dict:
    """A first_run.json of one case and one round, as bench_first_run.py writes it."""
    said = ["compiling the servo and plant kernels (first run only, about 60 s)..."]
    one = {"wall_s": first_wall, "cpu_s": 60.0, "stderr": said, "cache_ready_after_s": None}
    return {
        "command": "python benchmarks/bench_first_run.py --rounds 1 --json /tmp/x.json",
        "date": "2026-01-01T00:00:00+00:00",
        "machine": {"cpu": "Some CPU", "cores": 4},
        "pythonpath": "a checkout of commit 0123abc",
        "cases": {
            "paper": {
                "rounds": [{"first": one, "second": {**one, "stderr": []}}],
                "first_wall_s_median": first_wall,
                "first_cpu_s_median": 60.0,
                "first_cache_ready_after_s_median": None,
                "second_wall_s_median": second_wall,
                "second_cpu_s_median": 5.25,
                "second_cache_ready_after_s_median": None,
            }
        },
    }


def test_the_first_run_page_renders_its_json(generated):
    import results_pages  # the fixture put benchmarks/ on the path and imported it

    text = results_pages.first_run_markdown(
        _made_up_first_run(12.34, 1.26), before=_made_up_first_run(125.5, 9.3)
    )
    rows = [line for line in text.splitlines() if line.startswith("| `cartesian-lq paper` |")]
    assert rows == [
        "| `cartesian-lq paper` | 12.3 | 60.0 | – | 1.3 | 5.2 | `compiling the servo and plant "
        "kernels (first run only, about 60 s)...` |",
        "| `cartesian-lq paper` | 125.5 | 12.3 | 9.3 | 1.3 |",
    ], rows
    assert "- machine: Some CPU, 4 cores" in text
    assert "--json benchmarks/results/first_run.json" in text
    assert "0123abc" not in text  # the tree's commit stays in the JSON
    assert "## Before and after" not in results_pages.first_run_markdown(
        _made_up_first_run(12.34, 1.26)
    )
