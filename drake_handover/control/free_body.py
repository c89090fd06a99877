"""A free body's pose read off a MultibodyPlant's state vector, on plain
floats, to the bit of the plant's own body pose.

  rotation_of_quaternion(w, x, y, z)   the rows of R_WB

The plant stores a free body's positions as [quaternion wxyz, p_WB] and its
velocities as [w_WB, v_WB] (world frame); its body pose is
RigidTransform(RotationMatrix(Quaternion(q)), p).  The blocks read the
state vector (one vector port) instead of the plant's list-valued body-pose
ports.  tests/test_operator.py checks the bits against the plant.

Layer: numerics (no Drake).
"""


def rotation_of_quaternion(w, x, y, z) -> list:
    """The rows of the rotation of quaternion (w, x, y, z), as Drake's
    `RotationMatrix(Quaternion)` (and so a MultibodyPlant's free-body pose)
    computes them, to the bit: 2 / |q|^2 with the squared norm summed as
    (x^2 + z^2) + (y^2 + w^2), then the products of the scaled parts."""
    s = 2.0 / ((x * x + z * z) + (y * y + w * w))
    sx, sy, sz = s * x, s * y, s * z
    swx, swy, swz = sx * w, sy * w, sz * w
    sxx, sxy, sxz = sx * x, sy * x, sz * x
    syy, syz, szz = sy * y, sz * y, sz * z
    return [[1.0 - syy - szz, sxy - swz, sxz + swy],
            [sxy + swz, 1.0 - sxx - szz, syz - swx],
            [sxz - swy, syz + swx, 1.0 - sxx - syy]]
