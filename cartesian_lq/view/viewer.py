"""The viewer: an arm in a meshcat scene, its paths, animations, camera and static HTML.

:class:`ArmViewer` is Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` with
what it lacks for tracking studies:

* the visual model is built for the arm's reduced chain (:func:`build_visual_model`);
* a meshcat server of its own (:func:`~cartesian_lq.view.server.start_server`);
* :meth:`ArmViewer.animate` (blocking, paced by the wall clock at real time or
  scaled) and :meth:`ArmViewer.animate_frames` (non-blocking, recorded as a meshcat
  animation that the exported HTML replays);
* :meth:`ArmViewer.draw_path` for the reference and the traced tip path, given in the
  arm's base frame;
* small triads on the tip and, for redundant arms, on the extra coordinates' frames;
* :meth:`ArmViewer.set_camera` and :meth:`ArmViewer.frame_camera`, by setting the
  ``/Cameras/default`` nodes directly (meshcat 0.3.2 has no camera helpers that
  Pinocchio's wrapper could call);
* :meth:`ArmViewer.export_html`, a self-contained static HTML page of the scene.

Frames: the scene's frame is the model's world (the URDF root link); positions given
in the arm's base frame are placed with ``arm.base_in_world``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

from .._checks import as_array, positive_float
from ..errors import ShapeError
from .meshes import build_visual_model, split_dae_primitives
from .server import MeshcatServer, check_server, start_server

if TYPE_CHECKING:
    from ..arm import Arm
    from ..simulation import SimulationResult

__all__ = ["CAMERA_FOV_DEG", "REFERENCE_COLOR", "TIP_PATH_COLOR", "ArmViewer"]

CAMERA_FOV_DEG = 75.0
"""Vertical field of view of meshcat's default perspective camera [deg]."""

REFERENCE_COLOR = (0.85, 0.1, 0.1)
"""Default colour of the reference path (red)."""

TIP_PATH_COLOR = (0.1, 0.3, 0.9)
"""Default colour of the traced tip path (blue)."""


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
            check_server(zmq_url, timeout=5.0)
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
        """Place the arm at configuration q.

        Args:
            q: configuration, shape (nq,) [rad]; None keeps the current one.
        """
        if q is not None:
            q = self.arm.check_configuration(q)
        super().display(q)

    def jupyter_cell(self, height: int = 400) -> object:
        """An IPython HTML iframe of the live scene (the last expression of a cell).

        Args:
            height: height of the iframe [px].
        """
        return self.viewer.jupyter_cell(height=height)

    def show_grid(self, visible: bool = True) -> None:
        """Show or hide meshcat's ground grid.

        Headless software rendering drops the grid lines that cross the camera's near
        plane: screenshots look better without the grid.

        Args:
            visible: show (True) or hide (False) the grid.
        """
        self.viewer["/Grid"].set_property("visible", bool(visible))

    def loadMeshFromFile(self, geometry_object: pin.GeometryObject) -> object:
        """Pinocchio's mesh loader, with COLLADA files fixed by :func:`split_dae_primitives`.

        Args:
            geometry_object: the visual whose mesh file is loaded.
        """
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
        """Remove the path drawn under ``name``.

        Args:
            name: node name under ``<root>/paths``.
        """
        self.viewer[f"{self.viewerRootNodeName}/paths/{name}"].delete()

    def draw_result_paths(
        self,
        result: SimulationResult,
        *,
        reference_color: int | Sequence[float] = REFERENCE_COLOR,
        tip_color: int | Sequence[float] = TIP_PATH_COLOR,
    ) -> None:
        """Draw a run's reference path (``"reference"``) and traced tip path (``"tip"``).

        Args:
            result: the run (its ``reference_position`` and ``tip_position``, base frame).
            reference_color: colour of the reference path: 0xRRGGBB or (r, g, b) in [0, 1].
            tip_color: colour of the traced tip path: 0xRRGGBB or (r, g, b) in [0, 1].
        """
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

        Args:
            position: camera position in the scene (world) frame, shape (3,) [m].
            target: point the camera looks at, scene frame, shape (3,) [m].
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
        """Show or hide the arm's meshes and triads (paths stay).

        Args:
            visible: show (True) or hide (False) the arm.
        """
        self.viewer[self.viewerVisualGroupName].set_property("visible", bool(visible))
        self.viewer[self.viewerFramesGroupName].set_property("visible", bool(visible))

    def static_html(self) -> str:
        """The scene as one self-contained HTML page (about 1 MB plus the meshes)."""
        return self.viewer.static_html()

    def export_html(self, path: str | Path) -> Path:
        """Write :meth:`static_html` to ``path`` and return the path (do not commit it).

        Args:
            path: the HTML file written (its folder is created).
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.static_html(), encoding="utf-8")
        return path
