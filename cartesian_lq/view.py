"""3-D view of an arm in meshcat: configurations, animations, paths, frames, static HTML.

This module is imported only on demand (``import cartesian_lq.view``): the rest of the
library runs without meshcat and without a display. ``python -m cartesian_lq.view ARM
PNG`` runs the application :mod:`cartesian_lq.apps.view`.

:class:`ArmViewer` is Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` with
what it lacks for tracking studies:

* the visual model is built for the arm's reduced chain with ``package://`` URIs
  resolved as the loader resolves them; a missing mesh file is skipped with a
  :class:`~cartesian_lq.errors.MeshWarning` (the arm is drawn without it);
* a meshcat server of its own whose output goes to a log file (a server whose
  stdout/stderr pipe nobody reads blocks after many browser disconnects), and which
  exits with the Python process that started it;
* :meth:`ArmViewer.animate` (blocking, paced by the wall clock at real time or
  scaled) and :meth:`ArmViewer.animate_frames` (non-blocking, recorded as a meshcat
  animation that the exported HTML replays);
* :meth:`ArmViewer.draw_path` for the reference and the traced tip path, given in the
  arm's base frame;
* small triads on the tip and, for redundant arms, on the extra coordinates' frames;
* :meth:`ArmViewer.set_camera` and :meth:`ArmViewer.frame_camera`, by setting the
  ``/Cameras/default`` nodes directly (meshcat 0.3.2 has no camera helpers that
  Pinocchio's wrapper could call);
* :meth:`ArmViewer.export_html`, a self-contained static HTML page of the scene, and
  :func:`screenshot`, which renders such a page with headless Chromium.

Frames: the scene's frame is the model's world (the URDF root link); positions given
in the arm's base frame are placed with ``arm.base_in_world``.
"""

from __future__ import annotations

import atexit
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from copy import deepcopy
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import pinocchio as pin
import zmq
from lxml import etree
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

from ._checks import as_array, positive_float
from .errors import CartesianLQDeprecationWarning, CartesianLQError, MeshWarning, ShapeError
from .loading import resolve_package_uri

if TYPE_CHECKING:
    from .arm import Arm
    from .simulation import SimulationResult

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

CAMERA_FOV_DEG = 75.0
"""Vertical field of view of meshcat's default perspective camera [deg]."""

REFERENCE_COLOR = (0.85, 0.1, 0.1)
"""Default colour of the reference path (red)."""

TIP_PATH_COLOR = (0.1, 0.3, 0.9)
"""Default colour of the traced tip path (blue)."""


class ViewerConnectionError(CartesianLQError, ConnectionError):
    """No meshcat server answers at the given ``zmq_url``, or the server did not start."""


class BrowserNotFoundError(CartesianLQError, FileNotFoundError):
    """No Chromium executable was found on the PATH."""


class ScreenshotError(CartesianLQError, RuntimeError):
    """Chromium ran but did not write the screenshot."""


# --------------------------------------------------------------------------------------
# The meshcat server
# --------------------------------------------------------------------------------------

# Runs meshcat's server and exits when the process that started it is gone (even if
# that process was killed and could not run its atexit handlers).
_SERVER_SCRIPT = """
import os, sys, threading, time
parent = int(sys.argv[1])
def _watch_parent():
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(0)
threading.Thread(target=_watch_parent, daemon=True).start()
sys.argv = [sys.argv[0]]
from meshcat.servers.zmqserver import main
main()
"""


