"""xacro and MJCF descriptions, and telling the formats apart (cartesian_lq.loading).

The xacro fixture (``tests/descriptions/acme_arm_description``, vendor style: a macro
file, YAML parameters, an optional gripper package by ``$(find)``) expands to the
generic arm of :mod:`description_fixtures`; it is checked against that URDF. The MJCF
fixture (``tests/descriptions/acme7_mjcf/acme7.xml``, Menagerie style: default
classes, armature, damping, frictionloss, servo actuators, a tendon and an equality
coupling the fingers, mesh files absent) is checked against MuJoCo compiling the same
file.
"""

from __future__ import annotations

import re
import shutil
import warnings
from pathlib import Path

import description_fixtures as fixtures
import numpy as np
import pytest
from conftest import assert_one_line

from cartesian_lq import errors, load_arm
from cartesian_lq.loading import description_format

SEED = 20261223
DESCRIPTIONS = Path(__file__).resolve().parent / "descriptions"
XACRO = DESCRIPTIONS / "acme_arm_description" / "urdf" / "acme_arm.urdf.xacro"
MJCF = DESCRIPTIONS / "acme7_mjcf" / "acme7.xml"
SAME_MODEL_RTOL = 1e-12
"""xacro against the URDF it stands for: the same numbers, up to printing."""
MUJOCO_RTOL = 1e-9
"""Pinocchio's model of an MJCF against MuJoCo's of the same file (relative)."""
PLANT_AGREEMENT_RTOL = 0.10
PLANT_AGREEMENT_ATOL_MM = 1e-3
"""The MuJoCo plant's max tip error within 10 % + 1 µm of the own plant's (as for URDF arms)."""


def quiet_load(source: object, **options: object):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", errors.MeshWarning)
        return load_arm(source, **options)


# ------------------------------------------------------------------------ formats
def test_the_format_is_told_by_the_content(tmp_path: Path) -> None:
    assert description_format(XACRO) == "xacro"
    assert description_format(MJCF) == "mjcf"
    disguised = tmp_path / "acme7.urdf"  # an MJCF under a URDF's name
    shutil.copy(MJCF, disguised)
    assert description_format(disguised) == "mjcf"
    assert quiet_load(disguised).nv == 7
    urdf = fixtures.spatial_arm(tmp_path)
    assert description_format(urdf) == "urdf"
    # An exported URDF that keeps the xacro namespace declaration uses no xacro.
    from cartesian_lq.loading import example_robot_data_dir

    panda = example_robot_data_dir() / "robots" / "panda_description" / "urdf" / "panda.urdf"
    assert b"xmlns:xacro" in panda.read_bytes()
    assert description_format(panda) == "urdf"


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("<sdf version='1.7'><model name='m'/></sdf>", "<sdf>"),
        ("name: not xml\n", "not XML"),
        ("", "not XML"),
    ],
    ids=["sdf", "yaml", "empty"],
)
def test_a_file_that_is_no_description_is_one_line(tmp_path: Path, text: str, named: str) -> None:
    path = tmp_path / "arm.description"
    path.write_text(text)
    with pytest.raises(errors.DescriptionFormatError) as info:
        load_arm(path)
    assert_one_line(info.value, named, "arm.description")
    assert isinstance(info.value, ValueError)


# ------------------------------------------------------------------------- xacro
def test_xacro_expands_to_the_arm_it_stands_for(tmp_path: Path) -> None:
    arm = quiet_load(XACRO, package_dirs=[DESCRIPTIONS])
    reference = load_arm(fixtures.spatial_arm(tmp_path))
    assert (arm.name, arm.chain.description_format) == ("acme_arm", "xacro")
    assert (arm.base, arm.tip, arm.joint_names) == ("base_link", "tool0", fixtures.JOINT_NAMES)
    np.testing.assert_array_equal(arm.lower_limits, reference.lower_limits)
    np.testing.assert_array_equal(arm.effort_limits, reference.effort_limits)
    rng = np.random.default_rng(SEED)
    for _ in range(5):
        q = arm.random_configuration(rng)
        np.testing.assert_allclose(
            arm.mass_matrix(q), reference.mass_matrix(q), rtol=SAME_MODEL_RTOL, atol=1e-15
        )
        np.testing.assert_allclose(arm.gravity(q), reference.gravity(q), rtol=SAME_MODEL_RTOL)
        np.testing.assert_allclose(
            arm.frame_placement(q).homogeneous,
            reference.frame_placement(q).homogeneous,
            rtol=0,
            atol=1e-14,
        )


