"""What the compiled step reads from Pinocchio, computed without making a Python object.

:class:`KinematicTerms` has Pinocchio fill its data with the two calls that return
nothing, ``computeAllTerms(model, data, q, v)`` (the joint placements, the joint
Jacobians ``data.J``, the upper triangle of the mass matrix ``data.M``, n + g
``data.nle``) and ``updateFramePlacements(model, data)``, and reads them through numpy
views of the data made once (eigenpy's views: no copy); one compiled call
(:func:`cartesian_lq._compiled.frames.tip_terms`) then forms the tracked frame's
placement H and LOCAL_WORLD_ALIGNED Jacobian into buffers of its own, and M into the
caller's array. The calls that return arrays (``crba``, ``nonLinearEffects``,
``getFrameJacobian``, ``updateFramePlacement(...).homogeneous``) each make a new array
and its wrapper every step (``benchmarks/step_allocations.py`` measures it).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._compiled import frames


def _moving_columns(model, frame_id: int) -> np.ndarray:
    """1 on the velocity columns of the joints that move the frame, else 0, (nv,) int64."""
    moves = np.zeros(model.nv, dtype=np.int64)
    joint = model.frames[frame_id].parentJoint
    for support in model.supports[joint]:
        if support == 0:  # the universe
            continue
        start = model.joints[support].idx_v
        moves[start : start + model.joints[support].nv] = 1
    return moves


class KinematicTerms:
    """H, J of the tracked frame (and of extra frames), M and n + g at (q, q̇).

    Args:
        model: the arm's Pinocchio model.
        data: its data (this object's: nothing else may compute into it).
        frame: the tracked frame's index.
        extra_frames: the frames whose placement and Jacobian the extra coordinates
            need, with where to write each, ((frame, H (4, 4), J (6, nv)), ...).

    Attributes:
        H: the tracked frame's world placement, (4, 4), rewritten by :meth:`update`.
        J: its LOCAL_WORLD_ALIGNED Jacobian, (6, nv), rewritten by :meth:`update`.
        nle: n + g [N m], a view of ``data.nle``, (nv,), rewritten by :meth:`update`.
    """

    __slots__ = ("H", "J", "J_world", "data", "extra", "model", "nle", "tip", "upper")

    def __init__(
        self,
        model,
        data,
        frame: int,
        extra_frames: tuple[tuple[int, np.ndarray, np.ndarray], ...] = (),
    ) -> None:
        self.model, self.data = model, data
        self.H = np.eye(4)
        self.J = np.zeros((6, model.nv))
        self.J_world = data.J  # views of the data (no copy), bound once
        self.upper = data.M
        self.nle = data.nle
        for name, view in (("J", self.J_world), ("M", self.upper), ("nle", self.nle)):
            if view.flags.owndata:  # eigenpy handed a copy: the views would go stale
                raise RuntimeError(f"cartesian_lq internal error: data.{name} is not a view")
        self.tip = self._views(frame)
        self.extra = tuple((*self._views(f), H, J) for f, H, J in extra_frames)

    def _views(self, frame: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(moving columns, rotation view, translation view) of ``data.oMf[frame]``."""
        placement = self.data.oMf[frame]  # a reference into the data, kept alive by it
        return _moving_columns(self.model, frame), placement.rotation, placement.translation

    def update(self, q: np.ndarray, v: np.ndarray, M: np.ndarray) -> None:
        """Compute every term at (q, q̇) (shapes (nq,), (nv,)).

        Writes :attr:`H`, :attr:`J`, :attr:`nle`, the extra frames' H and J, and the
        symmetric mass matrix into ``M`` (nv, nv), C-contiguous.

        Args:
            q: joint positions, shape (nq,) [rad].
            v: joint velocities q̇, shape (nv,) [rad/s].
            M: the caller's buffer the mass matrix is written into, shape (nv, nv)
                [kg m^2], C-contiguous.
        """
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        moves, rotation, translation = self.tip
        frames.tip_terms(self.J_world, moves, rotation, translation, self.upper, self.H, self.J, M)
        extra, slot = self.extra, 0
        while slot < len(extra):  # (a for loop makes an iterator object)
            moves, rotation, translation, H, J = extra[slot]
            frames.frame_terms(self.J_world, moves, rotation, translation, H, J)
            slot += 1
