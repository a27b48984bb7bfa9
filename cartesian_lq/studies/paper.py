"""The seed paper's experiment (section 4), held exactly in one place, and its claims.

The experiment: the catalog arm ``four_link_planar`` (two 1 m, 20 kg links carrying two
0.1 m, 1 kg links, joint axes along z), planar task coordinates of the hand (x, y), the
extra coordinates of eq. (16) x̃1 = hand relative to the end of link 2 with
r̃1 = [0.1414, 0] m, the weights of :meth:`Weights.paper`, the reference of
:class:`PaperReference` and the start q = (30°, −60°, 75°, −90°) at rest.

Choices the paper leaves open, made here and reported with every run:

* The sample time: the paper gives none. Default 1 ms (a common servo rate), a
  parameter.
* The duration: the figures are lost. Default 1 s, five periods of the 0.2 s x
  oscillation, long enough to see the start-up and the steady motion.
* The start-up: the arm starts at rest while the reference starts with a velocity of
  0.1 m/s in y, so every "steady" measure is taken over t >= 0.2 s (one period of the
  x oscillation), :data:`START_UP`.
* "Amplitude" in "the end of link 2 moves with an amplitude of 3 mm while the small
  manipulator has an amplitude of 20 mm" is read as peak-to-peak. The hand's x is the
  sum of the two contributions and its reference moves 20 mm peak-to-peak (10 mm
  amplitude); with the half-swing reading the small manipulator would swing 40 mm, and
  link 2 would have to cancel 20 mm of it, contradicting its 3 mm. The swing is
  measured as the peak-to-peak of the 5 Hz component over t >= 0.2 s, with the slow
  drift fitted out (:func:`oscillation_peak_to_peak`): the end of link 2 also moves
  slowly in x while the arm travels 0.1 m/s in y, which the paper's "amplitude" of the
  fast motion does not mean. The plain max − min is reported too.

The default run is the method as printed (``riccati=Warm()``, ``model=Paper()``).
Its control deviation is not the paper's < 0.2 mm: the stationary costate of eq. (14)
is h = [Q22 r2 / dt; 0], whose feedforward Γᵀh is exactly zero, so the reference's
motion is followed through the position error alone (see :mod:`cartesian_lq.lq`).
``model=Moving()`` puts the reference's motion into the model and reaches it.
The claims table reports what was measured; nothing here is tuned toward the paper.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._checks import positive_float
from ..arm import Arm
from ..catalog import load_arm
from ..controller import CartesianLQController, Paper, ReferenceModel, RiccatiScheme
from ..controller.schemes import scheme_record
from ..coordinates import RelativePosition
from ..references import PaperReference
from ..simulation import SimulationResult, simulate
from ..weights import Weights

__all__ = [
    "ARM_NAME",
    "CLAIM_FACTOR",
    "DEFAULT_DT",
    "DEFAULT_DURATION",
    "LINK2_END",
    "MODERATE_TORQUE_NM",
    "Q0_DEG",
    "SHARE_TIME",
    "SMALL_REFERENCE",
    "START_UP",
    "Claim",
    "PaperRun",
    "claims",
    "format_claims_table",
    "format_summary",
    "oscillation_peak_to_peak",
    "paper_arm",
    "paper_controller",
    "paper_extra",
    "paper_initial_configuration",
    "paper_reference",
    "run_paper_experiment",
    "summary",
]

ARM_NAME = "four_link_planar"
"""Catalog name of the paper's arm."""

LINK2_END = "link2_end"
"""Frame at the end of link 2, the base of the small manipulator."""

HAND = "hand"
"""Frame at the end of link 4, the tracked point."""

Q0_DEG = (30.0, -60.0, 75.0, -90.0)
"""Initial configuration q(0) [deg]; the arm starts at rest."""

SMALL_REFERENCE = (0.1414, 0.0)
"""r̃1: reference of the hand relative to the end of link 2 [m]."""

DEFAULT_DT = 1e-3
"""Sample time [s] (not in the paper; a common servo rate)."""

DEFAULT_DURATION = 1.0
"""Simulated time [s]: five periods of the 0.2 s x oscillation."""

START_UP = 0.2
"""Start of the steady part [s]: one period of the x oscillation."""

SHARE_TIME = 0.05
"""Time [s] at which the share of the outer joints in the y displacement is measured."""

