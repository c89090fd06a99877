"""`Taker`: the simulated person who takes the box back from the robots.

The path is a `hand_path.TakePath` (seeded by the job).  Before the grip
the hand only moves (it reaches in; no force).  At `path.t_grip` the grip
engages: the box's centre-of-mass position and orientation are latched as
the anchor, and from then on the hand applies, at the box's centre of mass,
the grip of `operator.py` (the same spring-damper and its saturation) toward
the anchor moved by the path's lift, plus a feed-forward share of the
weight:

    f = sat(k (p_a + o(t) - p_b) + d (o_dot(t) - v_b)) + share(t) m (-g)
    tau = k_r theta_err + d_r (0 - w_b)

with o(t) = path.offset(t), share(t) = path.share(t), theta_err the
rotation vector from the box's orientation to the anchor's.  The person
never lets go (they take the box away).

Ports
  inputs   body_poses, body_spatial_velocities (the plant's)
  outputs  applied_force (list[ExternallyAppliedSpatialForce], one entry),
           hand_position (3), holding_force (1, the vertical component of
           f, N), engaged (1, 0 before the grip, then 1)
  discrete state (one group each): engaged (1), anchor (12: p (3), R
    row-major (9))

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_handover.planning.hand_path import TakePath
from drake_handover.control.rotation import rotation_log


class Taker(LeafSystem):
    """See the module doc.  `config`: the scenario's OperatorConfig (grip
    stiffness, damping, rotational gains, max_force)."""

    def __init__(self, config, plant, box_body, path: TakePath,
                 period: float = 0.001):
        super().__init__()
        self._c = config
        self._path = path
        self._box = box_body.index()
        self._com = np.asarray(box_body.default_com(), float)
        gravity = np.asarray(plant.gravity_field().gravity_vector(), float)
        self._weight_vec = -float(box_body.default_mass()) * gravity
        self._up = -gravity / np.linalg.norm(gravity)
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._vels = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
        self._engaged_state = self.DeclareDiscreteState(1)
        self._anchor_state = self.DeclareDiscreteState(
            np.concatenate([np.zeros(3), np.eye(3).ravel()]))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0,
                                                    self._latch)
        self.DeclareAbstractOutputPort(
            "applied_force",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_force)
        self.DeclareVectorOutputPort(
            "hand_position", 3, self._calc_hand,
            prerequisites_of_calc={self.time_ticket(),
                                   self.all_state_ticket()})
        self.DeclareVectorOutputPort("holding_force", 1, self._calc_holding)
        self.DeclareVectorOutputPort(
            "engaged", 1, lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._engaged_state).value()),
            prerequisites_of_calc={
                self.discrete_state_ticket(self._engaged_state)})

    @property
    def path(self) -> TakePath:
        return self._path

    def _box_state(self, context):
        X = self._poses.Eval(context)[self._box]
        V = self._vels.Eval(context)[self._box]
        R = X.rotation().matrix()
        r = R @ self._com
        w = V.rotational()
        return (X.translation() + r, V.translational() + np.cross(w, r),
                R, w)

    def _engaged(self, context) -> bool:
        return context.get_discrete_state(self._engaged_state).value()[0] > .5

    def _latch(self, context, state):
        if self._engaged(context) or context.get_time() < self._path.t_grip:
            return EventStatus.DidNothing()
        p, _, R, _ = self._box_state(context)
        state.get_mutable_discrete_state(self._engaged_state).set_value([1.0])
        state.get_mutable_discrete_state(self._anchor_state).set_value(
            np.concatenate([p, R.ravel()]))
        return EventStatus.Succeeded()

    def wrench(self, context) -> np.ndarray:
        """[tau, f] (6) on the box at its centre of mass (module doc)."""
        if not self._engaged(context):
            return np.zeros(6)
        c, t = self._c, context.get_time()
        anchor = context.get_discrete_state(self._anchor_state).value()
        o, o_dot = self._path.offset(t)
        p_b, v_b, R_b, w_b = self._box_state(context)
        f = c.stiffness * (anchor[:3] + o - p_b) + c.damping * (o_dot - v_b)
        norm = float(np.linalg.norm(f))
        if norm > c.max_force:
            f *= c.max_force / norm
        f = f + self._path.share(t) * self._weight_vec
        theta = rotation_log(anchor[3:].reshape(3, 3) @ R_b.T)
        tau = c.rotational_stiffness * theta - c.rotational_damping * w_b
        return np.concatenate([tau, f])

    def _calc_force(self, context, output):
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._box
        force.p_BoBq_B = self._com
        force.F_Bq_W = SpatialForce(self.wrench(context))
        output.set_value([force])

    def _calc_hand(self, context, output):
        t = context.get_time()
        if self._engaged(context):
            anchor = context.get_discrete_state(self._anchor_state).value()
            output.SetFromVector(anchor[:3] + self._path.offset(t)[0])
        else:
            output.SetFromVector(self._path.reach(t))

    def _calc_holding(self, context, output):
        output.SetFromVector([float(self.wrench(context)[3:] @ self._up)])
