"""Tuning under perturbations (Optuna): the weights returned meet the accuracy they claim."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import assert_one_line, require_optional

require_optional("optuna")
require_optional("pyarrow")

from cartesian_lq import ParameterError, Weights  # noqa: E402
from cartesian_lq.apps.track import setup_track  # noqa: E402
from cartesian_lq.sweep import RunSettings, SerialExecutor, run_one, tune  # noqa: E402
from cartesian_lq.tuning import TargetNotMetWarning  # noqa: E402

BASE = RunSettings("four_link_planar", duration=0.2, mass_spread=0.2, payload=0.5)
TARGET = 4e-5
"""[m]: reachable on these plants (the default weights track within about 0.05 mm)."""


def test_the_tuned_weights_meet_the_target_on_every_plant_of_the_quantile(four_link):
    result = tune(
        BASE,
        target_error=TARGET,
        quantile_level=1.0,
        seeds=2,
        trials=8,
        executor=SerialExecutor(),
        progress=False,
    )
    assert result.met, result.message
    assert len(result.trials) == 8
    # independently: the chosen settings, run again seed by seed
    errors = []
    for seed in range(2):
        row = run_one(dataclasses.replace(result.settings, seed=seed))
        assert row["status"] == "ok"
        errors.append(1e-3 * row["max_position_error_mm"])
    assert max(errors) <= TARGET, f"worst plant {max(errors)} m > target {TARGET} m"
    assert max(errors) == result.error
    # least torque among the feasible trials (up to the rounding of the scales)
    feasible = [t["torque"] for t in result.trials if t["feasible"]]
    assert result.torque <= min(feasible) * 1.05
    # the weights are the Bryson weights of the arm times the chosen scales
    bryson = setup_track(four_link).weights
    s = result.settings
    np.testing.assert_array_equal(result.weights.task, np.asarray(bryson.task) * s.task_scale)
    np.testing.assert_array_equal(result.weights.torque, np.asarray(bryson.torque) * s.torque_scale)
    # and the printed code builds them
    scope: dict[str, object] = {}
    exec(result.code(), scope)
    pasted = scope["weights"]
    assert isinstance(pasted, Weights)
    for name in ("task", "velocity", "torque", "extra"):
        np.testing.assert_array_equal(
            np.asarray(getattr(pasted, name)), np.asarray(getattr(result.weights, name))
        )


def test_an_unreachable_target_is_reported_not_met():
    with pytest.warns(TargetNotMetWarning, match="not met"):
        result = tune(
            BASE, target_error=1e-12, seeds=1, trials=2, executor=SerialExecutor(), progress=False
        )
    assert not result.met
    assert result.error == min(t["error"] for t in result.trials)


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"target_error": 0.0}, "target_error"),
        ({"target_error": 1e-4, "quantile_level": 0.0}, "quantile_level"),
        ({"target_error": 1e-4, "search": {"mass_scale": (0.5, 2.0)}}, "mass_scale"),
        ({"target_error": 1e-4, "search": {"horizon": (5, 50)}}, "preview"),
        ({"target_error": 1e-4, "search": {"dt": (2e-3, 1e-3)}}, "dt"),
    ],
)
def test_bad_tuning_options_are_refused(options, named):
    with pytest.raises(ParameterError) as info:
        tune(BASE, executor=SerialExecutor(), progress=False, **options)
    assert_one_line(info.value, named)
