"""Every parameter of every public function, method and class is documented in its docstring.

After python-control's discipline (``control/tests/docstrings_test.py``): the signature is
read with :mod:`inspect` and each of its parameters must have an entry in the Google-style
``Args:`` section of the docstring (for a class: of the class docstring, which documents
the constructor; a dataclass may document its fields under ``Attributes:``; a protocol, a
class with :class:`typing.Protocol` among its bases, is never constructed and has only its
methods checked). An entry may name several parameters (``q, v: ...``); ``*args`` and
``**options`` are named with or without their stars. Public means: a module of
``cartesian_lq`` with no component starting with an underscore, the names in its
``__all__`` (without one: its names that do not start with an underscore) that it defines
itself (a name it re-exports is checked where it is defined), and their methods whose names
do not start with an underscore.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re
import typing
import warnings

import pytest

import cartesian_lq

SECTION = re.compile(
    r"^(Args|Arguments|Attributes|Returns|Yields|Raises|Notes?|Examples?|See Also|Warns"
    r"|Warnings?|References|Todo):\s*$"
)
"""A Google-style section header, alone on its line."""

ENTRY = re.compile(
    r"^(\*{0,2}[A-Za-z_][A-Za-z0-9_]*(?:\s*,\s*\*{0,2}[A-Za-z_][A-Za-z0-9_]*)*)\s*(?:\([^)]*\))?\s*:"
)
"""An entry of a section: one or more names, an optional type in parentheses, a colon."""


def public_modules() -> list[str]:
    """Every module of the package whose dotted name has no private component."""
    names = ["cartesian_lq"]
    for info in pkgutil.walk_packages(cartesian_lq.__path__, "cartesian_lq."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return sorted(names)


def documented(docstring: str | None, sections: tuple[str, ...]) -> set[str]:
    """The names that the given sections of a Google-style docstring document.

    Args:
        docstring: the docstring (None: nothing documented).
        sections: the section headers to read (``"Args"``, ``"Attributes"``).
    """
    names: set[str] = set()
    lines = inspect.cleandoc(docstring or "").splitlines()
    reading = False
    indent: int | None = None
    for line in lines:
        header = SECTION.match(line.strip()) if not line.startswith(" ") else None
        if header:
            reading = header.group(1) in sections
            indent = None
            continue
        if not reading or not line.strip():
            continue
        depth = len(line) - len(line.lstrip())
        if depth == 0:
            reading = False
            continue
        if indent is None:
            indent = depth
        if depth == indent:
            entry = ENTRY.match(line.strip())
            if entry:
                names.update(name.strip().lstrip("*") for name in entry.group(1).split(","))
    return names


def parameters(function: object) -> list[str]:
    """The parameters of a callable's signature, without ``self`` and ``cls``.

    Args:
        function: a function, method or class.
    """
    try:
        signature = inspect.signature(function)  # type: ignore[arg-type]
    except (TypeError, ValueError):  # a builtin without a signature
        return []
    return [name for name in signature.parameters if name not in ("self", "cls")]


def _own(module: object, value: object) -> bool:
    return getattr(value, "__module__", None) == module.__name__  # type: ignore[attr-defined]


def public_callables() -> list[tuple[str, object, tuple[str, ...]]]:
    """``(qualified name, callable, docstring sections to read)`` of everything public."""
    found = []
    for module_name in public_modules():
        with warnings.catch_warnings():  # what a module warns on import is not its API
            warnings.simplefilter("ignore")
            module = importlib.import_module(module_name)
        names = getattr(module, "__all__", None)
        if names is None:  # no __all__: every name without an underscore
            names = [name for name in vars(module) if not name.startswith("_")]
        for name in names:
            value = getattr(module, name)
            if not _own(module, value):
                continue
            qualified = f"{module_name}.{name}"
            if inspect.isclass(value):
                if issubclass(value, BaseException):
                    continue  # an exception takes its message
                sections = ("Args", "Attributes") if dataclasses.is_dataclass(value) else ("Args",)
                constructed = "__init__" in value.__dict__ or dataclasses.is_dataclass(value)
                if constructed and typing.Protocol not in value.__bases__:
                    found.append((qualified, value, sections))
                for attribute, member in value.__dict__.items():
                    if attribute.startswith("_"):
                        continue
                    if isinstance(member, staticmethod | classmethod):
                        member = member.__func__
                    if inspect.isfunction(member):
                        found.append((f"{qualified}.{attribute}", member, ("Args",)))
            elif inspect.isfunction(value):
                found.append((qualified, value, ("Args",)))
    return found


CALLABLES = public_callables()


def test_the_walk_sees_the_public_api():
    names = {name for name, _, _ in CALLABLES}
    for expected in (
        "cartesian_lq.catalog.load_arm",
        "cartesian_lq.controller.cartesian.CartesianLQController",
        "cartesian_lq.simulation.simulate",
        "cartesian_lq.simulation.Controller.step_reference",
        "cartesian_lq.view.screenshots.screenshot",
    ):
        assert expected in names, f"{expected} not walked"
    assert "cartesian_lq.simulation.Controller" not in names, "a protocol has no constructor"


def test_the_reader_reads_google_style_entries():
    doc = """Summary.

    Args:
        q, v: measured state.
        dt (float): period [s].
        **options: further keywords.
            Continued: not an entry.

    Returns:
        value: not a parameter.
    """
    assert documented(doc, ("Args",)) == {"q", "v", "dt", "options"}


@pytest.mark.parametrize(
    ("name", "function", "sections"), CALLABLES, ids=[name for name, _, _ in CALLABLES]
)
def test_every_parameter_is_documented(name, function, sections):
    names = parameters(function)
    if not names:
        return
    missing = [p for p in names if p not in documented(function.__doc__, sections)]
    assert not missing, (
        f"{name}{inspect.signature(function)}: {missing} not documented under "
        f"{' or '.join(s + ':' for s in sections)} in its docstring"
    )
