"""Pose error of the tool frame against a target, and its derivative (pure numpy).

The error is the paper's ``err(T_target^-1 fk(theta))``: the translation of the relative pose
(in the target frame) and the x, y, z components of its unit quaternion (scalar part kept
non-negative). For small errors the quaternion part is half the rotation vector.
"""

from __future__ import annotations

import numpy as np


def skew(v: np.ndarray) -> np.ndarray:
    """The 3x3 cross-product matrix of ``v``."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of a rotation matrix, with ``w >= 0``."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0.0 else -q


def pose_error(target: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The 6-vector ``(p_x, p_y, p_z, q_x, q_y, q_z)`` of ``target^-1 * (rot, pos)``.

    Args:
        target: 4x4 target pose.
        pos: current position (3,), same frame as ``target``.
        rot: current rotation matrix (3, 3), same frame as ``target``.

    Returns:
        The error vector (6,).
    """
    Rt = target[:3, :3]
    p_err = Rt.T @ (pos - target[:3, 3])
    q = mat_to_quat(Rt.T @ rot)
    return np.concatenate([p_err, q[1:]])


def pose_error_jacobian(target: np.ndarray, pos: np.ndarray, rot: np.ndarray,
                        jac_pos: np.ndarray, jac_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Error and its Jacobian with respect to the joints.

    Args:
        target: 4x4 target pose.
        pos: current position (3,).
        rot: current rotation (3, 3).
        jac_pos: (3, n) translational Jacobian of the tool point, same frame as ``target``.
        jac_rot: (3, n) angular-velocity Jacobian, same frame as ``target``.

    Returns:
        ``(err, J)``: the error (6,) and its derivative (6, n).
    """
    Rt = target[:3, :3]
    p_err = Rt.T @ (pos - target[:3, 3])
    q = mat_to_quat(Rt.T @ rot)
    w, v = q[0], q[1:]
    # q_err(dq) = q_err * (1, delta/2) with delta = rot^T jac_rot dq (body-frame rotation).
    d_qv = 0.5 * (w * np.eye(3) + skew(v)) @ rot.T @ jac_rot
    J = np.vstack([Rt.T @ jac_pos, d_qv])
    return np.concatenate([p_err, v]), J


def rotation_angle(quat_xyz: np.ndarray) -> np.ndarray:
    """Rotation angle (rad) of unit quaternions given by their vector part (w >= 0)."""
    s = np.linalg.norm(np.atleast_2d(quat_xyz), axis=-1)
    return 2.0 * np.arcsin(np.clip(s, 0.0, 1.0))
