"""The closed loop's record against a straightforward per-sample run of the same loop.

:func:`simulate` integrates in place into preallocated arrays and derives the tip pose,
the coordinates (Euler angles with their wrapping) and the metrics once after the run,
vectorised. The oracle here does everything per sample with the textbook formulas: the
controller stepped on the measured state, the command clipped by ``numpy.clip``, the
plant integrated by classical RK4 (no friction) or by the exponential RK4 scheme of Cox
and Matthews written on the full state (q, q̇) with its φ-functions from
``scipy.linalg.expm`` of an augmented matrix (friction), the tip pose from
``Arm.frame_placement``, the coordinates from ``CoordinateMap.values`` (one
``charts.angles_from_rotation`` per sample), the metrics from their definitions.

Every float array agrees to RELATIVE_TOL of its largest entry, the flags and charts
exactly, on the README's quick start (UR5, no friction) and on the Panda's default
controller (viscous friction) with sensor noise, a disturbance torque and actuators
with rotor inertia, gains and their own limits.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import expm

import cartesian_lq as cl
from cartesian_lq import charts
from cartesian_lq.apps.track import setup_track
from cartesian_lq.references import Circle
from cartesian_lq.simulation import Plant, SensorNoise, simulate

DT = 1e-3
SUBSTEPS = 2
RELATIVE_TOL = 1e-12
"""Largest difference of a recorded array from the oracle's, over its largest entry."""
ELBOW_LIMIT = np.array([87.0, 87.0, 87.0, 22.3, 12.0, 12.0, 12.0])
"""[N m] The Panda's limits with the elbow's just above its gravity torque at the start:
clipped at the peaks of the circle."""
ARCCOS_TOL = 1e-7
"""[rad] arccos((tr − 1) / 2) of a trace known to rounding (4 eps) moves by at most
sqrt(8 eps) ≈ 4e-8 rad near a zero angle: the orientation error's allowance."""


# ------------------------------------------------------------------------ the oracle
def phi_functions(Z: np.ndarray) -> list[np.ndarray]:
    """φ₀(Z) .. φ₃(Z): the top block row of expm of [[Z, I, 0, 0], [0, 0, I, 0], ...]."""
    n = Z.shape[0]
    big = np.zeros((4 * n, 4 * n))
    big[:n, :n] = Z
    for j in range(3):
        big[j * n : (j + 1) * n, (j + 1) * n : (j + 2) * n] = np.eye(n)
    top = expm(big)[:n]
    return [top[:, j * n : (j + 1) * n] for j in range(4)]


