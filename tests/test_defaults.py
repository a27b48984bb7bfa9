"""Run defaults (cartesian_lq.defaults): the start's gravity margin.

PR2's arms (example-robot-data, no counterbalance spring in the URDF) could not hold
themselves at the start the manipulability search found before the gravity term:
shoulder_lift needed 1.09 and 1.22 times its 30 N m limit. The start now keeps every
joint's holding torque at most half its effort (the rest of the defaults are tested in
tests/test_track.py with run_track).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cartesian_lq.apps import example_robot_data
from cartesian_lq.defaults import (
    GRAVITY_FRACTION,
    GRAVITY_PENALTY,
    LIMIT_MARGIN,
    effort_scale,
    gravity_load,
    start_configuration,
)


@pytest.fixture(scope="module", params=["pr2_left", "pr2_right"])
def pr2(request):
    return example_robot_data.load(example_robot_data.entry(request.param))


def test_gravity_load_is_the_holding_torque_over_the_effort(pr2):
    q = pr2.q_nominal
    data = pr2.model.createData()
    zero = np.zeros(pr2.nv)
    holding = pin.rnea(pr2.model, data, q, zero, zero)  # independent: inverse dynamics at rest
    expected = np.abs(holding) / np.asarray(pr2.effort_limits)
    np.testing.assert_allclose(gravity_load(pr2, q), expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(gravity_load(pr2, q, 2.0 * effort_scale(pr2)), 0.5 * expected)


def test_pr2_starts_where_it_holds_itself_with_half_its_effort(pr2):
    q0 = start_configuration(pr2)
    load = gravity_load(pr2, q0)
    assert np.max(load) <= GRAVITY_FRACTION + 1e-3, (
        f"{pr2.name}: gravity load {np.round(load, 3)} above {GRAVITY_FRACTION}"
    )
    span = pr2.upper_limits - pr2.lower_limits
    bounded = np.isfinite(span)
    inside = (q0[bounded] >= pr2.lower_limits[bounded] + LIMIT_MARGIN * span[bounded] - 1e-12) & (
        q0[bounded] <= pr2.upper_limits[bounded] - LIMIT_MARGIN * span[bounded] + 1e-12
    )
    assert np.all(inside), f"{pr2.name}: q0 {q0} leaves the limit margin"
    np.testing.assert_array_equal(q0, start_configuration(pr2), "deterministic")


def test_the_gravity_term_is_the_documented_hinge():
    from cartesian_lq import load_arm
    from cartesian_lq.defaults import _start_objective, arm_reach, task_coordinates

    arm = load_arm("ur5")
    task = task_coordinates(arm)
    q = np.asarray(arm.q_nominal, dtype=float)
    reach = arm_reach(arm)
    load = np.max(gravity_load(arm, q))
    assert 0.0 < load
    free = _start_objective(arm, q, task, reach, np.full(arm.nv, 1e9))  # no load at all
    effort = np.abs(arm.gravity(q)) / 0.75  # every loaded joint at 0.75 of its scale
    effort = np.where(effort > 0.0, effort, 1e9)
    loaded = _start_objective(arm, q, task, reach, effort)
    joints = int(np.count_nonzero(np.abs(arm.gravity(q)) > 0.0))
    expected = GRAVITY_PENALTY * joints * ((0.75 - GRAVITY_FRACTION) / GRAVITY_FRACTION) ** 2
    assert free - loaded == pytest.approx(expected, rel=1e-9)
