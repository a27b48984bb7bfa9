"""Figures of a run as PNG files (matplotlib, Agg backend: works headless).

:func:`write_paper_figures` draws the equivalents of the paper's figures 3-8 from a
:class:`~cartesian_lq.studies.paper.PaperRun`; :func:`write_tracking_figures` draws any
:class:`~cartesian_lq.simulation.SimulationResult` (the ``track`` command).
matplotlib is imported when a figure is drawn, not when this module is imported.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..simulation import SimulationResult
    from .paper import PaperRun

__all__ = ["PAPER_FIGURES", "write_paper_figures", "write_tracking_figures"]

PAPER_FIGURES = (
    "fig3_reference.png",
    "fig4_x_expanded.png",
    "fig5_y_contributions.png",
    "fig6_x_contributions.png",
    "fig7_joint_angles.png",
    "fig8_torques.png",
)
"""File names written by :func:`write_paper_figures`, in the paper's order."""

EXPANDED_TIME = 0.4
"""End of the expanded time scale of figure 4 [s] (two periods of the x motion)."""

_DPI = 120


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(figure: Figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=_DPI)
    _pyplot().close(figure)
    return path


def _joint_labels(count: int) -> list[str]:
    return [f"joint {i + 1}" for i in range(count)]


# ------------------------------------------------------------------- the paper
def write_paper_figures(run: PaperRun, out_dir: str | Path) -> list[Path]:
    """Write the equivalents of figures 3-8 of the paper into ``out_dir``.

    Figures: 3 the reference (x and y against t); 4 x and its reference over
    0-0.4 s with the error [mm] on a second axis; 5 y with the contributions of the
    inner joints (y of the end of link 2) and the outer joints (hand relative to it);
    6 the same for x; 7 joint angles [deg]; 8 torques [N m].

    Args:
        run: the paper's experiment, run.
        out_dir: the folder written (created if missing).

    Returns:
        The paths written, in the order of :data:`PAPER_FIGURES`.
    """
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = run.result
    t = result.t
    hand, reference = result.tip_position, result.reference_position
    link2, small = run.link2_end_position, run.small_position
    title = f"riccati={run.riccati}, feedforward={run.feedforward}, dt={run.dt * 1e3:g} ms"
    paths = []

    figure, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    axes[0].plot(t, reference[:, 0], label="r1,x")
    axes[0].set_ylabel("x [m]")
    axes[1].plot(t, reference[:, 1], label="r1,y", color="C1")
    axes[1].set_ylabel("y [m]")
    axes[1].set_xlabel("t [s]")
    axes[0].set_title("Fig. 3: reference")
    for axis in axes:
        axis.grid(True)
        axis.legend(loc="best")
    paths.append(_save(figure, out / PAPER_FIGURES[0]))

    figure, axis = plt.subplots(figsize=(7, 4.5))
    window = t <= EXPANDED_TIME + 1e-12
    axis.plot(t[window], reference[window, 0], "--", label="reference x")
    axis.plot(t[window], hand[window, 0], label="hand x")
    axis.set_xlabel("t [s]")
    axis.set_ylabel("x [m]")
    axis.grid(True)
    error_axis = axis.twinx()
    error_axis.plot(
        t[window], (hand[window, 0] - reference[window, 0]) * 1e3, color="C3", label="error"
    )
    error_axis.set_ylabel("x error [mm]", color="C3")
    lines = axis.get_lines() + error_axis.get_lines()
    axis.legend(lines, [line.get_label() for line in lines], loc="best")
    axis.set_title(f"Fig. 4: x and reference, expanded time scale\n{title}")
    paths.append(_save(figure, out / PAPER_FIGURES[1]))

    figure, axis = plt.subplots(figsize=(7, 4.5))
    axis.plot(t, hand[:, 1], label="y (hand)")
    axis.plot(t, link2[:, 1], label="y1,2 (end of link 2: inner joints)")
    axis.plot(t, small[:, 1], label="y3,4 (hand - end of link 2: outer joints)")
    axis.plot(t, reference[:, 1], "k:", label="reference y")
    axis.set_xlabel("t [s]")
    axis.set_ylabel("y [m]")
    axis.grid(True)
    axis.legend(loc="best")
    axis.set_title("Fig. 5: y and the contributions of the inner and outer joints")
    paths.append(_save(figure, out / PAPER_FIGURES[2]))

    figure, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6.5))
    axes[0].plot(t, reference[:, 0], "k:", label="reference x")
    for axis, values, label in (
        (axes[0], hand[:, 0], "x (hand)"),
        (axes[1], link2[:, 0], "x1,2 (end of link 2)"),
        (axes[2], small[:, 0], "x3,4 (hand - end of link 2)"),
    ):
        axis.plot(t, values, label=label)
        axis.set_ylabel("x [m]")
        axis.grid(True)
        axis.legend(loc="best")
    axes[2].set_xlabel("t [s]")
    axes[0].set_title("Fig. 6: x and the contributions of the inner and outer joints")
    paths.append(_save(figure, out / PAPER_FIGURES[3]))

    figure, axis = plt.subplots(figsize=(7, 4.5))
    for i, label in enumerate(_joint_labels(result.q.shape[1])):
        axis.plot(t, np.degrees(result.q[:, i]), label=f"q{i + 1} ({label})")
    axis.set_xlabel("t [s]")
    axis.set_ylabel("joint angle [deg]")
    axis.grid(True)
    axis.legend(loc="best")
    axis.set_title("Fig. 7: joint angles")
    paths.append(_save(figure, out / PAPER_FIGURES[4]))

    figure, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    for i in range(result.command.shape[1]):
        axis = axes[0] if i < 2 else axes[1]
        axis.plot(t, result.command[:, i], label=f"u_a{i + 1}")
    axes[0].set_ylabel("inner torques [N m]")
    axes[1].set_ylabel("outer torques [N m]")
    axes[1].set_xlabel("t [s]")
    axes[0].set_title("Fig. 8: control vector (joint torques)")
    for axis in axes:
        axis.grid(True)
        axis.legend(loc="best")
    paths.append(_save(figure, out / PAPER_FIGURES[5]))
    return paths


