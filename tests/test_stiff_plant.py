"""The plant with viscous friction faster than the control period.

The exponential RK4 scheme (``Plant(integrator="exponential")``, the default for an arm
with friction) against independent computations:

* a free damped rotor (one joint, no gravity, constant inertia) under a constant
  torque, whose solution is known: v(t) = v∞ + (v0 − v∞) e^{−λt}, λ = V / (M + J_a),
  v∞ = τ / (V + C_a). The scheme is exact there whatever h λ: asserted to 1e-13
  relative to the motion's scale (errors in q̇ over max(|v0|, |v∞|), in q over that
  times t) at λ dt from 1e-3 to 1e5, where RK4 diverges from λ h > 2.79;
* scipy's ``solve_ivp(method="Radau")`` at rtol 1e-10 on multi-joint damped arms (the
  generated stiff-wrist fixture at V dt / M = 1e3 and TIAGo's arm of
  example-robot-data, λ_max dt = 252) under 20 ms of piecewise-constant torques:
  asserted within RADAU_TOL = 1e-9 rad at the default 2 substeps (measured 1.0e-10 rad
  on TIAGo, 2.3e-12 rad on the fixture) and 1e-11 rad at 32 substeps (measured 2e-13
  rad on both; Radau at rtol 1e-12 changes its answer by less than 1e-14 rad);
* itself with 16x the substeps (convergence: 2 against 32 substeps within 1e-8 rad;
  measured 1.4e-9 rad on TIAGo over 0.1 s of torque steps of 20 % of gravity).

And: the arm without friction still takes the classical RK4 path (bitwise), a mildly
damped arm (Panda, λ dt = 5e-4) gives the same motion with either scheme (1e-12 rad),
and a joint PD closed loop is stable and settles for V dt / M up to 1e3.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from description_fixtures import stiff_damping
from scipy.integrate import solve_ivp

from cartesian_lq import Actuators, ParameterError, load_arm
from cartesian_lq.references import ConstantPose
from cartesian_lq.simulation import INTEGRATORS, Plant, simulate

DT = 1e-3
ROTOR_INERTIA = 1e-4  # [kg m^2]
ROTOR_RTOL = 1e-13
RADAU_TOL = 1e-9  # [rad]
CONVERGENCE_TOL = 1e-8  # [rad]
EXAMPLE_ROBOTS = (
    Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
) / "site-packages/cmeel.prefix/share/example-robot-data/robots"
TIAGO = EXAMPLE_ROBOTS / "tiago_description/robots/tiago_no_hand.urdf"


def rotor_urdf(folder: Path, damping: float) -> Path:
    """One revolute joint about z (gravity along z: no gravity torque), M = 1e-4 kg m^2."""
    text = f"""<?xml version="1.0"?>
<robot name="rotor">
  <link name="base_link"/>
  <link name="rotor"><inertial><origin xyz="0 0 0"/><mass value="0.1"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="{ROTOR_INERTIA}"/>
  </inertial></link>
  <link name="tip"/>
  <joint name="spin" type="revolute"><parent link="base_link"/><child link="rotor"/>
    <axis xyz="0 0 1"/><limit lower="-1e6" upper="1e6" effort="100" velocity="1e6"/>
    <dynamics damping="{damping!r}"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="rotor"/><child link="tip"/>
    <origin xyz="0.1 0 0"/></joint>
