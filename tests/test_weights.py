"""Tests of cartesian_lq.weights: broadcasting, shapes, signs, the paper's weights."""

from __future__ import annotations

import re

import numpy as np
import pytest

import cartesian_lq as cl
from cartesian_lq.errors import CartesianLQError, WeightError


def test_scalars_broadcast_to_diagonals():
    Q11, Q22, P, Qe, W = cl.Weights(task=2.0, velocity=3.0, torque=4.0, extra=5.0).resolve(3, 2, 5)
    np.testing.assert_array_equal(Q11, [2.0] * 3)
    np.testing.assert_array_equal(Q22, [3.0] * 3)
    np.testing.assert_array_equal(P, [4.0] * 5)
    np.testing.assert_array_equal(Qe, [5.0] * 2)
    np.testing.assert_array_equal(W, [0.0] * 5)
    for array, size in ((Q11, 3), (Q22, 3), (P, 5), (Qe, 2), (W, 5)):
        assert array.shape == (size,) and array.dtype == np.float64


def test_diagonals_are_kept():
    weights = cl.Weights(
        task=(1.0, 2.0), velocity=[0.0, 1.0], torque=np.array([1.0, 2.0, 3.0]), joint_velocity=0.5
    )
    Q11, Q22, P, Qe, W = weights.resolve(2, 0, 3)
    np.testing.assert_array_equal(Q11, [1.0, 2.0])
    np.testing.assert_array_equal(Q22, [0.0, 1.0])  # a zero velocity weight is allowed
    np.testing.assert_array_equal(P, [1.0, 2.0, 3.0])
    assert Qe.shape == (0,)
    np.testing.assert_array_equal(W, [0.5] * 3)


def test_paper_weights_match_section_4():
    """Q = diag(1e8, 1e8, 1e4, 1e4, 1e4, 1e4), P = diag(0.01, 0.01, 1, 1)."""
    Q11, Q22, P, Qe, W = cl.Weights.paper().resolve(2, 2, 4)
    np.testing.assert_array_equal(np.concatenate((Q11, Q22, Qe)), [1e8, 1e8, 1e4, 1e4, 1e4, 1e4])
    np.testing.assert_array_equal(P, [0.01, 0.01, 1.0, 1.0])
    np.testing.assert_array_equal(W, 0.0)
    # "0.1 mm = 10 mm/s = 10 mm = 10 Nm = 1 Nm" all cost 1
    costs = [Q11[0] * 1e-4**2, Q22[0] * 1e-2**2, Qe[0] * 1e-2**2, P[0] * 10.0**2, P[2] * 1.0**2]
    np.testing.assert_allclose(costs, 1.0, rtol=1e-12, err_msg="the paper's equivalences")


def test_weights_are_immutable():
    weights = cl.Weights.paper()
    with pytest.raises(AttributeError):
        weights.task = 1.0  # type: ignore[misc]


BAD = [
    ("wrong task shape", dict(task=(1.0, 2.0, 3.0)), "shape (2,)"),
    ("2-d task", dict(task=[[1.0, 1.0]]), "shape (2,)"),
    ("wrong torque shape", dict(torque=(1.0, 1.0)), "shape (4,)"),
    ("wrong extra shape", dict(extra=(1.0,)), "shape (2,)"),
    ("wrong joint velocity shape", dict(joint_velocity=(1.0,) * 5), "shape (4,)"),
    ("negative task", dict(task=-1.0), "> 0"),
    ("zero task", dict(task=(1.0, 0.0)), "> 0"),
    ("negative velocity", dict(velocity=(1.0, -1e-3)), ">= 0"),
    ("zero torque", dict(torque=(0.01, 0.01, 0.0, 1.0)), "> 0"),
    ("negative torque", dict(torque=-1.0), "> 0"),
    ("zero extra", dict(extra=0.0), "> 0"),
    ("negative joint velocity", dict(joint_velocity=-1.0), ">= 0"),
    ("nan task", dict(task=np.nan), "finite"),
    ("inf torque", dict(torque=(1.0, 1.0, np.inf, 1.0)), "finite"),
    ("nan velocity", dict(velocity=(np.nan, 1.0)), "finite"),
    ("string", dict(task="1e8"), "number"),
    ("boolean", dict(torque=True), "number"),
    ("None", dict(extra=None), "number"),
    ("complex", dict(task=1.0 + 2.0j), "number"),
]


@pytest.mark.parametrize(("label", "change", "message"), BAD, ids=[b[0] for b in BAD])
def test_bad_weights_raise_weight_error(label, change, message):
    values = dict(task=1e8, velocity=1e4, torque=(0.01, 0.01, 1.0, 1.0), extra=1e4)
    values.update(change)
    with pytest.raises(WeightError, match=re.escape(message)) as info:
        cl.Weights(**values).resolve(2, 2, 4)
    assert isinstance(info.value, CartesianLQError) and isinstance(info.value, ValueError)


def test_extra_weight_may_be_zero_without_extra_coordinates():
    _, _, _, Qe, _ = cl.Weights(task=1.0, velocity=0.0, torque=1.0).resolve(6, 0, 6)
    assert Qe.shape == (0,)