# ----------------------------------------------------------------- any arm
def write_tracking_figures(
    result: SimulationResult, out_dir: str | Path, prefix: str = "track"
) -> list[Path]:
    """Write the figures of a tracking run into ``out_dir``.

    Files (``<prefix>_<name>.png``): ``path`` (tip path and reference projected on
    the three base planes [m]), ``position_error`` (components and norm [mm]),
    ``orientation_error`` (angle [deg], only with an orientation reference),
    ``joints`` (joint positions [rad]) and ``torques`` (commands [N m]).

    Args:
        result: the run.
        out_dir: the folder written (created if missing).
        prefix: the start of every file name.

    Returns:
        The paths written.
    """
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.t
    tip, reference = result.tip_position, result.reference_position
    paths = []

    figure, axes = plt.subplots(1, 3, figsize=(12, 4))
    for axis, (i, j) in zip(axes, ((0, 1), (0, 2), (1, 2)), strict=True):
        axis.plot(reference[:, i], reference[:, j], "k--", label="reference")
        axis.plot(tip[:, i], tip[:, j], label="tip")
        axis.plot(tip[:1, i], tip[:1, j], "o", color="C0", label="start")
        axis.set_xlabel(f"{'xyz'[i]} [m]")
        axis.set_ylabel(f"{'xyz'[j]} [m]")
        axis.set_aspect("equal", adjustable="datalim")
        axis.grid(True)
    axes[0].legend(loc="best")
    axes[1].set_title(f"tip path ({result.meta.get('arm', '')})")
    paths.append(_save(figure, out / f"{prefix}_path.png"))

    figure, axis = plt.subplots(figsize=(7, 4.5))
    error = result.position_error * 1e3
    for i in range(3):
        axis.plot(t, error[:, i], label=f"e_{'xyz'[i]}")
    axis.plot(t, np.linalg.norm(error, axis=1), "k", label="|e|")
    axis.set_xlabel("t [s]")
    axis.set_ylabel("position error [mm]")
    axis.grid(True)
    axis.legend(loc="best")
    axis.set_title("tip position error")
    paths.append(_save(figure, out / f"{prefix}_position_error.png"))

    orientation = result.orientation_error
    if orientation is not None:
        figure, axis = plt.subplots(figsize=(7, 4.5))
        axis.plot(t, np.degrees(orientation))
        axis.set_xlabel("t [s]")
        axis.set_ylabel("orientation error [deg]")
        axis.grid(True)
        axis.set_title("tip orientation error (angle of R_ref^T R_tip)")
        paths.append(_save(figure, out / f"{prefix}_orientation_error.png"))

    paths.append(
        _per_joint(
            t, result.q, "joint position [rad]", "joint positions", out / f"{prefix}_joints.png"
        )
    )
    paths.append(
        _per_joint(
            t,
            result.command,
            "command u_a [N m]",
            "actuator commands",
            out / f"{prefix}_torques.png",
        )
    )
    return paths


def _per_joint(t: np.ndarray, values: np.ndarray, ylabel: str, title: str, path: Path) -> Path:
    """One line per joint of ``values`` (K, nv) against t [s], saved to ``path``."""
    figure, axis = _pyplot().subplots(figsize=(7, 4.5))
    for i, label in enumerate(_joint_labels(values.shape[1])):
        axis.plot(t, values[:, i], label=label)
    axis.set_xlabel("t [s]")
    axis.set_ylabel(ylabel)
    axis.grid(True)
    axis.legend(loc="best", fontsize="small")
    axis.set_title(title)
    return _save(figure, path)
