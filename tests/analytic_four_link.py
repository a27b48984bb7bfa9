"""Analytic model of the seed paper's four-link planar arm (section 4, eq. 18-19).

Pure numpy, written from the paper and ../shared/paper/READING-NOTES.md, independent of
Pinocchio, so that it can serve as a reference for the URDF model.

Conventions:
- q: joint angles (relative), omega: absolute link angular velocities,
  omega_i = qdot_1 + ... + qdot_i, i.e. omega = T qdot with T lower-triangular ones.
- The paper writes (19) as ``M_omega(q) omegadot = c(q, omega) + T^{-T} u_a`` where
  c is the first vector on the right (S = sin) and u_a are ordinary joint torques.
- Since T is constant, omegadot = T qddot, and premultiplying by T^T gives
  ``T^T M_omega T qddot - T^T c(q, T qdot) = u_a``, i.e. Pinocchio's form
  ``M_q qddot + nle = tau`` with ``M_q = T^T M_omega T`` and ``nle = -T^T c``.
"""

from __future__ import annotations

import numpy as np

LENGTHS = (1.0, 1.0, 0.1, 0.1)
MASSES = (20.0, 20.0, 1.0, 1.0)

#: omega = T qdot (lower-triangular ones).
T = np.tril(np.ones((4, 4)))


def inertia_terms(lengths=LENGTHS, masses=MASSES) -> dict[str, float]:
    """Return the inertia terms J_ij of (19) for homogeneous beams (READING-NOTES)."""
    l1, l2, l3, l4 = lengths
    m1, m2, m3, m4 = masses
    return {
        "J11": m1 * l1**2 / 3 + (m2 + m3 + m4) * l1**2,
        "J12": (m2 / 2 + m3 + m4) * l1 * l2,
        "J13": (m3 / 2 + m4) * l1 * l3,
        "J14": (m4 / 2) * l1 * l4,
        "J22": m2 * l2**2 / 3 + (m3 + m4) * l2**2,
        "J23": (m3 / 2 + m4) * l2 * l3,
        "J24": (m4 / 2) * l2 * l4,
        "J33": m3 * l3**2 / 3 + m4 * l3**2,
        "J34": (m4 / 2) * l3 * l4,
        "J44": m4 * l4**2 / 3,
    }


def _jmat(lengths=LENGTHS, masses=MASSES) -> np.ndarray:
    """Symmetric 4x4 matrix of the J_ij."""
    j = inertia_terms(lengths, masses)
    out = np.empty((4, 4))
    for a in range(4):
        for b in range(4):
            i, k = min(a, b), max(a, b)
            out[a, b] = j[f"J{i + 1}{k + 1}"]
    return out


def absolute_angles(q) -> np.ndarray:
    """Absolute link angles theta_i = q_1 + ... + q_i."""
    return np.cumsum(np.asarray(q, dtype=float))


def mass_matrix_omega(q, lengths=LENGTHS, masses=MASSES) -> np.ndarray:
    """The paper's M(q) in absolute link velocities: M_ij = J_ij cos(q_{i+1} + ... + q_j)."""
    th = absolute_angles(q)
    return _jmat(lengths, masses) * np.cos(th[:, None] - th[None, :])


def coriolis_omega(q, omega, lengths=LENGTHS, masses=MASSES) -> np.ndarray:
    """First vector on the right of (19): c_i = sum_j J_ij sin(theta_j - theta_i) omega_j^2.

    Row 1, for instance, is J12 S2 w2^2 + J13 S23 w3^2 + J14 S234 w4^2 with
    theta_j - theta_1 = q_2 + ... + q_j.
    """
    th = absolute_angles(q)
    w = np.asarray(omega, dtype=float)
    jm = _jmat(lengths, masses)
    s = np.sin(th[None, :] - th[:, None])  # s[i, j] = sin(theta_j - theta_i)
    return (jm * s) @ (w**2)


