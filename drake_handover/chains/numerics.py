"""Build-time numbers the jobs share: postures and heights solved on the
scenario's models before a diagram runs.

  grasp_posture(scenario, box_xyz, standoff)  [q_l, q_r] (14) at a grasp
  handover_posture(ik, scenario, q0)          the IK's posture at standoff
  rest_height(world, scenario)                the box centre resting, m
  held_at_start(scenario)                     the scenario with the arms at
                                              the grasp and the person
                                              holding the box where it starts

handover_posture is a pure function of the scenario (its seed aside): the
last few results are kept by the scenario's repr (every field, floats
exactly), so the diagrams of a Monte Carlo study's seeds solve it once per
process.

Layer: chains (helpers of the sub-diagrams; no systems are added here).
"""

from __future__ import annotations

import collections
import copy
import dataclasses

import numpy as np

from drake_handover.control.grasp_ik import solve_grasp
from drake_handover.scene.plant import make_arms_plant
from drake_handover.scenario import Scenario, ScenarioError

#: handover_posture's results, newest last, by (the scenario's repr with
#: seed 0, q0's bytes); at most _POSTURES_KEPT.
_POSTURES: collections.OrderedDict = collections.OrderedDict()
_POSTURES_KEPT = 8


def grasp_posture(scenario: Scenario, box_xyz, standoff: float) -> np.ndarray:
    """[q_l, q_r] (14) putting each pad_contact origin `standoff` outside its
    grab point of a box (world-aligned) centred at box_xyz, with the pad's
    +z anti-parallel to the grab face's outward normal.  Inverse kinematics
    on the arms-only plant, near the scenario's q0.  Raises ScenarioError
    when the grasp is out of reach."""
    arms = make_arms_plant(scenario)
    q = solve_grasp(arms.plant, arms.left_pad, arms.right_pad, box_xyz,
                    [0.0, 1.0, 0.0], scenario.world.box_size[1] / 2,
                    standoff, arms.q0)
    if q is None:
        raise ScenarioError(
            f"world.box_xyz = {list(map(float, box_xyz))}: the arms cannot "
            "reach both grab faces there; allowed: a box within both arms' "
            "reach (e.g. [0.6, 0.0, 0.7])")
    return q


def handover_posture(ik, scenario: Scenario, q0) -> np.ndarray:
    """Both arms' posture with the pads at standoff on a box resting, axis-
    aligned, at the intercept point: found by the IK itself from q0 (so it
    is the posture the reach converges to, mirror-symmetric for mirrored
    mounts).  The IK's joint centering pulls toward it (ik.centering_posture
    = handover), which keeps the arms well conditioned at the hand-over:
    centering toward q0 (pads facing +x) lets them drift into postures where
    the elbow's 75 deg/s limit throttles the last centimetres.  `ik` must
    be the scenario's (chains.free_space); a scenario solved before in this
    process (the seed aside) returns that result (module doc)."""
    key = (repr(dataclasses.replace(scenario, seed=0)),
           np.asarray(q0, float).tobytes())
    if key in _POSTURES:
        _POSTURES.move_to_end(key)
        return _POSTURES[key].copy()
    q = _settled_handover_posture(ik, scenario, q0)
    _POSTURES[key] = q.copy()
    while len(_POSTURES) > _POSTURES_KEPT:
        _POSTURES.popitem(last=False)
    return q


def _settled_handover_posture(ik, scenario: Scenario, q0) -> np.ndarray:
    cfg = scenario.planner
    x_ic = np.asarray(cfg.intercept_xyz if cfg.intercept_xyz is not None
                      else scenario.operator.handover_xyz, float)
    reach = 0.5 * scenario.world.box_size[1] + cfg.standoff
    y = np.array([0.0, 1.0, 0.0])
    p_d = np.concatenate([x_ic + reach * y, x_ic - reach * y])
    n_d = np.concatenate([-y, y])
    return ik.settle(q0, p_d, n_d, duration_s=2.0)


def rest_height(world, scenario: Scenario) -> float:
    """The box centre's height when it rests on the table top (`world`:
    chains.world.World)."""
    context = world.plant.CreateDefaultContext()
    z_top = world.place_target.CalcPoseInWorld(context).translation()[2]
    return float(z_top + scenario.world.box_size[2] / 2)


def held_at_start(scenario: Scenario):
    """(a copy of `scenario` whose arms start at the grasp posture of the
    box's start pose, at planner.standoff, and whose person holds the box
    where it starts (no approach); that posture (14)).  The start of the
    hold and take-back jobs."""
    box_xyz = np.asarray(scenario.world.box_xyz, float)
    q_grasp = grasp_posture(scenario, box_xyz, scenario.planner.standoff)
    sc = copy.deepcopy(scenario)
    sc.world.left_arm.q0 = [float(v) for v in q_grasp[:7]]
    sc.world.right_arm.q0 = [float(v) for v in q_grasp[7:]]
    sc.operator.handover_xyz = [float(v) for v in box_xyz]
    sc.operator.handover_half_extent = [0.0, 0.0, 0.0]
    return sc, q_grasp