def test_xacro_arguments_and_included_packages(tmp_path: Path) -> None:
    arm = quiet_load(
        XACRO, package_dirs=[DESCRIPTIONS], xacro_args={"gripper": "true", "prefix": "r_"}
    )
    assert (arm.base, arm.tip) == ("r_base_link", "r_tool0"), arm
    assert arm.chain.tool_joints == ("r_left_finger_joint", "r_right_finger_joint")
    plain = quiet_load(XACRO, package_dirs=[DESCRIPTIONS], xacro_args={"prefix": "r_"})
    q = arm.random_configuration(np.random.default_rng(SEED))
    # The gripper's 0.6 kg hang on the last link: gravity differs, the kinematics not.
    assert np.abs(arm.gravity(q) - plain.gravity(q)).max() > 0.1
    np.testing.assert_allclose(arm.frame_position(q), plain.frame_position(q), atol=1e-14)


@pytest.mark.parametrize("variable", ["ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"])
def test_packages_are_found_through_the_ros_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, variable: str
) -> None:
    if variable == "ROS_PACKAGE_PATH":
        folder = DESCRIPTIONS
    else:  # an install prefix: packages under share/
        folder = tmp_path / "install"
        shutil.copytree(DESCRIPTIONS, folder / "share")
    monkeypatch.setenv(variable, str(folder))
    assert quiet_load(XACRO).nv == 6


def test_a_missing_package_is_one_line_naming_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    with pytest.raises(errors.PackageNotFoundError) as info:
        load_arm(XACRO)
    assert_one_line(info.value, "'acme_arm_description'", "package_dirs=", "--package-dir")
    assert info.value.package == "acme_arm_description"
    assert isinstance(info.value, FileNotFoundError)


def test_an_unknown_xacro_argument_is_one_line_listing_the_declared() -> None:
    with pytest.raises(errors.XacroError) as info:
        load_arm(XACRO, package_dirs=[DESCRIPTIONS], xacro_args={"ur_type": "ur5e"})
    assert_one_line(info.value, "'ur_type'", "arm_type, gripper, prefix")


def test_an_argument_without_value_is_one_line_naming_it(tmp_path: Path) -> None:
    path = tmp_path / "needs.urdf.xacro"
    path.write_text(
        '<robot name="needs" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<link name="$(arg base_name)"/></robot>'
    )
    with pytest.raises(errors.XacroError) as info:
        load_arm(path)
    assert_one_line(info.value, "'base_name'", "--xacro-arg base_name:=VALUE")


def test_xacro_arguments_for_a_plain_urdf_are_refused(tmp_path: Path) -> None:
    with pytest.raises(errors.XacroError, match="plain URDF"):
        load_arm(fixtures.spatial_arm(tmp_path), xacro_args={"a": 1})


# -------------------------------------------------------------------------- MJCF
def _mujoco_model(path: Path):
    """MuJoCo's model of the MJCF file, its mesh geoms and assets taken out by the test."""
    import mujoco
    from lxml import etree

    root = etree.parse(str(path)).getroot()
    for asset in root.findall("asset"):
        root.remove(asset)
    for geom in list(root.iter("geom")):
        if geom.get("mesh"):
            geom.getparent().remove(geom)
    return mujoco, mujoco.MjModel.from_xml_string(etree.tostring(root, encoding="unicode"))


def test_mjcf_reads_the_chain_and_the_drive() -> None:
    arm = load_arm(MJCF)
    chain = arm.chain
    assert (arm.base, arm.tip, chain.description_format) == ("link0", "attachment_site", "mjcf")
    assert arm.joint_names == tuple(f"joint{i}" for i in range(1, 8))
    assert chain.tool_joints == ("finger_joint1", "finger_joint2")
    np.testing.assert_array_equal(arm.actuators.rotor_inertia, [0.1] * 4 + [0.03] * 3)
    np.testing.assert_array_equal(arm.damping, [1.0] * 4 + [0.4] * 3)
    np.testing.assert_array_equal(arm.effort_limits, [87.0] * 4 + [12.0] * 3)
    assert chain.effort_limit_sources[4] == "motor ctrlrange x gear", chain.effort_limit_sources
    np.testing.assert_array_equal(arm.lower_limits[3:4], [-3.07])
    assert any("frictionloss" in note for note in chain.not_read), chain.not_read
    assert np.all(np.asarray(arm.model.armature) == 0.0)  # J_a counted once, in the actuators


