"""The paper's experiment: the setup as printed, the summary, the claims, the figures.

A short run (0.3 s, past the 0.2 s start-up) keeps the file fast; the full 1 s run is
what ``cartesian-lq paper`` does.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import analytic_four_link as afl
import numpy as np
import pytest

from cartesian_lq import Paper, ParameterError, Preview, Warm, Weights
from cartesian_lq.simulation import SimulationResult
from cartesian_lq.studies import paper
from cartesian_lq.studies.figures import PAPER_FIGURES, write_paper_figures

HERE = Path(__file__).resolve().parent

DURATION = 0.3

ISSUE_KEYS = (
    "dt",
    "riccati",
    "feedforward",
    "iterations",
    "duration",
    "max_error_x_mm",
    "max_error_y_mm",
    "max_error_mm_whole_run",
    "link2_x_peak_to_peak_mm",
    "small_x_peak_to_peak_mm",
    "outer_share_of_y_at_50ms",
    "peak_torque_Nm",
    "step_time_us_median",
)


@pytest.fixture(scope="module")
def run():
    return paper.run_paper_experiment(duration=DURATION)


@pytest.fixture(scope="module")
def values(run):
    return paper.summary(run)


# ------------------------------------------------------------------- the setup
def test_the_setup_is_section_4():
    arm = paper.paper_arm()
    q0 = paper.paper_initial_configuration()
    np.testing.assert_allclose(np.degrees(q0), [30.0, -60.0, 75.0, -90.0])
    hand = arm.frame_position(q0, "hand")
    small = hand - arm.frame_position(q0, paper.LINK2_END)
    # x(0) = [1.873 (exactly 1.8735), 0, 0.1414, 0, 0, 0, 0, 0]
    np.testing.assert_allclose(hand[:2], [1.8735, 0.0], atol=5e-5)
    np.testing.assert_allclose(small[:2], [0.1414, 0.0], atol=5e-5)
    np.testing.assert_allclose(hand[:2], afl.hand_position(q0), atol=1e-12)
    (extra,) = paper.paper_extra()
    assert (extra.frame, extra.origin, extra.axes) == ("hand", "link2_end", "xy")
    np.testing.assert_array_equal(extra.reference, [0.1414, 0.0])
    reference = paper.paper_reference().sample(0.05)
    np.testing.assert_allclose(
        reference.position[:2],
        [1.883 + 0.01 * math.sin(2 * math.pi / 0.2 * 0.05 - math.pi / 2), 0.1 * 0.05],
    )
    controller = paper.paper_controller(arm)
    assert controller.weights == Weights.paper()
    record = controller.settings_record()
    assert (record["riccati"], record["feedforward"], record["iterations"]) == (
        "warm",
        "paper",
        2,
    )
    assert (record["costate"], controller.dt) == ("passes", 1e-3)
    assert (controller.scheme, controller.model) == (Warm(), Paper())


def test_run_records_its_settings(run, values):
    assert run.result.t.size == round(DURATION / 1e-3)
    assert (values["dt"], values["duration"], values["riccati"]) == (1e-3, DURATION, "warm")
    assert (values["feedforward"], values["iterations"], values["costate"]) == (
        "paper",
        2,
        "passes",
    )
    assert values["horizon"] is None
    assert run.result.meta["settings"]["feedforward"] == "paper"


def test_bad_settings_raise():
    with pytest.raises(ParameterError, match="duration"):
        paper.run_paper_experiment(duration=-1.0)
    with pytest.raises(ParameterError, match="horizon"):
        paper.run_paper_experiment(duration=0.01, riccati=Preview(0))
    with pytest.raises(ParameterError, match="model"):
        paper.run_paper_experiment(duration=0.01, model="psychic")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="substeps"):
        paper.run_paper_experiment(duration=0.01, substeps=0)


def test_plant_integration_is_converged_at_the_default_substeps(run):
    """RK4 at the sample rate already resolves this run: the hand moves < 1e-11 m from
    8 substeps (measured over 1 s: 1.3e-12 m with 1 substep, 8e-14 m with 2)."""
    fine = paper.run_paper_experiment(duration=DURATION, substeps=8).result
    for substeps in (1, run.result.meta["substeps"]):
        coarse = paper.run_paper_experiment(duration=DURATION, substeps=substeps).result
        gap = np.abs(coarse.tip_position - fine.tip_position).max()
        assert gap < 1e-11, f"{substeps} substeps: the hand is {gap:.2e} m from 8 substeps"


# --------------------------------------------------------------------- summary
def test_summary_has_every_key_of_the_issue_with_finite_values(values):
    missing = [key for key in ISSUE_KEYS if key not in values]
    assert not missing, f"summary lacks {missing}"
    for key, value in values.items():
        if isinstance(value, float | int) and not isinstance(value, bool):
            assert math.isfinite(value), f"{key} = {value} is not finite"
        elif isinstance(value, list):
            assert all(math.isfinite(v) for v in value), f"{key} = {value}"
    assert len(values["peak_torque_Nm"]) == 4
    json.loads(json.dumps(values, allow_nan=False))


def test_summary_agrees_with_a_recomputation(run, values):
    """Errors from the record; the contributions from the analytic model of eq. (18)."""
    result = run.result
    steady = result.t >= 0.2 - 1e-12
    error = result.tip_position - result.reference_position
    assert values["max_error_x_mm"] == pytest.approx(np.abs(error[steady, 0]).max() * 1e3)
    assert values["max_error_y_mm"] == pytest.approx(np.abs(error[steady, 1]).max() * 1e3)
    whole = np.hypot(error[:, 0], error[:, 1]).max() * 1e3
    assert values["max_error_mm_whole_run"] == pytest.approx(whole)
    assert values["peak_torque_Nm"] == pytest.approx(np.abs(result.command).max(axis=0))
    assert values["step_time_us_median"] == pytest.approx(np.median(result.step_time) * 1e6)

    link2 = np.array([afl.link2_end_position(q) for q in result.q])
    small = np.array([afl.hand_relative_to_link2_end(q) for q in result.q])
    np.testing.assert_allclose(run.link2_end_position[:, :2], link2, atol=1e-12)
    np.testing.assert_allclose(run.small_position[:, :2], small, atol=1e-12)
    t = result.t[steady]
    for key, signal in (("link2_x", link2[:, 0]), ("small_x", small[:, 0])):
        expected = paper.oscillation_peak_to_peak(t, signal[steady], 0.2) * 1e3
        assert values[f"{key}_peak_to_peak_mm"] == pytest.approx(expected)
        assert values[f"{key}_raw_peak_to_peak_mm"] == pytest.approx(np.ptp(signal[steady]) * 1e3)
    k = 50  # t = 50 ms
    assert result.t[k] == pytest.approx(0.05)
    hand_y = result.tip_position[:, 1]
    share = (small[k, 1] - small[0, 1]) / (hand_y[k] - hand_y[0])
    assert values["outer_share_of_y_at_50ms"] == pytest.approx(share)
    inner = (link2[-1, 1] - link2[0, 1]) / (hand_y[-1] - hand_y[0])
    assert values["inner_share_of_y_at_end"] == pytest.approx(inner)


def test_summary_survives_save_and_load(run, values, tmp_path):
    loaded = SimulationResult.load(run.result.save(tmp_path / "paper.npz"))
    again = paper.summary(paper.PaperRun.from_result(loaded))
    assert again.keys() == values.keys()
    for key, value in values.items():
        if isinstance(value, str | bool) or value is None:
            assert again[key] == value, key
        else:
            assert again[key] == pytest.approx(value, rel=1e-12), key


def test_oscillation_peak_to_peak_removes_the_slow_drift():
    t = np.arange(0.2, 1.0, 1e-3)
    signal = 1.7 + 0.02 * t - 0.01 * t**2 + 0.0015 * np.sin(2 * np.pi * t / 0.2 + 0.4)
    assert paper.oscillation_peak_to_peak(t, signal, 0.2) == pytest.approx(0.003, rel=1e-9)
    assert np.ptp(signal) > 0.004  # the raw swing includes the drift
    assert math.isnan(paper.oscillation_peak_to_peak(t[:3], signal[:3], 0.2))


# ---------------------------------------------------------------------- claims
def _claims_by_text(values):
    return {claim.text: claim for claim in paper.claims(values)}


def test_claims_cover_the_paper(values):
    texts = [claim.text for claim in paper.claims(values)]
    assert len(texts) == 6
    for word in ("0.2 mm", "link 2", "small manipulator", "outer", "inner", "torques"):
        assert any(word in text for text in texts), word
    table = paper.format_claims_table(paper.claims(values))
    for text in texts:
        assert text in table
    assert "holds" in table.splitlines()[0]


@pytest.mark.parametrize(
    ("changes", "text", "holds"),
    [
        ({"max_error_x_mm": 0.15, "max_error_y_mm": 0.1}, "control deviation below 0.2 mm", True),
        ({"max_error_x_mm": 0.15, "max_error_y_mm": 0.25}, "control deviation below 0.2 mm", False),
        ({"link2_x_peak_to_peak_mm": 3.3}, "the end of link 2 moves about 3 mm in x", True),
        ({"link2_x_peak_to_peak_mm": 6.5}, "the end of link 2 moves about 3 mm in x", False),
        ({"link2_x_peak_to_peak_mm": 1.4}, "the end of link 2 moves about 3 mm in x", False),
        ({"small_x_peak_to_peak_mm": 25.0}, "the small manipulator moves about 20 mm in x", True),
        ({"small_x_peak_to_peak_mm": 45.0}, "the small manipulator moves about 20 mm in x", False),
        ({"outer_share_of_y_at_50ms": 0.8}, "the outer joints take the initial y movement", True),
        ({"outer_share_of_y_at_50ms": 0.3}, "the outer joints take the initial y movement", False),
        (
            {"inner_share_of_y_at_end": 0.9},
            "the inner joints take the slow, large y movement",
            True,
        ),
        (
            {"inner_share_of_y_at_end": 0.2},
            "the inner joints take the slow, large y movement",
            False,
        ),
        ({"peak_torque_Nm": [20.0, 10.0, 1.0, 1.0]}, "moderate torques", True),
        ({"peak_torque_Nm": [150.0, 10.0, 1.0, 1.0]}, "moderate torques", False),
        (
            {"peak_torque_Nm": [20.0, 10.0, 1.0, 1.0], "effort_limit_Nm": [10.0] * 4},
            "moderate torques",
            False,
        ),
    ],
)
def test_claims_follow_the_measured_values(values, changes, text, holds):
    claim = _claims_by_text({**values, **changes})[text]
    assert claim.holds is holds, f"{text}: {claim.measured} -> holds={claim.holds}, {claim.note}"


def test_claims_report_the_measured_numbers(values):
    claim = _claims_by_text(values)["control deviation below 0.2 mm"]
    assert f"{values['max_error_x_mm']:.3f}" in claim.measured
    changed = _claims_by_text({**values, "max_error_x_mm": 1.234})
    assert "1.234" in changed["control deviation below 0.2 mm"].measured


def test_the_printed_method_misses_the_deviation_claim(values):
    """The finding (see the module docstring): feedforward Γᵀh = 0 leaves a lag of mm."""
    claim = _claims_by_text(values)["control deviation below 0.2 mm"]
    assert not claim.holds
    assert values["max_error_x_mm"] > 1.0


# --------------------------------------------------------------------- figures
def test_every_figure_is_written(run, tmp_path):
    paths = write_paper_figures(run, tmp_path / "figures")
    assert [p.name for p in paths] == list(PAPER_FIGURES)
    assert PAPER_FIGURES[0] == "fig3_reference.png" and PAPER_FIGURES[-1] == "fig8_torques.png"
    for path in paths:
        assert path.exists() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path


def test_from_result_keeps_the_settings(run):
    rebuilt = paper.PaperRun.from_result(run.result)
    assert rebuilt.riccati == run.riccati
    assert (rebuilt.feedforward, rebuilt.iterations, rebuilt.costate) == ("paper", 2, "passes")
    assert rebuilt.duration == pytest.approx(DURATION)
