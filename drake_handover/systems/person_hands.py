"""`PersonHands`: the person's two hands as SceneGraph geometry that holds
the box and withdraws after the release (person_hands.py).

The hands are a geometry source of the world's SceneGraph: two boxes of
`operator.hand_size` on one frame F, at `person_hands.hand_offsets` of the
box face `operator.hand_face`.  Their roles: illustration (skin-coloured in
Meshcat) and proximity, filtered against every geometry (the plant's
contact never sees them; the robots pass through them) so that a
ground-truth block measures the robots' clearance to them with
`QueryObject.ComputeSignedDistancePairClosestPoints`, which ignores
filters (systems/hand_clearance.py).  No controller reads them.

F is sampled every `operator.hand_period_s` (`person_hands.hands_frame`
from the box's pose, the person's hand target and whether they hold) and
held in between, so the pose output SceneGraph reads at every plant step
is a cached value; its Python calc runs once per sample.

Ports
  inputs   box_state (13: the box's [quat wxyz, p, w, v]),
           hand_target (3: where the person's hand puts the box's origin),
           holding (1: > 0.5 while the hands hold the box)
  outputs  geometry_pose (FramePoseVector, for SceneGraph), frame (12:
           F's [p, R row-major], the state)
  discrete state  latch (13: [was_holding (-1 before the first sample),
           R_l row-major (9), d (3)]), frame (12)

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.geometry import (Box, CollisionFilterDeclaration, FramePoseVector,
                              GeometryFrame, GeometryInstance, GeometrySet,
                              IllustrationProperties, ProximityProperties,
                              Rgba)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem
from pydrake.systems.primitives import AffineSystem

from drake_handover.control.free_body import rotation_of_quaternion
from drake_handover.scene.hands import hand_offsets, hands_frame

#: The hands' colour in Meshcat.
SKIN = Rgba(0.93, 0.75, 0.6, 1.0)


class PersonHands(LeafSystem):
    """See the module doc.  `offsets`: X_BH (4 x 4) per hand; `size`: the
    hand box [length, width, thickness], m."""

    def __init__(self, scene_graph, offsets, size, period: float,
                 name: str = "hands"):
        super().__init__()
        self.period = float(period)
        self._source = scene_graph.RegisterSource(name)
        self._frame_id = scene_graph.RegisterFrame(
            self._source, GeometryFrame(f"{name}_frame"))
        self.geometry_ids = []
        for i, X_BH in enumerate(offsets):
            gid = scene_graph.RegisterGeometry(
                self._source, self._frame_id, GeometryInstance(
                    RigidTransform(np.asarray(X_BH)), Box(*size),
                    f"{name}_{i}"))
            illustration = IllustrationProperties()
            illustration.AddProperty("phong", "diffuse", SKIN)
            scene_graph.AssignRole(self._source, gid, illustration)
            scene_graph.AssignRole(self._source, gid, ProximityProperties())
            self.geometry_ids.append(gid)
        # Invisible to the plant's contact (and to any filtered query).
        everything = GeometrySet(
            scene_graph.model_inspector().GetAllGeometryIds())
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet(self.geometry_ids), everything))

        self._box = self.DeclareVectorInputPort("box_state", 13)
        self._target = self.DeclareVectorInputPort("hand_target", 3)
        self._holding = self.DeclareVectorInputPort("holding", 1)
        latch0 = np.concatenate([[-1.0], np.eye(3).ravel(), np.zeros(3)])
        self._latch = self.DeclareDiscreteState(latch0)
        self._frame = self.DeclareDiscreteState(
            np.concatenate([np.zeros(3), np.eye(3).ravel()]))
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "geometry_pose", lambda: AbstractValue.Make(FramePoseVector()),
            self._calc_pose,
            prerequisites_of_calc={self.discrete_state_ticket(self._frame)})
        self.DeclareStateOutputPort("frame", self._frame)

    def source_id(self):
        return self._source

    def set_frame(self, context, X_WF) -> None:
        """Sets `context`'s hands frame F to X_WF (a RigidTransform), as a
        sample would; for tests and tools."""
        context.SetDiscreteState(self._frame, np.concatenate(
            [X_WF.translation(), X_WF.rotation().matrix().ravel()]))

    def _update(self, context, discrete_state):
        v = context.get_discrete_state(self._latch).get_value()
        latch = (None if v[0] < 0.0 else
                 (v[0] > 0.5, v[1:10].reshape(3, 3), v[10:13]))
        holding = self._holding.Eval(context)[0] > 0.5
        x = self._box.Eval(context).tolist()
        target = None if holding else self._target.Eval(context)
        R, p, new_latch = hands_frame(
            holding, rotation_of_quaternion(*x[:4]), x[4:7], target, latch)
        if latch is None or new_latch[0] != latch[0]:
            R_l = np.eye(3) if new_latch[1] is None else new_latch[1]
            d = np.zeros(3) if new_latch[2] is None else new_latch[2]
            discrete_state.set_value(self._latch, np.concatenate(
                [[1.0 if new_latch[0] else 0.0], np.ravel(R_l), d]))
        frame = np.concatenate([p, np.ravel(R)])
        if np.array_equal(frame,
                          context.get_discrete_state(self._frame).get_value()):
            if latch is not None and new_latch[0] == latch[0]:
                # Still (the withdrawal done): the caches stay valid.
                return EventStatus.DidNothing()
        else:
            discrete_state.set_value(self._frame, frame)
        return EventStatus.Succeeded()

    def _calc_pose(self, context, output):
        f = context.get_discrete_state(self._frame).get_value()
        poses = FramePoseVector()
        poses.set_value(self._frame_id, RigidTransform(
            RotationMatrix(f[3:].reshape(3, 3)), f[:3]))
        output.set_value(poses)


def add_person_hands(builder, world, scenario, hand_target, holding=None,
                     released=None, name: str = "hands") -> PersonHands:
    """Add `PersonHands` of `scenario.operator` on a box of
    `scenario.world.box_size` to the world's SceneGraph (appended to
    `world.hands`), on the box's pose, wired to `hand_target` (3) and
    either `holding` (1, > 0.5 while holding) or `released` (1, the
    operator's: holding is 1 - released, through a C++ AffineSystem)."""
    config = scenario.operator
    offsets = hand_offsets(scenario.world.box_size, config.hand_face,
                           config.hand_size, config.hand_spacing_m)
    hands = builder.AddNamedSystem(name, PersonHands(
        world.scene_graph, offsets, config.hand_size, config.hand_period_s,
        name=name))
    builder.Connect(hands.GetOutputPort("geometry_pose"),
                    world.scene_graph.get_source_pose_port(hands.source_id()))
    builder.Connect(world.box_state, hands.GetInputPort("box_state"))
    builder.Connect(hand_target, hands.GetInputPort("hand_target"))
    if released is not None:
        invert = builder.AddNamedSystem(f"{name}_holding", AffineSystem(
            D=[[-1.0]], y0=[1.0]))
        builder.Connect(released, invert.get_input_port())
        holding = invert.get_output_port()
    builder.Connect(holding, hands.GetInputPort("holding"))
    world.hands.append(hands)
    return hands