def test_mjcf_agrees_with_mujoco_compiling_the_same_file() -> None:
    mujoco, model = _mujoco_model(MJCF)
    data = mujoco.MjData(model)
    arm = load_arm(MJCF)
    dofs = [model.joint(name).dofadr[0] for name in arm.joint_names]
    qpos = [model.joint(name).qposadr[0] for name in arm.joint_names]
    site = model.site("attachment_site").id
    rng = np.random.default_rng(SEED)
    for _ in range(6):
        q = arm.random_configuration(rng)
        data.qpos[:] = 0.0
        data.qpos[qpos] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        expected_M = full[np.ix_(dofs, dofs)]
        M = arm.mass_matrix(q) + np.diag(arm.actuators.rotor_inertia)
        scale = np.abs(expected_M).max()
        assert np.abs(M - expected_M).max() <= MUJOCO_RTOL * scale, np.abs(M - expected_M).max()
        g = data.qfrc_bias[dofs]
        assert np.abs(arm.gravity(q) - g).max() <= MUJOCO_RTOL * np.abs(g).max()
        placement = arm.frame_placement(q)
        np.testing.assert_allclose(placement.translation, data.site_xpos[site], atol=MUJOCO_RTOL)
        np.testing.assert_allclose(
            placement.rotation, data.site_xmat[site].reshape(3, 3), atol=MUJOCO_RTOL
        )


def test_mjcf_tracks_in_both_plants_alike() -> None:
    from cartesian_lq.apps.track import run_track
    from cartesian_lq.mujoco_plant import MujocoPlant
    from cartesian_lq.simulation import simulate

    own = run_track(MJCF, dt=1e-3, duration=1.0)
    own_mm = own.summary["max_position_error_mm"]
    assert own.summary["all_finite"] and own_mm < 0.5, own.summary
    result = simulate(
        own.arm,
        own.controller.with_weights(),
        own.reference,
        own.q0,
        duration=1.0,
        plant=MujocoPlant(own.arm),
    )
    other_mm = result.metrics(axes="xyz")["max_position_error_mm"]
    assert abs(other_mm - own_mm) <= PLANT_AGREEMENT_RTOL * own_mm + PLANT_AGREEMENT_ATOL_MM, (
        own_mm,
        other_mm,
    )


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = MJCF.read_text()
    assert old in text, old
    start, end = text.index("<keyframe>"), text.index("</keyframe>") + len("</keyframe>")
    text = text[:start] + text[end:]  # the home key has the fixture's joints
    path = tmp_path / "edited.xml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "named"),
    [
        (
            '<joint name="joint4" axis="0 0 1" range="-3.07 -0.07"/>',
            '<joint name="joint4" type="ball"/>',
            "'joint4'",
        ),
        (
            '<body name="link0" childclass="acme7">',
            '<body name="link0" childclass="acme7"><freejoint name="float"/>',
            "free",
        ),
    ],
    ids=["ball", "free"],
)
def test_a_joint_of_several_coordinates_on_the_chain_is_one_line(
    tmp_path: Path, old: str, new: str, named: str
) -> None:
    path = _edited(tmp_path, old, new)
    with pytest.raises(errors.ChainError) as info:
        load_arm(path, base="universe", tip="attachment_site")
    assert_one_line(info.value, named, "serial arm")


def test_arm_joints_coupled_by_an_equality_are_one_line(tmp_path: Path) -> None:
    path = _edited(tmp_path, "<equality>", '<equality><joint joint1="joint2" joint2="joint3"/>')
    with pytest.raises(errors.CoupledJointsError) as info:
        load_arm(path)
    assert_one_line(info.value, "joint2", "joint3", "equality constraint or a tendon")


