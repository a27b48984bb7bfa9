"""The meshcat view: every catalog arm drawn, paths, animations, static HTML, a real browser."""

from __future__ import annotations

import base64
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from cartesian_lq import MeshWarning, catalog_names, load_arm
from cartesian_lq.errors import ShapeError
from cartesian_lq.simulation import SimulationResult
from cartesian_lq.view import ArmViewer, find_browser, screenshot, split_dae_primitives

#: A screenshot "shows the robot" when at least this fraction of its pixels differ
#: (by more than PIXEL_TOLERANCE in some RGB channel) from the same scene with the
#: robot hidden. Measured for ur5 at q_nominal, 1024x768, camera from frame_camera():
#: about 11 % of the pixels; a blank or background-only page gives 0 %.
MIN_ROBOT_FRACTION = 0.03
PIXEL_TOLERANCE = 24  # of 255


def test_the_core_does_not_import_meshcat():
    code = (
        "import sys, cartesian_lq; "
        "print('meshcat' in sys.modules, 'cartesian_lq.view' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"], out.stdout


@pytest.fixture(scope="module")
def arms():
    return {name: load_arm(name) for name in catalog_names()}


@pytest.fixture
def viewer_factory(tmp_path):
    viewers = []

    def make(arm, **kwargs):
        viewer = ArmViewer(arm, log_file=tmp_path / f"meshcat-{len(viewers)}.log", **kwargs)
        viewers.append(viewer)
        return viewer

    yield make
    for viewer in viewers:
        viewer.close()


def _fake_result(arm, steps: int = 40, dt: float = 0.05) -> SimulationResult:
    """A result whose joints move sinusoidally around q_nominal (no simulation needed)."""
    t = dt * np.arange(steps)
    q = arm.q_nominal + 0.2 * np.sin(2 * np.pi * 0.5 * t)[:, None] * np.ones(arm.nq)
    tip = np.array([arm.frame_position(qk) for qk in q])
    K, nv = steps, arm.nv
    return SimulationResult(
        t=t,
        q=q,
        v=np.zeros((K, nv)),
        command=np.zeros((K, nv)),
        saturated=np.zeros((K, nv), dtype=bool),
        tip_position=tip,
        tip_rotation=np.tile(np.eye(3), (K, 1, 1)),
        reference_position=tip + 0.01,
        reference_velocity=np.zeros((K, 3)),
        reference_rotation=None,
        coordinates=None,
        coordinate_error=None,
        chart=np.array(["zyz"] * K),
        step_time=np.zeros(K),
        dt=dt,
    )


@pytest.mark.parametrize("name", catalog_names())
def test_every_catalog_arm_is_drawn_with_its_meshes(name, arms, viewer_factory, tmp_path):
    arm = arms[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)  # every mesh resolves
        viewer = viewer_factory(arm)
    assert viewer.visual_model.ngeoms > 0
    assert viewer.server is not None and viewer.server.running
    assert viewer.url.startswith("http://")
    assert arm.tip in viewer.marked_frames
    viewer.display(arm.q_nominal)
    result = _fake_result(arm)
    viewer.draw_result_paths(result)
    frames = viewer.animate_frames(result, speed=1.0, fps=20)
    assert frames == 40, f"{frames} key frames for 1.95 s at 20 fps, expected 40"
    html = viewer.export_html(tmp_path / f"{name}.html")
    text = html.read_text()
    assert html.stat().st_size > 100_000  # the viewer's JavaScript is inlined
    assert "set_animation" in text or "animations" in text
    log = viewer.server.log_file.read_text()
    assert "zmq_url=" in log


def test_redundant_arms_mark_their_extra_frames(arms, viewer_factory):
    assert "link2_end" in viewer_factory(arms["four_link_planar"]).marked_frames
    assert "mini_base" in viewer_factory(arms["macro_mini_spatial"]).marked_frames


def test_meshes_are_in_the_scene_frame(arms, viewer_factory):
    arm = arms["ur5"]
    viewer = viewer_factory(arm)
    viewer.display(arm.q_nominal)
    tip_id = arm.tip_frame_id
    tip_world = viewer.data.oMf[tip_id].translation
    expected = arm.base_in_world.act(arm.frame_position(arm.q_nominal))
    np.testing.assert_allclose(tip_world, expected, atol=1e-12)


def test_bad_inputs_are_rejected(arms, viewer_factory):
    viewer = viewer_factory(arms["four_link_planar"])
    with pytest.raises(ShapeError, match=r"\(K, 3\)"):
        viewer.draw_path("bad", np.zeros((5, 2)))
    with pytest.raises(ShapeError):
        viewer.display(np.zeros(3))
    with pytest.raises(ShapeError, match=r"result\.q"):
        viewer.animate_frames(_fake_result(arms["ur5"]))


