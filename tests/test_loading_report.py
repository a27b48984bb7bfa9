"""What ``cartesian-lq inspect`` reports (cartesian_lq.loading.report, catalog.inspect_description).

Each report is checked against the Arm that :func:`load_arm` builds from the same
description, and the command's exit code against the report's verdict.
"""

from __future__ import annotations

import json
from pathlib import Path

import description_fixtures as fixtures
import pytest

from cartesian_lq import load_arm
from cartesian_lq.apps import cli
from cartesian_lq.catalog import inspect_description

DESCRIPTIONS = Path(__file__).resolve().parent / "descriptions"
XACRO = DESCRIPTIONS / "acme_arm_description" / "urdf" / "acme_arm.urdf.xacro"
MJCF = DESCRIPTIONS / "acme7_mjcf" / "acme7.xml"


def test_the_report_holds_what_the_arm_holds() -> None:
    report = inspect_description(MJCF)
    arm = load_arm(MJCF)
    assert report.usable and report.reason == "", report.reason
    assert (report.base, report.tip, report.description_format) == (arm.base, arm.tip, "mjcf")
    assert report.tip_reason == arm.chain.tip_reason
    assert report.locked_joints == arm.locked_joints
    assert report.tool_joints == ("finger_joint1", "finger_joint2")
    assert [joint["name"] for joint in report.joints] == list(arm.joint_names)
    for index, joint in enumerate(report.joints):
        assert joint["lower"] == arm.lower_limits[index]
        assert joint["upper"] == arm.upper_limits[index]
        assert joint["effort"] == arm.effort_limits[index]
        assert joint["velocity"] is None  # MJCF gives no speed limit
        assert joint["rotor_inertia"] == arm.actuators.rotor_inertia[index]
        assert joint["damping"] == arm.damping[index]
    assert report.not_read == arm.chain.not_read
    assert json.loads(json.dumps(report.to_dict()))["joints"][0]["name"] == "joint1"


def test_missing_effort_limits_and_meshes_are_reported(tmp_path: Path) -> None:
    report = inspect_description(fixtures.effort_zero(tmp_path))
    assert report.usable
    assert any("fallback scale" in line for line in report.missing), report.missing
    assert all(joint["effort"] is None for joint in report.joints)
    assert {joint["effort_source"] for joint in report.joints} == {"none"}
    meshes = inspect_description(fixtures.missing_meshes(tmp_path))
    assert any("mesh file(s) not found" in line for line in meshes.missing), meshes.missing


def test_a_kinematic_only_arm_is_reported_unusable(tmp_path: Path) -> None:
    report = inspect_description(fixtures.no_inertials(tmp_path))
    assert not report.usable and "no dynamics" in report.reason, report.reason
    assert report.tip == "tool0" and len(report.joints) == 6
    assert any("no torque control" in line for line in report.missing), report.missing


def test_an_open_tip_lists_the_arms(tmp_path: Path) -> None:
    report = inspect_description(fixtures.two_arms(tmp_path))
    assert not report.usable and report.base == "", report
    assert report.candidates == (("left_tool0", 6), ("right_tool0", 6))
    assert "\n" not in report.reason


def test_inspect_prints_json_and_exits_by_the_verdict(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = cli.main(["inspect", str(MJCF), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, (code, out, err)
    assert json.loads(out)["tip"] == "attachment_site"
    code = cli.main(["inspect", str(fixtures.two_arms(tmp_path))])
    out, err = capsys.readouterr()
    assert code == 2 and "left_tool0 (6 arm joints)" in out, (code, out, err)
    assert "Traceback" not in out + err


def test_inspect_takes_the_xacro_flags(capsys: pytest.CaptureFixture[str]) -> None:
    arguments = ["inspect", str(XACRO), "--package-dir", str(DESCRIPTIONS), "--json"]
    code = cli.main([*arguments, "--xacro-arg", "gripper:=true", "--xacro-arg", "prefix:=r_"])
    out, err = capsys.readouterr()
    report = json.loads(out)
    assert code == 0, (code, out, err)
    assert (report["format"], report["tip"]) == ("xacro", "r_tool0")
    assert report["tool_joints"] == ["r_left_finger_joint", "r_right_finger_joint"]
    code = cli.main(["inspect", str(XACRO), "--package-dir", str(DESCRIPTIONS)])
    out, _ = capsys.readouterr()
    assert code == 0 and "base base_link, tip tool0" in out, out


def test_a_malformed_xacro_flag_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["inspect", str(XACRO), "--xacro-arg", "gripper=true"]) == 2
    assert "NAME:=VALUE" in capsys.readouterr().err


def test_track_takes_the_xacro_flags(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = cli.main(
        [
            "track",
            str(XACRO),
            "--package-dir",
            str(DESCRIPTIONS),
            "--xacro-arg",
            "gripper:=true",
            "--duration",
            "0.2",
            "--out",
            str(tmp_path),
        ]
    )
    out, err = capsys.readouterr()
    assert code == 0, (code, out, err)
    rows = {line.split()[0]: line.split(None, 1)[1] for line in out.splitlines()[:6]}
    assert (rows["base"], rows["tip"]) == ("base_link", "tool0"), rows
    assert "left_finger_joint" in rows["locked_joints"], rows
