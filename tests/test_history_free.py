"""No history in the code: issue and session numbers, commit hashes, machine loads, timings.

Code and docstrings say what and why, never when or by whom: such a number is true of one
commit on one machine and rots the day the code changes. Measured numbers live in
``benchmarks/results/*.json`` and the results pages generated from them, history in the
commit messages. Every line of ``cartesian_lq/`` is read; of the tests, the comments and
docstrings (their string literals are test data). ``.ci/run`` runs this file with the rest.
"""

from __future__ import annotations

import ast
import io
import itertools
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

PATTERNS = {
    "a commit hash": re.compile(
        # 7 to 40 hexadecimal digits with at least one letter and one digit: not a seed
        # (all digits), not a word (all letters), not a hex literal (0x...: no boundary)
        r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b"
    ),
    "an issue or session number": re.compile(r"\b(?:[Ii]ssues?|[Ss]essions?) #?[0-9]+"),
    "a machine load": re.compile(
        r"\b(?:machine|system|CPU|cpu) load\b|\bload(?: average)? (?:of )?~?[0-9]+(?:\.[0-9]+)?\b"
    ),
    "a measured timing": re.compile(
        # a time or an allocation someone measured once, after a tilde, "about" or
        # "measured", or followed by "measured" (the cases: the test below)
        r"(?:[~≈] ?|\babout |\bmeasured:? )[0-9]+(?:\.[0-9]+)?(?:-[0-9]+(?:\.[0-9]+)?)?"
        r" ?(?:µs|μs|us|ms|s|min|minutes|seconds|kB)\b"
        r"|\b[0-9]+(?:\.[0-9]+)? ?(?:µs|μs|us|ms|s|kB) measured\b"
    ),
}
"""What counts as history, each with the reason it is not something else."""


def _docstring_lines(tree: ast.AST) -> set[int]:
    """Line numbers covered by the docstrings of a module, its classes and functions."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                if isinstance(body[0].value.value, str):
                    end = body[0].end_lineno or body[0].lineno
                    lines.update(range(body[0].lineno, end + 1))
        # an attribute's docstring: a string statement right after an assignment
        for field in ("body", "orelse"):
            statements = getattr(node, field, None)
            if not isinstance(statements, list):
                continue
            for before, after in itertools.pairwise(statements):
                if (
                    isinstance(before, ast.Assign | ast.AnnAssign)
                    and isinstance(after, ast.Expr)
                    and isinstance(after.value, ast.Constant)
                    and isinstance(after.value.value, str)
                ):
                    lines.update(range(after.lineno, (after.end_lineno or after.lineno) + 1))
    return lines


def prose(path: Path) -> list[tuple[int, str]]:
    """The comments and docstrings of a Python file, as (line number, text) pairs."""
    source = path.read_text(encoding="utf-8")
    lines = source.splitlines()
    found = [
        (token.start[0], token.string)
        for token in tokenize.generate_tokens(io.StringIO(source).readline)
        if token.type == tokenize.COMMENT
    ]
    found += [(n, lines[n - 1]) for n in sorted(_docstring_lines(ast.parse(source)))]
    return found


def every_line(path: Path) -> list[tuple[int, str]]:
    """Every line of a file, as (line number, text) pairs."""
    return list(enumerate(path.read_text(encoding="utf-8").splitlines(), start=1))


def offences(lines: list[tuple[int, str]]) -> list[str]:
    """``line: what (the text)`` for every line that holds history.

    Args:
        lines: (line number, text) pairs.
    """
    found = []
    for number, text in lines:
        for what, pattern in PATTERNS.items():
            match = pattern.search(text)
            if match:
                found.append(f"{number}: {what} ({match.group(0)!r} in {text.strip()!r})")
    return found


LIBRARY = sorted((ROOT / "cartesian_lq").rglob("*.py"))
TESTS = sorted((ROOT / "tests").glob("*.py"))


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_library_holds_no_history(path):
    found = offences(every_line(path))
    assert not found, f"{path.relative_to(ROOT)}:\n" + "\n".join(found)


@pytest.mark.parametrize("path", TESTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_tests_comments_and_docstrings_hold_no_history(path):
    found = offences(prose(path))
    assert not found, f"{path.relative_to(ROOT)}:\n" + "\n".join(found)


@pytest.mark.parametrize(
    ("text", "what"),
    [
        ("# issue 11: masses needed", "an issue or session number"),
        ("found in session 4", "an issue or session number"),
        ('"Step time against 74dca25"', "a commit hash"),
        ("rerun on the quiet machine (load 0.3-1.3)", "a machine load"),
        ("# exact: ~13 ms per step", "a measured timing"),
        ("makes about 3.9 kB a step on the Panda", "a measured timing"),
        ("loads it (0.4 s measured)", "a measured timing"),
    ],
)
def test_each_kind_of_history_is_caught(text, what):
    assert [w for w, pattern in PATTERNS.items() if pattern.search(text)] == [what]


@pytest.mark.parametrize(
    "text",
    [
        "SEED = 20240611",  # a seed: digits only
        "color = 0x1f77b4",  # a hex literal
        "the defaced decade",  # words of hexadecimal letters
        "dt: control period [s], e.g. 1 ms",  # a parameter, not a measurement
        "the measured q, shape (nq,) [rad]",
        "load_arm(source)",
    ],
)
def test_ordinary_text_is_not_history(text):
    assert not [w for w, pattern in PATTERNS.items() if pattern.search(text)]
