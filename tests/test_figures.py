"""The figures (studies/figures.py): each writes its PNG and holds the data it claims.

Drawn headless (Agg) from a short real run: the paper's experiment over 0.5 s (figure 4's
expanded window, 0.4 s, inside it) and a 0.1 s UR5 pose run with orientation. Each
figure is caught as ``_save`` writes it (the saved figure's axes stay readable after it
is closed); its axis labels and every line's data are compared with the arrays of the
result, exactly.
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from cartesian_lq import CartesianLQController, Weights, simulate
from cartesian_lq.references import Circle
from cartesian_lq.studies import figures, paper

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def caught(monkeypatch):
    """The figures ``_save`` writes, by file name, in order."""
    saved = {}
    original = figures._save

    def save(figure, path):
        saved[path.name] = figure
        return original(figure, path)

    monkeypatch.setattr(figures, "_save", save)
    return saved


@pytest.fixture(scope="module")
def paper_run():
    return paper.run_paper_experiment(duration=0.5)


def lines_of(axis) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {line.get_label(): (line.get_xdata(), line.get_ydata()) for line in axis.get_lines()}


def assert_line(axis, label: str, x: np.ndarray, y: np.ndarray) -> None:
    lines = lines_of(axis)
    assert label in lines, f"no line {label!r} in {sorted(lines)}"
    found_x, found_y = lines[label]
    np.testing.assert_array_equal(np.asarray(found_x, dtype=float), x, err_msg=f"{label}: x")
    np.testing.assert_array_equal(np.asarray(found_y, dtype=float), y, err_msg=f"{label}: y")


def assert_png(path) -> None:
    assert path.exists(), path
    with open(path, "rb") as file:
        assert file.read(8) == PNG_SIGNATURE, f"{path} is not a PNG"
    assert path.stat().st_size > 5_000, f"{path}: {path.stat().st_size} bytes, an empty plot?"


def test_figures_draw_with_the_agg_backend(paper_run, tmp_path):
    figures.write_paper_figures(paper_run, tmp_path)
    assert matplotlib.get_backend().lower() == "agg"


def test_paper_figures_are_written_in_the_paper_s_order(paper_run, tmp_path, caught):
    paths = figures.write_paper_figures(paper_run, tmp_path / "new" / "folder")
    assert [p.name for p in paths] == list(figures.PAPER_FIGURES)
    for path in paths:
        assert_png(path)
    assert list(caught) == list(figures.PAPER_FIGURES)


def test_paper_figures_hold_the_run_s_arrays(paper_run, tmp_path, caught):
    figures.write_paper_figures(paper_run, tmp_path)
    result = paper_run.result
    t, hand, reference = result.t, result.tip_position, result.reference_position
    link2, small = paper_run.link2_end_position, paper_run.small_position

    top, bottom = caught["fig3_reference.png"].axes
    assert (top.get_ylabel(), bottom.get_ylabel(), bottom.get_xlabel()) == (
        "x [m]",
        "y [m]",
        "t [s]",
    )
    assert_line(top, "r1,x", t, reference[:, 0])
    assert_line(bottom, "r1,y", t, reference[:, 1])

    axis, error_axis = caught["fig4_x_expanded.png"].axes
    window = t <= figures.EXPANDED_TIME + 1e-12
    assert window.sum() == round(figures.EXPANDED_TIME / result.dt) + 1
    assert (axis.get_ylabel(), error_axis.get_ylabel()) == ("x [m]", "x error [mm]")
    assert_line(axis, "reference x", t[window], reference[window, 0])
    assert_line(axis, "hand x", t[window], hand[window, 0])
    error = (hand[window, 0] - reference[window, 0]) * 1e3
    assert_line(error_axis, "error", t[window], error)

    (axis,) = caught["fig5_y_contributions.png"].axes
    assert axis.get_ylabel() == "y [m]"
    assert_line(axis, "y (hand)", t, hand[:, 1])
    assert_line(axis, "y1,2 (end of link 2: inner joints)", t, link2[:, 1])
    assert_line(axis, "y3,4 (hand - end of link 2: outer joints)", t, small[:, 1])
    assert_line(axis, "reference y", t, reference[:, 1])
    # the contributions add up to the hand: what the figure is drawn to show
    np.testing.assert_allclose(link2[:, 1] + small[:, 1], hand[:, 1], atol=1e-12)

    hand_axis, link2_axis, small_axis = caught["fig6_x_contributions.png"].axes
    assert_line(hand_axis, "x (hand)", t, hand[:, 0])
    assert_line(hand_axis, "reference x", t, reference[:, 0])
    assert_line(link2_axis, "x1,2 (end of link 2)", t, link2[:, 0])
    assert_line(small_axis, "x3,4 (hand - end of link 2)", t, small[:, 0])

    (axis,) = caught["fig7_joint_angles.png"].axes
    assert axis.get_ylabel() == "joint angle [deg]"
    for i in range(4):
        assert_line(axis, f"q{i + 1} (joint {i + 1})", t, np.degrees(result.q[:, i]))

    inner, outer = caught["fig8_torques.png"].axes
    assert (inner.get_ylabel(), outer.get_ylabel()) == (
        "inner torques [N m]",
        "outer torques [N m]",
    )
    for i in range(4):
        assert_line(inner if i < 2 else outer, f"u_a{i + 1}", t, result.command[:, i])


@pytest.fixture(scope="module")
def pose_run(ur5):
    tip = ur5.frame_placement(ur5.q_nominal)
    reference = Circle(tip.translation - [0.02, 0.0, 0.0], radius=0.02, period=1.0)
    reference = reference.with_orientation(tip.rotation)
    weights = Weights(
        task=[1e8] * 3 + [1e6] * 3,
        velocity=[1e4] * 3 + [1e2] * 3,
        torque=1.0 / (0.02 * ur5.effort_limits) ** 2,
    )
    controller = CartesianLQController(ur5, coordinates="pose", dt=1e-3, weights=weights)
    return simulate(ur5, controller, reference, ur5.q_nominal, duration=0.1)


def test_tracking_figures_hold_the_result_s_arrays(pose_run, tmp_path, caught):
    paths = figures.write_tracking_figures(pose_run, tmp_path, prefix="run")
    names = ["path", "position_error", "orientation_error", "joints", "torques"]
    assert [p.name for p in paths] == [f"run_{name}.png" for name in names]
    for path in paths:
        assert_png(path)
    t, tip, reference = pose_run.t, pose_run.tip_position, pose_run.reference_position

    planes = caught["run_path.png"].axes
    for axis, (i, j) in zip(planes, ((0, 1), (0, 2), (1, 2)), strict=True):
        assert (axis.get_xlabel(), axis.get_ylabel()) == (f"{'xyz'[i]} [m]", f"{'xyz'[j]} [m]")
        assert_line(axis, "reference", reference[:, i], reference[:, j])
        assert_line(axis, "tip", tip[:, i], tip[:, j])
        assert_line(axis, "start", tip[:1, i], tip[:1, j])

    (axis,) = caught["run_position_error.png"].axes
    assert axis.get_ylabel() == "position error [mm]"
    error = pose_run.position_error * 1e3
    for i in range(3):
        assert_line(axis, f"e_{'xyz'[i]}", t, error[:, i])
    assert_line(axis, "|e|", t, np.linalg.norm(error, axis=1))

    (axis,) = caught["run_orientation_error.png"].axes
    assert axis.get_ylabel() == "orientation error [deg]"
    (line,) = axis.get_lines()
    np.testing.assert_array_equal(line.get_ydata(), np.degrees(pose_run.orientation_error))

    for name, values, ylabel in (
        ("run_joints.png", pose_run.q, "joint position [rad]"),
        ("run_torques.png", pose_run.command, "command u_a [N m]"),
    ):
        (axis,) = caught[name].axes
        assert axis.get_ylabel() == ylabel
        for i in range(values.shape[1]):
            assert_line(axis, f"joint {i + 1}", t, values[:, i])


def test_a_result_without_orientation_has_no_orientation_figure(paper_run, tmp_path):
    paths = figures.write_tracking_figures(paper_run.result, tmp_path)
    assert [p.name for p in paths] == [
        "track_path.png",
        "track_position_error.png",
        "track_joints.png",
        "track_torques.png",
    ]
