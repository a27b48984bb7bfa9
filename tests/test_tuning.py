"""Weights from the task (cartesian_lq.tuning) and the hook in run_track.

The search is checked against the exhaustive ladder on a small arm (the paper's
four-link arm, a short circle at dt = 2 ms), the gain margin against the closed form of
a discrete double integrator and against an independent dense scan on a real arm's
frozen loop.
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest

from cartesian_lq import Accelerating, Moving, ParameterError, load_arm, lq
from cartesian_lq.apps.track import run_track
from cartesian_lq.defaults import (
    default_extra,
    default_weights,
    make_trajectory,
    start_configuration,
    task_coordinates,
)
from cartesian_lq.tuning import (
    EFFORT_FRACTION,
    GAIN_MARGIN_BOUND,
    TORQUE_SCALES,
    TargetNotMetWarning,
    gain_margin,
    start_margins,
    tune_weights,
)

DT = 2e-3
DURATION = 0.4
LADDER = tuple(10.0 ** (-k / 2) for k in range(6))  # 1 .. 1e-2.5


@pytest.fixture(scope="module")
def task_setup():
    arm = load_arm("four_link_planar")
    task = task_coordinates(arm)
    q0 = start_configuration(arm, task)
    extra = default_extra(arm, task, q0=q0)
    reference = make_trajectory("circle", arm, q0, task)
    return arm, task, q0, extra, reference


def _tune(task_setup, **options):
    """tune_weights on the setup; the moving model unless ``model`` is given.

    The search's tests need an error that falls along the ladder, as the moving model's
    does; the accelerating model's (the default) is flat at 0.41-0.54 µm on this arm, so
    every rung meets any target above that and the search takes the softest.
    """
    arm, task, q0, extra, reference = task_setup
    options.setdefault("model", Moving())
    return tune_weights(
        arm, reference, q0, dt=DT, duration=DURATION, coordinates=task, extra=extra, **options
    )


@pytest.fixture(scope="module")
def ladder_errors(task_setup):
    """Every rung of LADDER rehearsed on its own (the exhaustive reference)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TargetNotMetWarning)
        return [_tune(task_setup, scales=(scale,)).chosen for scale in LADDER]


# ----------------------------------------------------------------- the search


def test_the_ladder_stiffens_and_the_error_falls(ladder_errors):
    errors = [rung.max_position_error for rung in ladder_errors]
    assert all(rung.admissible for rung in ladder_errors)
    assert all(b < a for a, b in itertools.pairwise(errors)), errors


@pytest.mark.parametrize("between", [0, 2, 4])
def test_the_pick_is_the_least_torque_rung_that_meets_the_target(
    task_setup, ladder_errors, between
):
    errors = [rung.max_position_error for rung in ladder_errors]
    target = math.sqrt(errors[between] * errors[between + 1])  # met from rung between + 1 on
    tuning = _tune(task_setup, scales=LADDER, target_error=target)
    expected = min(k for k, error in enumerate(errors) if error <= target)
    assert expected == between + 1
    assert tuning.met, tuning.message
    assert tuning.scale == LADDER[expected], (tuning.scale, LADDER[expected], errors, target)
    assert tuning.chosen.max_position_error == pytest.approx(errors[expected], rel=1e-12)
    assert len(tuning.rehearsals) <= math.ceil(math.log2(len(LADDER) + 1)) + 1
    base = np.asarray(default_weights(task_setup[0], task_setup[1], task_setup[3]).torque)
    np.testing.assert_allclose(tuning.weights.torque, base * LADDER[expected], rtol=1e-15)
    assert "<= target" in tuning.message


def test_the_chosen_rehearsal_is_the_run(task_setup):
    arm, _task, q0, _extra, reference = task_setup
    # the default model (None), met by the first rung
    tuning = _tune(task_setup, scales=LADDER, target_error=1.0, model=None)
    assert tuning.met and tuning.scale == 1.0
    assert tuning.controller.model == Accelerating()
    again = tuning.controller.__class__(
        arm,
        coordinates=tuning.controller.task,
        dt=DT,
        weights=tuning.weights,
        extra=tuning.controller.coordinates.extra,
    )
    from cartesian_lq.simulation import simulate

    rerun = simulate(arm, again, reference, q0, duration=DURATION)
    np.testing.assert_array_equal(rerun.q, tuning.result.q)


def test_an_unreachable_target_gives_the_stiffest_admissible_rung_and_says_so(
    task_setup, ladder_errors
):
    with pytest.warns(TargetNotMetWarning, match="not met"):
        tuning = _tune(task_setup, scales=LADDER, target_error=1e-9)
    assert not tuning.met
    assert tuning.scale == LADDER[-1]
    assert tuning.chosen.max_position_error == pytest.approx(
        ladder_errors[-1].max_position_error, rel=1e-12
    )
    assert "stiffest" in tuning.message
    assert tuning.as_dict()["met"] is False


def test_no_admissible_rung_gives_the_least_peak_torque_and_says_so(task_setup):
    with pytest.warns(TargetNotMetWarning, match="no rung rehearsed is admissible"):
        tuning = _tune(task_setup, scales=LADDER, effort_fraction=1e-6)
    assert not tuning.met
    assert not any(rehearsal.admissible for rehearsal in tuning.rehearsals)
    least = min(rehearsal.peak_torque_fraction for rehearsal in tuning.rehearsals)
    assert tuning.chosen.peak_torque_fraction == least


def test_bad_settings_raise_parameter_errors(task_setup):
    for options in (
        {"target_error": 0.0},
        {"effort_fraction": 1.5},
        {"scales": ()},
        {"scales": (1.0, 1.0)},
        {"scales": (0.1, 1.0)},
        {"scales": (1.0, -1.0)},
    ):
        with pytest.raises(ParameterError):
            _tune(task_setup, **options)


