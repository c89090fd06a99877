"""Small rotation helpers on plain floats (numpy only, no Drake).

  exp_rotation(w)           exp([w]x), w = angle * axis (rad)
  rotation_log(R)           log(R) as angle * axis (rad), the inverse
  rotation_log_floats(R)    the same as a tuple of floats
  quaternion_to_rotation(q) R of a quaternion [w, x, y, z]

Used every step by the mocap (orientation noise), the person (orientation
error of the hand) and the contact controller (object orientation and its
error), where numpy's general routines cost more than the arithmetic.
"""

import math

import numpy as np


def exp_rotation(w) -> np.ndarray:
    """exp([w]x) for a rotation vector w (angle * axis: 3 floats or an
    array), by Rodrigues' formula I + sin(a) K + (1 - cos(a)) K^2 with
    K = [w / |w|]x."""
    wx, wy, wz = w.tolist() if hasattr(w, "tolist") else w
    angle = math.sqrt(wx * wx + wy * wy + wz * wz)
    if angle < 1e-12:
        return np.eye(3)
    x, y, z = wx / angle, wy / angle, wz / angle
    s, c = math.sin(angle), math.cos(angle)
    t = 1.0 - c
    return np.array([[c + x * x * t, x * y * t - z * s, x * z * t + y * s],
                     [x * y * t + z * s, c + y * y * t, y * z * t - x * s],
                     [x * z * t - y * s, y * z * t + x * s, c + z * z * t]])


def quaternion_to_rotation(q) -> np.ndarray:
    """The rotation matrix of a quaternion [w, x, y, z] (normalised first),
    as a MultibodyPlant's free-body positions store it."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rotation_log(R) -> np.ndarray:
    """log(R) as angle * axis (3,), angle in [0, pi], for a rotation matrix
    R (3 x 3 array or rows): `rotation_log_floats` as an array."""
    return np.array(rotation_log_floats(R))


def rotation_log_floats(R) -> tuple:
    """log(R) as angle * axis, a tuple of 3 floats, angle in [0, pi], for a
    rotation matrix R (3 x 3 array or rows).  Closed form angle =
    atan2(|v| / 2, (tr R - 1) / 2), v = (r21 - r12, r02 - r20, r10 - r01);
    within ~0.45 rad of pi, where v vanishes, the axis comes from the
    symmetric part of R projected onto SO(3)."""
    rows = R.tolist() if hasattr(R, "tolist") else R
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rows
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    if c < -0.9:
        return tuple(_log_near_pi(np.array(rows, dtype=float)).tolist())
    vx, vy, vz = r21 - r12, r02 - r20, r10 - r01
    s = 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz)
    angle = math.atan2(s, c)
    f = (0.5 * (1.0 + angle * angle / 6.0) if angle < 1e-4
         else 0.5 * angle / s)
    return (f * vx, f * vy, f * vz)


def _log_near_pi(R: np.ndarray) -> np.ndarray:
    """rotation_log for an angle near pi: R projected onto SO(3) (SVD),
    then (R + R^T) / 2 - cos(angle) I = (1 - cos(angle)) a a^T gives the
    axis a up to sign, and the skew part 2 sin(angle) a its sign."""
    U, _, Vt = np.linalg.svd(R)
    if np.linalg.det(U @ Vt) < 0:
        U[:, -1] = -U[:, -1]
    R = U @ Vt
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    c = min(1.0, max(-1.0, 0.5 * (np.trace(R) - 1.0)))
    angle = math.atan2(0.5 * float(np.linalg.norm(v)), c)
    B = 0.5 * (R + R.T) - c * np.eye(3)
    i = int(np.argmax(np.diag(B)))
    axis = B[:, i] / math.sqrt(max(B[i, i] * (1.0 - c), 1e-300))
    if float(axis @ v) < 0:
        axis = -axis
    return angle * axis / np.linalg.norm(axis)