@dataclass
class MeshcatServer:
    """A meshcat server process started by :func:`start_server`.

    Attributes:
        process: the server process.
        zmq_url: where Python clients connect (``tcp://127.0.0.1:6000``...).
        web_url: the page a browser opens (``http://127.0.0.1:7000/static/``...).
        log_file: the file receiving the server's stdout and stderr.
    """

    process: subprocess.Popen
    zmq_url: str
    web_url: str
    log_file: Path

    @property
    def running(self) -> bool:
        """Whether the process is still alive."""
        return self.process.poll() is None

    def stop(self, timeout: float = 5.0) -> None:
        """Terminate the server process (kill it if it does not exit in ``timeout`` [s])."""
        if self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def start_server(log_file: str | Path | None = None, *, timeout: float = 30.0) -> MeshcatServer:
    """Start a local meshcat server whose output goes to ``log_file``.

    The server listens on the first free ZMQ port from 6000 and web port from 7000, and
    exits when this Python process exits.

    Args:
        log_file: file for the server's stdout and stderr; default a new temporary file.
        timeout: how long to wait for the server to report its URLs [s].

    Raises:
        ViewerConnectionError: the server exited or did not report its URLs in time.
    """
    timeout = positive_float("timeout", timeout)
    if log_file is None:
        handle, name = tempfile.mkstemp(prefix="meshcat-server-", suffix=".log")
        os.close(handle)
        log_path = Path(name)
    else:
        log_path = Path(log_file)
        log_path.parent.mkdir(parents=True, exist_ok=True)
    with log_path.open("wb") as log:
        process = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_SCRIPT, str(os.getpid())],
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    deadline = time.monotonic() + timeout
    urls: dict[str, str] = {}
    while time.monotonic() < deadline:
        for line in log_path.read_text(errors="replace").splitlines():
            key, sep, value = line.strip().partition("=")
            if sep and key in ("zmq_url", "web_url"):
                urls[key] = value
        if len(urls) == 2:
            server = MeshcatServer(process, urls["zmq_url"], urls["web_url"], log_path)
            atexit.register(server.stop)
            return server
        if process.poll() is not None:
            break
        time.sleep(0.05)
    if process.poll() is None:
        process.kill()
        process.wait()
    tail = log_path.read_text(errors="replace")[-2000:]
    raise ViewerConnectionError(
        f"the meshcat server did not report its URLs within {timeout:g} s "
        f"(exit code {process.poll()}); its log {log_path} ends with:\n{tail}"
    )


def _check_server(zmq_url: str, timeout: float) -> None:
    """Raise ViewerConnectionError unless a meshcat server answers at ``zmq_url``."""
    context: Any = zmq.Context.instance()
    socket = context.socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(1000 * timeout))
    try:
        socket.connect(zmq_url)
        socket.send(b"url")
        socket.recv()
    except zmq.ZMQError as error:
        raise ViewerConnectionError(
            f"no meshcat server answered at {zmq_url!r} within {timeout:g} s ({error}); "
            "start one with `meshcat-server` or pass zmq_url=None"
        ) from error
    finally:
        socket.close()


# --------------------------------------------------------------------------------------
# The visual model
# --------------------------------------------------------------------------------------


def _urdf_text(arm: Arm) -> str:
    xml = arm.urdf_xml
    return xml.decode("utf-8") if isinstance(xml, bytes) else str(xml)


def _resolve_mesh(uri: str, arm: Arm) -> Path | None:
    found = resolve_package_uri(uri, list(arm.package_dirs))
    if found is not None:
        return found.resolve()
    if "://" not in uri:
        relative = arm.urdf_path.parent / uri
        if relative.exists():
            return relative.resolve()
    return None


def build_visual_model(arm: Arm) -> pin.GeometryModel:
    """The visual GeometryModel of the arm's (reduced) Pinocchio model.

    Mesh URIs (``package://``, ``file://``, absolute, or relative to the URDF file) are
    resolved against ``arm.package_dirs``; a ``<visual>`` whose mesh file cannot be found
    is left out with a :class:`MeshWarning`. If Pinocchio still cannot read the meshes
    (a corrupt file), every mesh is left out with a warning and only primitive shapes
    are drawn. Never raises for a mesh problem.
    """
    root = ET.fromstring(_urdf_text(arm))
    missing: list[str] = []
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            uri = mesh.get("filename", "")
            path = _resolve_mesh(uri, arm)
            if path is None:
                missing.append(f"{link.get('name')}: {uri}")
                link.remove(visual)
            else:
                mesh.set("filename", str(path))
    if missing:
        warnings.warn(
            f"{arm.name}: {len(missing)} visual mesh file(s) not found, drawn without "
            f"them: {'; '.join(missing)} (searched {list(arm.package_dirs)})",
            MeshWarning,
            stacklevel=3,
        )
    text = ET.tostring(root, encoding="unicode")
    package_dirs = list(arm.package_dirs)
    try:
        return pin.buildGeomFromUrdfString(arm.model, text, pin.VISUAL, package_dirs=package_dirs)
    except (ValueError, RuntimeError) as error:
        for link in root.iter("link"):
            for visual in list(link.findall("visual")):
                if visual.find("geometry/mesh") is not None:
                    link.remove(visual)
        warnings.warn(
            f"{arm.name}: Pinocchio could not read the visual meshes ({error}); "
            "drawing primitive shapes only",
            MeshWarning,
            stacklevel=3,
        )
        text = ET.tostring(root, encoding="unicode")
        return pin.buildGeomFromUrdfString(arm.model, text, pin.VISUAL, package_dirs=package_dirs)