def test_arm_joints_coupled_by_a_tendon_are_one_line(tmp_path: Path) -> None:
    path = _edited(
        tmp_path,
        "<tendon>",
        '<tendon><fixed name="wrist"><joint joint="joint6" coef="1"/>'
        '<joint joint="joint7" coef="1"/></fixed>',
    )
    with pytest.raises(errors.CoupledJointsError) as info:
        load_arm(path)
    assert_one_line(info.value, "joint6", "joint7")


CONVERSION_RTOL = 1e-5
"""MuJoCo writes the MJCF it converts with six significant digits (a quaternion's
0.707107), so its Panda agrees with the URDF's to about 2e-6 relative, not to rounding."""


def mujoco_conversion(urdf: Path, target: Path) -> Path:
    """MuJoCo's own conversion of a URDF to MJCF (visuals dropped, inertias as written)."""
    import mujoco
    from lxml import etree

    root = etree.parse(str(urdf)).getroot()
    for link in root.findall("link"):
        for element in link.findall("visual") + link.findall("collision"):
            link.remove(element)
    options = {"balanceinertia": "false", "inertiafromgeom": "false", "fusestatic": "false"}
    etree.SubElement(etree.SubElement(root, "mujoco"), "compiler", discardvisual="true", **options)
    model = mujoco.MjModel.from_xml_string(etree.tostring(root, encoding="unicode"))
    mujoco.mj_saveLastXML(str(target), model)
    return target


NOT_CONVERTED = {
    "tiago": "inertia must have positive eigenvalues",
    "tiago_dual_left": "inertia must have positive eigenvalues",
    "tiago_dual_right": "inertia must have positive eigenvalues",
    "pr2_left": "A + B >= C",
    "pr2_right": "A + B >= C",
    "icub_left": "inertia must have positive eigenvalues",
    "icub_right": "inertia must have positive eigenvalues",
    "romeo_left": "mjMINVAL",
    "romeo_right": "mjMINVAL",
    "anymal_kinova": "inertia must have positive eigenvalues",
    "b1_z1": "inertia must have positive eigenvalues",
    "human_left": "mjMINVAL",
    "human_right": "mjMINVAL",
}
"""Example-robot-data arms whose URDF MuJoCo's compiler refuses as written (unphysical
inertia tensors, massless moving bodies), with its reason."""


def test_mujocos_conversion_of_every_example_robot_data_arm_loads_as_its_urdf(
    tmp_path: Path,
) -> None:
    """A second, independent source for the MJCF reader: each table arm's URDF, converted
    by MuJoCo, loads from the same base to the same tip with the same joints, M(q), g(q)
    and tip placement as the URDF (within the six digits MuJoCo writes)."""
    from cartesian_lq.apps import example_robot_data

    rng = np.random.default_rng(SEED)
    for entry in example_robot_data.entries():
        target = tmp_path / f"{entry.name}.xml"
        if entry.name in NOT_CONVERTED:
            with pytest.raises(ValueError, match=re.escape(NOT_CONVERTED[entry.name])):
                mujoco_conversion(entry.urdf_path(), target)
            continue
        expected = quiet_load(
            entry.urdf_path(),
            base=entry.base,
            tip=entry.tip,
            locked_joints=dict(entry.locked_joints) or None,
        )
        arm = load_arm(
            mujoco_conversion(entry.urdf_path(), target),
            base=entry.base,
            tip=entry.tip,
            locked_joints=dict(entry.locked_joints) or None,
        )
        assert arm.joint_names == expected.joint_names, entry.name
        q = expected.random_configuration(rng)
        M = expected.mass_matrix(q)
        error_M = np.abs(arm.mass_matrix(q) - M).max() / np.abs(M).max()
        g = expected.gravity(q)
        error_g = np.abs(arm.gravity(q) - g).max() / max(np.abs(g).max(), 1.0)
        difference = arm.frame_placement(q).homogeneous - expected.frame_placement(q).homogeneous
        assert max(error_M, error_g, np.abs(difference).max()) <= CONVERSION_RTOL, (
            entry.name,
            error_M,
            error_g,
            np.abs(difference).max(),
        )


