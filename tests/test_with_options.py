"""CartesianLQController.with_options: the same controller but the named options.

Every keyword of the constructor (but the arm) is changed once on the four-link arm's
tracking controller: the new controller reads the new value back and every other option
as given; ``with_options()`` rebuilds the same options; the changes are checked as the
constructor checks them.
"""

from __future__ import annotations

import dataclasses
import inspect
import math

import numpy as np
import pytest
from conftest import assert_one_line

from cartesian_lq import CartesianLQController, charts
from cartesian_lq.actuators import Actuators
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import (
    Accelerating,
    ControllerOptions,
    Moving,
    Preview,
    SchemeError,
    Warm,
)
from cartesian_lq.coordinates import TaskCoordinates
from cartesian_lq.errors import ParameterError
from cartesian_lq.limits import Limits


def options_of(controller: CartesianLQController) -> dict[str, object]:
    """The controller's options as a dict of field name to value (not copied)."""
    return controller.options.keywords()


MAX_PARAMETERS = 14
"""The most parameters the constructor takes (the arm and the keywords)."""


@pytest.fixture(scope="module")
def base() -> CartesianLQController:
    return run_track("four_link_planar", duration=0.01).controller


def same(a: object, b: object) -> bool:
    """Numbers, names and Limits equal, tuples item by item, any other object the same object.

    (The controller reads its limits back with the range barrier resolved: a new Limits.)
    """
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, int | float | str) and isinstance(b, int | float | str):
        return a == b
    if isinstance(a, Limits) and isinstance(b, Limits):
        return a == b
    return a is b


def changes(base: CartesianLQController) -> dict[str, tuple[object, object]]:
    """Per keyword: (a value other than the base's, how the new controller reads it)."""
    nv = base.arm.nv
    (extra,) = base.coordinates.extra
    actuators = Actuators(np.full(nv, 0.01), np.full(nv, 0.2), np.ones(nv), np.full(nv, 50.0))
    weights = dataclasses.replace(base.weights, torque=np.asarray(base.weights.torque) * 2.0)
    moved_extra = dataclasses.replace(extra, reference=np.array([0.12, 0.01]))
    policy = charts.ChartPolicy(switch_below=0.1, return_above=0.4)
    return {
        "coordinates": (TaskCoordinates("planar", frame="hand"), lambda c: c.task),
        "dt": (2e-3, lambda c: c.dt),
        "weights": (weights, lambda c: c.weights),
        "extra": ((moved_extra,), lambda c: tuple(c.coordinates.extra)),
        "riccati": (Warm(iterations=3), lambda c: c.scheme),
        "model": (Accelerating(time=0.05, estimate="first_order"), lambda c: c.model),
        "actuators": (actuators, lambda c: c.actuators),
        "discretization": ("zoh", lambda c: c.discretization),
        "chart_policy": (policy, lambda c: c.chart_policy),
        "implementation": ("numpy", lambda c: c.implementation),
        "limits": (Limits("torque", barrier=0.2), lambda c: c.limits),
        "servo_buffers": (True, lambda c: c.servo_buffers),
    }


def test_every_constructor_option_round_trips(base):
    keywords = set(inspect.signature(CartesianLQController).parameters) - {"arm"}
    table = changes(base)
    assert set(table) == keywords, "a constructor option with_options is not tested for"
    assert set(options_of(base)) == keywords
    assert len(inspect.signature(CartesianLQController).parameters) <= MAX_PARAMETERS
    assert isinstance(base.options, ControllerOptions)
    with pytest.raises(dataclasses.FrozenInstanceError):
        base.options.dt = 1.0  # type: ignore[misc]
    rebuilt = base.with_options()
    assert rebuilt is not base and options_of(rebuilt).keys() == options_of(base).keys()
    for name, value in options_of(base).items():
        assert options_of(rebuilt)[name] is value, name  # carried as given, not copied
    for name, (value, read) in table.items():
        changed = base.with_options(**{name: value})
        got = read(changed)
        assert same(got, value), f"{name}: {got!r} != {value!r}"
        assert not same(read(base), value), f"{name}: the base already has it"
        for other, given in options_of(base).items():
            if other != name:
                assert options_of(changed)[other] is given, f"{name} changed {other}"
        assert changed.arm is base.arm


def test_an_option_left_to_its_default_is_derived_again(base):
    """model=None: Accelerating() for Warm, Moving() for a Preview."""
    assert base.options.model is None and base.model == Accelerating()
    preview = base.with_options(riccati=Preview(5))
    assert preview.model == Moving() and preview.horizon == 5
    assert math.isclose(base.with_options(dt=2e-3).dt, 2e-3)


def test_changes_are_checked_as_the_constructor_checks_them(base):
    with pytest.raises(ParameterError, match="with_options takes") as error:
        base.with_options(arm=base.arm)
    assert_one_line(error)
    with pytest.raises(ParameterError, match="iterations") as error:
        base.with_options(iterations=3)
    assert_one_line(error)
    accelerating = base.with_options(model=Accelerating(terms=("reference",)))
    with pytest.raises(SchemeError, match="Accelerating") as error:
        accelerating.with_options(riccati=Preview(5))  # the carried model
    assert_one_line(error)
    assert accelerating.with_options(riccati=Preview(5), model=None).model == Moving()
    with pytest.raises(ParameterError, match="dt"):
        base.with_options(dt=-1.0)


def test_with_weights_is_with_options_of_the_weights(base):
    weights = dataclasses.replace(base.weights, torque=np.asarray(base.weights.torque) * 3.0)
    new = base.with_weights(weights)
    assert new.weights is weights
    assert {k: v for k, v in options_of(new).items() if k != "weights"} == {
        k: v for k, v in options_of(base).items() if k != "weights"
    }
    assert base.with_weights().weights is base.weights
