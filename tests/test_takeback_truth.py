"""takeback_truth.py: the take-back's metrics on synthetic series."""

import numpy as np
import numpy.testing as npt

from drake_handover.scene import takeback_truth as tt


def test_robot_support_rotates_pad_forces_to_the_world():
    T = 3
    w = np.zeros((12, T))
    w[3:6] = np.array([[0.0], [2.0], [5.0]])         # left pad frame
    w[9:12] = np.array([[1.0], [0.0], [5.0]])
    R = np.zeros((T, 2, 3, 3))
    # Left pad: +y of the pad along world +z; right: pad +x along world z.
    R[:, 0] = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    R[:, 1] = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]])
    npt.assert_allclose(tt.robot_support(w, R), [3.0] * T)
    npt.assert_allclose(tt.pad_force_norms(w)[0],
                        [np.sqrt(29.0), np.sqrt(26.0)])


def _series():
    t = np.arange(0.0, 3.0, 0.01)
    person = np.clip((t - 1.0) / 0.5, 0.0, 1.2)     # 0 -> 1.2 over 1-1.6 s
    robot = 1.0 - person
    touch = np.ones((len(t), 2), bool)
    touch[t >= 1.9] = False
    norms = np.full((len(t), 2), 20.0)
    norms[(t > 1.5) & (t < 1.6)] = 35.0
    return t, person, robot, touch, norms


def test_metrics_of_a_good_takeback():
    t, person, robot, touch, norms = _series()
    m = tt.takeback_metrics(t, person, touch, norms, robot, 0.9, 1.45, 2.0,
                            1.0 + 0 * t, np.zeros_like(t))
    npt.assert_allclose(m["person_carries_time_s"], 1.35)
    npt.assert_allclose(m["release_delay_s"], 0.10)
    npt.assert_allclose(m["exit_delay_s"], 0.1)
    assert m["false_releases"] == 0 and not m["dropped"] and m["success"]
    assert m["tug_peak_force_n"] == 35.0
    npt.assert_allclose(m["tug_pull_down_s"], 0.4 - 0.01, atol=0.011)


def test_false_release_early_exit_and_drop():
    t, person, robot, touch, norms = _series()
    z = np.where(t > 1.2, 0.9, 1.0)
    m = tt.takeback_metrics(t, person, touch, norms, robot, 0.9, 1.1, 1.5,
                            z, np.zeros_like(t))
    assert m["false_releases"] == 1 and m["dropped"] and not m["success"]
    assert m["exit_before_open"] and m["exit_delay_s"] < 0
    # No release at all: no delay, not a success.
    m = tt.takeback_metrics(t, person, touch, norms, robot, 0.9, None, None,
                            1.0 + 0 * t, np.zeros_like(t))
    assert m["release_delay_s"] is None and not m["success"]


def test_estimator_error():
    t = np.linspace(0, 1, 101)
    e = tt.estimator_error(t, t + 0.1, t, 0.2, 0.5)
    npt.assert_allclose([e["rms"], e["max"], e["p95"]], [0.1] * 3)
    assert tt.estimator_error(t, t, t, 2.0, 3.0)["samples"] == 0
