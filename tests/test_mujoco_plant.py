"""MuJoCo as a second, independent plant: model, dynamics and closed loop against Pinocchio.

Skipped without the optional extra (``pip install -e ".[mujoco]"``).

Tolerances. MuJoCo reads the same URDF inertials and computes M(q) (CRB) and
qfrc_bias (RNE) in double precision, as Pinocchio does, so the two agree to rounding:
measured (MuJoCo 4.0.1) max |ΔM| / max |M| <= 3e-15 and max |Δb| / max |b| <= 3e-15
over every catalog arm; asserted at RTOL = 1e-10. With ``integrator="rk4"`` on both
plants they integrate the same ODE with the same RK4 steps (h = 0.25 ms) and the same
zero-order hold, so 0.2 s of a sinusoidal torque ends with |Δq| <= 2e-14 rad,
|Δq̇| <= 2e-14 (relative to the peak speed) measured; asserted at STATE_TOL = 1e-9.
The paper's experiment (1 s, 1000 closed loop steps) gives max |error| x 3.522 mm,
y 1.318 mm on both plants, equal to 1e-13 mm; asserted at PAPER_TOL_MM = 1e-6 mm.

MuJoCo's own integrator (the default, ``implicitfast`` at 0.1 ms, first order) is the
independent check: closed-loop tracking of the default :func:`run_track` circle agrees
with the Pinocchio plant within AGREEMENT_RTOL = 10 % + AGREEMENT_ATOL_MM = 1 um of
the maximum tip error, on TIAGo's arm (λ_max dt = 252), the stiff-wrist fixture at
V dt / M = 1e3, UR5 and the paper's arm.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import require_mujoco

mujoco = require_mujoco()

from description_fixtures import stiff_damping  # noqa: E402

from cartesian_lq import (  # noqa: E402
    Actuators,
    ParameterError,
    URDFError,
    catalog_names,
    load_arm,
)
from cartesian_lq.apps.track import run_track  # noqa: E402
from cartesian_lq.mujoco_plant import (  # noqa: E402
    IMPLICIT_TIMESTEP,
    MUJOCO_INTEGRATORS,
    MujocoPlant,
    mujoco_urdf,
)
from cartesian_lq.simulation import Plant, simulate  # noqa: E402
from cartesian_lq.studies import paper  # noqa: E402

EXAMPLE_ROBOTS = (
    Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
) / "site-packages/cmeel.prefix/share/example-robot-data/robots"
TIAGO = EXAMPLE_ROBOTS / "tiago_description/robots/tiago_no_hand.urdf"

RTOL = 1e-10
STATE_TOL = 1e-9
PAPER_TOL_MM = 1e-6
AGREEMENT_RTOL = 0.1
AGREEMENT_ATOL_MM = 1e-3
DT = 1e-3
SUBSTEPS = 4
STATES = 10

ARMS = catalog_names()
LOCKED_VARIANTS = {
    "panda_joint4_locked": (
        "panda",
        {"locked_joints": {"panda_joint4": -1.5, "panda_finger_joint1": 0.03}},
    ),
    "mini_on_locked_macro": (
        "macro_mini_spatial",
        {
            "base": "mini_base",
            "locked_joints": {"macro_yaw": 0.4, "macro_shoulder": 0.7, "macro_elbow": 1.1},
        },
    ),
    "ur5_elbow_locked": ("ur5", {"locked_joints": {"elbow_joint": 0.8}}),
}


@pytest.fixture(scope="module", params=ARMS)
def arm_and_plant(request):
    arm = load_arm(request.param)
    return arm, MujocoPlant(arm)


def _relative(found: np.ndarray, expected: np.ndarray) -> float:
    return float(np.abs(found - expected).max() / np.abs(expected).max())


def _states(arm, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        yield arm.random_configuration(rng), rng.uniform(-2.0, 2.0, arm.nv)


# ------------------------------------------------------------------ the model
def test_mujoco_dofs_are_the_arm_joints(arm_and_plant):
    arm, plant = arm_and_plant
    model = plant.model
    assert (model.nq, model.nv) == (arm.nq, arm.nv)
    names = [model.joint(int(j)).name for j in model.dof_jntid[plant.dof_index]]
    assert names == list(arm.joint_names)
    assert sorted(plant.qpos_index) == list(range(arm.nq))
    assert isinstance(plant, Plant), "simulate() needs a Plant"


def test_rewritten_urdf_has_only_meshes_mujoco_reads(arm_and_plant):
    arm, _ = arm_and_plant
    xml = mujoco_urdf(arm)
    assert "package://" not in xml
    assert ".dae" not in xml
    assert "<visual" not in xml
    assert 'inertiafromgeom="false"' in xml


def test_mass_matrix_equals_pinocchio(arm_and_plant):
    arm, plant = arm_and_plant
    worst = max(_relative(plant.mass_matrix(q), arm.mass_matrix(q)) for q, _ in _states(arm, 0))
    assert worst <= RTOL, f"{arm.name}: max |ΔM| / max |M| = {worst:.3g} > {RTOL:g}"


def test_bias_forces_equal_pinocchio(arm_and_plant):
    arm, plant = arm_and_plant
    worst = 0.0
    for q, v in _states(arm, 1):
        expected = arm.nonlinear_effects(q, v) + arm.gravity(q)
        worst = max(worst, _relative(plant.bias(q, v), expected))
    assert worst <= RTOL, f"{arm.name}: max |Δ(n + g)| / max |n + g| = {worst:.3g} > {RTOL:g}"


@pytest.mark.parametrize("variant", list(LOCKED_VARIANTS))
def test_locked_joints_are_fixed_at_their_values(variant):
    name, options = LOCKED_VARIANTS[variant]
    arm = load_arm(name, **options)
    plant = MujocoPlant(arm)
    assert plant.model.nv == arm.nv
    worst = 0.0
    for q, v in _states(arm, 2):
        worst = max(worst, _relative(plant.mass_matrix(q), arm.mass_matrix(q)))
        expected = arm.nonlinear_effects(q, v) + arm.gravity(q)
        worst = max(worst, _relative(plant.bias(q, v), expected))
    assert worst <= RTOL, f"{variant}: relative difference {worst:.3g} > {RTOL:g}"


def test_an_arm_changed_in_memory_is_refused():
    arm = load_arm("four_link_planar").with_inertia_scaled(1.2)
    with pytest.raises(URDFError, match="with_inertia_scaled"):
        MujocoPlant(arm)


# ------------------------------------------------------------- the dynamics
def _actuator_variants(arm):
    yield "ideal", None
    yield (
        "rotor+damping+gain",
        Actuators(
            rotor_inertia=np.full(arm.nv, 0.05),
            damping=np.full(arm.nv, 0.3),
            gain=np.full(arm.nv, 2.0),
            command_limit=np.full(arm.nv, 20.0),
        ),
    )


def test_torque_driven_trajectory_agrees_with_pinocchio_plant(arm_and_plant):
    arm, _ = arm_and_plant
    rng = np.random.default_rng(3)
    q0 = arm.q_nominal + rng.uniform(-0.2, 0.2, arm.nq)
    v0 = rng.uniform(-0.5, 0.5, arm.nv)
    amplitude = 2.0 * np.diag(arm.mass_matrix(q0))  # ~2 rad/s^2 per joint
    phase = rng.uniform(0.0, 2.0 * np.pi, arm.nv)
    disturbance = np.full(arm.nv, 0.1)
    for label, actuators in _actuator_variants(arm):
        ours = MujocoPlant(arm, actuators, disturbance, integrator="rk4")
        reference = Plant(arm, actuators, disturbance, integrator="rk4")
        qa, va, qb, vb = q0, v0, q0, v0
        dq = dv = 0.0
        for k in range(round(0.2 / DT)):
            command = amplitude * np.sin(2.0 * np.pi * 5.0 * k * DT + phase)
            qa, va = ours.integrate(qa, va, command, DT, SUBSTEPS)
            qb, vb = reference.integrate(qb, vb, command, DT, SUBSTEPS)
            dq = max(dq, float(np.abs(qa - qb).max()))
            dv = max(dv, float(np.abs(va - vb).max() / max(1.0, np.abs(vb).max())))
        assert np.abs(qb - q0).max() > 1e-2, f"{arm.name} {label}: the arm did not move"
        assert dq <= STATE_TOL and dv <= STATE_TOL, (
            f"{arm.name} {label}: max |Δq| {dq:.3g} rad, max |Δq̇|/peak {dv:.3g}, "
            f"tolerance {STATE_TOL:g}"
        )


def test_energy_and_acceleration_agree_with_pinocchio_plant(arm_and_plant):
    arm, _ = arm_and_plant
    for label, actuators in _actuator_variants(arm):
        ours = MujocoPlant(arm, actuators=actuators)
        reference = Plant(arm, actuators=actuators)
        for q, v in _states(arm, 4):
            command = np.sin(np.arange(arm.nv))
            found, expected = ours.energy(q, v), reference.energy(q, v)
            assert abs(found - expected) <= RTOL * max(1.0, abs(expected)), (
                f"{arm.name} {label}: energy {found} vs {expected}"
            )
            error = _relative(
                ours.acceleration(q, v, command), reference.acceleration(q, v, command)
            )
            assert error <= RTOL, f"{arm.name} {label}: q̈ relative difference {error:.3g}"


def test_timestep_sets_the_mujoco_step():
    arm = load_arm("ur5")
    q, v, command = arm.q_nominal, np.zeros(arm.nv), np.ones(arm.nv)
    by_substeps = MujocoPlant(arm, integrator="rk4").integrate(q, v, command, DT, SUBSTEPS)
    plant = MujocoPlant(arm, timestep=DT / SUBSTEPS, integrator="rk4")
    by_timestep = plant.integrate(q, v, command, DT, 1)
    np.testing.assert_allclose(by_timestep[0], by_substeps[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(by_timestep[1], by_substeps[1], rtol=0, atol=1e-12)
    with pytest.raises(ParameterError, match="timestep"):
        MujocoPlant(arm, timestep=0.0)


def test_divergence_gives_nan_not_a_silent_reset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warnings to MUJOCO_LOG.TXT here
    arm = load_arm("ur5")
    plant = MujocoPlant(arm, actuators=Actuators.ideal(np.full(arm.nv, np.inf)))
    q, _ = plant.integrate(arm.q_nominal, np.zeros(arm.nv), np.full(arm.nv, 1e300), DT, 4)
    assert not np.all(np.isfinite(q)), f"MuJoCo reset the state instead of diverging: {q}"


# -------------------------------------------------------------- closed loop
@pytest.fixture(scope="module")
def paper_runs():
    pinocchio_run = paper.run_paper_experiment()
    arm = paper.paper_arm()
    result = simulate(
        arm,
        paper.paper_controller(arm),
        paper.paper_reference(),
        paper.paper_initial_configuration(),
        duration=paper.DEFAULT_DURATION,
        plant=MujocoPlant(arm, integrator="rk4"),
    )
    return pinocchio_run, paper.PaperRun.from_result(result, arm)


def test_paper_experiment_on_mujoco_tracks_as_on_pinocchio(paper_runs):
    pinocchio_run, mujoco_run = paper_runs
    ours, theirs = paper.summary(mujoco_run), paper.summary(pinocchio_run)
    assert ours["all_finite"] and not ours["diverged"]
    for key in ("max_error_x_mm", "max_error_y_mm", "rms_error_mm", "max_error_mm_whole_run"):
        assert abs(ours[key] - theirs[key]) <= PAPER_TOL_MM, (
            f"{key}: MuJoCo {ours[key]:.6f} mm, Pinocchio {theirs[key]:.6f} mm, "
            f"tolerance {PAPER_TOL_MM:g} mm"
        )
    dq = np.abs(mujoco_run.result.q - pinocchio_run.result.q).max()
    assert dq <= STATE_TOL, f"closed-loop max |Δq| {dq:.3g} rad > {STATE_TOL:g}"


# ------------------------------------------------------------ MuJoCo's own integrator
def test_the_default_integrator_is_mujoco_s_implicit_one():
    arm = load_arm("ur5")
    plant = MujocoPlant(arm)
    assert plant.integrator == "implicitfast" and plant.scheme == "mujoco-implicitfast"
    assert plant.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert plant.timestep == IMPLICIT_TIMESTEP
    assert MUJOCO_INTEGRATORS == ("implicitfast", "implicit", "rk4")
    plant.integrate(arm.q_nominal, np.zeros(arm.nv), np.zeros(arm.nv), DT, SUBSTEPS)
    assert plant.model.opt.timestep == pytest.approx(IMPLICIT_TIMESTEP, rel=1e-12)
    with pytest.raises(ParameterError, match="integrator"):
        MujocoPlant(arm, integrator="euler")


def test_implicit_integrator_is_stable_where_rk4_diverges(tmp_path):
    """V dt / M = 1e3 on the wrist: MuJoCo's RK4 at 0.5 ms diverges, implicitfast not."""
    arm = load_arm(stiff_damping(tmp_path, 1e3, dt=DT))
    q, v, command = arm.q_nominal, np.zeros(arm.nv), arm.gravity(arm.q_nominal) + 0.1
    for integrator, finite in (("implicitfast", True), ("rk4", False)):
        plant = MujocoPlant(arm, integrator=integrator)
        qa, va = np.array(q), np.array(v)
        for _ in range(20):
            qa, va = plant.integrate(qa, va, command, DT, 2)
        bounded = bool(np.all(np.isfinite(va)) and np.abs(va).max() < 1e3)
        assert bounded == finite, f"{integrator}: v = {va}"


