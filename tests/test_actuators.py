"""The actuator model of eq. (2): ideal defaults, saturation, input checks."""

from __future__ import annotations

import numpy as np
import pytest

from cartesian_lq import Actuators, errors, load_arm


def make(**overrides) -> Actuators:
    values = {
        "rotor_inertia": [0.1, 0.2, 0.0],
        "damping": [0.0, 1.0, 2.0],
        "gain": [1.0, -2.0, 50.0],
        "command_limit": [1.0, 2.0, np.inf],
    }
    values.update(overrides)
    return Actuators(**values)


def test_ideal() -> None:
    ideal = Actuators.ideal(np.array([87.0, 0.0, -1.0, np.inf]))
    assert ideal.size == 4
    np.testing.assert_array_equal(ideal.rotor_inertia, np.zeros(4))
    np.testing.assert_array_equal(ideal.damping, np.zeros(4))
    np.testing.assert_array_equal(ideal.gain, np.ones(4))
    # Zero or negative effort limits mean "no limit given".
    np.testing.assert_array_equal(ideal.command_limit, [87.0, np.inf, np.inf, np.inf])


def test_arm_default_actuators_are_ideal_with_urdf_effort_limits() -> None:
    arm = load_arm("panda")
    actuators = arm.actuators
    assert actuators.size == arm.nv
    np.testing.assert_array_equal(actuators.command_limit, arm.effort_limits)
    np.testing.assert_array_equal(actuators.gain, np.ones(arm.nv))
    assert not np.any(actuators.rotor_inertia) and not np.any(actuators.damping)


def test_saturate_clips_and_flags() -> None:
    actuators = make()
    clipped, flags = actuators.saturate(np.array([1.5, -2.0, 1e9]))
    np.testing.assert_array_equal(clipped, [1.0, -2.0, 1e9])
    np.testing.assert_array_equal(flags, [True, False, False])  # exactly at the limit: not
    clipped, flags = actuators.saturate(np.array([-3.0, 2.5, -1e12]))
    np.testing.assert_array_equal(clipped, [-1.0, 2.0, -1e12])
    np.testing.assert_array_equal(flags, [True, True, False])
    assert flags.dtype == bool and flags.shape == (3,)
    inside, none = actuators.saturate([0.5, 0.0, -7.0])
    np.testing.assert_array_equal(inside, [0.5, 0.0, -7.0])
    assert not none.any()


def test_saturate_checks_the_command_size() -> None:
    with pytest.raises(errors.ShapeError, match=r"\(3,\)"):
        make().saturate(np.zeros(2))


def test_fields_are_read_only_copies() -> None:
    gain = np.array([1.0, 2.0, 3.0])
    limit = np.array([1.0, 1.0, 1.0])
    actuators = make(gain=gain, command_limit=limit)
    gain[0] = limit[0] = 7.0
    assert gain.flags.writeable and limit.flags.writeable
    assert actuators.gain[0] == 1.0 and actuators.command_limit[0] == 1.0
    for name in ("rotor_inertia", "damping", "gain", "command_limit"):
        with pytest.raises(ValueError):
            getattr(actuators, name)[0] = 0.0


@pytest.mark.parametrize(
    ("overrides", "error", "pattern"),
    [
        ({"rotor_inertia": [-0.1, 0.0, 0.0]}, errors.ParameterError, ">= 0"),
        ({"damping": [0.0, -1.0, 0.0]}, errors.ParameterError, ">= 0"),
        ({"gain": [1.0, 0.0, 1.0]}, errors.ParameterError, "non-zero"),
        ({"command_limit": [1.0, 0.0, 1.0]}, errors.ParameterError, "positive"),
        ({"command_limit": [1.0, -np.inf, 1.0]}, errors.ParameterError, "positive"),
        ({"command_limit": [1.0, np.nan, 1.0]}, errors.ParameterError, "positive"),
        ({"command_limit": [1.0, 1.0]}, errors.ParameterError, "3 positive"),
        ({"rotor_inertia": [0.0, 0.0]}, errors.ShapeError, r"rotor_inertia must have shape \(3,\)"),
        ({"damping": np.zeros((3, 1))}, errors.ShapeError, "damping"),
        ({"gain": [1.0, np.nan, 1.0]}, errors.NonFiniteError, "gain"),
        ({"rotor_inertia": [np.inf, 0.0, 0.0]}, errors.NonFiniteError, "rotor_inertia"),
    ],
)
def test_bad_values_raise(overrides: dict, error: type, pattern: str) -> None:
    with pytest.raises(error, match=pattern) as info:
        make(**overrides)
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, errors.CartesianLQError)
