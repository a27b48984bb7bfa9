"""Perturbed plants against independent computations: masses, payload, friction, jitter."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_one_line

from cartesian_lq import ParameterError
from cartesian_lq.perturbations import JitteredPlant, PerturbationModel, PlantPerturbation
from cartesian_lq.simulation import Plant

G0 = 9.81


def test_a_common_mass_factor_is_the_arms_own_inertia_scaling(panda):
    q = np.array(panda.q_nominal) + 0.1
    perturbed = PlantPerturbation(mass_scale=1.2).arm(panda)
    reference = panda.with_inertia_scaled(1.2)
    np.testing.assert_allclose(
        perturbed.mass_matrix(q), reference.mass_matrix(q), rtol=1e-13, atol=1e-13
    )
    np.testing.assert_allclose(perturbed.gravity(q), reference.gravity(q), rtol=1e-13, atol=1e-12)


def test_each_body_gets_its_own_factor(panda):
    scales = tuple(1.0 + 0.05 * i for i in range(panda.nv))
    perturbed = PlantPerturbation(mass_scale=scales).arm(panda)
    masses = np.array([panda.model.inertias[i].mass for i in range(1, panda.nv + 1)])
    got = np.array([perturbed.model.inertias[i].mass for i in range(1, panda.nv + 1)])
    np.testing.assert_allclose(got, masses * np.array(scales), rtol=1e-15)
    total = pin.computeTotalMass(perturbed.model)
    assert total == pytest.approx(float(masses @ np.array(scales)), rel=1e-13)
    assert panda.model.inertias[3].mass == masses[2], "the controller's model was modified"


def test_a_payload_adds_its_weight_through_the_tool_jacobian(panda):
    """g(q) grows by m g0 J_z(q)ᵀ, J_z the world z row of the tool's linear Jacobian."""
    q = np.array(panda.q_nominal) + np.linspace(-0.2, 0.2, panda.nv)
    payload = 1.5
    perturbed = PlantPerturbation(payload=payload).arm(panda)
    data = panda.create_data()
    pin.computeJointJacobians(panda.model, data, q)
    pin.updateFramePlacements(panda.model, data)
    J = pin.getFrameJacobian(
        panda.model, data, panda.tip_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    expected = panda.gravity(q) + payload * G0 * J[2]
    np.testing.assert_allclose(perturbed.gravity(q), expected, rtol=1e-12, atol=1e-10)
    # and the tool's inertia about its axes: M grows by m J_vᵀ J_v (a point mass)
    expected_M = panda.mass_matrix(q) + payload * J[:3].T @ J[:3]
    np.testing.assert_allclose(perturbed.mass_matrix(q), expected_M, rtol=1e-12, atol=1e-10)


def test_friction_is_added_to_the_joints(panda, four_link):
    perturbed = PlantPerturbation(friction=0.5).arm(panda)
    np.testing.assert_array_equal(perturbed.damping, panda.damping + 0.5)
    assert not np.any(four_link.damping)
    assert PlantPerturbation(friction=0.5).plant(four_link).scheme == "exponential"
    assert PlantPerturbation().plant(four_link).scheme == "rk4"


def test_the_jittered_periods_wander_around_the_grid_without_drift(four_link):
    dt, jitter, steps = 1e-3, 0.2, 400
    plant = JitteredPlant(four_link, jitter=jitter, seed=3)
    periods = np.array([plant.period(dt) for _ in range(steps)])
    # independent draw of the same offsets: eps_k = j dt u_k, u ~ U(-1, 1)
    offsets = np.random.default_rng(3).uniform(-1.0, 1.0, steps + 1) * jitter * dt
    np.testing.assert_allclose(periods, dt + np.diff(offsets), rtol=0, atol=1e-18)
    assert np.all(periods >= dt * (1 - 2 * jitter)) and np.all(periods <= dt * (1 + 2 * jitter))
    drift = periods.sum() - steps * dt
    assert abs(drift) <= 2 * jitter * dt + 1e-15, f"drift {drift} s"


def test_the_jittered_plant_integrates_over_the_true_period(four_link):
    q, v = np.array(four_link.q_nominal), np.zeros(four_link.nv)
    u = np.array([5.0, -3.0, 0.2, 0.1])
    plant = JitteredPlant(four_link, jitter=0.3, seed=1)
    period = JitteredPlant(four_link, jitter=0.3, seed=1).period(1e-3)
    got = plant.integrate(q, v, u, 1e-3, 2)
    expected = Plant(four_link).integrate(q, v, u, period, 2)
    np.testing.assert_array_equal(got[0], expected[0])
    np.testing.assert_array_equal(got[1], expected[1])
    assert plant.elapsed == period


def test_a_model_draws_the_same_plant_from_the_same_seed():
    model = PerturbationModel(
        mass_spread=0.2, payload=1.0, payload_spread=0.5, friction=0.2, friction_spread=0.1
    )
    a, b, c = model.sample(7, 11), model.sample(7, 11), model.sample(7, 12)
    assert a == b and a != c
    assert all(0.8 <= s <= 1.2 for s in a.mass_scale)  # type: ignore[union-attr]
    assert 0.5 <= a.payload <= 1.5
    assert all(0.1 <= f <= 0.3 for f in a.friction)  # type: ignore[union-attr]
    assert model.is_random and not PerturbationModel(payload=2.0).is_random
    assert PerturbationModel().sample(4, 0).is_nominal


def test_the_mass_factors_are_uniform_with_the_stated_spread():
    """Over many seeds, the mean and variance of U(1 - s, 1 + s): 1 and s²/3."""
    s = 0.2
    model = PerturbationModel(mass_spread=s)
    draws = np.array([model.sample(1, k).mass_scale for k in range(1000)])
    assert draws.mean() == pytest.approx(1.0, abs=4 * s / np.sqrt(3 * 1000))
    assert draws.var() == pytest.approx(s**2 / 3, rel=0.08)


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"mass_scale": 0.0}, "mass_scale"),
        ({"payload": -1.0}, "payload"),
        ({"jitter": 0.5}, "jitter"),
        ({"friction": float("nan")}, "friction"),
    ],
)
def test_bad_perturbations_name_the_field(options, named):
    with pytest.raises(ParameterError) as info:
        PlantPerturbation(**options)
    assert_one_line(info.value, named)


def test_bad_models_name_the_field():
    with pytest.raises(ParameterError) as info:
        PerturbationModel(payload=0.5, payload_spread=1.0)
    assert_one_line(info.value, "payload_spread")
    with pytest.raises(ParameterError) as info:
        PerturbationModel(mass_spread=1.0)
    assert_one_line(info.value, "mass_spread")


def test_per_joint_values_must_match_the_arm(four_link):
    with pytest.raises(ParameterError) as info:
        PlantPerturbation(mass_scale=(1.0, 1.0)).arm(four_link)
    assert_one_line(info.value, "mass_scale", "4")


def test_another_chain_is_not_a_model_of_this_arm(four_link, panda):
    with pytest.raises(ParameterError) as info:
        four_link.with_model(pin.Model(panda.model), "mixed")
    assert_one_line(info.value, "nv=7", "nv=4")
