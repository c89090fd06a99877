"""exp_rotation equals Drake's AngleAxis rotation."""

import numpy as np
import numpy.testing as npt

from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix

from drake_handover.control.rotation import exp_rotation


def test_exp_rotation_matches_drake():
    rng = np.random.default_rng(0)
    for w in list(rng.normal(size=(20, 3))) + [np.zeros(3), [1e-14, 0, 0]]:
        w = np.asarray(w, dtype=float)
        angle = np.linalg.norm(w)
        axis = w / angle if angle > 0 else np.array([1.0, 0.0, 0.0])
        R = RotationMatrix(AngleAxis(angle, axis)).matrix()
        npt.assert_allclose(exp_rotation(w), R, atol=1e-12)


def test_quaternion_to_rotation_matches_drake():
    from pydrake.common.eigen_geometry import Quaternion
    from drake_handover.control.rotation import quaternion_to_rotation
    rng = np.random.default_rng(1)
    for q in rng.normal(size=(20, 4)):
        R = RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()
        npt.assert_allclose(quaternion_to_rotation(3.0 * q), R, atol=1e-12)


def test_rotation_log_inverts_exp_and_matches_drake_near_pi():
    from drake_handover.control.rotation import rotation_log
    rng = np.random.default_rng(2)
    ws = [w / np.linalg.norm(w) * a for w, a in
          zip(rng.normal(size=(40, 3)), np.linspace(0.0, np.pi - 1e-3, 40))]
    for w in ws + [np.zeros(3), np.array([1e-6, 0.0, 0.0])]:
        R = exp_rotation(w)
        npt.assert_allclose(rotation_log(R), w, atol=1e-9)
        # The rows as plain lists give the same.
        npt.assert_array_equal(rotation_log(R.tolist()), rotation_log(R))
        aa = RotationMatrix(R).ToAngleAxis()
        npt.assert_allclose(rotation_log(R), aa.angle() * aa.axis(),
                            atol=1e-9)


def test_rotation_log_floats_is_rotation_log_as_floats():
    from drake_handover.control.rotation import rotation_log, rotation_log_floats
    rng = np.random.default_rng(3)
    for w in list(rng.normal(size=(10, 3))) + [np.array([0.0, 0.0, 3.1])]:
        R = exp_rotation(w)
        out = rotation_log_floats(R)
        assert isinstance(out, tuple) and len(out) == 3
        assert all(type(c) is float for c in out)
        npt.assert_array_equal(np.array(out), rotation_log(R))
    # exp_rotation takes the floats as they come.
    npt.assert_array_equal(exp_rotation(out), exp_rotation(np.array(out)))