CLAIMED_DEVIATION_MM = 0.2
CLAIMED_LINK2_X_MM = 3.0
CLAIMED_SMALL_X_MM = 20.0
CLAIM_FACTOR = 2.0
"""An "about v" claim holds if the measured value is within a factor 2 of v."""

MODERATE_TORQUE_NM = 100.0
"""A peak torque is "moderate" if below this and below the joint's effort limit [N m]."""


# ------------------------------------------------------------------- the setup
def paper_arm() -> Arm:
    """The four-link planar arm of section 4 (catalog ``four_link_planar``)."""
    return load_arm(ARM_NAME)


def paper_extra() -> tuple[RelativePosition]:
    """x̃1 of section 4: the hand relative to the end of link 2, (x, y), r̃1 = [0.1414, 0]."""
    return (RelativePosition(HAND, LINK2_END, "xy", reference=np.array(SMALL_REFERENCE)),)


def paper_reference() -> PaperReference:
    """r1 = [1.883 + 0.01 sin(2π t / 0.2 − π/2), 0.1 t] [m], r2 = dr1/dt (no fade-in)."""
    return PaperReference()


def paper_initial_configuration() -> np.ndarray:
    """q(0) = (30°, −60°, 75°, −90°) [rad], shape (4,)."""
    return np.radians(np.array(Q0_DEG))


def paper_controller(
    arm: Arm,
    *,
    dt: float = DEFAULT_DT,
    riccati: str | RiccatiScheme = "warm",
    model: ReferenceModel | None = None,
    implementation: str = "compiled",
) -> CartesianLQController:
    """The controller of section 4 with the given solver settings (defaults: as printed).

    Args:
        arm: the four-link arm (:func:`paper_arm`).
        dt: sample time [s], > 0.
        riccati: the Riccati scheme (:class:`CartesianLQController`); the paper's is
            ``Warm()``, its preview ``Preview(N, sweep="riccati")``.
        model: the reference model; default (None) ``Paper()``, eq. (8)-(14) as printed.
        implementation: the step's implementation (:class:`CartesianLQController`):
            ``"compiled"`` or ``"numpy"``.
    """
    return CartesianLQController(
        arm,
        coordinates="planar",
        dt=dt,
        weights=Weights.paper(),
        extra=paper_extra(),
        riccati=riccati,
        model=Paper() if model is None else model,
        implementation=implementation,
    )


# ----------------------------------------------------------------------- a run
@dataclass(frozen=True)
class PaperRun:
    """One run of the paper's experiment.

    Attributes:
        result: the closed-loop record.
        link2_end_position: origin of the end of link 2 per sample, shape (K, 3) [m]
            (the contribution of the inner joints to the hand position).
        dt: sample time [s].
        duration: simulated time [s].
        riccati, iterations, feedforward, horizon, costate: controller settings.
        effort_limit: the arm's effort limits, shape (nv,) [N m].
    """

    result: SimulationResult
    link2_end_position: np.ndarray
    dt: float
    duration: float
    riccati: str
    iterations: int
    feedforward: str
    horizon: int | None
    costate: str
    effort_limit: np.ndarray

    @property
    def small_position(self) -> np.ndarray:
        """Hand relative to the end of link 2 (outer joints' contribution), (K, 3) [m]."""
        return self.result.tip_position - self.link2_end_position

    @classmethod
    def from_result(cls, result: SimulationResult, arm: Arm | None = None) -> PaperRun:
        """Rebuild a run from a (saved and loaded) result of the paper's experiment.

        Args:
            result: the result of the paper's experiment.
            arm: the four-link arm; default loaded from the catalog.
        """
        arm = arm if arm is not None else paper_arm()
        settings = result.meta.get("settings", {})
        return cls(
            result=result,
            link2_end_position=arm.frame_positions(result.q, LINK2_END),
            dt=float(result.dt),
            duration=float(result.meta.get("duration", result.t[-1] + result.dt)),
            riccati=str(settings.get("riccati", "warm")),
            iterations=int(settings.get("iterations", 2)),
            feedforward=str(settings.get("feedforward", "paper")),
            horizon=settings.get("horizon"),
            costate=str(settings.get("costate", "passes")),
            effort_limit=np.asarray(arm.effort_limits, dtype=float),
        )


