"""The box as an obstacle of the centralised IK's collision model: a body
welded to the world through a frame whose pose (a context parameter) is set
from where the mocap sees the box, and that pose from [centre, grab axis].

Layer: numerics (the plant and its models).
"""

from __future__ import annotations

import numpy as np

from pydrake.geometry import Box
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia

from drake_handover.scenario import Scenario, ScenarioError

#: The IK's box obstacle: its instance, body and pose frame (the frame's
#: pose in the world is a context parameter: where the mocap sees the box).
BOX_OBSTACLE = "box_obstacle"
BOX_OBSTACLE_POSE = "box_obstacle_pose"
#: Where the obstacle waits while no box is seen, world, m.
BOX_OBSTACLE_PARKED = (0.0, 0.0, -10.0)


def add_box_obstacle(plant: MultibodyPlant, scenario: Scenario) -> None:
    """The box as an obstacle of the IK's model: a body welded to the
    world through frame BOX_OBSTACLE_POSE (moved by setting that frame's
    pose in a context), with the box's collision shape grown by
    ik.box_clearance - ik.safety_distance per side, so that the collision
    constraint's safety distance keeps the arm links box_clearance from
    the box itself (the IK filters the pads' links against it)."""
    grow = scenario.ik.box_clearance - scenario.ik.safety_distance
    size = [float(v) + 2.0 * grow for v in scenario.world.box_size]
    if min(size) <= 0.0:
        raise ScenarioError(
            f"ik.box_clearance = {scenario.ik.box_clearance!r} is out of "
            "range; allowed: 0 (no obstacle) or more than ik.safety_distance "
            f"- {0.5 * min(scenario.world.box_size):g} (half the box's "
            "smallest side), metres")
    instance = plant.AddModelInstance(BOX_OBSTACLE)
    body = plant.AddRigidBody(BOX_OBSTACLE, instance,
                              SpatialInertia.SolidBoxWithMass(1.0, *size))
    frame = plant.AddFrame(FixedOffsetFrame(
        BOX_OBSTACLE_POSE, plant.world_frame(),
        RigidTransform(list(BOX_OBSTACLE_PARKED))))
    plant.WeldFrames(frame, body.body_frame())
    plant.RegisterCollisionGeometry(body, RigidTransform(), Box(*size),
                                    BOX_OBSTACLE, CoulombFriction(0.5, 0.5))


def box_transform(box_pose) -> RigidTransform:
    """X_WB of a box seen as [centre, grab axis] (6): y_B along the axis,
    z_B the world's up made orthogonal to it, x_B = y_B x z_B; NaN (or a
    degenerate axis): BOX_OBSTACLE_PARKED."""
    p = np.asarray(box_pose[:3], float)
    y = np.asarray(box_pose[3:6], float)
    n = float(np.linalg.norm(y))
    if not (np.isfinite(p).all() and np.isfinite(y).all()) or n < 1e-6:
        return RigidTransform(list(BOX_OBSTACLE_PARKED))
    y = y / n
    z = np.array([0.0, 0.0, 1.0]) - y[2] * y
    nz = float(np.linalg.norm(z))
    if nz < 1e-6:                             # the axis is vertical
        z = np.array([1.0, 0.0, 0.0]) - y[0] * y
        nz = float(np.linalg.norm(z))
    z = z / nz
    R = np.column_stack([np.cross(y, z), y, z])
    return RigidTransform(RotationMatrix(R), p)
