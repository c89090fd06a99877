"""Can both arms grasp a box here?  The two-pad grasp as inverse kinematics
on the arms-only plant (Drake's `InverseKinematics`; no systems).

`solve_grasp` puts each pad_contact origin `standoff` outside its grab point
of a box centred at `centre` whose grab axis (right -> left face normal,
unit) is `axis`, with the pad's +z anti-parallel to its face's outward
normal, near the posture `q_guess`.  It returns the posture, or None where
the solver finds none within the joint limits.  The IK is local: from a
single guess it can miss a reachable grasp, so `q_guess` may be a list of
postures (rows), tried in turn until one succeeds (cost and initial guess
both that row).

Layer: numerics (Drake's multibody IK, no systems).
"""

from __future__ import annotations

import numpy as np

from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

#: The position tolerance of each pad, m, and of its normal, rad.
POSITION_TOLERANCE = 1e-4
ANGLE_TOLERANCE = 1e-3


def solve_grasp(plant, left_pad, right_pad, centre, axis, half_width: float,
                standoff: float, q_guess):
    """[q_l, q_r] (plant's positions) or None (module doc)."""
    guesses = np.atleast_2d(np.asarray(q_guess, float))
    for guess in guesses:
        q = _solve_grasp(plant, left_pad, right_pad, centre, axis,
                         half_width, standoff, guess)
        if q is not None:
            return q
    return None


def _solve_grasp(plant, left_pad, right_pad, centre, axis, half_width,
                 standoff, q_guess):
    ik = InverseKinematics(plant, plant.CreateDefaultContext())
    q = ik.q()
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    centre = np.asarray(centre, float)
    for frame, sign in ((left_pad, 1.0), (right_pad, -1.0)):
        p = centre + sign * (half_width + standoff) * axis
        ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(),
                                 p - POSITION_TOLERANCE,
                                 p + POSITION_TOLERANCE)
        ik.AddAngleBetweenVectorsConstraint(
            plant.world_frame(), -sign * axis, frame,
            np.array([0.0, 0.0, 1.0]), 0.0, ANGLE_TOLERANCE)
    ik.prog().AddQuadraticErrorCost(np.eye(len(q_guess)), q_guess, q)
    ik.prog().SetInitialGuess(q, q_guess)
    result = Solve(ik.prog())
    return result.GetSolution(q) if result.is_success() else None