def _tiago():
    if not TIAGO.exists():
        pytest.skip(f"example-robot-data's TIAGo not found at {TIAGO}")
    return load_arm(TIAGO, tip="arm_tool_link", base="torso_lift_link")


def test_tiago_compiles_with_its_unphysical_antenna_inertia():
    """TIAGo's 1 mg antennas have an inertia that is not positive definite: made physical."""
    arm = _tiago()
    plant = MujocoPlant(arm)
    worst = max(_relative(plant.mass_matrix(q), arm.mass_matrix(q)) for q, _ in _states(arm, 9))
    assert worst <= RTOL, f"TIAGo: max |ΔM| / max |M| = {worst:.3g} > {RTOL:g}"


@pytest.mark.parametrize("which", ["tiago", "stiff_wrist_1e3", "ur5"])
def test_tracking_in_mujoco_s_own_integrator_agrees_with_the_own_plant(which, tmp_path):
    """The default run_track circle (1 s): max tip error within 10 % + 1 um."""
    if which == "tiago":
        arm = _tiago()
    elif which == "ur5":
        arm = load_arm("ur5")
    else:
        arm = load_arm(stiff_damping(tmp_path, 1e3, dt=DT))
    run = run_track(arm, duration=1.0)
    theirs = simulate(
        arm, run.controller, run.reference, run.q0, duration=1.0, plant=MujocoPlant(arm)
    )
    assert theirs.meta["integrator"] == "mujoco-implicitfast"
    own = run.summary["max_position_error_mm"]
    found = theirs.metrics()["max_position_error_mm"]
    assert not theirs.diverged and not run.result.diverged
    bound = AGREEMENT_RTOL * own + AGREEMENT_ATOL_MM
    assert abs(found - own) <= bound, (
        f"{which}: max tip error MuJoCo {found:.5f} mm, own plant {own:.5f} mm, "
        f"allowed difference {bound:.5f} mm"
    )


def test_paper_experiment_in_mujoco_s_own_integrator(paper_runs):
    pinocchio_run, _ = paper_runs
    arm = paper.paper_arm()
    result = simulate(
        arm,
        paper.paper_controller(arm),
        paper.paper_reference(),
        paper.paper_initial_configuration(),
        duration=paper.DEFAULT_DURATION,
        plant=MujocoPlant(arm),
    )
    ours = paper.summary(paper.PaperRun.from_result(result, arm))
    theirs = paper.summary(pinocchio_run)
    for key in ("max_error_x_mm", "max_error_y_mm"):
        bound = AGREEMENT_RTOL * theirs[key] + AGREEMENT_ATOL_MM
        assert abs(ours[key] - theirs[key]) <= bound, (
            f"{key}: MuJoCo {ours[key]:.5f} mm, Pinocchio {theirs[key]:.5f} mm, "
            f"allowed {bound:.5f} mm"
        )
