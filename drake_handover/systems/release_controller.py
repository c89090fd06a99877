"""`ReleaseController`: the robots let go of the box and open.

The opening law u_o is a Cartesian impedance of each pad toward its pose
latched at the release, moved `opening[0]` out along the pad's own normal
(-z of pad_contact: away from the face) and `opening[1]` up, with gravity
compensation and joint damping, on the arms' model:

    u_o = g(q) + sum_i J_i^T [K_r log(R_i* R_i^T) - D_r w_i;
                              K_t (p_i* - p_i) - D_t p_dot_i] - D_q v

(g: the torque gravity needs; p_i*, R_i*: latched, moved as above).  Its
damping, D_q + sum_i J_i^T diag(D_r, D_t) J_i in the joints, is limited to
what a 1 kHz controller can apply (discrete_damping.limit_damping, on each
joint's smallest effective inertia at the plant's default posture): the
pad's rotational damping on the iiwa's light last joint alone is 4x that
bound.  It never looks at the box or the mocap (u2 never chases the box).  Until the
first release (blend > 0) it holds the poses latched at its first update.

Outputs (14 each, clipped at the effort limits):
  contact_actuation = (1 - alpha) u_contact + alpha u_o  (the selector's
                      u_contact: alpha 0 -> 1 ramps u1's squeeze down)
  free_actuation    = u_o                                (the selector's u_free)

Ports
  inputs   robot_state (28), u_contact (14, u1), blend (1, alpha),
           opening (2, [out, up] m)
  outputs  contact_actuation (14), free_actuation (14)
  discrete state: latch (1: 0 none, 1 initial, 2 at the release),
    pad_positions (6), pad_rotations (18, row-major), u_o (14)

Layer: systems.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_handover.control.discrete_damping import limit_damping
from drake_handover.control.rotation import rotation_log
from drake_handover.systems.impedance import plant_effort_limits


@dataclass(frozen=True)
class OpeningGains:
    translational_stiffness: float = 800.0
    translational_damping: float = 60.0
    rotational_stiffness: float = 40.0
    rotational_damping: float = 3.0
    joint_damping: float = 1.0


class ReleaseController(LeafSystem):
    """See the module doc.  `plant`: the arms-only plant; `pad_frames`:
    (left, right) pad_contact frames."""

    def __init__(self, plant, pad_frames, gains: OpeningGains = OpeningGains(),
                 period: float = 0.001):
        super().__init__()
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._n = n = plant.num_velocities()
        self._pads = tuple(pad_frames)
        self._g = gains
        self._limits = plant_effort_limits(plant)
        self._period = float(period)
        # Each joint's smallest effective inertia 1 / (M^-1)_ii, the scale
        # of the damping's bound (the last joint's barely moves with q).
        self._inertia = 1.0 / np.diag(np.linalg.inv(
            plant.CalcMassMatrix(self._ctx)))
        self._x = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._u1 = self.DeclareVectorInputPort("u_contact", n)
        self._blend = self.DeclareVectorInputPort("blend", 1)
        self._opening = self.DeclareVectorInputPort("opening", 2)
        self._latch_state = self.DeclareDiscreteState(1)
        self._p_state = self.DeclareDiscreteState(6)
        self._R_state = self.DeclareDiscreteState(18)
        self._u_state = self.DeclareDiscreteState(n)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("free_actuation", self._u_state)
        self.DeclareVectorOutputPort("contact_actuation", n,
                                     self._calc_contact)

    def _poses(self, x):
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        world = plant.world_frame()
        out = []
        for f in self._pads:
            X = plant.CalcRelativeTransform(ctx, world, f)
            J = plant.CalcJacobianSpatialVelocity(
                ctx, JacobianWrtVariable.kV, f, np.zeros(3), world, world)
            out.append((X.translation(), X.rotation().matrix(), J))
        return out

    def law(self, x, p_latched, R_latched, opening) -> np.ndarray:
        """u_o (14, unclipped) at state x toward the latched poses (p: 6,
        R: 18 row-major) moved by opening = [out, up]."""
        g, n = self._g, self._n
        v = x[n:]
        poses = self._poses(x)
        tau = -self._plant.CalcGravityGeneralizedForces(self._ctx)
        damping = g.joint_damping * np.eye(n)
        c = np.array([g.rotational_damping] * 3
                     + [g.translational_damping] * 3)
        up = np.array([0.0, 0.0, 1.0])
        for i, (p, R, J) in enumerate(poses):
            R_star = np.asarray(R_latched[9 * i:9 * i + 9]).reshape(3, 3)
            normal = R_star[:, 2]
            p_star = (np.asarray(p_latched[3 * i:3 * i + 3])
                      - opening[0] * normal + opening[1] * up)
            w = np.concatenate([
                g.rotational_stiffness * rotation_log(R_star @ R.T),
                g.translational_stiffness * (p_star - p)])
            tau = tau + J.T @ w
            damping = damping + (J.T * c) @ J
        tau = tau - limit_damping(damping, self._inertia,
                                  self._period) @ v
        return tau

    def _update(self, context, discrete_state):
        x = self._x.Eval(context)
        latch = context.get_discrete_state(self._latch_state).value()[0]
        releasing = self._blend.Eval(context)[0] > 0.0
        if latch < 0.5 or (releasing and latch < 1.5):
            poses = self._poses(x)
            p = np.concatenate([pp for pp, _, _ in poses])
            R = np.concatenate([RR.ravel() for _, RR, _ in poses])
            discrete_state.set_value(self._p_state, p)
            discrete_state.set_value(self._R_state, R)
            discrete_state.set_value(self._latch_state,
                                     [2.0 if releasing else 1.0])
        else:
            p = context.get_discrete_state(self._p_state).value()
            R = context.get_discrete_state(self._R_state).value()
        u = self.law(x, p, R, self._opening.Eval(context))
        discrete_state.set_value(self._u_state,
                                 np.clip(u, -self._limits, self._limits))

    def _calc_contact(self, context, output):
        a = float(np.clip(self._blend.Eval(context)[0], 0.0, 1.0))
        u_o = context.get_discrete_state(self._u_state).value()
        if a <= 0.0:
            output.SetFromVector(self._u1.Eval(context))
            return
        u = (1.0 - a) * self._u1.Eval(context) + a * u_o
        output.SetFromVector(np.clip(u, -self._limits, self._limits))
