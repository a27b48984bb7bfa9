"""The compiled path's per-step state constructor builds what the ordinary one builds.

:meth:`ServoState.of_block` skips the keyword call of ``__init__`` (the compiled step
makes one state per step); every attribute must be the one ``__init__`` sets, and R
and h must be the same read-only views of the block.
"""

from __future__ import annotations

import numpy as np

from cartesian_lq.controller.state import ServoState


def _block(m: int, nv: int, at: int) -> np.ndarray:
    nx = m + nv
    return np.random.default_rng(3).normal(size=at + nx * nx + nx)


def test_state_of_block_is_the_keyword_state():
    m, nv, at = 6, 7, 40
    block = _block(m, nv, at)
    fast = ServoState.of_block("rpy", block, at, m + nv)
    plain = ServoState("rpy", block=block, at=at, nx=m + nv)
    for name in ServoState.__slots__:
        assert getattr(fast, name) is getattr(plain, name), name
    assert fast.warm and plain.warm
    np.testing.assert_array_equal(fast.R, plain.R)
    np.testing.assert_array_equal(fast.h, plain.h)
    assert not fast.R.flags.writeable and not fast.h.flags.writeable
    assert fast.R.base is block.base or fast.R.base is block  # a view, not a copy


def test_state_of_block_carries_the_accelerating_model_as_the_keyword_state():
    m, p, nv, at = 7, 6, 7, 40
    block = _block(m, nv, at)
    slope = block[:13]
    history = (13, 19, 25, 25 + p * nv, 25 + 2 * p * nv, p, nv)  # r2, r2', J, J', valid
    valid = history[4]
    block[valid : valid + 2] = (2.0, 2.0)  # both samples of the roll-pitch-yaw chart
    fast = ServoState.of_block("rpy", block, at, m + nv, slope, history)
    plain = ServoState("rpy", block=block, at=at, nx=m + nv, slope=slope, history=history)
    for name in ServoState.__slots__:
        assert getattr(fast, name) is getattr(plain, name), name
    # the samples are views of the block at the history's offsets, read when asked for
    (r2, J), (r2_before, J_before) = fast.previous, fast.before
    np.testing.assert_array_equal(r2, block[13:19])
    np.testing.assert_array_equal(r2_before, block[19:25])
    np.testing.assert_array_equal(J, block[25 : 25 + p * nv].reshape(p, nv))
    np.testing.assert_array_equal(J_before, block[67 : 67 + p * nv].reshape(p, nv))
    assert r2.base is not None and J_before.base is not None  # views, not copies
    block[valid + 1] = 0.0  # no sample before the last one in this chart
    single = ServoState.of_block("rpy", block, at, m + nv, slope, history)
    assert single.before is None and single.previous is not None
