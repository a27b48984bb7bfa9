"""Pictures of a scene: Chromium found on the PATH, a page rendered headless to a PNG.

:func:`screenshot` renders an HTML page (e.g. :meth:`ArmViewer.export_html
<cartesian_lq.view.ArmViewer.export_html>`) with headless Chromium; :func:`snapshot`
draws an arm (and a run's paths) and renders it in one call.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import CartesianLQError
from .viewer import ArmViewer

if TYPE_CHECKING:
    from ..arm import Arm
    from ..simulation import SimulationResult

__all__ = [
    "BROWSER_NAMES",
    "CHROMIUM_FLAGS",
    "BrowserNotFoundError",
    "ScreenshotError",
    "find_browser",
    "screenshot",
    "snapshot",
]

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
"""Flags with which headless Chromium renders meshcat's WebGL scene on a machine
without a GPU (software rendering by SwiftShader)."""

BROWSER_NAMES = ("chromium", "chromium-browser")
"""Executables :func:`find_browser` looks for on the PATH, in this order."""


class BrowserNotFoundError(CartesianLQError, FileNotFoundError):
    """No Chromium executable was found on the PATH."""


class ScreenshotError(CartesianLQError, RuntimeError):
    """Chromium ran but did not write the screenshot."""


def find_browser() -> str | None:
    """Path of a Chromium executable on the PATH (see :data:`BROWSER_NAMES`), or None."""
    for name in BROWSER_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    html_path: str | Path,
    png_path: str | Path,
    *,
    window_size: tuple[int, int] = (1024, 768),
    virtual_time_budget_ms: int = 10000,
    browser: str | None = None,
    timeout: float = 180.0,
) -> Path:
    """Render an HTML page (e.g. from :meth:`ArmViewer.export_html`) to a PNG.

    Runs ``chromium`` with :data:`CHROMIUM_FLAGS`, a fresh profile directory,
    ``--window-size``, ``--virtual-time-budget`` and ``--screenshot``.

    Args:
        html_path: the page.
        png_path: the PNG written.
        window_size: (width, height) [px].
        virtual_time_budget_ms: page time granted before the capture [ms].
        browser: the executable; default :func:`find_browser`.
        timeout: wall-clock limit for Chromium [s].

    Returns:
        ``png_path``.

    Raises:
        BrowserNotFoundError: no browser given and none on the PATH.
        ScreenshotError: Chromium failed or wrote no PNG.
    """
    executable = browser or find_browser()
    if executable is None:
        raise BrowserNotFoundError(
            f"no Chromium on the PATH (looked for {', '.join(BROWSER_NAMES)}); "
            "on Debian: apt-get install chromium"
        )
    html_path = Path(html_path).resolve()
    png_path = Path(png_path).resolve()
    png_path.parent.mkdir(parents=True, exist_ok=True)
    if png_path.exists():
        png_path.unlink()
    width, height = (int(v) for v in window_size)
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        command = [
            executable,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={width},{height}",
            f"--virtual-time-budget={int(virtual_time_budget_ms)}",
            f"--screenshot={png_path}",
            html_path.as_uri(),
        ]
        try:
            completed = subprocess.run(
                command, capture_output=True, text=True, timeout=timeout, check=False
            )
        except subprocess.TimeoutExpired as error:
            raise ScreenshotError(f"Chromium did not finish in {timeout:g} s") from error
    if not png_path.is_file():
        raise ScreenshotError(
            f"Chromium (exit code {completed.returncode}) wrote no {png_path}; "
            f"stderr ends with:\n{completed.stderr[-2000:]}"
        )
    return png_path


def snapshot(
    arm: Arm,
    png_path: str | Path,
    *,
    q: object | None = None,
    result: SimulationResult | None = None,
    window_size: tuple[int, int] = (1024, 768),
    grid: bool = False,
    direction: Sequence[float] = (1.0, 0.9, 0.55),
    browser: str | None = None,
) -> Path:
    """A PNG of the arm in meshcat, rendered by headless Chromium (see :func:`screenshot`).

    Args:
        arm: the arm.
        png_path: the PNG written.
        q: configuration shown, shape (nq,) [rad]; default the last of ``result``, or the
            nominal one.
        result: a run whose reference (red) and traced tip path (blue) are drawn.
        window_size: (width, height) [px].
        grid: draw meshcat's ground grid.
        direction: from the arm towards the camera (see :meth:`ArmViewer.frame_camera`).
        browser: the Chromium executable; default :func:`find_browser`.

    Returns:
        ``png_path``.
    """
    if q is None:
        q = result.q[-1] if result is not None else arm.q_nominal
    with ArmViewer(arm) as viewer, tempfile.TemporaryDirectory(prefix="arm-scene-") as folder:
        viewer.show_grid(grid)
        viewer.display(q)
        points = None
        if result is not None:
            viewer.draw_result_paths(result)
            points = np.vstack((result.reference_position, result.tip_position))
        aspect = window_size[0] / window_size[1]
        viewer.frame_camera(q, direction=direction, points=points, aspect=aspect)
        html = viewer.export_html(Path(folder) / "scene.html")
        return screenshot(html, png_path, window_size=window_size, browser=browser)