def run_paper_experiment(
    *,
    dt: float = DEFAULT_DT,
    duration: float = DEFAULT_DURATION,
    riccati: str | RiccatiScheme = "warm",
    model: ReferenceModel | None = None,
    substeps: int = 2,
    implementation: str = "compiled",
    progress: bool | Callable[[int, int], None] = False,
) -> PaperRun:
    """Simulate section 4 of the paper.

    Args:
        dt: sample time [s], > 0.
        duration: simulated time [s], > 0.
        riccati: the Riccati scheme: ``Warm()`` (the paper, ``"warm"``), ``Exact()`` or
            a :class:`Preview` (the paper's is ``Preview(N, sweep="riccati")``).
        model: the reference model; default (None) ``Paper()`` (eq. 8-14 as printed).
        substeps: RK4 steps of the plant per sample (:func:`simulate`), >= 1.
        implementation: the controller step's implementation: ``"compiled"`` (numba)
            or ``"numpy"`` (:class:`CartesianLQController`).
        progress: show a progress bar, or a callback ``(k, K)``.

    Returns:
        The :class:`PaperRun`.

    Raises:
        ParameterError: a bad dt, duration, substeps or controller setting.
    """
    duration = positive_float("duration", duration)
    arm = paper_arm()
    controller = paper_controller(
        arm, dt=dt, riccati=riccati, model=model, implementation=implementation
    )
    result = simulate(
        arm,
        controller,
        paper_reference(),
        paper_initial_configuration(),
        duration=duration,
        substeps=substeps,
        progress=progress,
    )
    record = scheme_record(controller.scheme)
    return PaperRun(
        result=result,
        link2_end_position=arm.frame_positions(result.q, LINK2_END),
        dt=controller.dt,
        duration=duration,
        riccati=record["riccati"],  # type: ignore[arg-type]
        iterations=record["iterations"],  # type: ignore[arg-type]
        feedforward=controller.model.name,
        horizon=controller.horizon,
        costate=record["costate"],  # type: ignore[arg-type]
        effort_limit=np.asarray(arm.effort_limits, dtype=float),
    )


# --------------------------------------------------------------------- summary
def _peak_to_peak_mm(values: np.ndarray) -> float:
    return float(np.ptp(values) * 1e3) if values.size else math.nan


def oscillation_peak_to_peak(t: np.ndarray, values: np.ndarray, period: float) -> float:
    """Peak-to-peak of the component of ``values`` at the period ``period``, same unit.

    Least-squares fit of ``a0 + a1 t + a2 t² + A sin(ωt) + B cos(ωt)``, ω = 2π/period,
    returning 2 √(A² + B²). The quadratic absorbs the slow motion (the arm travels in y,
    which moves the end of link 2 slowly in x too). NaN with fewer than 5 samples.

    Args:
        t: times, shape (K,) [s].
        values: signal, shape (K,).
        period: period of the oscillation [s].
    """
    if t.size < 5:
        return math.nan
    omega = 2.0 * math.pi / period
    tc = t - t.mean()
    basis = np.column_stack((np.ones_like(tc), tc, tc**2, np.sin(omega * t), np.cos(omega * t)))
    coefficients = np.linalg.lstsq(basis, values, rcond=None)[0]
    return float(2.0 * math.hypot(coefficients[3], coefficients[4]))


def _share(part: np.ndarray, whole: np.ndarray, k: int) -> float:
    """(part(k) − part(0)) / (whole(k) − whole(0)); NaN if the whole has not moved."""
    moved = whole[k] - whole[0]
    return float((part[k] - part[0]) / moved) if abs(moved) > 1e-12 else math.nan


