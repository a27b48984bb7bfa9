"""3-D view of an arm in meshcat: configurations, animations, paths, frames, pictures.

This package is imported only on demand (``import cartesian_lq.view``): the rest of the
library runs without meshcat and without a display. Its modules, one job each:

* :mod:`~cartesian_lq.view.server`: a meshcat server of the viewer's own, whose output
  goes to a log file and which exits with the Python process that started it;
* :mod:`~cartesian_lq.view.meshes`: the arm's visual model, its ``package://`` URIs
  resolved as the loader resolves them (a missing mesh file is skipped with a
  :class:`~cartesian_lq.errors.MeshWarning`), and COLLADA files rewritten so that
  meshcat draws every material;
* :mod:`~cartesian_lq.view.viewer`: :class:`ArmViewer`, the arm in a scene, its paths,
  animations, camera and static HTML;
* :mod:`~cartesian_lq.view.screenshots`: Chromium found on the PATH and a page
  rendered to a PNG (:func:`screenshot`, :func:`snapshot`).

``python -m cartesian_lq.apps.view ARM PNG`` is the application that draws an arm
tracking its default circle.
"""

from .meshes import build_visual_model, split_dae_primitives
from .screenshots import (
    CHROMIUM_FLAGS,
    BrowserNotFoundError,
    ScreenshotError,
    find_browser,
    screenshot,
    snapshot,
)
from .server import MeshcatServer, ViewerConnectionError, start_server
from .viewer import ArmViewer

__all__ = [
    "CHROMIUM_FLAGS",
    "ArmViewer",
    "BrowserNotFoundError",
    "MeshcatServer",
    "ScreenshotError",
    "ViewerConnectionError",
    "build_visual_model",
    "find_browser",
    "screenshot",
    "snapshot",
    "split_dae_primitives",
    "start_server",
]