def test_realtime_animation_is_paced_by_the_clock(arms, viewer_factory):
    import time

    arm = arms["four_link_planar"]
    viewer = viewer_factory(arm)
    result = _fake_result(arm, steps=11, dt=0.05)  # 0.5 s of motion
    start = time.perf_counter()
    viewer.animate(result, speed=2.0, fps=20)  # 0.25 s at twice real time
    elapsed = time.perf_counter() - start
    assert 0.2 <= elapsed < 2.0, f"played 0.5 s at speed 2 in {elapsed:.3f} s, expected ~0.25 s"


def test_missing_mesh_warns_and_arm_still_loads(tmp_path, viewer_factory):
    urdf = tmp_path / "broken.urdf"
    urdf.write_text(
        """<robot name="broken">
  <link name="base"><visual><geometry><mesh filename="package://nowhere/base.stl"/>
  </geometry></visual></link>
  <link name="arm">
    <inertial><mass value="1"/><origin xyz="0 0 0.25"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.25"/><geometry><box size="0.05 0.05 0.5"/></geometry></visual>
    <visual><geometry><mesh filename="meshes/missing.dae"/></geometry></visual>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="3"/></joint>
</robot>"""
    )
    arm = load_arm(urdf)  # control needs no mesh
    assert arm.nv == 1
    with pytest.warns(MeshWarning, match=r"2 visual mesh file\(s\) not found") as record:
        viewer = viewer_factory(arm)
    assert "nowhere/base.stl" in str(record[0].message)
    assert viewer.visual_model.ngeoms == 1  # the box is still drawn
    viewer.display(arm.q_nominal)
    assert viewer.export_html(tmp_path / "broken.html").is_file()


def test_split_dae_primitives_gives_one_group_per_geometry():
    dae = """<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
 <library_geometries><geometry id="g"><mesh>
  <source id="g-pos"/><vertices id="g-v"><input semantic="POSITION" source="#g-pos"/></vertices>
  <triangles material="a"><input semantic="VERTEX" source="#g-v" offset="0"/></triangles>
  <triangles material="b"><input semantic="VERTEX" source="#g-v" offset="0"/></triangles>
 </mesh></geometry></library_geometries>
 <library_visual_scenes><visual_scene id="s"><node id="n">
  <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
</COLLADA>"""
    out = split_dae_primitives(dae)
    assert out.count("<triangles") == 2
    assert 'id="g__part0"' in out and 'id="g__part1"' in out
    assert 'url="#g__part0"' in out and 'url="#g__part1"' in out
    assert 'source="#g-pos__part1"' in out and 'source="#g-v__part0"' in out
    single = dae.replace('<triangles material="b">', "<lines>").replace(
        "</triangles>\n </mesh>", "</lines>\n </mesh>"
    )
    assert split_dae_primitives("<not xml") == "<not xml"
    assert split_dae_primitives(single).count("__part") > 0  # triangles + lines: 2 groups


# ------------------------------------------------------------------ the browser test


def _robot_pixels(shown: Path, hidden: Path) -> float:
    """Fraction of pixels that differ between the two screenshots."""
    from matplotlib import image

    a = (image.imread(shown)[..., :3] * 255).astype(int)
    b = (image.imread(hidden)[..., :3] * 255).astype(int)
    assert a.shape == b.shape == (768, 1024, 3), f"screenshot shapes {a.shape}, {b.shape}"
    differs = np.abs(a - b).max(axis=2) > PIXEL_TOLERANCE
    return float(differs.mean())


@pytest.mark.skipif(
    find_browser() is None,
    reason="no Chromium on the PATH (chromium or chromium-browser): "
    "`apt-get install chromium` to run the browser test",
)
def test_browser_screenshot_shows_the_robot(arms, viewer_factory, tmp_path):
    arm = arms["ur5"]
    viewer = viewer_factory(arm)
    viewer.display(arm.q_nominal)
    result = _fake_result(arm)
    viewer.draw_path("tip", result.tip_position, (0.1, 0.3, 0.9))
    viewer.frame_camera(arm.q_nominal, points=result.tip_position)
    shown_html = viewer.export_html(tmp_path / "shown.html")
    viewer.set_robot_visible(False)
    hidden_html = viewer.export_html(tmp_path / "hidden.html")

    shown = screenshot(shown_html, tmp_path / "shown.png")
    hidden = screenshot(hidden_html, tmp_path / "hidden.png")
    fraction = _robot_pixels(shown, hidden)
    assert fraction >= MIN_ROBOT_FRACTION, (
        f"only {100 * fraction:.2f} % of the pixels show the robot "
        f"(need >= {100 * MIN_ROBOT_FRACTION:.0f} %); see {shown} and {hidden}"
    )
    # The hidden scene is not blank either: the page did render (background, axes).
    from matplotlib import image

    background = image.imread(hidden)[..., :3]
    assert background.std() > 0.01, "the page rendered a uniform image"