def _marked_frames(arm: Arm, frames: Sequence[str] | None) -> list[str]:
    """The tip, the origins and frames of the catalog's extra coordinates, and ``frames``."""
    names = [arm.tip]
    specs: Any = arm.metadata.get("extra", ()) or ()
    for spec in specs:
        if isinstance(spec, dict) or hasattr(spec, "get"):
            for key in ("origin", "frame"):
                value = spec.get(key)
                if isinstance(value, str):
                    names.append(value)
    names.extend(frames or ())
    unique: list[str] = []
    for name in names:
        arm.frame_id(name)  # raises FrameNotFoundError for an unknown name
        if name not in unique:
            unique.append(name)
    return unique


def _rgb_int(color: int | Sequence[float]) -> int:
    if isinstance(color, (int, np.integer)):
        return int(color)
    rgb = np.clip(np.asarray(color, dtype=float), 0.0, 1.0)
    if rgb.shape != (3,):
        raise ShapeError(f"a colour is 0xRRGGBB or (r, g, b) in [0, 1], got {color!r}")
    r, g, b = (round(255 * float(c)) for c in rgb)
    return (r << 16) + (g << 8) + b


_DAE_PRIMITIVES = (
    "triangles",
    "polylist",
    "polygons",
    "lines",
    "linestrips",
    "trifans",
    "tristrips",
)


def split_dae_primitives(text: str) -> str:
    """Rewrite a COLLADA document so that every ``<geometry>`` has one primitive group.

    meshcat 0.3.2's viewer merges the meshes of a DAE file into one geometry with one
    material group per mesh; a mesh with several primitive groups (one per material,
    e.g. example-robot-data's UR5) then loses the materials of all but one group and
    is partly not drawn. Each such geometry becomes one geometry per group (ids
    suffixed ``__part<k>``), instanced at the same nodes with the same materials.
    Documents without such geometries are returned unchanged.
    """
    try:
        root = etree.fromstring(text.encode("utf-8"))
    except etree.XMLSyntaxError:
        return text

    def local(element: etree._Element) -> str:
        return etree.QName(element).localname if isinstance(element.tag, str) else ""

    split: dict[str, list[str]] = {}
    for library in [e for e in root.iter() if local(e) == "library_geometries"]:
        for geometry in [g for g in library if local(g) == "geometry"]:
            mesh = next((c for c in geometry if local(c) == "mesh"), None)
            if mesh is None:
                continue
            count = sum(local(c) in _DAE_PRIMITIVES for c in mesh)
            if count < 2 or not geometry.get("id"):
                continue
            position = library.index(geometry)
            parts = []
            for k in range(count):
                part = deepcopy(geometry)
                part_mesh = next(c for c in part if local(c) == "mesh")
                groups = [c for c in part_mesh if local(c) in _DAE_PRIMITIVES]
                for index, group in enumerate(groups):
                    if index != k:
                        part_mesh.remove(group)
                ids = {e.get("id") for e in part.iter() if e.get("id")}
                suffix = f"__part{k}"
                for element in part.iter():
                    if element.get("id"):
                        element.set("id", element.get("id") + suffix)
                    reference = element.get("source")
                    if reference and reference.startswith("#") and reference[1:] in ids:
                        element.set("source", reference + suffix)
                library.insert(position + 1 + k, part)
                parts.append(part.get("id"))
            split[geometry.get("id")] = parts
            library.remove(geometry)
    if not split:
        return text
    for instance in [e for e in root.iter() if local(e) == "instance_geometry"]:
        part_ids = split.get(instance.get("url", "")[1:])
        if part_ids is None:
            continue
        parent = instance.getparent()
        position = parent.index(instance)
        for k, part_id in enumerate(part_ids):
            copy = deepcopy(instance)
            copy.set("url", "#" + part_id)
            parent.insert(position + 1 + k, copy)
        parent.remove(instance)
    return etree.tostring(root, xml_declaration=True, encoding="utf-8").decode("utf-8")