class OraclePlant:
    """(M + J_a) q̈ = B_a u + τ_d − D q̇ − n(q, q̇) − g(q), stepped per sample."""

    def __init__(self, arm: cl.Arm, actuators: cl.Actuators, disturbance: np.ndarray) -> None:
        self.arm, self.actuators, self.disturbance = arm, actuators, disturbance
        self.model, self.data = arm.model, arm.create_data()
        self.friction = arm.damping + actuators.damping
        self.rotor = np.asarray(actuators.rotor_inertia, dtype=float)

    def mass(self, q: np.ndarray) -> np.ndarray:
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T + np.diag(self.rotor)

    def acceleration(self, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        tau = self.actuators.gain * u + self.disturbance - self.friction * v
        if not np.any(self.rotor):
            return pin.aba(self.model, self.data, q, v, tau)
        nle = pin.nonLinearEffects(self.model, self.data, q, v)
        return np.linalg.solve(self.mass(q), tau - nle)

    def rk4(self, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = DT / SUBSTEPS
        for _ in range(SUBSTEPS):
            a1 = self.acceleration(q, v, u)
            v2 = v + 0.5 * h * a1
            a2 = self.acceleration(q + 0.5 * h * v, v2, u)
            v3 = v + 0.5 * h * a2
            a3 = self.acceleration(q + 0.5 * h * v2, v3, u)
            v4 = v + h * a3
            a4 = self.acceleration(q + h * v3, v4, u)
            q = q + h / 6 * (v + 2 * v2 + 2 * v3 + v4)
            v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        return q, v

    def etdrk4(self, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cox and Matthews' ETDRK4 on y = (q, q̇), y' = A y + N(y), L frozen at the start."""
        nv = v.size
        h = DT / SUBSTEPS
        tau = 0.5 * h
        L = np.linalg.solve(self.mass(q), np.diag(self.friction))
        A = np.zeros((2 * nv, 2 * nv))
        A[:nv, nv:] = np.eye(nv)
        A[nv:, nv:] = -L
        half_exp, half_phi1 = phi_functions(tau * A)[:2]
        full_exp, phi1, phi2, phi3 = phi_functions(h * A)
        f1, f2, f3 = phi1 - 3 * phi2 + 4 * phi3, phi2 - 2 * phi3, 4 * phi3 - phi2

        def N(y: np.ndarray) -> np.ndarray:
            qs, vs = y[:nv], y[nv:]
            return np.concatenate((np.zeros(nv), self.acceleration(qs, vs, u) + L @ vs))

        y = np.concatenate((q, v))
        for _ in range(SUBSTEPS):
            Ny = N(y)
            a = half_exp @ y + tau * half_phi1 @ Ny
            Na = N(a)
            b = half_exp @ y + tau * half_phi1 @ Na
            Nb = N(b)
            c = half_exp @ a + tau * half_phi1 @ (2 * Nb - Ny)
            Nc = N(c)
            y = full_exp @ y + h * (f1 @ Ny + 2 * f2 @ (Na + Nb) + f3 @ Nc)
        return y[:nv], y[nv:]


def oracle_run(arm, controller, reference, q0, steps, plant: OraclePlant, noise=None, replay=None):
    """The loop sample by sample: what simulate records, computed the plain way.

    With ``replay`` (a result), each period starts from the result's recorded state
    instead of the oracle's own, and the oracle's next state is recorded under
    ``"q_next"``, ``"v_next"`` (one period of each, no accumulation over the run).
    """
    samples = reference.window(0.0, DT, steps - 1)
    rng = np.random.default_rng(noise.seed) if noise is not None else None
    limit = plant.actuators.command_limit
    step = plant.etdrk4 if np.any(plant.friction) else plant.rk4
    controller.reset()
    q, v = np.array(q0, dtype=float), np.zeros(arm.nv)
    rows: dict[str, list] = {
        key: [] for key in ("q", "v", "command", "saturated", "error", "chart", "coordinates")
    }
    rows.update(tip_position=[], tip_rotation=[], q_next=[], v_next=[])
    data = arm.create_data()
    for k in range(steps):
        if replay is not None:
            q, v = replay.q[k], replay.v[k]
        q_measured, v_measured = q, v
        if rng is not None:
            q_measured = q + rng.normal(0.0, 1.0, arm.nq) * noise.position_std
            v_measured = v + rng.normal(0.0, 1.0, arm.nv) * noise.velocity_std
        command = controller.step_reference(q_measured, v_measured, samples[k])
        diagnostics = controller.diagnostics
        applied = np.clip(command, -limit, limit)
        chart = diagnostics.chart
        placement = arm.frame_placement(q)
        pin.framesForwardKinematics(arm.model, data, q)
        rows["q"].append(q)
        rows["v"].append(v)
        rows["command"].append(applied)
        rows["saturated"].append((applied != command) | diagnostics.saturated)
        rows["error"].append(np.array(diagnostics.error))
        rows["chart"].append(chart)
        rows["coordinates"].append(controller.coordinates.values(data, q, chart))
        rows["tip_position"].append(placement.translation.copy())
        rows["tip_rotation"].append(placement.rotation.copy())
        q, v = step(q, v, applied)
        rows["q_next"].append(q)
        rows["v_next"].append(v)
    out = {key: np.array(value) for key, value in rows.items()}
    out["reference_position"] = np.array([samples[k].position for k in range(steps)])
    out["reference_rotation"] = np.array([samples[k].rotation for k in range(steps)])
    return out


def oracle_metrics(run: dict[str, np.ndarray]) -> dict[str, object]:
    """The metrics' definitions, sample by sample."""
    distance = [
        float(np.linalg.norm(p - r))
        for p, r in zip(run["tip_position"], run["reference_position"], strict=True)
    ]
    angle = [
        float(np.arccos(np.clip(0.5 * (np.trace(R_ref.T @ R) - 1.0), -1.0, 1.0)))
        for R, R_ref in zip(run["tip_rotation"], run["reference_rotation"], strict=True)
    ]
    u = run["command"]
    return {
        "max_position_error_mm": max(distance) * 1e3,
        "rms_position_error_mm": float(np.sqrt(sum(d * d for d in distance) / len(distance))) * 1e3,
        "max_orientation_error_rad": max(angle),
        "peak_torque_Nm": [max(abs(x) for x in column) for column in u.T],
        "rms_torque_Nm": [float(np.sqrt(sum(x * x for x in c) / len(c))) for c in u.T],
        "integral_u2": float(sum(float(row @ row) for row in u) * DT),
        "peak_joint_speed_rad_s": max(float(np.max(np.abs(row))) for row in run["v"]),
        "saturated_fraction": sum(bool(np.any(row)) for row in run["saturated"]) / len(u),
    }


# ------------------------------------------------------------------------ the runs
def quick_start():
    arm = cl.load_arm("ur5")
    tip = arm.frame_placement(arm.q_nominal)
    center = tip.translation - [0.05, 0.0, 0.0]
    reference = Circle(center, radius=0.05, period=2.0, ramp_time=0.5).with_orientation(
        tip.rotation
    )
    weights = cl.Weights(
        task=[1e8] * 3 + [1e6] * 3,
        velocity=[1e4] * 3 + [1e2] * 3,
        torque=1.0 / (0.02 * arm.effort_limits) ** 2,
    )
    controller = cl.CartesianLQController(arm, coordinates="pose", dt=DT, weights=weights)
    return arm, controller, reference, arm.q_nominal


def panda_default():
    setup = setup_track("panda")
    controller = cl.CartesianLQController(
        setup.arm, coordinates=setup.task, dt=DT, weights=setup.weights, extra=setup.extra
    )
    return setup.arm, controller, setup.reference, setup.q0


def assert_close(
    name: str, new: np.ndarray, oracle: np.ndarray, scale: float | None = None
) -> None:
    """Largest difference within RELATIVE_TOL of ``scale`` (default the oracle's largest)."""
    assert new.shape == oracle.shape, (name, new.shape, oracle.shape)
    if scale is None:
        scale = max(float(np.max(np.abs(oracle))), np.finfo(float).tiny)
    worst = float(np.max(np.abs(new - oracle))) / scale
    assert worst <= RELATIVE_TOL, f"{name}: {worst:.3g} of its scale > {RELATIVE_TOL}"


def check_against_oracle(result, oracle: dict[str, np.ndarray]) -> None:
    for name in ("q", "v", "command", "tip_position", "tip_rotation", "reference_position"):
        assert_close(name, getattr(result, name), oracle[name])
    assert_close("coordinates", result.coordinates, oracle["coordinates"])
    # Δx1A is a difference of coordinates: rounding in them is rounding in it
    scale = float(np.max(np.abs(oracle["coordinates"])))
    assert_close("coordinate_error", result.coordinate_error, oracle["error"], scale)
    np.testing.assert_array_equal(result.saturated, oracle["saturated"])
    np.testing.assert_array_equal(result.chart, oracle["chart"])
    metrics, expected = result.metrics(), oracle_metrics(oracle)
    for key, value in expected.items():
        got = np.asarray(metrics[key], dtype=float)
        if key == "max_orientation_error_rad":
            assert abs(float(got) - value) <= ARCCOS_TOL, (key, float(got), value)
            continue
        want = np.asarray(value, dtype=float)
        scale = max(float(np.max(np.abs(want))), np.finfo(float).tiny)
        if key.endswith("position_error_mm"):  # a distance between positions: their scale
            scale = 1e3 * float(np.max(np.abs(oracle["reference_position"])))
        worst = float(np.max(np.abs(got - want))) / scale
        assert worst <= RELATIVE_TOL, f"{key}: {got} against {want} ({worst:.3g})"
    assert not result.diverged and metrics["all_finite"]


def test_the_quick_start_records_what_a_per_sample_loop_computes():
    arm, controller, reference, q0 = quick_start()
    result = simulate(arm, controller, reference, q0, duration=1.0)
    assert result.meta["integrator"] == "rk4"
    oracle = oracle_run(
        arm, controller, reference, q0, result.t.size, OraclePlant(arm, arm.actuators, 0.0)
    )
    check_against_oracle(result, oracle)


@pytest.mark.parametrize("drive", ["ideal", "rotor"])
def test_the_panda_with_friction_records_what_a_per_sample_loop_computes(drive):
    """Friction (the exponential scheme), noise, a disturbance; with rotor inertia, gains
    and tighter limits, ABA's direct path gives way to the general acceleration."""
    arm, controller, reference, q0 = panda_default()
    disturbance = np.linspace(-0.5, 0.5, arm.nv)
    actuators = arm.actuators
    if drive == "rotor":
        actuators = cl.Actuators(
            rotor_inertia=np.full(arm.nv, 0.01),
            damping=np.full(arm.nv, 0.2),
            gain=np.linspace(0.9, 1.1, arm.nv),
            command_limit=np.minimum(arm.effort_limits, ELBOW_LIMIT),
        )
    noise = SensorNoise(position_std=1e-6, velocity_std=1e-5, seed=5)
    plant = Plant(arm, actuators=actuators, disturbance=disturbance)
    result = simulate(arm, controller, reference, q0, duration=0.4, plant=plant, noise=noise)
    assert result.meta["integrator"] == "exponential"
    # Clipped in most periods, the loop amplifies the rounding differences of the two
    # arrangements of the scheme (1e-16 per period) past RELATIVE_TOL within the run:
    # the oracle replays the recorded states, one period at a time.
    replay = result if drive == "rotor" else None
    oracle = oracle_run(
        arm,
        controller,
        reference,
        q0,
        result.t.size,
        OraclePlant(arm, actuators, disturbance),
        noise=noise,
        replay=replay,
    )
    check_against_oracle(result, oracle)
    if replay is not None:
        assert_close("q next", result.q[1:], oracle["q_next"][:-1])
        assert_close("v next", result.v[1:], oracle["v_next"][:-1])
        assert result.saturated.any(), "the elbow's limit clips some command"


def test_batch_angles_equal_the_per_rotation_angles():
    """charts.angles_from_rotations against angles_from_rotation, at random rotations and
    on and next to both charts' singularities, with a chart per rotation."""
    rng = np.random.default_rng(11)
    random = [charts.rotation_from_angles(rng.uniform(-np.pi, np.pi, 3), "zyz") for _ in range(400)]
    near = []
    for middle in (0.0, np.pi, 1e-13, 3e-12, np.pi - 1e-13):
        near.append(charts.rotation_from_angles([0.7, middle, -2.1], "zyz"))
    for middle in (np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-13, -np.pi / 2 + 3e-12):
        near.append(charts.rotation_from_angles([1.3, middle, 2.9], "rpy"))
    rotations = np.array(random + near * 4)
    names = rng.choice(np.array(charts.CHARTS), rotations.shape[0])
    batch = charts.angles_from_rotations(rotations, names)
    for R, name, angles in zip(rotations, names, batch, strict=True):
        expected = charts.angles_from_rotation(R, str(name))
        np.testing.assert_allclose(angles, expected, rtol=0.0, atol=RELATIVE_TOL)
    for name in charts.CHARTS:
        one_chart = charts.angles_from_rotations(rotations, name)
        expected = np.array([charts.angles_from_rotation(R, name) for R in rotations])
        np.testing.assert_allclose(one_chart, expected, rtol=0.0, atol=RELATIVE_TOL)


def test_batch_angles_reject_bad_input():
    with pytest.raises(cl.errors.ShapeError, match=r"\(K, 3, 3\)"):
        charts.angles_from_rotations(np.eye(3), "zyz")
    with pytest.raises(cl.errors.ShapeError, match="one name or 2"):
        charts.angles_from_rotations(np.stack([np.eye(3)] * 2), ["zyz"] * 3)
    with pytest.raises(cl.errors.ChartError, match="xyz"):
        charts.angles_from_rotations(np.stack([np.eye(3)] * 2), ["zyz", "xyz"])
    with pytest.raises(cl.errors.NonFiniteError):
        charts.angles_from_rotations(np.full((1, 3, 3), np.nan), "zyz")