</robot>"""
    path = folder / f"rotor_{damping:g}.urdf"
    path.write_text(text)
    return path


def rotor_exact(t, v0, torque, inertia, friction):
    """Angle and speed of a free damped rotor under a constant torque (from q = 0)."""
    rate = friction / inertia
    v_inf = torque / friction
    decay = -np.expm1(-rate * t)  # 1 − e^{−λt}, accurate for small λt
    return v_inf * t + (v0 - v_inf) * decay / rate, v_inf + (v0 - v_inf) * (1.0 - decay)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("stiff")


@pytest.fixture(scope="module")
def tiago():
    if not TIAGO.exists():
        pytest.skip(f"example-robot-data's TIAGo not found at {TIAGO}")
    return load_arm(TIAGO, tip="arm_tool_link", base="torso_lift_link")


@pytest.fixture(scope="module")
def stiff_wrist(folder):
    return load_arm(stiff_damping(folder, 1e3, dt=DT))


# ----------------------------------------------------------------- the exact rotor
@pytest.mark.parametrize("ratio", [1e-3, 1.0, 30.0, 1e3, 1e5])
@pytest.mark.parametrize("substeps", [1, 2])
def test_damped_rotor_under_constant_torque_is_exact(folder, ratio, substeps):
    """V dt / M = ratio: 50 periods of a constant torque from a spinning start."""
    arm = load_arm(rotor_urdf(folder, ratio * ROTOR_INERTIA / DT))
    plant = Plant(arm)
    assert plant.scheme == "exponential"
    rate = plant.friction_rates(arm.q_nominal)[-1]
    assert rate * DT == pytest.approx(ratio, rel=1e-12)
    q, v, torque, v0 = np.zeros(1), np.array([3.0]), np.array([0.02]), 3.0
    for k in range(1, 51):
        q, v = plant.integrate(q, v, torque, DT, substeps)
        q_exact, v_exact = rotor_exact(k * DT, v0, 0.02, ROTOR_INERTIA, arm.damping[0])
        speed = max(abs(v0), abs(0.02 / arm.damping[0]))  # the scale of the motion
        dq = abs(q[0] - q_exact) / (speed * k * DT)
        dv = abs(v[0] - v_exact) / speed
        assert dq < ROTOR_RTOL and dv < ROTOR_RTOL, (
            f"V dt/M = {ratio:g}, period {k}: q {q[0]!r} vs {q_exact!r} ({dq:.2e}), "
            f"v {v[0]!r} vs {v_exact!r} ({dv:.2e}), tolerance {ROTOR_RTOL:g}"
        )


def test_rotor_with_actuator_inertia_and_damping_is_exact(folder):
    """M + J_a and V + C_a both enter the rates; gain B_a scales the torque."""
    arm = load_arm(rotor_urdf(folder, 0.05))
    actuators = Actuators(
        rotor_inertia=np.array([3e-4]),
        damping=np.array([0.35]),
        gain=np.array([2.0]),
        command_limit=np.array([1.0]),
    )
    plant = Plant(arm, actuators=actuators)
    inertia, friction = ROTOR_INERTIA + 3e-4, 0.05 + 0.35
    assert plant.friction_rates(arm.q_nominal)[-1] == pytest.approx(friction / inertia)
    q, v = np.zeros(1), np.zeros(1)
    for _ in range(20):
        q, v = plant.integrate(q, v, np.array([0.3]), DT, 2)
    q_exact, v_exact = rotor_exact(20 * DT, 0.0, 0.6, inertia, friction)
    np.testing.assert_allclose([q[0], v[0]], [q_exact, v_exact], rtol=ROTOR_RTOL, atol=0.0)


def test_rk4_diverges_where_the_exponential_scheme_is_exact(folder):
    """The test means something: RK4's real-axis limit is h λ ≈ 2.79."""
    arm = load_arm(rotor_urdf(folder, 1e3 * ROTOR_INERTIA / DT))
    plant = Plant(arm, integrator="rk4")
    q, v = np.zeros(1), np.array([1.0])
    for _ in range(50):
        q, v = plant.integrate(q, v, np.zeros(1), DT, 2)
    assert not np.all(np.isfinite(v)) or abs(v[0]) > 1e10, f"RK4 did not diverge: v = {v}"


# -------------------------------------------------------------- multi-joint arms
def _torques(arm, periods, seed):
    """Gravity at q_nominal plus random steps every period (20 % or 0.5 N m)."""
    rng = np.random.default_rng(seed)
    g0 = arm.gravity(arm.q_nominal)
    return g0 + rng.normal(0.0, 0.2, (periods, arm.nv)) * np.maximum(np.abs(g0), 0.5)


def _run(plant, q0, torques, substeps):
    q, v = np.array(q0, dtype=float), np.zeros(plant.arm.nv)
    path = [q]
    for torque in torques:
        q, v = plant.integrate(q, v, torque, DT, substeps)
        path.append(q)
    return np.array(path)


def _radau(plant, q0, torques):
    """The same piecewise-constant torques by scipy's Radau, period by period."""
    nv = plant.arm.nv
    y = np.concatenate([q0, np.zeros(nv)])
    path = [np.array(q0, dtype=float)]
    for torque in torques:

        def f(_t, y, torque=torque):
            return np.concatenate([y[nv:], plant.acceleration(y[:nv], y[nv:], torque)])

        y = solve_ivp(f, (0.0, DT), y, method="Radau", rtol=1e-10, atol=1e-12).y[:, -1]
        path.append(y[:nv])
    return np.array(path)


