"""TorqueShaper: the clip, Franka's rate limit, the ramp to zero, never a NaN sent."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_one_line

from cartesian_lq.errors import NonFiniteError, ParameterError, ShapeError
from cartesian_lq.franka import FRANKA_CYCLE, FRANKA_MAX_TORQUE_RATE, TorqueShaper

LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])


def reference_shape(desired, last, limit, rate, dt):
    """The rule of the module docstring, written out per joint in plain Python."""
    out = []
    for d, t_last, t_max, r in zip(desired, last, limit, rate, strict=True):
        target = t_last if not math.isfinite(d) else min(max(d, -t_max), t_max)
        change = min(max(target - t_last, -r * dt), r * dt)
        out.append(target if abs(target - t_last) <= r * dt else t_last + change)
    return np.array(out)


def test_franka_constants_are_the_documented_ones():
    # franka::kMaxTorqueRate: the documented 1000 N m/s, one kLimitEps inside [N m/s]
    assert FRANKA_MAX_TORQUE_RATE == 1000.0 - 1e-3
    assert TorqueShaper(LIMITS).rate_limit.tolist() == [1000.0 - 1e-3] * 7
    assert FRANKA_CYCLE == 1e-3


def test_shaping_follows_the_rule_on_random_streams():
    rng = np.random.default_rng(3)
    rate = np.array([1000.0, 500.0, 1000.0, 2000.0, 1000.0, 100.0, 1000.0])
    shaper = TorqueShaper(LIMITS, rate, 1e-3)
    last = np.zeros(7)
    for k in range(400):
        desired = rng.normal(0.0, 40.0, 7) if k % 50 else rng.normal(0.0, 0.2, 7)
        if k % 97 == 0:
            desired[k % 7] = np.nan
        expected = reference_shape(desired, last, LIMITS, rate, 1e-3)
        sent = shaper.shape(desired)
        np.testing.assert_allclose(sent, expected, rtol=0, atol=1e-12)
        assert np.all(np.isfinite(sent))
        assert np.all(np.abs(sent - last) <= rate * 1e-3 + 1e-12), "rate limit broken"
        assert np.all(np.abs(sent) <= LIMITS), "torque limit broken"
        np.testing.assert_array_equal(shaper.limited, sent != desired)
        assert shaper.nonfinite == (not np.all(np.isfinite(desired)))
        last = expected


def test_a_command_within_the_limits_passes_bit_for_bit():
    shaper = TorqueShaper(LIMITS, initial=np.full(7, 0.1))
    desired = np.full(7, 0.3)  # 0.1 + (0.3 - 0.1) is 0.30000000000000004
    np.testing.assert_array_equal(shaper.shape(desired), desired)
    assert not shaper.limited.any()


def test_a_small_change_passes_unchanged():
    shaper = TorqueShaper(LIMITS, 1000.0)
    desired = np.array([0.9, -0.9, 0.5, 0.0, 0.1, -0.2, 0.999])
    np.testing.assert_array_equal(shaper.shape(desired), desired)
    assert not shaper.limited.any()
    # 1 N m per 1 ms cycle at 1000 N m/s: exactly the step, not more
    step = shaper.shape(desired + 1.0)
    np.testing.assert_allclose(step, desired + 1.0, atol=1e-12)
    beyond = shaper.shape(desired + 3.0)
    np.testing.assert_allclose(beyond, desired + 2.0, atol=1e-12)
    assert shaper.limited.all()


def test_a_step_to_the_limit_is_a_ramp_and_the_ramp_to_zero_is_exact():
    shaper = TorqueShaper(LIMITS, 1000.0)
    target = np.array([200.0, -87.0, 10.0, 0.0, -30.0, 12.0, 0.5])
    sent = [shaper.shape(target).copy() for _ in range(100)]
    np.testing.assert_allclose(sent[0], [1.0, -1.0, 1.0, 0.0, -1.0, 1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(sent[-1], np.clip(target, -LIMITS, LIMITS), atol=1e-9)
    assert shaper.longest_ramp == 87
    cycles = shaper.cycles_to_zero()
    assert cycles == 87  # |87 N m| at 1 N m per cycle
    zeros = np.zeros(7)
    ramp = []
    while shaper.cycles_to_zero():
        ramp.append(shaper.shape(zeros).copy())
    assert len(ramp) == cycles
    np.testing.assert_array_equal(ramp[-1], zeros)  # exactly zero, not a residue
    steps = np.abs(np.diff(np.vstack((sent[-1], *ramp)), axis=0))
    assert steps.max() <= 1.0 + 1e-12


def test_a_nan_holds_the_last_torque():
    shaper = TorqueShaper(LIMITS, initial=np.full(7, 0.5))
    sent = shaper.shape(np.full(7, np.nan))
    np.testing.assert_array_equal(sent, np.full(7, 0.5))
    assert shaper.nonfinite and shaper.limited.all()
    sent = shaper.shape(np.array([np.inf, -np.inf, 0.5, 0.5, 0.5, 0.5, 0.5]))
    np.testing.assert_array_equal(sent, np.full(7, 0.5))
    assert shaper.nonfinite


def test_warm_up_leaves_the_state_alone():
    shaper = TorqueShaper(LIMITS, initial=np.full(7, 2.0))
    shaper.warm_up()
    np.testing.assert_array_equal(shaper.last, np.full(7, 2.0))


@pytest.mark.parametrize(
    ("kwargs", "error", "names"),
    [
        ({"torque_limit": [1.0, -1.0]}, ParameterError, ("torque_limit", "positive")),
        ({"torque_limit": [1.0, np.nan]}, NonFiniteError, ("torque_limit",)),
        ({"torque_limit": 5.0}, ParameterError, ("torque_limit", "vector")),
        ({"torque_limit": LIMITS, "rate_limit": 0.0}, ParameterError, ("rate_limit",)),
        ({"torque_limit": LIMITS, "rate_limit": [1.0, 2.0]}, ShapeError, ("rate_limit", "(7,)")),
        ({"torque_limit": LIMITS, "dt": 0.0}, ParameterError, ("dt",)),
        ({"torque_limit": LIMITS, "initial": np.zeros(3)}, ShapeError, ("initial",)),
    ],
)
def test_bad_settings_are_refused(kwargs, error, names):
    with pytest.raises(error) as info:
        TorqueShaper(**kwargs)
    assert_one_line(info.value, *names)