def _scene_commands(html: str) -> list[dict]:
    """The meshcat commands a static page replays on load (base64 msgpack, in order)."""
    import umsgpack  # meshcat's own msgpack

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def _quaternion_matrix(xyzw) -> np.ndarray:
    x, y, z, w = xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _moving_result(arm):
    """2 s of shoulder motion (0 to 1.2 rad) at 20 Hz, the rest held at q_nominal."""
    result = _fake_result(arm, steps=41, dt=0.05)
    result.q[:] = arm.q_nominal + np.outer(np.linspace(0.0, 1.2, 41), np.eye(arm.nq)[0])
    return result


def test_exported_html_holds_the_animation_s_frames(arms, viewer_factory, tmp_path):
    """The page's recorded key frames, read from the HTML: no browser, no clock.

    Every animated node has one key per played frame (30 fps over the run's 2 s), the
    first key at the run's first pose and the last at its last pose (within 1e-12 m,
    1e-9 of rotation), and the animation is set to play once on load.
    """
    arm = arms["ur5"]
    result = _moving_result(arm)
    viewer = viewer_factory(arm)
    frames = viewer.animate_frames(result, fps=30.0)
    commands = _scene_commands(viewer.export_html(tmp_path / "anim.html").read_text())
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert animation["options"] == {"play": True, "repetitions": 1}, animation["options"]
    assert frames == round(result.t[-1] * 30.0) + 1, frames
    tracks = {}
    for entry in animation["animations"]:
        assert entry["clip"]["fps"] == 30.0, entry["clip"]
        tracks[entry["path"]] = {track["name"]: track["keys"] for track in entry["clip"]["tracks"]}
    expected = {
        index: {f"/meshcat/{name.lstrip('/')}": T for name, T in viewer._node_transforms(q).items()}
        for index, q in ((0, result.q[0]), (-1, result.q[-1]))
    }
    assert set(tracks) == set(expected[0]), sorted(set(tracks) ^ set(expected[0]))
    moved = 0
    for path, keys in tracks.items():
        positions, quaternions = keys[".position"], keys[".quaternion"]
        assert [k["time"] for k in positions] == list(range(frames)), path
        for index in (0, -1):
            T = expected[index][path]
            rotation = T[:3, :3] / np.linalg.norm(T[:3, :3], axis=0)
            np.testing.assert_allclose(positions[index]["value"], T[:3, 3], atol=1e-12)
            found = _quaternion_matrix(quaternions[index]["value"])
            np.testing.assert_allclose(found, rotation, atol=1e-9, err_msg=f"{path} [{index}]")
        moved += not np.allclose(positions[0]["value"], positions[-1]["value"], atol=1e-3)
    assert moved >= 4, f"only {moved} nodes move between the first and the last key frame"


@pytest.mark.skipif(find_browser() is None, reason="no Chromium on the PATH (see above)")
def test_exported_animation_page_shows_its_first_pose_before_playing(
    arms, viewer_factory, tmp_path
):
    """One pixel check that no clock decides: the page with the animation paused.

    (What the page plays is checked from its recorded frames above; a screenshot of the
    played page depended on how fast the machine ran the 10 s of virtual time.)
    """
    arm = arms["ur5"]
    result = _moving_result(arm)
    viewer = viewer_factory(arm)
    viewer.show_grid(False)
    viewer.display(result.q[0])
    first = screenshot(viewer.export_html(tmp_path / "first.html"), tmp_path / "first.png")
    viewer.display(result.q[-1])
    last = screenshot(viewer.export_html(tmp_path / "last.html"), tmp_path / "last.png")
    viewer.animate_frames(result, play=False)  # static pose back at q[0], paused
    paused = screenshot(viewer.export_html(tmp_path / "anim.html"), tmp_path / "anim.png")
    from_first, from_last = _robot_pixels(paused, first), _robot_pixels(paused, last)
    assert from_first < 0.005 < MIN_ROBOT_FRACTION < from_last, (
        f"the paused page differs from the first pose in {100 * from_first:.2f} % and from "
        f"the last in {100 * from_last:.2f} % of the pixels"
    )
