"""A frame's placement and Jacobian, and the mass matrix, from Pinocchio's data arrays.

The controller's glue (:mod:`cartesian_lq.controller.kinematics`) has Pinocchio fill its
data with calls that return nothing (``computeAllTerms``, ``updateFramePlacements``)
and reads the results through numpy views of that data, bound once; these loops copy
them into the kernel's C-contiguous inputs, so that no Python object is made per step.
The Jacobian follows Pinocchio's ``getFrameJacobian`` with ``LOCAL_WORLD_ALIGNED``
term by term (same operations, same order: the same floats): column j of the joint
Jacobian in the world frame, J_W = [v_O; ω] (v_O: the velocity of the point at the
world origin), becomes [v_O − p × ω; ω], the velocity of the frame's origin p, on the
columns of the joints that move the frame, and zero on the others.
"""

from __future__ import annotations

from .dense import compiled


@compiled
def frame_terms(J_world, moves, rotation, translation, H, J):
    """H (4, 4) and J (6, nv) of one frame from Pinocchio's data.

    Args:
        J_world: ``data.J``, the joint Jacobians in the world frame, (6, nv).
        moves: 1 where joint column j moves the frame, else 0, (nv,) int64.
        rotation: the frame's world rotation (``data.oMf[frame].rotation``), (3, 3).
        translation: its world position p (``.translation``), (3,) [m].
        H: out, the homogeneous placement; its last row is left as it is, (4, 4).
        J: out, the LOCAL_WORLD_ALIGNED Jacobian, (6, nv).
    """
    for i in range(3):
        for j in range(3):
            H[i, j] = rotation[i, j]
        H[i, 3] = translation[i]
    px, py, pz = translation[0], translation[1], translation[2]
    for j in range(J.shape[1]):
        if moves[j]:
            wx, wy, wz = J_world[3, j], J_world[4, j], J_world[5, j]
            J[0, j] = J_world[0, j] - (py * wz - pz * wy)
            J[1, j] = J_world[1, j] - (pz * wx - px * wz)
            J[2, j] = J_world[2, j] - (px * wy - py * wx)
            J[3, j] = wx
            J[4, j] = wy
            J[5, j] = wz
        else:
            for i in range(6):
                J[i, j] = 0.0


@compiled
def tip_terms(J_world, moves, rotation, translation, upper, H, J, M):
    """:func:`frame_terms` of the tracked frame, and M (nv, nv) from its upper triangle.

    Args:
        J_world: ``data.J``, (6, nv).
        moves: the tracked frame's moving columns, (nv,) int64.
        rotation: its world rotation, (3, 3).
        translation: its world position [m], (3,).
        H: out, its homogeneous placement (top three rows), (4, 4).
        J: out, its LOCAL_WORLD_ALIGNED Jacobian, (6, nv).
        upper: ``data.M``, whose upper triangle ``computeAllTerms`` fills, (nv, nv).
        M: out, the symmetric mass matrix (both triangles the upper's), (nv, nv).
    """
    frame_terms(J_world, moves, rotation, translation, H, J)
    n = M.shape[0]
    for i in range(n):
        for j in range(i, n):
            value = upper[i, j]
            M[i, j] = value
            M[j, i] = value