@pytest.mark.parametrize("which", ["stiff_wrist", "tiago"])
def test_damped_arm_agrees_with_radau(which, request):
    arm = request.getfixturevalue(which)
    plant = Plant(arm)
    rate = plant.friction_rates(arm.q_nominal)[-1] * DT
    assert plant.scheme == "exponential" and rate > 200.0, f"λ_max dt = {rate:.3g}"
    torques = _torques(arm, 20, seed=5)
    ours = _run(plant, arm.q_nominal, torques, 2)
    radau = _radau(plant, np.array(arm.q_nominal, dtype=float), torques)
    moved = np.abs(radau - radau[0]).max()
    gap = np.abs(ours - radau).max()
    assert moved > 1e-4, f"{which}: the arm moved only {moved:.2e} rad"
    assert gap < RADAU_TOL, f"{which}: max |Δq| = {gap:.3e} rad vs Radau >= {RADAU_TOL:g}"
    fine = np.abs(_run(plant, arm.q_nominal, torques, 32) - radau).max()
    assert fine < 1e-11, f"{which}: 32 substeps are {fine:.3e} rad from Radau"


@pytest.mark.parametrize("which", ["stiff_wrist", "tiago"])
def test_default_substeps_are_converged(which, request):
    arm = request.getfixturevalue(which)
    plant = Plant(arm)
    torques = _torques(arm, 100, seed=6)
    coarse = _run(plant, arm.q_nominal, torques, 2)
    fine = _run(plant, arm.q_nominal, torques, 32)
    gap = np.abs(coarse - fine).max()
    assert gap < CONVERGENCE_TOL, f"{which}: 2 vs 32 substeps differ by {gap:.3e} rad"


def test_rk4_diverges_on_tiago_even_with_16_substeps(tiago):
    """The issue's observation, kept: λ_max dt = 252 needs h <= 2.79 / λ_max (91 steps)."""
    plant = Plant(tiago, integrator="rk4")
    path = _run(plant, tiago.q_nominal, _torques(tiago, 30, seed=7), 16)
    assert not np.all(np.isfinite(path)) or np.abs(path).max() > 1e6


# ----------------------------------------------------------- the schemes together
def test_an_arm_without_friction_keeps_classical_rk4():
    arm = load_arm("ur5")
    assert not np.any(arm.damping)
    plant = Plant(arm)
    assert plant.scheme == "rk4"
    torques = _torques(arm, 20, seed=8)
    np.testing.assert_array_equal(
        _run(plant, arm.q_nominal, torques, 2),
        _run(Plant(arm, integrator="rk4"), arm.q_nominal, torques, 2),
    )
    # the exponential scheme with L = 0 is another 4th-order scheme of the same ODE
    other = _run(Plant(arm, integrator="exponential"), arm.q_nominal, torques, 2)
    gap = np.abs(other - _run(plant, arm.q_nominal, torques, 2)).max()
    assert gap < 1e-11, f"exponential vs RK4 without friction: {gap:.3e} rad"


def test_a_mildly_damped_arm_moves_the_same_with_either_scheme():
    arm = load_arm("panda")
    plant = Plant(arm)
    assert plant.scheme == "exponential" and plant.friction_rates(arm.q_nominal)[-1] * DT < 1e-3
    torques = _torques(arm, 50, seed=9)
    ours = _run(plant, arm.q_nominal, torques, 2)
    rk4 = _run(Plant(arm, integrator="rk4"), arm.q_nominal, torques, 2)
    assert np.abs(ours - ours[0]).max() > 1e-3
    gap = np.abs(ours - rk4).max()
    assert gap < 1e-12, f"Panda: exponential vs RK4 {gap:.3e} rad"


class JointPD:
    """u = g(q) + K (q* − q) − B q̇ at the measured state: a closed loop without the LQ."""

    def __init__(self, arm, target, stiffness, damping, dt=DT):
        self.arm, self.target, self.dt = arm, np.asarray(target, dtype=float), dt
        self.stiffness, self.damping = stiffness, damping

    @property
    def needs_window(self) -> bool:
        return False

    def step_reference(self, q, v, reference):
        return self.arm.gravity(q) + self.stiffness * (self.target - q) - self.damping * v

    def reset(self) -> None:
        pass