# --------------------------------------------------------------------------------------
# The viewer
# --------------------------------------------------------------------------------------


class ArmViewer(MeshcatVisualizer):
    """An :class:`~cartesian_lq.Arm` in a meshcat scene.

    Args:
        arm: the arm to draw (its model is not modified).
        zmq_url: a running meshcat server to connect to; default: start one with
            :func:`start_server` (stopped by :meth:`close` or at exit).
        open: open the scene in the default web browser.
        log_file: file for the output of the server started here (ignored with
            ``zmq_url``); default a temporary file, see :attr:`server`.
        frames: frames to mark with a triad besides the tip and the catalog's extra
            coordinate frames (e.g. ``link2_end``, ``mini_base``).
        root: name of the arm's node in the scene.

    Attributes:
        arm: the arm.
        server: the :class:`MeshcatServer` started here, or None.
        marked_frames: names of the frames drawn with a triad.
        triad_length: length of the triads' axes [m].
        camera: (position, target) of the camera in the scene frame, shapes (3,) [m].

    Raises:
        ViewerConnectionError: no server answers at ``zmq_url`` or none could start.
        FrameNotFoundError: a name in ``frames`` is not a frame of the arm.
    """

    def __init__(
        self,
        arm: Arm,
        *,
        zmq_url: str | None = None,
        open: bool = False,
        log_file: str | Path | None = None,
        frames: Sequence[str] | None = None,
        root: str = "arm",
    ) -> None:
        super().__init__(arm.model, None, build_visual_model(arm))
        self.arm = arm
        self.server: MeshcatServer | None = None
        if zmq_url is None:
            self.server = start_server(log_file)
            zmq_url = self.server.zmq_url
        else:
            _check_server(zmq_url, timeout=5.0)
        self.initViewer(viewer=meshcat.Visualizer(zmq_url=zmq_url), open=open)
        self.loadViewerModel(rootNodeName=root)
        self.marked_frames = _marked_frames(arm, frames)
        self._marked_ids = [arm.frame_id(name) for name in self.marked_frames]
        self.triad_length = 0.1 * self._arm_size(arm.q_nominal)
        self.displayFrames(True, frame_ids=self._marked_ids, axis_length=self.triad_length)
        self.display(arm.q_nominal)
        self.frame_camera()

    # ----------------------------------------------------------------- basics
    @property
    def url(self) -> str:
        """Address of the live scene for a browser."""
        return self.viewer.url()

    def close(self) -> None:
        """Stop the server started by this viewer (a server given by URL is left alone)."""
        if self.server is not None:
            self.server.stop()

    def __enter__(self) -> ArmViewer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def display(self, q: object | None = None) -> None:
        """Place the arm at configuration q, shape (nq,) [rad]; None keeps the current one."""
        if q is not None:
            q = self.arm.check_configuration(q)
        super().display(q)

    def jupyter_cell(self, height: int = 400) -> object:
        """An IPython HTML iframe of the live scene (the last expression of a cell)."""
        return self.viewer.jupyter_cell(height=height)

    def show_grid(self, visible: bool = True) -> None:
        """Show or hide meshcat's ground grid.

        Headless software rendering drops the grid lines that cross the camera's near
        plane: screenshots look better without the grid.
        """
        self.viewer["/Grid"].set_property("visible", bool(visible))

    def loadMeshFromFile(self, geometry_object: pin.GeometryObject) -> object:
        """Pinocchio's mesh loader, with COLLADA files fixed by :func:`split_dae_primitives`."""
        obj = super().loadMeshFromFile(geometry_object)
        if hasattr(obj, "dae_raw"):
            obj.dae_raw = split_dae_primitives(obj.dae_raw)
        return obj

    # ---------------------------------------------------------------- geometry
    def _scene_points(self, q: np.ndarray) -> np.ndarray:
        """Visual bounding-box corners and frame origins at q, in the scene, shape (n, 3) [m]."""
        data = self.arm.create_data()
        pin.framesForwardKinematics(self.model, data, q)
        points = [frame.translation for frame in data.oMf]
        visual_data = self.visual_model.createData()
        pin.updateGeometryPlacements(self.model, data, self.visual_model, visual_data)
        for index, visual in enumerate(self.visual_model.geometryObjects):
            try:
                visual.geometry.computeLocalAABB()
                box = visual.geometry.aabb_local
                low = np.asarray(box.min_) * visual.meshScale
                high = np.asarray(box.max_) * visual.meshScale
            except (AttributeError, RuntimeError):
                continue
            if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
                continue
            corners = np.array(
                [
                    [x, y, z]
                    for x in (low[0], high[0])
                    for y in (low[1], high[1])
                    for z in (low[2], high[2])
                ]
            )
            placement = visual_data.oMg[index]
            points.extend(corners @ placement.rotation.T + placement.translation)
        return np.array(points)

    def _arm_size(self, q: np.ndarray) -> float:
        points = self._scene_points(np.asarray(q, dtype=float))
        size = float(np.max(np.ptp(points, axis=0)))
        return size if size > 1e-6 else 1.0

    def _to_scene(self, points: np.ndarray) -> np.ndarray:
        """Base-frame points (K, 3) to scene (world) points (K, 3)."""
        placement = self.arm.base_in_world
        return points @ placement.rotation.T + placement.translation

    # ------------------------------------------------------------------- paths
    def draw_path(
        self,
        name: str,
        points: object,
        color: int | Sequence[float] = REFERENCE_COLOR,
        *,
        linewidth: float = 2.0,
    ) -> None:
        """Draw a polyline through ``points`` (replacing any path of the same name).

        Args:
            name: node name under ``<root>/paths``.
            points: positions in the arm's base frame, shape (K, 3) [m], K >= 2.
            color: 0xRRGGBB or (r, g, b) in [0, 1].
            linewidth: line width in pixels (WebGL renderers often draw 1 pixel).

        Raises:
            ShapeError, NonFiniteError: points not finite of shape (K, 3) with K >= 2.
        """
        array = np.asarray(points, dtype=float)
        if array.ndim != 2 or array.shape[1] != 3 or array.shape[0] < 2:
            raise ShapeError(f"points must have shape (K, 3) with K >= 2, got {array.shape}")
        array = as_array("points", array, array.shape)
        scene = self._to_scene(array).astype(np.float32)
        line = mg.Line(
            mg.PointsGeometry(position=scene.T),
            mg.LineBasicMaterial(color=_rgb_int(color), linewidth=float(linewidth)),
        )
        self.viewer[f"{self.viewerRootNodeName}/paths/{name}"].set_object(line)

    def delete_path(self, name: str) -> None:
        """Remove the path drawn under ``name``."""
        self.viewer[f"{self.viewerRootNodeName}/paths/{name}"].delete()

    def draw_result_paths(
        self,
        result: SimulationResult,
        *,
        reference_color: int | Sequence[float] = REFERENCE_COLOR,
        tip_color: int | Sequence[float] = TIP_PATH_COLOR,
    ) -> None:
        """Draw a run's reference path (``"reference"``) and traced tip path (``"tip"``)."""
        self.draw_path("reference", result.reference_position, reference_color)
        self.draw_path("tip", result.tip_position, tip_color)

    # -------------------------------------------------------------- animation
    def _check_result(self, result: SimulationResult) -> np.ndarray:
        q = np.asarray(result.q, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.arm.nq or q.shape[0] < 1:
            raise ShapeError(
                f"result.q must have shape (K, {self.arm.nq}) for {self.arm.name}, got {q.shape}"
            )
        return q

    @staticmethod
    def _frame_indices(t: np.ndarray, speed: float, fps: float) -> np.ndarray:
        """Sample index shown at each playback frame: sim time = speed * frame / fps."""
        t = np.asarray(t, dtype=float)
        duration = float(t[-1] - t[0])
        frames = max(1, math.floor(duration / speed * fps + 1e-9) + 1)
        times = t[0] + speed * np.arange(frames) / fps
        return np.clip(np.searchsorted(t, times - 1e-12), 0, len(t) - 1)

    def animate(self, result: SimulationResult, speed: float = 1.0, fps: float = 30.0) -> None:
        """Play a run in the live scene, blocking, paced by the wall clock.

        Args:
            result: the run (its ``q`` and ``t``).
            speed: simulated seconds per wall-clock second (1 real time, 0.25 slow
                motion), > 0.
            fps: display rate [1/s], > 0.
        """
        speed = positive_float("speed", speed)
        fps = positive_float("fps", fps)
        q = self._check_result(result)
        start = time.perf_counter()
        for frame, index in enumerate(self._frame_indices(result.t, speed, fps)):
            self.display(q[index])
            delay = start + frame / fps - time.perf_counter()
            if delay > 0:
                time.sleep(delay)

    def _node_transforms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Homogeneous transforms (4, 4) of every visual and marked frame node at q."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)
        transforms = {}
        for index, visual in enumerate(self.visual_model.geometryObjects):
            name = self.getViewerNodeName(visual, pin.GeometryType.VISUAL)
            T = self.visual_data.oMg[index].homogeneous
            transforms[name] = applyScalingOnHomegeneousTransform(T, visual.meshScale)
        for frame_id in self._marked_ids:
            name = f"{self.viewerFramesGroupName}/{self.model.frames[frame_id].name}"
            transforms[name] = self.data.oMf[frame_id].homogeneous
        return transforms

    def animate_frames(
        self,
        result: SimulationResult,
        speed: float = 1.0,
        fps: float = 30.0,
        *,
        play: bool = True,
        repetitions: int = 1,
    ) -> int:
        """Send a run to the scene as a meshcat animation, without blocking.

        The animation is part of the scene: browsers connected now or later play it
        (with a time slider) and :meth:`export_html` pages replay it.

        Args:
            result: the run (its ``q`` and ``t``).
            speed: simulated seconds per played second, > 0.
            fps: key frames per played second, > 0.
            play: start playing at once.
            repetitions: how many times to play it.

        Returns:
            The number of key frames.
        """
        speed = positive_float("speed", speed)
        fps = positive_float("fps", fps)
        q = self._check_result(result)
        animation = meshcat.animation.Animation(default_framerate=fps)
        indices = self._frame_indices(result.t, speed, fps)
        for frame, index in enumerate(indices):
            with animation.at_frame(self.viewer, frame) as frame_view:
                for name, T in self._node_transforms(q[index]).items():
                    frame_view[name].set_transform(T)
        self.viewer.set_animation(animation, play=play, repetitions=int(repetitions))
        self.display(q[indices[0]])
        return len(indices)

    # ----------------------------------------------------------------- camera
    def set_camera(self, position: object, target: object) -> None:
        """Place meshcat's default camera at ``position`` looking at ``target``.

        Both are in the scene (world) frame [m]. The camera controls of meshcat 0.3.2
        always aim at and orbit the origin of the page, whatever the transform of
        ``/Cameras/default``: so the scene (``/meshcat``, ``/Grid`` and ``/Axes``) is
        translated by ``-target`` and the camera placed at ``position - target``, in
        the coordinates of ``/Cameras/default/rotated`` (y up). Scene coordinates given
        to the viewer's methods are unaffected.
        """
        position = as_array("position", position, (3,))
        target = as_array("target", target, (3,))
        shift = mtf.translation_matrix(-target)
        for node in ("/meshcat", "/Grid", "/Axes"):
            self.viewer[node].set_transform(shift)
        self.viewer["/Cameras/default"].set_transform(np.eye(4))
        # "rotated" is turned by +90 deg about x (three.js is y-up): a scene offset
        # (x, y, z) is (x, z, -y) in its coordinates.
        offset = position - target
        local = [float(offset[0]), float(offset[2]), float(-offset[1])]
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", local)
        self.camera = (position, target)

    def frame_camera(
        self,
        q: object | None = None,
        *,
        direction: Sequence[float] = (1.0, 0.9, 0.55),
        points: object | None = None,
        margin: float = 1.1,
        aspect: float = 4.0 / 3.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Point the camera so the arm at q (and ``points``) fills the view.

        The target is the centre of the arm's extent seen from ``direction``; the
        distance is the smallest at which every visual's bounding box and every frame
        lies inside the perspective view, times ``margin``.

        Args:
            q: configuration, shape (nq,) [rad]; default the nominal one.
            direction: from the target towards the camera, in the scene frame (not
                vertical).
            points: extra positions to keep in view (a path), base frame, shape (K, 3) [m].
            margin: >= 1 leaves room around the arm.
            aspect: width / height of the page the scene is shown in.

        Returns:
            (position, target) of the camera in the scene frame, shapes (3,) [m].
        """
        q = self.arm.q_nominal if q is None else self.arm.check_configuration(q)
        cloud = self._scene_points(q)
        if points is not None:
            extra = np.asarray(points, dtype=float).reshape(-1, 3)
            cloud = np.vstack((cloud, self._to_scene(extra)))
        back = np.asarray(direction, dtype=float)
        back = back / np.linalg.norm(back)
        right = np.cross((0.0, 0.0, 1.0), back)
        right = right / np.linalg.norm(right)
        up = np.cross(back, right)
        # Centre the extent across the view, then back off until every point fits.
        lateral = cloud @ np.column_stack((right, up))
        centre = 0.5 * (lateral.min(axis=0) + lateral.max(axis=0))
        depth_centre = 0.5 * float(np.ptp(cloud @ back)) + float(np.min(cloud @ back))
        target = centre[0] * right + centre[1] * up + depth_centre * back
        tan_v = math.tan(math.radians(CAMERA_FOV_DEG) / 2.0)
        tan_h = tan_v * aspect

        def fit(target: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
            relative = cloud - target
            depth = relative @ back
            across, upward = relative @ right, relative @ up
            needed = np.maximum(np.abs(across) / tan_h, np.abs(upward) / tan_v) + depth
            distance = margin * max(float(np.max(needed)), 1e-3)
            along = np.maximum(distance - depth, 1e-6)
            return distance, across / along, upward / along

        for _ in range(10):  # perspective: re-centre the projected extent, then refit
            distance, x, y = fit(target)
            target = target + 0.5 * distance * (
                (x.max() + x.min()) * right + (y.max() + y.min()) * up
            )
        distance, _, _ = fit(target)
        position = target + distance * back
        self.set_camera(position, target)
        return position, target

    # ------------------------------------------------------------------- export
    def set_robot_visible(self, visible: bool) -> None:
        """Show or hide the arm's meshes and triads (paths stay)."""
        self.viewer[self.viewerVisualGroupName].set_property("visible", bool(visible))
        self.viewer[self.viewerFramesGroupName].set_property("visible", bool(visible))

    def static_html(self) -> str:
        """The scene as one self-contained HTML page (about 1 MB plus the meshes)."""
        return self.viewer.static_html()

    def export_html(self, path: str | Path) -> Path:
        """Write :meth:`static_html` to ``path`` and return the path (do not commit it)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.static_html(), encoding="utf-8")
        return path


# --------------------------------------------------------------------------------------
# Screenshots with headless Chromium
# --------------------------------------------------------------------------------------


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


def __getattr__(name: str) -> object:
    """``main``, moved to :mod:`cartesian_lq.apps.view`, with a DeprecationWarning."""
    if name == "main":
        warnings.warn(
            "cartesian_lq.view.main has moved to cartesian_lq.apps.view.main (the alias goes in "
            "the next release); `python -m cartesian_lq.view` keeps working",
            CartesianLQDeprecationWarning,
            stacklevel=2,
        )
        from .apps.view import main

        return main
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


if __name__ == "__main__":  # ``python -m cartesian_lq.view``: the application's command
    from cartesian_lq.apps.view import main

    raise SystemExit(main())
