"""The nonlinear plant and simulate(): energy, analytic dynamics, ZOH, variants, storage, errors.

Tolerances are stated where they are used. The energy tests integrate the free arm (zero
torque, no friction) for 1 s at dt = 1 ms with 4 RK4 substeps (h = 0.25 ms): the
four-link arm keeps its energy to a relative drift < 1e-9 (measured ~1e-14); the
spatial macro-mini arm, whose light positioner spins past 100 rad/s under gravity,
to < 1e-6 (measured 1.2e-7), falling with the 4th power of h.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import analytic_four_link as afl
import numpy as np
import pytest

from cartesian_lq import (
    Actuators,
    CartesianLQController,
    Moving,
    NonFiniteError,
    ParameterError,
    RelativePosition,
    ShapeError,
    Weights,
    load_arm,
)
from cartesian_lq.references import PaperReference, ReferenceSample, ReferenceWindow
from cartesian_lq.simulation import (
    Controller,
    DiagnosticsCapable,
    Plant,
    PreviewCapable,
    SensorNoise,
    SimulationResult,
    TaskSpaceCapable,
    simulate,
)

HERE = Path(__file__).resolve().parent

Q_PAPER = np.deg2rad([30.0, -60.0, 75.0, -90.0])
ENERGY_DRIFT_TOL = 1e-9
DYNAMICS_RTOL = 1e-10


@pytest.fixture(scope="module")
def spatial():
    return load_arm("macro_mini_spatial")


class ScriptedController:
    """A controller that returns a scripted command sequence (one row per step)."""

    def __init__(self, commands: np.ndarray, dt: float = 1e-3) -> None:
        self.commands = np.atleast_2d(commands)
        self.dt = dt
        self.k = 0

    @property
    def needs_window(self) -> bool:
        return False

    def step_reference(self, q, v, reference):
        command = self.commands[min(self.k, len(self.commands) - 1)]
        self.k += 1
        return command

    def reset(self) -> None:
        self.k = 0


def paper_controller(arm, dt=1e-3):
    return CartesianLQController(
        arm,
        coordinates="planar",
        dt=dt,
        weights=Weights.paper(),
        extra=[RelativePosition("hand", "link2_end", "xy", reference=[0.1414, 0.0])],
        model=Moving(),
    )


# --------------------------------------------------------------------------- energy
def _energy_drift(arm, substeps: int) -> tuple[float, float]:
    """Max relative energy drift over 1 s (dt = 1 ms) of the free arm, and its peak speed."""
    plant = Plant(arm)
    rng = np.random.default_rng(7)
    q = np.asarray(arm.q_nominal, dtype=float)
    v = rng.normal(0.0, 1.0, arm.nv)
    zero = np.zeros(arm.nv)
    e0 = plant.energy(q, v)
    drift, speed = 0.0, 0.0
    for _ in range(1000):
        q, v = plant.integrate(q, v, zero, 1e-3, substeps)
        drift = max(drift, abs(plant.energy(q, v) - e0) / abs(e0))
        speed = max(speed, float(np.max(np.abs(v))))
    return drift, speed


def test_free_four_link_arm_conserves_energy(four_link):
    """Planar, no gravity, speeds about 1 rad/s: drift at round-off level (measured ~1e-14)."""
    assert not np.any(four_link.damping), "the energy test needs an arm without friction"
    drift, speed = _energy_drift(four_link, 4)
    assert drift < ENERGY_DRIFT_TOL, (
        f"relative energy drift over 1 s is {drift:.3e} >= {ENERGY_DRIFT_TOL:g}"
    )
    assert speed > 0.1, "the arm must actually move for the test to mean anything"


def test_free_spatial_arm_conserves_energy_to_rk4_order(spatial):
    """With gravity the light positioner of macro_mini_spatial spins up past 100 rad/s, so
    the drift is RK4 truncation error (measured 1.2e-7 with 4 substeps, 7e-9 with 8): it must
    stay below 1e-6 and fall by more than 10 (order 4: 16) when the substeps double."""
    assert not np.any(spatial.damping)
    drift4, speed = _energy_drift(spatial, 4)
    drift8, _ = _energy_drift(spatial, 8)
    assert speed > 10.0
    assert drift4 < 1e-6, f"relative energy drift {drift4:.3e} >= 1e-6 with 4 substeps"
    assert drift8 < drift4 / 10.0, f"drift {drift4:.3e} -> {drift8:.3e}: not 4th order"


def test_simulate_free_arm_with_zero_controller_conserves_energy(four_link):
    """The same through simulate(): a zero command, the recorded states keep their energy."""
    plant = Plant(four_link)
    v0 = np.array([1.0, -0.5, 2.0, -3.0])
    result = simulate(
        four_link,
        ScriptedController(np.zeros(4)),
        PaperReference(),
        Q_PAPER,
        v0=v0,
        duration=1.0,
    )
    energy = np.array([plant.energy(q, v) for q, v in zip(result.q, result.v, strict=True)])
    drift = np.max(np.abs(energy - energy[0])) / energy[0]
    assert drift < ENERGY_DRIFT_TOL, f"relative drift {drift:.3e} >= {ENERGY_DRIFT_TOL:g}"


# ------------------------------------------------------------- analytic four-link model
def test_plant_forward_dynamics_match_the_analytic_model(four_link):
    """q̈ = T⁻¹ ω̇ with ω̇ from eq. (19), ω = T q̇, u_a ordinary joint torques."""
    plant = Plant(four_link)
    rng = np.random.default_rng(20240518)
    T_inv = np.linalg.inv(afl.T)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 4)
        v = rng.normal(0.0, 2.0, 4)
        u = rng.uniform(-100.0, 100.0, 4)
        expected = T_inv @ afl.forward_dynamics_omega(q, afl.T @ v, u)
        actual = plant.acceleration(q, v, u)
        error = np.max(np.abs(actual - expected)) / max(np.max(np.abs(expected)), 1.0)
        assert error < DYNAMICS_RTOL, (
            f"relative error {error:.3e} >= {DYNAMICS_RTOL:g} at q={q}, v={v}, u={u}:\n"
            f"plant {actual}\nanalytic {expected}"
        )


def test_one_rk4_step_matches_the_analytic_model_integrated_by_hand(four_link):
    plant = Plant(four_link)
    q, v, u, h = Q_PAPER, np.array([0.3, -0.2, 1.0, 0.5]), np.array([5.0, -3.0, 0.5, 0.1]), 1e-3

    def f(q, v):
        return np.linalg.inv(afl.T) @ afl.forward_dynamics_omega(q, afl.T @ v, u)

    a1 = f(q, v)
    a2 = f(q + 0.5 * h * v, v + 0.5 * h * a1)
    a3 = f(q + 0.5 * h * (v + 0.5 * h * a1), v + 0.5 * h * a2)
    a4 = f(q + h * (v + 0.5 * h * a2), v + h * a3)
    v_next = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    q_next = q + h / 6 * (v + 2 * (v + 0.5 * h * a1) + 2 * (v + 0.5 * h * a2) + v + h * a3)
    q_plant, v_plant = plant.integrate(q, v, u, h, 1)
    np.testing.assert_allclose(q_plant, q_next, rtol=0, atol=1e-13)
    np.testing.assert_allclose(v_plant, v_next, rtol=0, atol=1e-11)


# ----------------------------------------------------------------------------- ZOH
class RecordingPlant(Plant):
    """A plant that records the drive torque B_a u_a + τ_d of every RK4 stage.

    Ideal actuators and no disturbance: the drive is the (clipped) command itself.
    """

    def __init__(self, arm):
        super().__init__(arm)
        self.seen: list[np.ndarray] = []

    def _acceleration(self, q, v, drive):
        self.seen.append(np.array(drive))
        return super()._acceleration(q, v, drive)


def test_direct_aba_stages_equal_the_general_acceleration_path(four_link):
    """Plant calls ABA directly when nothing is added to the drive; the result is the same.

    RecordingPlant overrides _acceleration, so it takes the general path (bitwise equal).
    """
    q, v, u = Q_PAPER, np.array([0.3, -0.2, 1.0, 0.5]), np.array([5.0, -3.0, 0.5, 0.1])
    direct = Plant(four_link).integrate(q, v, u, 1e-3, 2)
    general = RecordingPlant(four_link).integrate(q, v, u, 1e-3, 2)
    np.testing.assert_array_equal(direct[0], general[0])
    np.testing.assert_array_equal(direct[1], general[1])


def test_disturbance_and_actuators_are_fixed_at_construction(four_link):
    torque = np.array([1.0, 0.0, 0.0, 0.0])
    plant = Plant(four_link, disturbance=torque)
    torque[0] = 5.0
    assert plant.disturbance[0] == 1.0
    with pytest.raises(ValueError):
        plant.disturbance[0] = 2.0
    with pytest.raises(AttributeError):
        plant.actuators = Actuators.ideal(np.full(4, 1.0))  # fixed at construction


def test_a_diverging_run_stops_and_is_flagged(four_link):
    """Unbounded actuators and 1e150 N m: the state overflows, the run stops there."""
    unbounded = Actuators.ideal(np.full(4, np.inf))
    plant = Plant(four_link, actuators=unbounded)
    commands = np.full((20, 4), 1e150)
    result = simulate(
        four_link,
        ScriptedController(commands),
        PaperReference(),
        Q_PAPER,
        duration=0.02,
        plant=plant,
    )
    assert result.diverged
    assert 1 <= result.t.size < 20, "the run stops at the first non-finite state"
    assert result.chart.shape == result.t.shape == (result.q.shape[0],)
    assert np.all(np.isfinite(result.q)), "the recorded states are the ones before divergence"
    assert not result.metrics()["all_finite"]


def test_command_is_held_over_the_period_and_clipped(four_link):
    plant = RecordingPlant(four_link)
    limits = four_link.actuators.command_limit
    command = np.array([5000.0, -3000.0, 50.0, -500.0])  # joints 1, 2, 4 above their limits
    clipped = np.clip(command, -limits, limits)
    plant.integrate(Q_PAPER, np.zeros(4), command, 1e-3, 4)
    assert len(plant.seen) == 16, "4 substeps x 4 RK4 stages"
    for seen in plant.seen:
        np.testing.assert_array_equal(seen, clipped)
    q_big, v_big = Plant(four_link).integrate(Q_PAPER, np.zeros(4), command, 1e-3, 4)
    q_ok, v_ok = Plant(four_link).integrate(Q_PAPER, np.zeros(4), clipped, 1e-3, 4)
    np.testing.assert_array_equal(q_big, q_ok)
    np.testing.assert_array_equal(v_big, v_ok)


def test_simulate_records_the_clipped_command_and_steps_with_it(four_link):
    rng = np.random.default_rng(3)
    commands = rng.uniform(-3000.0, 3000.0, (50, 4))
    limits = four_link.actuators.command_limit
    result = simulate(
        four_link,
        ScriptedController(commands),
        PaperReference(),
        Q_PAPER,
        duration=0.05,
        substeps=4,
    )
    assert result.t.shape == (50,)
    np.testing.assert_allclose(result.t, np.arange(50) * 1e-3, atol=1e-15)
    expected = np.clip(commands, -limits, limits)
    np.testing.assert_array_equal(result.command, expected)
    np.testing.assert_array_equal(result.saturated, expected != commands)
    assert result.saturated.any() and not result.saturated.all()
    plant = Plant(four_link)
    for k in range(49):  # state k+1 is state k advanced by dt under the held command k
        q, v = plant.integrate(result.q[k], result.v[k], result.command[k], 1e-3, 4)
        np.testing.assert_array_equal(result.q[k + 1], q)
        np.testing.assert_array_equal(result.v[k + 1], v)


# ----------------------------------------------------------------- plant variants
def _robust_run(arm, seed):
    return simulate(
        arm,
        paper_controller(arm),
        PaperReference(),
        Q_PAPER,
        duration=0.2,
        plant=arm.with_inertia_scaled(1.2),
        noise=SensorNoise(position_std=1e-5, velocity_std=1e-4, seed=seed),
        disturbance=np.array([5.0, -5.0, 0.2, -0.2]),
    )


def test_scaled_plant_noise_and_disturbance_run_and_are_reproducible(four_link):
    first = _robust_run(four_link, seed=11)
    metrics = first.metrics()
    assert metrics["all_finite"] and not first.diverged
    assert first.t.size == 200
    # The loop still tracks: the 10 mm-amplitude reference is followed within 5 mm.
    assert metrics["max_position_error_mm"] < 5.0, metrics["max_position_error_mm"]
    again = _robust_run(four_link, seed=11)
    np.testing.assert_array_equal(first.q, again.q)
    np.testing.assert_array_equal(first.command, again.command)
    other = _robust_run(four_link, seed=12)
    assert np.max(np.abs(other.q - first.q)) > 0.0, "another seed must give another run"
    assert first.meta["plant"] != first.meta["arm"]


def test_the_plant_really_differs_from_the_model(four_link):
    scaled = Plant(four_link.with_inertia_scaled(1.2))
    nominal = Plant(four_link)
    u = np.array([10.0, 5.0, 0.5, 0.1])
    a_scaled = scaled.acceleration(Q_PAPER, np.zeros(4), u)
    a_nominal = nominal.acceleration(Q_PAPER, np.zeros(4), u)
    np.testing.assert_allclose(a_scaled, a_nominal / 1.2, rtol=1e-12)
    disturbed = Plant(four_link, disturbance=np.array([1.0, 0.0, 0.0, 0.0]))
    a_disturbed = disturbed.acceleration(Q_PAPER, np.zeros(4), u - np.array([1.0, 0, 0, 0]))
    np.testing.assert_allclose(a_disturbed, a_nominal, rtol=1e-12)


# ---------------------------------------------------------------------- storage
def test_save_load_round_trip(four_link, tmp_path):
    result = simulate(
        four_link, paper_controller(four_link), PaperReference(), Q_PAPER, duration=0.03
    )
    path = result.save(tmp_path / "run.npz")
    assert path.exists()
    loaded = SimulationResult.load(path)
    for name in (
        "t",
        "q",
        "v",
        "command",
        "saturated",
        "tip_position",
        "tip_rotation",
        "reference_position",
        "reference_velocity",
        "coordinates",
        "coordinate_error",
        "chart",
        "step_time",
    ):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(result, name), err_msg=name)
    assert loaded.reference_rotation is None and result.reference_rotation is None
    assert loaded.dt == result.dt
    assert loaded.diverged == result.diverged
    assert loaded.meta == result.meta
    assert loaded.metrics() == result.metrics()


def test_save_adds_the_npz_suffix(four_link, tmp_path):
    result = simulate(
        four_link, ScriptedController(np.zeros(4)), PaperReference(), Q_PAPER, duration=0.005
    )
    path = result.save(tmp_path / "run")
    assert path.name == "run.npz" and path.exists()
    np.testing.assert_array_equal(SimulationResult.load(path).q, result.q)


# ------------------------------------------------------------------ bad arguments
@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"duration": 0.0}, ParameterError, "duration"),
        ({"duration": -1.0}, ParameterError, "duration"),
        ({"duration": 0.01, "substeps": 0}, ParameterError, "substeps"),
        ({"duration": 0.01, "q0": np.zeros(3)}, ShapeError, r"q0 must have shape \(4,\)"),
        ({"duration": 0.01, "q0": [0.0, np.nan, 0.0, 0.0]}, NonFiniteError, "q0"),
        ({"duration": 0.01, "v0": np.zeros(5)}, ShapeError, "v0"),
        ({"duration": 0.01, "disturbance": np.zeros(2)}, ShapeError, "disturbance"),
    ],
)
def test_bad_arguments_raise_named_errors(four_link, kwargs, error, match):
    kwargs = dict(kwargs)
    q0 = kwargs.pop("q0", Q_PAPER)
    with pytest.raises(error, match=match):
        simulate(four_link, ScriptedController(np.zeros(4)), PaperReference(), q0, **kwargs)


def test_bad_arguments_are_value_errors(four_link):
    """Callers that only know the built-ins can still catch them."""
    with pytest.raises(ValueError):
        simulate(four_link, ScriptedController(np.zeros(4)), PaperReference(), Q_PAPER, duration=-1)


def test_saturation_flags_come_from_the_controller_that_clips_its_own_command(four_link):
    """The LQ controller saturates before the plant sees the command: its flags count."""
    from cartesian_lq import CartesianLQController, RelativePosition, Weights
    from cartesian_lq.actuators import Actuators

    tight = Actuators(np.zeros(4), np.zeros(4), np.ones(4), np.full(4, 0.5))
    controller = CartesianLQController(
        four_link,
        coordinates="planar",
        dt=1e-3,
        weights=Weights.paper(),
        extra=[RelativePosition("hand", "link2_end", "xy", reference=[0.1414, 0.0])],
        actuators=tight,
    )
    result = simulate(four_link, controller, PaperReference(), Q_PAPER, duration=0.02)
    assert result.saturated.any(), "0.5 N m limits must saturate on the paper reference"
    at_limit = np.isclose(np.abs(result.command), 0.5)
    np.testing.assert_array_equal(result.saturated, at_limit)
    assert result.metrics()["saturated_fraction"] > 0.0


@pytest.mark.parametrize(
    ("source", "base", "coordinates"),
    [
        ("four_link_planar", None, "planar"),
        ("panda", None, "pose"),
        ("panda", "panda_link2", "position"),
    ],
)
def test_recorded_tip_and_coordinates_match_per_state_kinematics(source, base, coordinates):
    """The recorder's vectorised pass equals the arm's own per-state kinematics (1e-12).

    The Panda with base panda_link2 (joints 1-2 locked) has a base away from the world.
    """
    from cartesian_lq import CartesianLQController, Weights
    from cartesian_lq.coordinates import JointPositions, RelativePosition
    from cartesian_lq.references import ConstantPose

    arm = load_arm(source, base=base)
    if source == "four_link_planar":
        extra = [RelativePosition("hand", "link2_end", "xy")]
    elif base is None:
        extra = [RelativePosition("panda_hand_tcp", "panda_link4", "z")]
    else:
        extra = [
            RelativePosition("panda_hand_tcp", "panda_link4", "z"),
            JointPositions(("panda_joint7",)),
        ]
    weights = Weights(task=1e6, velocity=1e2, torque=1e-2, extra=1e4)
    q0 = np.array(arm.q_nominal)
    tip = arm.frame_placement(q0)
    reference = ConstantPose(tip.translation + 0.01, tip.rotation)
    controller = CartesianLQController(
        arm, coordinates=coordinates, dt=1e-3, weights=weights, extra=extra
    )
    result = simulate(arm, controller, reference, q0, duration=0.03)
    assert not arm.base_in_world.isIdentity() or base is None
    for k in range(0, result.t.size, 7):
        q = result.q[k]
        placement = arm.frame_placement(q)
        np.testing.assert_allclose(result.tip_position[k], placement.translation, atol=1e-12)
        np.testing.assert_allclose(result.tip_rotation[k], placement.rotation, atol=1e-12)
        expected = controller.coordinates.compute(q, str(result.chart[k])).x1
        np.testing.assert_allclose(result.coordinates[k], expected, atol=1e-12)


def test_a_controller_s_own_saturation_flags_may_be_numbers(four_link):
    """diagnostics.saturated of a custom controller as 0/1 integers is OR-ed in as booleans."""

    class FlaggingController(ScriptedController):
        @property
        def diagnostics(self):
            return SimpleNamespace(saturated=np.array([1, 0, 0, 0]), chart="zyz", error=None)

    result = simulate(
        four_link,
        FlaggingController(np.zeros((5, 4))),
        PaperReference(),
        Q_PAPER,
        duration=0.005,
    )
    np.testing.assert_array_equal(result.saturated, np.tile([True, False, False, False], (5, 1)))


# ------------------------------------------------------------------ the controller protocol
class MinimalController:
    """Only the required members of the Controller protocol: dt, needs_window, step, reset."""

    def __init__(self, nv: int, dt: float = 1e-3) -> None:
        self.dt = dt
        self.nv = nv
        self.needs_window = False
        self.steps = 0
        self.resets = 0

    def step_reference(self, q, v, reference):
        assert isinstance(reference, ReferenceSample), type(reference).__name__
        self.steps += 1
        return -10.0 * v

    def reset(self) -> None:
        self.resets += 1


def test_a_minimal_user_controller_with_only_the_required_members_runs(four_link):
    controller = MinimalController(four_link.nv)
    assert isinstance(controller, Controller)
    for capability in (PreviewCapable, TaskSpaceCapable, DiagnosticsCapable):
        assert not isinstance(controller, capability), capability.__name__
    result = simulate(four_link, controller, PaperReference(), Q_PAPER, duration=0.01)
    assert (controller.resets, controller.steps) == (1, 10)
    assert result.coordinates is None and result.coordinate_error is None
    assert set(result.chart.tolist()) == {"zyz"}
    tip = four_link.frame_placement(result.q[-1]).translation  # the arm's default tip
    np.testing.assert_allclose(result.tip_position[-1], tip, atol=1e-12)
    assert not result.saturated.any()


def test_a_window_controller_without_a_horizon_gets_one_sample_windows(four_link):
    class WindowController(MinimalController):
        def step_reference(self, q, v, reference):
            assert isinstance(reference, ReferenceWindow), type(reference).__name__
            assert reference.times.size == 1, reference.times.size
            self.steps += 1
            return np.zeros(self.nv)

    controller = WindowController(four_link.nv)
    controller.needs_window = True
    simulate(four_link, controller, PaperReference(), Q_PAPER, duration=0.005)
    assert controller.steps == 5


def test_the_capabilities_are_read_once_before_the_first_step(four_link):
    """simulate() asks whether the optional members exist before the run, not per step.

    20 steps; a member is asked at most twice: for the capability, and (``horizon``) for
    the settings recorded in the result's meta.
    """
    asked: list[str] = []

    class Counting(MinimalController):
        def __getattr__(self, name):  # only reached for members the class lacks
            asked.append(name)
            raise AttributeError(name)

    result = simulate(four_link, Counting(four_link.nv), PaperReference(), Q_PAPER, duration=0.02)
    assert result.t.size == 20
    for name in ("horizon", "task", "coordinates", "diagnostics"):
        assert asked.count(name) <= 2, f"{name} asked {asked.count(name)} times: {asked}"


def test_the_library_controllers_have_every_capability(four_link):
    from cartesian_lq.studies.baselines import OperationalSpaceController, ResolvedRateController

    lq = paper_controller(four_link)
    baselines = [
        cls(four_link, coordinates="planar", dt=1e-3)
        for cls in (ResolvedRateController, OperationalSpaceController)
    ]
    for controller in [lq, *baselines]:
        for protocol in (Controller, PreviewCapable, TaskSpaceCapable, DiagnosticsCapable):
            name = type(controller).__name__
            assert isinstance(controller, protocol), f"{name} is no {protocol.__name__}"