@pytest.mark.parametrize("ratio", [1.0, 30.0, 250.0, 1e3])
def test_joint_pd_on_the_stiff_wrist_is_stable_and_settles(folder, ratio):
    arm = load_arm(stiff_damping(folder, ratio, dt=DT))
    assert Plant(arm).friction_rates(arm.q_nominal)[-1] * DT == pytest.approx(ratio, rel=0.05)
    target = np.array(arm.q_nominal) + 0.02
    mass = np.diag(arm.mass_matrix(arm.q_nominal))
    # ω ≈ 20 rad/s where inertia dominates, a rate K/V >= 10 1/s where friction does
    controller = JointPD(arm, target, 400.0 * mass + 10.0 * arm.damping, 30.0 * mass)
    tip = arm.frame_placement(arm.q_nominal)
    result = simulate(
        arm,
        controller,
        ConstantPose(tip.translation, tip.rotation),
        arm.q_nominal,
        duration=1.0,
    )
    assert result.meta["integrator"] == "exponential"
    assert not result.diverged and result.metrics()["all_finite"]
    error = np.abs(result.q[-1] - target).max()
    assert error < 1e-3, f"V dt/M = {ratio:g}: |q − q*| = {error:.3e} rad after 1 s"


def test_unknown_integrator_is_refused():
    assert INTEGRATORS == ("auto", "rk4", "exponential")
    with pytest.raises(ParameterError, match="integrator"):
        Plant(load_arm("ur5"), integrator="euler")


# ------------------------------------------------------------ the operators themselves
OPERATOR_RTOL = 1e-14
"""The scheme's matrices against long-double power series, over the largest of their update."""


def series_operators(M0: np.ndarray, D: np.ndarray, h: float) -> list[np.ndarray]:
    """L, τφ₁, τ²φ₂ (τ = h/2) and h f₁..f₃, h² g₁..g₃ of −hL, as long-double power series."""
    L = np.linalg.solve(M0, np.diag(D)).astype(np.longdouble)
    nv = D.size

    def phi(step, k):
        Z, out, power = -np.longdouble(step) * L, np.zeros((nv, nv), np.longdouble), None
        power = np.eye(nv, dtype=np.longdouble)
        for j in range(60):
            out += power / np.longdouble(math.factorial(j + k))
            power = power @ Z
        return out

    tau, h_ = np.longdouble(h) / 2, np.longdouble(h)
    p = [None, *(phi(h, k) for k in range(1, 5))]
    return [
        L,
        tau * phi(h / 2, 1),
        tau * tau * phi(h / 2, 2),
        h_ * (p[1] - 3 * p[2] + 4 * p[3]),
        h_ * (p[2] - 2 * p[3]),
        h_ * (4 * p[3] - p[2]),
        h_ * h_ * (p[2] - 3 * p[3] + 4 * p[4]),
        h_ * h_ * (p[3] - 2 * p[4]),
        h_ * h_ * (4 * p[4] - p[3]),
    ]


@pytest.mark.parametrize("norm", [1e-9, 1e-6, 1e-3, 0.03, 0.0624, 0.0626, 0.3, 1.0])
def test_friction_operators_equal_their_power_series(norm):
    """Both ways of forming the matrices, the power series of L below ‖hL‖_∞ = 1/16 and
    the eigenvectors above, against the series summed in long double (the Panda's
    inertia, rotor inertia, unequal friction scaled to ‖hL‖_∞ = norm)."""
    import pinocchio as pin

    from cartesian_lq._rk4 import OPERATOR_SCRATCH, OPERATORS, friction_operators

    arm = load_arm("panda")
    q = arm.q_nominal + np.linspace(-0.3, 0.3, arm.nv)
    M = pin.crba(arm.model, arm.create_data(), q)
    rotor = np.full(arm.nv, 0.05)
    M0 = np.triu(M) + np.triu(M, 1).T + np.diag(rotor)
    h = DT / 2
    shape = np.linspace(1.0, 4.0, arm.nv)
    D = shape * norm / (h * np.abs(np.linalg.solve(M0, np.diag(shape))).sum(axis=1).max())
    ops = np.empty((OPERATORS, arm.nv, arm.nv))
    scratch = np.empty((OPERATOR_SCRATCH, arm.nv, arm.nv))
    assert friction_operators(M, rotor, D, h, ops, scratch, np.empty(arm.nv), np.empty((2, 5)))
    expected = series_operators(M0, D, h)
    for m, matrix in enumerate(expected):
        # h² g₃ is O(hL) against h² g₁ of the same update (and h f₃ against h f₁): each
        # matrix is measured against the largest of its update (L; τφ₁; τ²φ₂; the q̇
        # update's h f; the q update's h² g)
        family = {0: [0], 1: [1], 2: [2]}.get(m, [3, 4, 5] if m < 6 else [6, 7, 8])
        scale = max(float(np.abs(expected[k]).max()) for k in family)
        error = float(np.abs(ops[m] - matrix).max()) / scale
        assert error <= OPERATOR_RTOL, f"operator {m} at ‖hL‖ {norm}: {error:.3g}"