def summary(run: PaperRun) -> dict[str, object]:
    """The measured numbers of a run (JSON-ready; lengths in mm, torques in N m).

    Keys:
        dt, duration, riccati, iterations, feedforward, horizon, costate: settings.
        start_up_s: t from which the steady measures are taken (:data:`START_UP`).
        max_error_x_mm, max_error_y_mm: max |hand − r1| in x, y over t >= start-up.
        rms_error_mm: RMS of the xy error distance over t >= start-up.
        max_error_mm_whole_run: max xy error distance over the whole run.
        link2_x_peak_to_peak_mm, small_x_peak_to_peak_mm: peak-to-peak of the 0.2 s
            (5 Hz) component, over t >= start-up, of the x of the end of link 2 and of
            the hand's x relative to it (:func:`oscillation_peak_to_peak`: the slow
            drift is fitted out).
        hand_x_peak_to_peak_mm, reference_x_peak_to_peak_mm: the same for the hand
            and the reference (20 mm).
        link2_x_raw_peak_to_peak_mm, small_x_raw_peak_to_peak_mm: plain max − min
            over t >= start-up, slow drift included.
        x_period_s: period of the x oscillation [s].
        outer_share_of_y_at_50ms: (ỹ(t) − ỹ(0)) / (y(t) − y(0)) at t = 50 ms, the
            share of the hand's y displacement made by the outer joints.
        inner_share_of_y_at_end: (y₂(T) − y₂(0)) / (y(T) − y(0)) at the last sample,
            y₂ the y of the end of link 2.
        peak_torque_Nm, rms_torque_Nm, effort_limit_Nm: per joint.
        saturated_fraction, all_finite, diverged.
        step_time_us_median, step_time_us_p99: controller time per sample [µs].

    Args:
        run: the run.
    """
    result = run.result
    steady = result.after(START_UP)
    error = result.position_error
    distance = np.linalg.norm(error[:, :2], axis=1)
    hand, link2, small = result.tip_position, run.link2_end_position, run.small_position
    k_share = min(round(SHARE_TIME / result.dt), result.t.size - 1)
    metrics = result.metrics()

    period = paper_reference().period

    def oscillation_mm(values: np.ndarray) -> float:
        return oscillation_peak_to_peak(result.t[steady], values[steady], period) * 1e3

    def steady_max(values: np.ndarray) -> float:
        return float(np.max(np.abs(values[steady])) * 1e3) if steady.any() else math.nan

    return {
        "dt": run.dt,
        "duration": run.duration,
        "riccati": run.riccati,
        "iterations": run.iterations,
        "feedforward": run.feedforward,
        "horizon": run.horizon,
        "costate": run.costate,
        "start_up_s": START_UP,
        "max_error_x_mm": steady_max(error[:, 0]),
        "max_error_y_mm": steady_max(error[:, 1]),
        "rms_error_mm": float(np.sqrt(np.mean(distance[steady] ** 2)) * 1e3)
        if steady.any()
        else math.nan,
        "max_error_mm_whole_run": float(distance.max() * 1e3),
        "link2_x_peak_to_peak_mm": oscillation_mm(link2[:, 0]),
        "small_x_peak_to_peak_mm": oscillation_mm(small[:, 0]),
        "hand_x_peak_to_peak_mm": oscillation_mm(hand[:, 0]),
        "reference_x_peak_to_peak_mm": oscillation_mm(result.reference_position[:, 0]),
        "link2_x_raw_peak_to_peak_mm": _peak_to_peak_mm(link2[steady, 0]),
        "small_x_raw_peak_to_peak_mm": _peak_to_peak_mm(small[steady, 0]),
        "x_period_s": period,
        "outer_share_of_y_at_50ms": _share(small[:, 1], hand[:, 1], k_share),
        "share_time_s": float(result.t[k_share]),
        "inner_share_of_y_at_end": _share(link2[:, 1], hand[:, 1], result.t.size - 1),
        "peak_torque_Nm": metrics["peak_torque_Nm"],
        "rms_torque_Nm": metrics["rms_torque_Nm"],
        "effort_limit_Nm": [float(v) for v in run.effort_limit],
        "saturated_fraction": metrics["saturated_fraction"],
        "all_finite": metrics["all_finite"],
        "diverged": metrics["diverged"],
        "step_time_us_median": metrics["step_time_us_median"],
        "step_time_us_p99": metrics["step_time_us_p99"],
    }


# ---------------------------------------------------------------------- claims
@dataclass(frozen=True)
class Claim:
    """One claim of the paper, checked against a run.

    Attributes:
        text: the claim, as the paper makes it.
        measured: what the run measured, formatted with units.
        holds: whether the measured values satisfy the stated criterion.
        note: the criterion, and how the measured value was obtained.
    """

    text: str
    measured: str
    holds: bool
    note: str


def _about(measured: float, claimed: float) -> bool:
    return bool(
        np.isfinite(measured) and claimed / CLAIM_FACTOR <= measured <= claimed * CLAIM_FACTOR
    )


def _number(value: object) -> float:
    """A summary value as a float (the values are numbers written by :func:`summary`)."""
    return float(value)  # type: ignore[arg-type]


