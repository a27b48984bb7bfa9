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
    slope, previous = block[:13], (block[13:19], block[19 : 19 + p * nv].reshape(p, nv))
    fast = ServoState.of_block("zyz", block, at, m + nv, slope, previous)
    plain = ServoState("zyz", block=block, at=at, nx=m + nv, slope=slope, previous=previous)
    for name in ServoState.__slots__:
        assert getattr(fast, name) is getattr(plain, name), name
