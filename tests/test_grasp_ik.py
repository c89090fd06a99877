"""control/grasp_ik.py: the two-pad grasp as inverse kinematics (the
planner's reach check)."""

import numpy as np
import pytest

from drake_handover import load_scenario
from drake_handover.control.grasp_ik import (ANGLE_TOLERANCE,
                                             POSITION_TOLERANCE, solve_grasp)
from drake_handover.scene.plant import make_arms_plant

PRIOR = np.array([0.6, 0.0, 0.7])


@pytest.fixture(scope="module")
def arms():
    return make_arms_plant(load_scenario("handover"))


def _pads(arms, q):
    context = arms.plant.CreateDefaultContext()
    arms.plant.SetPositions(context, q)
    return [f.CalcPoseInWorld(context) for f in (arms.left_pad,
                                                 arms.right_pad)]


@pytest.mark.parametrize("yaw_deg", [0.0, 25.0, -25.0])
def test_the_pads_sit_at_their_grab_points_facing_the_box(arms, yaw_deg):
    a = np.radians(yaw_deg)
    axis = np.array([-np.sin(a), np.cos(a), 0.0])
    q = solve_grasp(arms.plant, arms.left_pad, arms.right_pad, PRIOR, axis,
                    0.2, 0.01, arms.q0)
    assert q is not None
    lo = arms.plant.GetPositionLowerLimits()
    hi = arms.plant.GetPositionUpperLimits()
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    for X, sign in zip(_pads(arms, q), (1.0, -1.0)):
        target = PRIOR + sign * 0.21 * axis
        assert np.max(np.abs(X.translation() - target)) <= \
            POSITION_TOLERANCE + 1e-6
        # The pad's +z against the face's outward normal (within the
        # solver's feasibility tolerance beyond the constraint's).
        cos = X.rotation().matrix()[:, 2] @ (-sign * axis)
        assert np.arccos(min(1.0, cos)) <= ANGLE_TOLERANCE + 1e-5


def test_a_box_beyond_both_arms_has_no_grasp(arms):
    assert solve_grasp(arms.plant, arms.left_pad, arms.right_pad,
                       [1.3, 0.0, 0.7], [0, 1, 0], 0.2, 0.01,
                       arms.q0) is None


def test_several_guesses_return_the_first_that_succeeds(arms):
    at_prior = solve_grasp(arms.plant, arms.left_pad, arms.right_pad, PRIOR,
                           [0, 1, 0], 0.2, 0.01, arms.q0)
    guesses = np.vstack([arms.q0, at_prior])
    rng = np.random.default_rng(3)
    for _ in range(6):
        centre = PRIOR + rng.uniform(-0.15, 0.15, 3)
        one = [solve_grasp(arms.plant, arms.left_pad, arms.right_pad, centre,
                           [0, 1, 0], 0.2, 0.01, g) for g in guesses]
        both = solve_grasp(arms.plant, arms.left_pad, arms.right_pad, centre,
                           [0, 1, 0], 0.2, 0.01, guesses)
        first = next((q for q in one if q is not None), None)
        if first is None:
            assert both is None
        else:
            np.testing.assert_array_equal(both, first)
