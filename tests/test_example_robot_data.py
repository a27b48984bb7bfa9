"""Every serial arm of example-robot-data, run and compared.

The arms and their runs: :mod:`cartesian_lq.apps.example_robot_data`.

For each arm of :data:`cartesian_lq.apps.example_robot_data.ARMS`, loaded by URDF path with its own
damping, the default ``run_track`` circle at dt = 1 ms for 2 s:

* in the library's plant: finite, never saturated, max position error below 0.5 mm;
* in the MuJoCo plant (its default integrator), the same controller, reference and
  start: finite, and its max position error within 10 % + 1 µm of the own plant's.

An arm that cannot pass yet is marked ``xfail(strict=True)`` with the measured failure
and its cause, so that the mark fails (and must be removed) when the fix lands. The own
run of each arm is made once and shared by both tests.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from cartesian_lq.apps import example_robot_data
from cartesian_lq.loading import example_robot_data_dir

MAX_POSITION_ERROR_MM = 0.5

XFAIL_OWN: dict[str, str] = {}
"""Arms whose own-plant run fails today, with the measured failure and its cause."""

XFAIL_MUJOCO: dict[str, str] = {}
"""Arms whose MuJoCo run cannot agree today, with the measured failure and its cause."""


def _params(xfails: dict[str, str]) -> list:
    return [
        pytest.param(
            arm,
            id=arm.name,
            marks=[pytest.mark.xfail(strict=True, reason=xfails[arm.name])]
            if arm.name in xfails
            else [],
        )
        for arm in example_robot_data.entries()
    ]


@functools.cache
def own_run(name: str) -> example_robot_data.ArmRun:
    """The default run of one arm in the own plant (made once per test session)."""
    return example_robot_data.run(name)


# ----------------------------------------------------------------- the table itself


def test_table_declares_each_arm_once_with_its_files():
    names = [arm.name for arm in example_robot_data.entries()]
    assert len(names) == len(set(names)), f"duplicate names in {names}"
    robots = example_robot_data_dir() / "robots"
    for arm in example_robot_data.entries():
        assert not arm.urdf.startswith("/"), f"{arm.name}: {arm.urdf} is not relative"
        assert (robots / arm.urdf).is_file(), f"{arm.name}: no file {robots / arm.urdf}"
        assert arm.urdf_path() == robots / arm.urdf
    for required in ("panda", "ur3", "ur5", "ur10", "kinova", "xarm7", "z1", "so100", "so101"):
        assert required in names
    for pair in ("baxter", "talos", "tiago_dual", "tiago_pro", "pr2"):
        assert {f"{pair}_left", f"{pair}_right"} <= set(names)
    assert "tiago" in names


def test_entry_names_the_known_arms_when_unknown():
    with pytest.raises(LookupError, match="panda"):
        example_robot_data.entry("no_such_arm")


def test_friction_stiffness_is_damping_dt_over_the_mass_matrix_diagonal():
    arm = example_robot_data.load(example_robot_data.entry("z1"))
    q = arm.q_nominal
    expected = np.max(arm.damping * 1e-3 / np.diag(arm.mass_matrix(q)))
    assert example_robot_data.friction_stiffness(arm, q) == pytest.approx(expected, rel=1e-12)
    assert expected > 0.0


def test_table_formats_rows_and_failures():
    rows = [
        {
            "robot": "A",
            "nv": 6,
            "max_position_error_mm": 0.1,
            "max_orientation_error_mrad": 0.5,
            "peak_torque_fraction": 0.25,
            "saturated_fraction": 0.0,
            "mujoco_max_position_error_mm": 0.105,
            "agrees": True,
        },
        {"robot": "B", "error": "URDFError: bad\nsecond line"},
    ]
    text = example_robot_data.table(rows).splitlines()
    assert text[0].startswith("| arm | joints | max position error [mm]")
    assert text[2] == "| A | 6 | 0.10 | 0.50 | 0.25 | no | 0.10 | +5.0 |"
    assert text[3].startswith("| B | – | fails: URDFError: bad |")


def test_main_prints_the_table_and_writes_json(tmp_path, capsys):
    path = tmp_path / "example_robot_data.json"
    assert example_robot_data.main(["ur3", "--duration", "0.2", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "| UR3 | 6 |" in out
    (row,) = json.loads(path.read_text())
    assert row["name"] == "ur3" and row["agrees"] and row["error"] is None


# ----------------------------------------------------------------- every arm


@pytest.mark.parametrize("arm", _params(XFAIL_OWN))
def test_default_circle_is_tracked_within_half_a_millimetre(arm):
    summary = own_run(arm.name).summary
    error = summary["max_position_error_mm"]
    assert summary["all_finite"], f"{arm.name}: not finite (max error {error} mm)"
    assert summary["saturated_fraction"] == 0.0, (
        f"{arm.name}: saturated {summary['saturated_fraction']:.3f} of the samples"
    )
    assert error < MAX_POSITION_ERROR_MM, (
        f"{arm.name}: max position error {error:.4f} mm >= {MAX_POSITION_ERROR_MM} mm"
    )


@pytest.mark.parametrize("arm", _params(XFAIL_MUJOCO))
def test_mujoco_plant_agrees_with_the_own_plant(arm):
    own = own_run(arm.name)
    other = example_robot_data.run(arm, "mujoco", own=own)
    own_mm = own.summary["max_position_error_mm"]
    other_mm = other.summary["max_position_error_mm"]
    assert own.summary["all_finite"] and other.summary["all_finite"], (
        f"{arm.name}: own finite {own.summary['all_finite']} ({own_mm} mm), "
        f"MuJoCo finite {other.summary['all_finite']} ({other_mm} mm)"
    )
    tolerance = example_robot_data.AGREEMENT_RTOL * own_mm + example_robot_data.AGREEMENT_ATOL_MM
    assert abs(other_mm - own_mm) <= tolerance, (
        f"{arm.name}: MuJoCo {other_mm:.5f} mm, own {own_mm:.5f} mm, "
        f"differ by more than {tolerance:.5f} mm"
    )
