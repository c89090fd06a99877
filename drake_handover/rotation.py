"""Small rotation helpers on plain floats (numpy only, no Drake).

Shared by the mocap (orientation noise) and the contact controller (the
object's mean orientation), which both need exp([w]x) every step, where
numpy's general routines cost more than the arithmetic.
"""

import math

import numpy as np


def exp_rotation(w) -> np.ndarray:
    """exp([w]x) for a rotation vector w (angle * axis), by Rodrigues'
    formula I + sin(a) K + (1 - cos(a)) K^2 with K = [w / |w|]x."""
    wx, wy, wz = (float(c) for c in w)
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