def test_mujocos_conversion_of_a_urdf_loads_as_the_urdf(tmp_path: Path) -> None:
    """The Panda converted by MuJoCo: the tip rule and the drive read as from the URDF."""
    from cartesian_lq.loading import example_robot_data_dir

    urdf = example_robot_data_dir() / "robots" / "panda_description" / "urdf" / "panda.urdf"
    converted = mujoco_conversion(urdf, tmp_path / "panda.xml")
    expected = quiet_load(urdf)
    arm = load_arm(converted)
    assert (arm.base, arm.tip, arm.joint_names) == (
        expected.base,
        expected.tip,
        expected.joint_names,
    )
    np.testing.assert_allclose(arm.damping, expected.damping, rtol=CONVERSION_RTOL)
    np.testing.assert_allclose(arm.effort_limits, expected.effort_limits, rtol=CONVERSION_RTOL)
    rng = np.random.default_rng(SEED)
    for _ in range(5):
        q = expected.random_configuration(rng)
        M = expected.mass_matrix(q)
        assert np.abs(arm.mass_matrix(q) - M).max() <= CONVERSION_RTOL * np.abs(M).max()
        g = expected.gravity(q)
        assert np.abs(arm.gravity(q) - g).max() <= CONVERSION_RTOL * np.abs(g).max()
        difference = arm.frame_placement(q).homogeneous - expected.frame_placement(q).homogeneous
        assert np.abs(difference).max() <= CONVERSION_RTOL


def test_the_loading_benchmark_writes_its_report(tmp_path: Path) -> None:
    import json
    import sys

    benchmarks = Path(__file__).resolve().parent.parent / "benchmarks"
    sys.path.insert(0, str(benchmarks))
    try:
        import bench_loading
    finally:
        sys.path.remove(str(benchmarks))
    target = tmp_path / "loading.json"
    assert bench_loading.main(["--rounds", "1", "--json", str(target)]) == 0
    report = json.loads(target.read_text())
    assert {"command", "date", "machine", "rows"} <= report.keys()
    assert report["machine"]["cpu"] and report["machine"]["cores"]
    assert set(report["rows"]) == {"urdf", "xacro", "mjcf"}
    for name, row in report["rows"].items():
        assert (row["format"], row["tip"], row["nv"]) == (name, "panda_hand_tcp", 7), row


def test_missing_meshes_give_one_warning_at_the_callers_line(tmp_path: Path) -> None:
    for source, listed in (
        (MJCF, "MJCF"),
        (fixtures.missing_meshes(tmp_path), "URDF"),
    ):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            load_arm(source)
        meshes = [w for w in caught if issubclass(w.category, errors.MeshWarning)]
        assert len(meshes) == 1, [str(w.message) for w in caught]
        assert meshes[0].filename == __file__, meshes[0].filename
        message = str(meshes[0].message)
        assert message.startswith(listed) and "the dynamics need none" in message, message
        if listed == "MJCF":
            assert "3 mesh file(s) not found (link0.obj, link1.obj, hand.obj)" in message


def test_load_chain_names_an_mjcf_or_xacro_it_is_given(tmp_path: Path) -> None:
    from cartesian_lq.loading import load_chain

    for path, kind in ((MJCF, "an MJCF"), (XACRO, "a xacro")):
        with pytest.raises(errors.DescriptionFormatError) as info:
            load_chain(path)
        assert_one_line(info.value, kind, "load_arm")


def test_a_urdf_element_without_its_name_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "nameless.urdf"
    path.write_text('<robot name="r"><link name="a"/><link/></robot>')
    with pytest.raises(errors.URDFError) as info:
        load_arm(path)
    assert_one_line(info.value, "required attribute 'name'")


def test_a_free_joint_above_the_arm_is_locked_from_the_default_base(tmp_path: Path) -> None:
    """A floating robot (a free joint on the root body): the default base is the body on
    the free joint, which is locked; the arm and its MuJoCo plant are the fixed arm's."""
    from cartesian_lq.mujoco_plant import MujocoPlant

    floating = _edited(
        tmp_path,
        '<body name="link0" childclass="acme7">',
        '<body name="link0" childclass="acme7"><freejoint name="float"/>',
    )
    arm, fixed = quiet_load(floating), quiet_load(MJCF)
    assert (arm.base, arm.tip, arm.joint_names) == (fixed.base, fixed.tip, fixed.joint_names)
    q = fixed.random_configuration(np.random.default_rng(SEED))
    np.testing.assert_allclose(arm.mass_matrix(q), fixed.mass_matrix(q), rtol=1e-14, atol=1e-15)
    assert MujocoPlant(arm).model.nv == arm.nv