def coriolis_omega_explicit(q, omega, lengths=LENGTHS, masses=MASSES) -> np.ndarray:
    """Term-by-term transcription of the first vector of (19) (x5..x8 = omega_1..4)."""
    j = inertia_terms(lengths, masses)
    _, q2, q3, q4 = np.asarray(q, dtype=float)
    x5, x6, x7, x8 = np.asarray(omega, dtype=float)
    s2, s23, s234 = np.sin(q2), np.sin(q2 + q3), np.sin(q2 + q3 + q4)
    s3, s34, s4 = np.sin(q3), np.sin(q3 + q4), np.sin(q4)
    return np.array(
        [
            j["J12"] * s2 * x6**2 + j["J13"] * s23 * x7**2 + j["J14"] * s234 * x8**2,
            -j["J12"] * s2 * x5**2 + j["J23"] * s3 * x7**2 + j["J24"] * s34 * x8**2,
            -j["J13"] * s23 * x5**2 - j["J23"] * s3 * x6**2 + j["J34"] * s4 * x8**2,
            -j["J14"] * s234 * x5**2 - j["J24"] * s34 * x6**2 - j["J34"] * s4 * x7**2,
        ]
    )


def jacobian_omega(q, lengths=LENGTHS) -> np.ndarray:
    """The 4x4 matrix of (18): rows x, y, x~, y~; columns omega_1..omega_4."""
    th = absolute_angles(q)
    lv = np.asarray(lengths, dtype=float)
    jac = np.zeros((4, 4))
    jac[0] = -lv * np.sin(th)
    jac[1] = lv * np.cos(th)
    jac[2, 2:] = jac[0, 2:]
    jac[3, 2:] = jac[1, 2:]
    return jac


def mass_matrix_q(q, lengths=LENGTHS, masses=MASSES) -> np.ndarray:
    """Joint-space mass matrix T^T M_omega T."""
    return T.T @ mass_matrix_omega(q, lengths, masses) @ T


def nonlinear_effects_q(q, qdot, lengths=LENGTHS, masses=MASSES) -> np.ndarray:
    """Coriolis/centrifugal vector in Pinocchio's convention (M qdd + nle = tau).

    Gravity does not enter (axes along z).
    """
    return -T.T @ coriolis_omega(q, T @ np.asarray(qdot, dtype=float), lengths, masses)


def jacobian_q(q, lengths=LENGTHS) -> np.ndarray:
    """Jacobian of (x, y, x~, y~) with respect to qdot: jacobian_omega(q) T."""
    return jacobian_omega(q, lengths) @ T


def hand_position(q, lengths=LENGTHS) -> np.ndarray:
    """(x, y) of the end of link 4 in the base frame."""
    th = absolute_angles(q)
    lv = np.asarray(lengths, dtype=float)
    return np.array([lv @ np.cos(th), lv @ np.sin(th)])


def link2_end_position(q, lengths=LENGTHS) -> np.ndarray:
    """(x, y) of the end of link 2 (base of the small manipulator)."""
    th = absolute_angles(q)[:2]
    lv = np.asarray(lengths[:2], dtype=float)
    return np.array([lv @ np.cos(th), lv @ np.sin(th)])


def hand_relative_to_link2_end(q, lengths=LENGTHS) -> np.ndarray:
    """(x~, y~): hand minus end of link 2, in base-frame axes."""
    th = absolute_angles(q)[2:]
    lv = np.asarray(lengths[2:], dtype=float)
    return np.array([lv @ np.cos(th), lv @ np.sin(th)])


def forward_dynamics_omega(q, omega, u, lengths=LENGTHS, masses=MASSES) -> np.ndarray:
    """Omegadot from (19): M_omega omegadot = c + T^{-T} u."""
    u_omega = np.linalg.solve(T.T, np.asarray(u, dtype=float))
    rhs = coriolis_omega(q, omega, lengths, masses) + u_omega
    return np.linalg.solve(mass_matrix_omega(q, lengths, masses), rhs)
