"""Helpers the test files share: cached arms, error-message checks, URDFs written to a folder.

Test files import the plain functions (``from conftest import cached_arm``: pytest puts
this folder on ``sys.path`` and registers this module as ``conftest``, so every file sees
one cache); the fixtures below need no import.

The run's policy on skips: where ``CI`` is set (``.ci/run`` sets ``CI=true``), a test
skipped because an optional module of the dev extra (mujoco, the notebook tools) is
missing fails instead, since the dev extra
installs it there (:func:`require_optional`).

At collection, every test gets the tier markers that ``tests/tiers.py`` declares for it.
"""

from __future__ import annotations

import functools
import importlib
import os
from pathlib import Path
from types import ModuleType

import pytest

from cartesian_lq import Arm, CartesianLQController, load_arm
from cartesian_lq.apps.settings import limits_from_options, model_from_options, scheme_from_options

# --------------------------------------------------------------------------- arms
PANDA_FROM_LINK2 = {"base": "panda_link2", "locked_joints": (("panda_joint1", 0.7),)}
"""The Panda cut at link 2 (joint 1 locked, joint 2 the first joint), for a base away from
the world; ``cached_arm("panda", **PANDA_FROM_LINK2)``."""


@functools.cache
def cached_arm(
    source: str,
    *,
    base: str | None = None,
    tip: str | None = None,
    locked_joints: tuple[tuple[str, float], ...] = (),
) -> Arm:
    """``load_arm(source, ...)`` once per session (arms are not modified by the tests).

    Args:
        source: catalog name or URDF path.
        base: base link, default the description's root.
        tip: tip frame, default the loader's choice.
        locked_joints: ``(joint name, value [rad or m])`` pairs (a tuple: the cache key).
    """
    return load_arm(source, base=base, tip=tip, locked_joints=dict(locked_joints) or None)


@pytest.fixture(scope="session")
def four_link() -> Arm:
    """The paper's four-link planar arm."""
    return cached_arm("four_link_planar")


@pytest.fixture(scope="session")
def ur5() -> Arm:
    """The UR5 of the catalog."""
    return cached_arm("ur5")


@pytest.fixture(scope="session")
def panda() -> Arm:
    """The Panda of the catalog."""
    return cached_arm("panda")


# ------------------------------------------------------------------- controllers
FLAT_SCHEME_KEYWORDS = ("iterations", "costate", "horizon", "preview_terminal")
"""The Riccati scheme's settings as flat keywords (the command line's flags)."""
FLAT_MODEL_KEYWORDS = ("acceleration", "acceleration_time", "acceleration_estimate")
"""The accelerating model's settings as flat keywords (the command line's flags)."""


def typed_options(options: dict[str, object]) -> dict[str, object]:
    """Controller options with the flat spellings of the scheme, model and limits typed.

    The tests name settings the short way (``riccati="warm", iterations=3``,
    ``feedforward="moving"``, ``limits="all", limit_barrier=0``); this makes them the
    typed settings (``riccati=Warm(3)``, ``model=Moving()``, ``limits=Limits("all", 0)``)
    with the library's own conversion (:mod:`cartesian_lq.apps.settings`). Options
    without those keywords are returned as given (an invalid ``riccati`` still reaches
    the controller, whose error a test may assert).
    """
    options = dict(options)
    flat = {name: options.pop(name) for name in FLAT_SCHEME_KEYWORDS if name in options}
    riccati = options.get("riccati", "warm")
    if flat and isinstance(riccati, str):
        options["riccati"] = scheme_from_options(riccati, **flat)  # type: ignore[arg-type]
    else:
        options.update(flat)
    model = {name: options.pop(name) for name in FLAT_MODEL_KEYWORDS if name in options}
    if "feedforward" in options or model:
        scheme = options.get("riccati", "warm")
        if isinstance(scheme, str):
            scheme = scheme_from_options(scheme)
        options["model"] = model_from_options(
            options.pop("feedforward", None),  # type: ignore[arg-type]
            scheme,  # type: ignore[arg-type]
            **model,  # type: ignore[arg-type]
        )
    if "limit_barrier" in options:
        options["limits"] = limits_from_options(
            options.get("limits", "torque"),  # type: ignore[arg-type]
            options.pop("limit_barrier"),  # type: ignore[arg-type]
        )
    return options


def lq_controller(arm: Arm, **options: object) -> CartesianLQController:
    """``CartesianLQController(arm, **options)`` with the scheme typed (:func:`typed_options`)."""
    return CartesianLQController(arm, **typed_options(options))  # type: ignore[arg-type]


# ----------------------------------------------------------------- error messages
def assert_names(error: BaseException, *names: str, one_line: bool = False) -> str:
    """Assert that the error's message names each of ``names``; returns the message.

    Args:
        error: the exception (``info.value`` of ``pytest.raises``).
        names: strings the message must contain.
        one_line: also assert that the message is a single line.
    """
    message = str(error)
    if one_line:
        assert "\n" not in message, f"message spans several lines: {message!r}"
    missing = [name for name in names if name not in message]
    assert not missing, f"{missing} not named in: {message}"
    return message


def assert_one_line(error: BaseException, *names: str) -> str:
    """:func:`assert_names` with ``one_line=True``."""
    return assert_names(error, *names, one_line=True)


# ------------------------------------------------------------------- URDF folders
def write_urdf_text(folder: Path, name: str, text: str) -> Path:
    """Write ``text`` to ``folder / name`` (``.urdf`` added without a suffix); the path."""
    path = Path(folder) / (name if Path(name).suffix else f"{name}.urdf")
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def urdf_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One temporary folder per test module for generated descriptions."""
    return tmp_path_factory.mktemp("urdf")


# ------------------------------------------------------------- optional extras
def in_ci() -> bool:
    """Whether this run is the project's CI (``CI`` set to anything but empty/0/false)."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def require_optional(name: str) -> ModuleType:
    """Import an optional third-party module, or skip where it is missing.

    In CI (:func:`in_ci`) a missing module of the dev extra (mujoco, the notebook tools)
    fails the run instead: the dev extra installs them there, so a skip would hide a
    broken install. Works at module level and inside a test.
    """
    try:
        return importlib.import_module(name)
    except ImportError as error:
        if in_ci():
            pytest.fail(
                f"{name} is not importable in CI ({error}); the dev extra installs it",
                pytrace=False,
            )
        pytest.skip(f"{name} (optional) is not installed: {error}", allow_module_level=True)


def require_mujoco() -> ModuleType:
    """``require_optional("mujoco")``."""
    return require_optional("mujoco")


# ------------------------------------------------------------------ test tiers
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark every collected test with its tiers, as ``tests/tiers.py`` declares them.

    Args:
        config: pytest's configuration.
        items: the collected tests, marked in place.
    """
    import tiers

    root = Path(str(config.rootpath))
    seen: set[str] = set()
    for item in items:
        nodeid = Path(item.path).relative_to(root).as_posix() + "::" + item.name
        function = nodeid.partition("[")[0]
        for marker in tiers.markers_of(nodeid, first_case=function not in seen):
            item.add_marker(getattr(pytest.mark, marker))
        seen.add(function)