def claims(values: dict[str, object]) -> list[Claim]:
    """Check the paper's section-4 claims against :func:`summary` values.

    Every verdict is computed from ``values``; the criteria are stated in each note.

    Args:
        values: what :func:`summary` returns for a run.
    """
    start = f"t >= {values['start_up_s']:g} s"
    ex, ey = _number(values["max_error_x_mm"]), _number(values["max_error_y_mm"])
    deviation = max(ex, ey)
    link2 = _number(values["link2_x_peak_to_peak_mm"])
    small = _number(values["small_x_peak_to_peak_mm"])
    outer = _number(values["outer_share_of_y_at_50ms"])
    inner = _number(values["inner_share_of_y_at_end"])
    peaks = np.asarray(values["peak_torque_Nm"], dtype=float)
    limits = np.asarray(values["effort_limit_Nm"], dtype=float)
    moderate = bool(np.all(peaks < limits) and np.all(peaks < MODERATE_TORQUE_NM))
    factor = f"within a factor {CLAIM_FACTOR:g}"
    share_t = f"{_number(values['share_time_s']) * 1e3:g} ms"
    return [
        Claim(
            "control deviation below 0.2 mm",
            f"x {ex:.3f} mm, y {ey:.3f} mm",
            bool(deviation < CLAIMED_DEVIATION_MM),
            f"max |hand - r1| in x and in y over {start} (after the start from rest), "
            f"both < {CLAIMED_DEVIATION_MM:g} mm",
        ),
        Claim(
            "the end of link 2 moves about 3 mm in x",
            f"{link2:.2f} mm peak-to-peak",
            _about(link2, CLAIMED_LINK2_X_MM),
            f"peak-to-peak of the 5 Hz part of x(link2_end) over {start}, {factor} of "
            f"{CLAIMED_LINK2_X_MM:g} mm ('amplitude' read as peak-to-peak; raw max - min "
            f"{_number(values['link2_x_raw_peak_to_peak_mm']):.2f} mm)",
        ),
        Claim(
            "the small manipulator moves about 20 mm in x",
            f"{small:.2f} mm peak-to-peak",
            _about(small, CLAIMED_SMALL_X_MM),
            f"peak-to-peak of the 5 Hz part of x(hand) - x(link2_end) over {start}, "
            f"{factor} of {CLAIMED_SMALL_X_MM:g} mm (hand "
            f"{_number(values['hand_x_peak_to_peak_mm']):.1f} mm, reference "
            f"{_number(values['reference_x_peak_to_peak_mm']):.1f} mm)",
        ),
        Claim(
            "the outer joints take the initial y movement",
            f"outer share {outer:.2f} at {share_t}",
            bool(np.isfinite(outer) and outer > 0.5),
            f"(y~(t) - y~(0)) / (y(t) - y(0)) at t = {share_t} > 0.5",
        ),
        Claim(
            "the inner joints take the slow, large y movement",
            f"inner share {inner:.2f} at t = {_number(values['duration']):g} s",
            bool(np.isfinite(inner) and inner > 0.5),
            "(y(link2_end)(T) - y(link2_end)(0)) / (y(T) - y(0)) at the last sample > 0.5",
        ),
        Claim(
            "moderate torques",
            "peak " + ", ".join(f"{p:.2f}" for p in peaks) + " N m",
            moderate,
            f"every peak |u_a| below the joint's effort limit and below {MODERATE_TORQUE_NM:g} N m",
        ),
    ]


def format_claims_table(items: list[Claim]) -> str:
    """A plain-text table: claim, measured, holds, criterion.

    Args:
        items: what :func:`claims` returns.
    """
    header = ("claim of the paper", "measured", "holds", "criterion")
    rows = [(c.text, c.measured, "yes" if c.holds else "NO", c.note) for c in items]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(3)]
    lines = []
    for row in [header, *rows]:
        cells = [row[i].ljust(widths[i]) for i in range(3)]
        lines.append("  ".join([*cells, row[3]]).rstrip())
    lines.insert(1, "  ".join("-" * w for w in [*widths, len(header[3])]))
    return "\n".join(lines)


def format_summary(values: dict[str, object]) -> str:
    """The summary as ``key: value`` lines (floats to 4 significant digits).

    Args:
        values: what :func:`summary` returns.
    """

    def show(value: object) -> str:
        if isinstance(value, float):
            return f"{value:.4g}"
        if isinstance(value, list):
            return "[" + ", ".join(show(v) for v in value) + "]"
        return str(value)

    width = max(len(key) for key in values)
    return "\n".join(f"{key.ljust(width)}  {show(value)}" for key, value in values.items())