def test_the_defaults_are_the_documented_ones():
    assert TORQUE_SCALES[0] == 1.0 and len(TORQUE_SCALES) == 9
    assert TORQUE_SCALES[-1] == pytest.approx(1e-4)
    np.testing.assert_allclose(np.diff(np.log10(TORQUE_SCALES)), -0.5)
    assert EFFORT_FRACTION == 0.8


# ----------------------------------------------------------------- the gain margin


def _double_integrator(dt=0.01, b=2.0, q1=1e4, q2=1.0, p=1e-2):
    Phi = np.array([[1.0, dt], [0.0, 1.0]])
    Gamma = np.array([[0.0], [b * dt]])
    R = lq.stationary_riccati(Phi, Gamma, np.diag([q1, q2]), np.array([[p]]))
    K = lq.lq_gain(R, Phi, Gamma, np.array([[p]]))
    return Phi, Gamma, K, dt, b


def test_gain_margin_of_a_discrete_double_integrator_is_the_jury_bound():
    Phi, Gamma, K, dt, b = _double_integrator()
    c1, c2 = b * dt * K[0, 0], b * dt * K[0, 1]
    # λ² − (2 − βc2)λ + 1 − β(c2 − c1 dt): Jury's p(−1) > 0 binds first
    expected = 4.0 / (2.0 * c2 - c1 * dt)
    assert 1.0 < expected < GAIN_MARGIN_BOUND
    lower, upper = gain_margin(Phi, Gamma, K)
    assert upper == pytest.approx(expected, rel=1e-9), (upper, expected)
    assert lower == pytest.approx(1.0 / GAIN_MARGIN_BOUND)  # stable for every β in (0, 1]
    assert max(abs(np.linalg.eigvals(Phi - 0.999 * expected * Gamma @ K))) < 1.0
    assert max(abs(np.linalg.eigvals(Phi - 1.001 * expected * Gamma @ K))) > 1.0


def test_gain_margin_of_an_unstable_loop_is_nan():
    Phi, Gamma, K, *_ = _double_integrator()
    assert all(math.isnan(x) for x in gain_margin(Phi, Gamma, -K))
    with pytest.raises(ParameterError):
        gain_margin(Phi, Gamma, K, bound=0.5)


def test_start_margins_agree_with_an_independent_scan(task_setup):
    arm, task, q0, extra, reference = task_setup
    from cartesian_lq import CartesianLQController

    weights = default_weights(arm, task, extra)
    controller = CartesianLQController(arm, coordinates=task, dt=DT, weights=weights, extra=extra)
    margins = start_margins(controller, q0, reference)
    # independently: the model from an exact-scheme step, DARE by scipy, a dense scan
    import scipy.linalg

    probe = CartesianLQController(
        arm, coordinates=task, dt=DT, weights=weights, extra=extra, riccati="exact"
    )
    probe.step_reference(q0, np.zeros(arm.nv), reference.sample(0.0))
    Phi, Gamma, Qbar, P, _ = probe.diagnostics.linear_model()
    R = scipy.linalg.solve_discrete_are(Phi, Gamma, Qbar, P)
    K = np.linalg.solve(P + Gamma.T @ R @ Gamma, Gamma.T @ R @ Phi)
    rho = max(abs(np.linalg.eigvals(Phi - Gamma @ K)))
    assert margins.spectral_radius == pytest.approx(rho, rel=1e-9)
    betas = np.linspace(1.0, 10.0, 9001)
    unstable = [b for b in betas if max(abs(np.linalg.eigvals(Phi - b * Gamma @ K))) >= 1.0]
    lower, upper = margins.gain_margin
    assert unstable, "the scan found no instability up to 10"
    assert unstable[0] - 1e-3 <= upper <= unstable[0] + 1e-9, (upper, unstable[0])
    assert lower < 1.0


# ----------------------------------------------------------------- run_track


def test_run_track_tunes_by_default_and_records_it():
    bryson = run_track("ur3", duration=0.3, dt=DT, weights="bryson").summary
    target = 0.8e-3 * bryson["max_position_error_mm"]  # below the default's error [m]
    run = run_track("ur3", duration=0.3, dt=DT, target_error=target)
    summary = run.summary
    tuning = summary["tuning"]
    assert summary["weights"] == "tuned" and tuning["met"], tuning["message"]
    assert summary["torque_scale"] == tuning["torque_scale"] < 1.0
    assert summary["max_position_error_mm"] <= 1e3 * target
    assert 0.0 < summary["spectral_radius"] < 1.0
    lower, upper = summary["gain_margin"]
    assert lower < 1.0 < upper
    chosen = [r for r in tuning["rehearsals"] if r["torque_scale"] == tuning["torque_scale"]]
    assert chosen[0]["max_position_error_mm"] == pytest.approx(summary["max_position_error_mm"])
    assert run.controller.weights.torque is not None


def test_run_track_keeps_the_bryson_weights_on_request():
    run = run_track("ur3", duration=0.3, dt=DT, weights="bryson")
    arm = run.arm
    expected = default_weights(arm, run.controller.task, run.controller.coordinates.extra)
    np.testing.assert_array_equal(run.controller.weights.torque, expected.torque)
    assert run.summary["tuning"] is None and run.summary["torque_scale"] == 1.0
    assert 0.0 < run.summary["spectral_radius"] < 1.0
    with pytest.raises(ParameterError):
        run_track("ur3", duration=0.3, weights="stiff")
